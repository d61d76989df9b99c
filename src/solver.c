/*
 * solver.c: the factory of the solvers of the reduced camera system
 * (solver.h), the one place where SBA_SOLVER_AUTO is resolved:
 *
 * - motion only or structure only: block diagonal, whatever is asked;
 * - AUTO: PCG above SOLVER_PCG_FROM camera parameters (the crossover
 *   measured in docs/performance.md; not for the compatible drivers, whose
 *   steps are exact solves as sba 1.6's), else the envelope Cholesky,
 *   unless its envelope (in the envelope solver's camera order, RCM's
 *   where the given numbering is worse) is nearly full and large, where
 *   LAPACK's dense one is as good (with an optimized BLAS, better): the
 *   envelope solver is made first to know, and closed before the dense
 *   one is made (sba_rcs_pattern, rcs_pattern.c, asks the same two
 *   questions, sbai_solver_want and sbai_solver_auto_dense, without
 *   making a solver);
 * - PCG where it does not apply (blocks larger than it takes): as AUTO
 *   without PCG; CHOLMOD in a build without it: the envelope.
 *
 * Copyright (c) 2026 The sba developers.  BSD-2-Clause, see LICENSE.
 */
#include <string.h>

#include "solver.h"

#define SOLVER_PCG_FROM 3000.0 /* m cnp */

/* AUTO takes the envelope when its factorization work is at most this
   fraction of the dense one, or when S is not large (nc <= this): on this
   project's machine (2-core Xeon, AVX2, reference BLAS) the envelope
   factorization of a full 864 x 864 S takes 8.2 ms, dpotrf 60 ms; only an
   optimized BLAS on a large, nearly full S can make LAPACK worth it */
#define SOLVER_ENV_FRACTION 0.7
#define SOLVER_ENV_SMALL 3000.0

static int open_type(struct sbai_solver *s, const struct sbai_solver_type *t,
                     const struct sbai_problem *pb,
                     const struct sba_options *o)
{
  s->type = t;
  s->state = NULL;
  if (t->alloc(&s->state, pb, o)) {
    s->type = NULL;
    return SBA_ERROR;
  }
  return 0;
}

int sbai_solver_want(const struct sbai_problem *pb,
                     const struct sba_options *o)
{
  int want = o->linear_solver;
  if (want == SBA_SOLVER_AUTO && !pb->direct_only &&
      (double)pb->m * pb->cnp > SOLVER_PCG_FROM)
    want = SBA_SOLVER_PCG;
  if (want == SBA_SOLVER_PCG && !sbai_pcg_applies(pb)) want = SBA_SOLVER_AUTO;
#ifndef SBA_HAVE_CHOLMOD
  if (want == SBA_SOLVER_CHOLMOD) want = SBA_SOLVER_SPARSE;
#endif
  return want;
}

int sbai_solver_auto_dense(const struct sbai_problem *pb, double fill)
{
  const double nc = (double)(pb->m - pb->mcon) * pb->cnp;
  return nc > SOLVER_ENV_SMALL && fill > SOLVER_ENV_FRACTION;
}

int sbai_solver_open(struct sbai_solver *s, const struct sbai_problem *pb,
                     const struct sba_options *o)
{
  memset(s, 0, sizeof *s);
  if (pb->dist) return open_type(s, pb->dist->solver, pb, o); /* its own */
  if (!pb->cnp || !pb->pnp) return open_type(s, &sbai_solver_blockdiag, pb, o);
  switch (sbai_solver_want(pb, o)) {
  case SBA_SOLVER_DENSE:
    return open_type(s, &sbai_solver_dense, pb, o);
  case SBA_SOLVER_PCG:
    return open_type(s, &sbai_solver_pcg, pb, o);
#ifdef SBA_HAVE_CHOLMOD
  case SBA_SOLVER_CHOLMOD:
    return open_type(s, &sbai_solver_cholmod, pb, o);
#endif
  case SBA_SOLVER_SPARSE:
    return open_type(s, &sbai_solver_envelope, pb, o);
  default: /* AUTO among the Cholesky solvers */
    if (open_type(s, &sbai_solver_envelope, pb, o)) return SBA_ERROR;
    if (sbai_solver_auto_dense(pb, sbai_envelope_fill(s->state))) {
      sbai_solver_close(s);
      return open_type(s, &sbai_solver_dense, pb, o);
    }
    return 0;
  }
}

void sbai_solver_close(struct sbai_solver *s)
{
  if (s->type) s->type->free(s->state);
  memset(s, 0, sizeof *s);
}
