/*
 * solver_blockdiag.c: motion only (pnp == 0) and structure only (cnp ==
 * 0).  Without points to eliminate, the augmented normal matrix is block
 * diagonal: each free camera's (U_j + mu I) da_j = eps_a_j, or each free
 * point's (V_i + mu I) db_i = eps_b_i, solved block by block (the sba
 * paper's sections 3.2 and 3.3).
 *
 * Copyright (c) 2026 The sba developers.  BSD-2-Clause, see LICENSE.
 */
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "schur.h"
#include "smallmat.h"
#include "solver.h"

struct blockdiag {
  double *blk; /* one block, max(cnp, pnp)^2 */
};

static void bd_free(void *state)
{
  struct blockdiag *b = state;
  if (!b) return;
  free(b->blk);
  free(b);
}

static int bd_alloc(void **state, const struct sbai_problem *pb,
                    const struct sba_options *o)
{
  const size_t k = (size_t)(pb->cnp > pb->pnp ? pb->cnp : pb->pnp);
  struct blockdiag *b = calloc(1, sizeof *b);
  (void)o;
  *state = b;
  if (b) b->blk = malloc((k * k + 1) * sizeof(double));
  if (!b || !b->blk) {
    bd_free(b);
    *state = NULL;
    return SBA_ERROR;
  }
  return 0;
}

static int bd_solve(void *state, const struct sbai_problem *pb,
                    const struct sbai_normal *ne,
                    const struct sbai_solve_in *in, double *dp,
                    struct sbai_solve_out *out)
{
  struct blockdiag *b = state;
  const int cnp = pb->cnp, pnp = pb->pnp;
  const size_t ucnt = (size_t)cnp * cnp, np = pb->nparams;
  const double mu = in->mu, *ga = ne->g, *gb = ne->g + (size_t)pb->m * cnp;
  double *da = dp, *db = dp + (size_t)pb->m * cnp, dL = 0.0;
  size_t q;
  int i, j, a;

  memset(dp, 0, np * sizeof(double));
  out->iters = 0;
  out->dL = 0.0;
  if (!cnp) { /* structure only: db_i = V*_i^-1 eps_b_i */
    for (i = pb->ncon; i < pb->n; ++i) {
      if (sbai_vstar_inverse(ne, i, pnp, mu, b->blk)) return SBAI_NOT_PD;
      sbai_matvec(db + (size_t)i * pnp, b->blk, gb + (size_t)i * pnp, pnp,
                  pnp);
    }
  } else { /* motion only: S = U*, block diagonal */
    for (j = pb->mcon; j < pb->m; ++j) {
      memcpy(b->blk, ne->U + (size_t)j * ucnt, ucnt * sizeof(double));
      for (a = 0; a < cnp; ++a) b->blk[a * cnp + a] += mu;
      if (sbai_chol_lower(b->blk, cnp)) return SBAI_NOT_PD;
      sbai_chol_solve(b->blk, ga + (size_t)j * cnp, da + (size_t)j * cnp,
                      cnp);
    }
  }
  for (q = 0; q < np; ++q)
    if (!isfinite(dp[q])) return SBAI_NOT_PD;
  for (q = 0; q < np; ++q) dL += dp[q] * (mu * dp[q] + ne->g[q]);
  out->dL = dL;
  return SBAI_OK;
}

/* reported as the dense solver, which it is, block by block */
const struct sbai_solver_type sbai_solver_blockdiag = {
    "block-diagonal", SBA_SOLVER_DENSE, 0, bd_alloc, bd_solve, bd_free};
