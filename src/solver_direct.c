/*
 * solver_direct.c: the step of a Cholesky solver of the reduced camera
 * system (solver.h): the points eliminated into S (schur.c), S factored
 * and solved by the solver's own factorization, the points back
 * substituted, and the model's predicted reduction, which for an exact
 * solve of (J^T J + mu I) dp = g is L(0) - L(dp) = dp^T (mu dp + g)
 * (Madsen, Nielsen and Tingleff, "Methods for non-linear least squares
 * problems", eq. 3.10).  With shared blocks (shared.c) S has a dense
 * border, ordered last: S is factored once and solved for the right-hand
 * side and the border's columns together, then the border's own small
 * Schur complement gives the shared step (block elimination: the exact
 * solution of the bordered system).
 *
 * Copyright (c) 2026 The sba developers.  BSD-2-Clause, see LICENSE.
 */
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "schur.h"
#include "solver.h"

/* The bordered step's linear algebra, after the elimination of the points:
   rhs (nr) := da in S's order, dg (ncols) the shared step.  0, SBAI_*
   from the factorization, or SBAI_FATAL when out of memory. */
static int bordered(struct sbai_schur *sc, const struct sbai_direct_ops *ops,
                    void *fs, const struct sbai_problem *pb,
                    const struct sbai_normal *ne, double mu, int formS,
                    double *dg)
{
  const int cnp = pb->cnp, bs = sc->bs;
  const size_t nr = formS ? (size_t)sc->nfc * bs : 0;
  const size_t ncols = (size_t)pb->ng * pb->gnp;
  double *R, *E, *F0, *rg;
  int *rowof, *pos, j, a, st = SBAI_OK;

  R = malloc(((2 * ncols + 1) * nr + ncols * (ncols + 1) + 1) *
             sizeof(double));
  rowof = malloc(((size_t)pb->m + cnp + 1) * sizeof(int));
  if (!R || !rowof) {
    free(R);
    free(rowof);
    return SBAI_FATAL;
  }
  E = R + (ncols + 1) * nr; /* R: y then X, E, F0, rg */
  F0 = E + ncols * nr;
  rg = F0 + ncols * ncols;
  pos = rowof + pb->m;
  for (j = 0; j < pb->m; ++j)
    rowof[j] = !formS || j < pb->mcon
                   ? -1
                   : (sc->perm ? sc->perm[j - pb->mcon] : j - pb->mcon) * bs;
  for (a = 0; a < cnp; ++a) pos[a] = -1;
  for (a = 0; a < bs; ++a) pos[sc->act[a]] = a;
  a = sbai_border_form(pb, ne, mu, nr, rowof, pos, E, F0, rg);
  if (a) {
    st = a == 1 ? SBAI_NOT_PD : SBAI_FATAL;
  } else {
    memcpy(R, sc->rhs, nr * sizeof(double));
    memcpy(R + nr, E, ncols * nr * sizeof(double));
    if (formS)
      st = ops->factor_solve(fs, R, (int)ncols + 1,
                             sbai_team(pb, sc->nthreads));
    if (st == SBAI_OK &&
        sbai_border_finish(pb, nr, E, R + nr, F0, rg, R, dg))
      st = SBAI_NOT_PD;
    if (st == SBAI_OK) memcpy(sc->rhs, R, nr * sizeof(double));
  }
  free(R);
  free(rowof);
  return st;
}

int sbai_direct_solve(struct sbai_schur *sc, const struct sbai_direct_ops *ops,
                      void *fs, const struct sbai_problem *pb,
                      const struct sbai_normal *ne,
                      const struct sbai_solve_in *in, double *dp,
                      struct sbai_solve_out *out)
{
  const double mu = in->mu;
  const size_t np = pb->nparams;
  const int bs = sbai_schur_active(sc, pb, ne);
  const int formS = bs > 0 && sc->nfc > 0;
  double dL = 0.0;
  size_t q;
  int st;

  memset(dp, 0, np * sizeof(double));
  out->iters = 0;
  out->dL = 0.0;
  if (formS && ops->layout(fs, bs)) return SBAI_FATAL;
  if (sbai_schur_eliminate(sc, pb, ne, mu, formS ? ops->store(fs) : NULL))
    return SBAI_NOT_PD;
  if (pb->ng) { /* the border ordered last */
    struct sbai_normal nb = *ne;
    double *dg = dp + pb->goff;
    st = bordered(sc, ops, fs, pb, ne, mu, formS, dg);
    if (st != SBAI_OK) return st;
    /* eq. 23 with eps_b - Z dg */
    nb.g = malloc((np + 1) * sizeof(double));
    if (!nb.g) return SBAI_FATAL;
    memcpy(nb.g, ne->g, np * sizeof(double));
    sbai_shared_point_rhs(pb, ne->jac, dg, nb.g + (size_t)pb->m * pb->cnp);
    st = sbai_schur_back(sc, pb, &nb, mu, dp);
    free(nb.g);
    if (st) return SBAI_NOT_PD;
  } else if (formS) {
    st = ops->factor_solve(fs, sc->rhs, 1, sbai_team(pb, sc->nthreads));
    if (st != SBAI_OK) return st;
  }
  if (!pb->ng && sbai_schur_back(sc, pb, ne, mu, dp)) return SBAI_NOT_PD;
  for (q = 0; q < np; ++q)
    if (!isfinite(dp[q])) return SBAI_NOT_PD;
  for (q = 0; q < np; ++q) dL += dp[q] * (mu * dp[q] + ne->g[q]);
  out->dL = dL;
  return SBAI_OK;
}
