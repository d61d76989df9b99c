/*
 * solver_blockdiag.c: motion only (pnp == 0) and structure only (cnp ==
 * 0).  Without points to eliminate, the augmented normal matrix is block
 * diagonal: each free camera's (U_j + mu I) da_j = eps_a_j, or each free
 * point's (V_i + mu I) db_i = eps_b_i, solved block by block (the sba
 * paper's sections 3.2 and 3.3).  Motion only with shared blocks
 * (shared.c): the block diagonal U* bordered by Y, the border eliminated
 * last.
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

/* motion only with shared blocks: [U* Y; Y^T G*] [da; dg] = [eps_a;
   eps_g], U* block by block for eps_a and Y's columns, then the border */
static int bd_bordered(struct blockdiag *b, const struct sbai_problem *pb,
                       const struct sbai_normal *ne, double mu, double *dp)
{
  const int cnp = pb->cnp;
  const size_t nr = (size_t)pb->m * cnp, ncols = (size_t)pb->ng * pb->gnp;
  const size_t ucnt = (size_t)cnp * cnp;
  double *E, *X, *F0, *rg;
  int *rowof, *pos, j, a, st = SBAI_OK;
  size_t c;

  E = malloc((2 * ncols * nr + ncols * (ncols + 1) + 1) * sizeof(double));
  rowof = malloc(((size_t)pb->m + cnp + 1) * sizeof(int));
  if (!E || !rowof) {
    free(E);
    free(rowof);
    return SBAI_FATAL;
  }
  X = E + ncols * nr, F0 = X + ncols * nr, rg = F0 + ncols * ncols;
  pos = rowof + pb->m;
  for (j = 0; j < pb->m; ++j) rowof[j] = j < pb->mcon ? -1 : j * cnp;
  for (a = 0; a < cnp; ++a) pos[a] = a;
  sbai_border_form(pb, ne, mu, nr, rowof, pos, E, F0, rg); /* no points */
  memset(X, 0, ncols * nr * sizeof(double));
  for (j = pb->mcon; j < pb->m && st == SBAI_OK; ++j) {
    const size_t r0 = (size_t)j * cnp;
    memcpy(b->blk, ne->U + (size_t)j * ucnt, ucnt * sizeof(double));
    for (a = 0; a < cnp; ++a) b->blk[a * cnp + a] += mu;
    if (sbai_chol_lower(b->blk, cnp)) {
      st = SBAI_NOT_PD;
      break;
    }
    sbai_chol_solve(b->blk, ne->g + r0, dp + r0, cnp);
    for (c = 0; c < ncols; ++c)
      sbai_chol_solve(b->blk, E + c * nr + r0, X + c * nr + r0, cnp);
  }
  if (st == SBAI_OK &&
      sbai_border_finish(pb, nr, E, X, F0, rg, dp, dp + pb->goff))
    st = SBAI_NOT_PD;
  free(E);
  free(rowof);
  return st;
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
  } else if (pb->ng) {
    const int st = bd_bordered(b, pb, ne, mu, dp);
    if (st != SBAI_OK) return st;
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
