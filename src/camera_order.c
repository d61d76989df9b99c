/*
 * camera_order.c: the order of the free cameras in the envelope solver's
 * S, whose work and storage follow its envelope (Triggs et al., section
 * 6.3), whatever the user's numbering: the given one when it is good,
 * else reverse Cuthill-McKee's (ordering.c).
 *
 * "Good": the envelope factorization work of the given order is at most
 * ORDER_KEEP times that of RCM's.  Sequences come in a good order, and
 * then nothing changes, bit for bit.
 *
 * Copyright (c) 2026 The sba developers.  BSD-2-Clause, see LICENSE.
 */
#include <stdlib.h>

#include "envchol.h"
#include "ordering.h"
#include "schur.h"

#define ORDER_KEEP 1.1

/* the envelope of S in the order perm (NULL: the given one) into *first,
   and its factorization work in bs^3; < 0 when out of memory */
static double envelope_of(const struct sbai_problem *pb, const int *perm,
                          int **first)
{
  struct sbai_env env;
  int maxq;
  double w = -1.0;
  *first = NULL;
  if (sbai_schur_envelope(pb, perm, first, &maxq)) return -1.0;
  if (!sbai_env_alloc(&env, pb->m - pb->mcon, *first)) {
    w = sbai_env_work(&env);
    sbai_env_free(&env);
  }
  return w;
}

int sbai_camera_order(const struct sbai_problem *pb, int **perm_out,
                      int **first_out)
{
  const int nfc = pb->m - pb->mcon;
  int *perm = NULL, *f0 = NULL, *f1 = NULL, maxq;
  double w0, w1;
  *perm_out = NULL;
  if (first_out) *first_out = NULL;
  if (!pb->cnp || !pb->pnp || nfc < 3) { /* nothing to order */
    return first_out ? sbai_schur_envelope(pb, NULL, first_out, &maxq) : 0;
  }
  perm = malloc((size_t)nfc * sizeof(int));
  if (!perm || sbai_order_rcm(pb, perm)) goto fail;
  w0 = envelope_of(pb, NULL, &f0);
  w1 = envelope_of(pb, perm, &f1);
  if (w0 < 0.0 || w1 < 0.0) goto fail;
  if (w0 <= ORDER_KEEP * w1) { /* the given order is good enough */
    free(perm);
    free(f1);
    perm = NULL;
  } else {
    free(f0);
    f0 = f1;
  }
  *perm_out = perm;
  if (first_out) *first_out = f0;
  else free(f0);
  return 0;
fail:
  free(perm);
  free(f0);
  free(f1);
  return SBA_ERROR;
}
