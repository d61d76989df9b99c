/* ordering.c: placeholder (identity), replaced by the ordering branch */
#include "ordering.h"
int sbai_order_rcm(const struct sbai_problem *pb, int *perm)
{
  int j;
  for (j = 0; j < pb->m - pb->mcon; ++j) perm[j] = j;
  return 0;
}
