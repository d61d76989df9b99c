/*
 * solver_direct.c: the step of a Cholesky solver of the reduced camera
 * system (solver.h): the points eliminated into S (schur.c), S factored
 * and solved by the solver's own factorization, the points back
 * substituted, and the model's predicted reduction, which for an exact
 * solve of (J^T J + mu I) dp = g is L(0) - L(dp) = dp^T (mu dp + g)
 * (Madsen, Nielsen and Tingleff, "Methods for non-linear least squares
 * problems", eq. 3.10).
 *
 * Copyright (c) 2026 The sba developers.  BSD-2-Clause, see LICENSE.
 */
#include <math.h>
#include <string.h>

#include "schur.h"
#include "solver.h"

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
  if (formS) {
    st = ops->factor_solve(fs, sc->rhs, sbai_team(pb, sc->nthreads));
    if (st != SBAI_OK) return st;
  }
  if (sbai_schur_back(sc, pb, ne, mu, dp)) return SBAI_NOT_PD;
  for (q = 0; q < np; ++q)
    if (!isfinite(dp[q])) return SBAI_NOT_PD;
  for (q = 0; q < np; ++q) dL += dp[q] * (mu * dp[q] + ne->g[q]);
  out->dL = dL;
  return SBAI_OK;
}
