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

/* the factorization work of the envelope of S in the order perm (NULL:
   the given one), in bs^3; < 0 when out of memory */
static double envelope_work(const struct sbai_problem *pb, const int *perm)
{
  struct sbai_env env;
  int *first = NULL, maxq;
  double w = -1.0;
  if (sbai_schur_envelope(pb, perm, &first, &maxq)) return -1.0;
  if (!sbai_env_alloc(&env, pb->m - pb->mcon, first)) {
    w = sbai_env_work(&env);
    sbai_env_free(&env);
  }
  free(first);
  return w;
}

int sbai_camera_order(const struct sbai_problem *pb, int **perm_out)
{
  const int nfc = pb->m - pb->mcon;
  int *perm = NULL;
  double w0, w1;
  *perm_out = NULL;
  if (!pb->cnp || !pb->pnp || nfc < 3) return 0; /* nothing to order */
  perm = malloc((size_t)nfc * sizeof(int));
  if (!perm || sbai_order_rcm(pb, perm)) goto fail;
  w0 = envelope_work(pb, NULL);
  w1 = envelope_work(pb, perm);
  if (w0 < 0.0 || w1 < 0.0) goto fail;
  if (w0 <= ORDER_KEEP * w1) { /* the given order is good enough */
    free(perm);
    return 0;
  }
  *perm_out = perm;
  return 0;
fail:
  free(perm);
  return SBA_ERROR;
}
