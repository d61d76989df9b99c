/* ordering.h: placeholder, replaced by the ordering branch */
#ifndef SBA_ORDERING_H
#define SBA_ORDERING_H
#include "sba_internal.h"
int sbai_order_rcm(const struct sbai_problem *pb, int *perm);
#endif
