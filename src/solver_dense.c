/*
 * solver_dense.c: the reduced camera system formed in full and factored
 * by LAPACK's dense Cholesky (dpotrf, dpotrs).  For small problems, or S
 * nearly full and large with an optimized BLAS.
 *
 * Copyright (c) 2026 The sba developers.  BSD-2-Clause, see LICENSE.
 */
#include <stdlib.h>

#include "lapack.h"
#include "schur.h"
#include "solver.h"

struct dense {
  struct sbai_schur sc;
  struct sbai_store st;
};

static void dense_free(void *state)
{
  struct dense *d = state;
  if (!d) return;
  sbai_schur_free(&d->sc);
  sbai_store_free(&d->st);
  free(d);
}

static int dense_alloc(void **state, const struct sbai_problem *pb,
                       const struct sba_options *o)
{
  struct dense *d = calloc(1, sizeof *d);
  (void)o;
  *state = d;
  if (!d || sbai_store_dense(&d->st, pb->m - pb->mcon, pb->cnp) ||
      sbai_schur_init(&d->sc, pb, NULL, sbai_schur_maxq(pb))) {
    dense_free(d);
    *state = NULL;
    return SBA_ERROR;
  }
  return 0;
}

static int dense_layout(void *fs, int bs)
{
  return sbai_store_layout(&((struct dense *)fs)->st, bs);
}

static const struct sbai_store *dense_store(void *fs)
{
  return &((struct dense *)fs)->st;
}

static int dense_factor_solve(void *fs, double *rhs, int nrhs, int nthreads)
{
  struct dense *d = fs;
  const int n = d->st.nb * d->st.bs;
  int info = 0;
  (void)nthreads; /* LAPACK's own */
  dpotrf_("L", &n, d->st.val, &n, &info, 1);
  if (info != 0) return info > 0 ? SBAI_NOT_PD : SBAI_FATAL;
  dpotrs_("L", &n, &nrhs, d->st.val, &n, rhs, &n, &info, 1);
  return info == 0 ? SBAI_OK : SBAI_FATAL;
}

static const struct sbai_direct_ops dense_ops = {dense_layout, dense_store,
                                                 dense_factor_solve};

static int dense_solve(void *state, const struct sbai_problem *pb,
                       const struct sbai_normal *ne,
                       const struct sbai_solve_in *in, double *dp,
                       struct sbai_solve_out *out)
{
  struct dense *d = state;
  return sbai_direct_solve(&d->sc, &dense_ops, d, pb, ne, in, dp, out);
}

const struct sbai_solver_type sbai_solver_dense = {
    "dense", SBA_SOLVER_DENSE, 0, dense_alloc, dense_solve, dense_free};
