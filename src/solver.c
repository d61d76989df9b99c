/*
 * solver.c: the factory of the solvers of the reduced camera system
 * (solver.h), the one place where SBA_SOLVER_AUTO is resolved:
 *
 * - motion only or structure only: block diagonal, whatever is asked;
 * - AUTO: the envelope Cholesky up to SOLVER_PCG_FROM camera parameters;
 *   beyond, PCG unless the predicted time of an exact solve (forming S on
 *   its envelope and factoring it) is at most that of PCG's set-up plus
 *   SOLVER_CG_EXPECTED CG iterations (direct_pays: an exact step also
 *   saves LM iterations, docs/performance.md, issue 15), which it is on
 *   sequences (a street's S is banded) and not on large photo
 *   collections (S nearly dense); never PCG for the compatible drivers,
 *   whose steps are exact solves as sba 1.6's.  Among the Cholesky
 *   solvers the envelope one, unless its envelope (in the envelope
 *   solver's camera order, RCM's where the given numbering is worse) is
 *   nearly full and large, where LAPACK's dense one is as good (with an
 *   optimized BLAS, better): the envelope solver is made first to know,
 *   and closed before the dense one is made (sba_rcs_pattern,
 *   rcs_pattern.c, asks the same two questions, sbai_solver_want and
 *   sbai_solver_auto_dense, without making a solver);
 * - PCG where it does not apply (blocks larger than it takes): as AUTO
 *   without PCG; CHOLMOD in a build without it: the envelope.
 *
 * Copyright (c) 2026 The sba developers.  BSD-2-Clause, see LICENSE.
 */
#include <stdlib.h>
#include <string.h>

#include "envchol.h"
#include "ordering.h"
#include "solver.h"

#define SOLVER_PCG_FROM 3000.0 /* m cnp */

/* The work model of direct_pays, in multiply-adds per linear system, with
   rates relative to forming S measured on this project's machine (2-core
   EPYC, AVX2; docs/performance.md, "Converging at city scale"): the
   envelope factorization of a narrow band runs about as fast
   (SOLVER_FACTOR_RATE), PCG's products over the Jacobian about
   1/SOLVER_PCG_RATE times as fast (memory bound: each block is read for
   two multiply-adds) */
#define SOLVER_CG_EXPECTED 20.0 /* CG iterations of a typical solve */
#define SOLVER_FACTOR_RATE 1.0
#define SOLVER_PCG_RATE 2.7
/* and the envelope's values at most the Jacobian's plus this (doubles) */
#define SOLVER_ENV_SLACK 16777216.0
/* AUTO takes the envelope when its factorization work is at most this
   fraction of the dense one, or when S is not large (nc <= this): on this
   project's machine (2-core EPYC, AVX2, reference BLAS) the envelope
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

/* 1 when an exact solve by the envelope Cholesky is predicted to take at
   most the time of SOLVER_CG_EXPECTED CG iterations and PCG's set-up, its
   envelope fits next to the Jacobian and S is not nearly full (below); 0
   when not; SBA_ERROR when out of
   memory.  Per linear system, t_i the free cameras of point i:
     envelope: sum_i (t_i cnp pnp^2 + t_i (t_i + 1) / 2 cnp^2 pnp)   (form)
               + W_env cnp^3 / SOLVER_FACTOR_RATE                   (factor)
     PCG:      SOLVER_PCG_RATE nvis [cnp pnp (mnp + pnp) + cnp^2 pnp / 2
               + SOLVER_CG_EXPECTED 2 mnp (cnp + pnp)]
   (the camera blocks of the preconditioner, then two products with each
   Jacobian block per CG iteration). */
static int direct_pays(const struct sbai_problem *pb)
{
  const double cnp = pb->cnp, pnp = pb->pnp, mnp = pb->mnp;
  const double nvis = (double)pb->nvis;
  double form = 0.0, direct, pcg, envd, jacd;
  int *perm = NULL, *first = NULL, i, k;
  struct sbai_env env;
  int nearly_full;
  for (i = pb->ncon; i < pb->n; ++i) {
    double t = 0.0;
    for (k = pb->idx.rowptr[i]; k < pb->idx.rowptr[i + 1]; ++k)
      if (pb->idx.colidx[k] >= pb->mcon) t += 1.0;
    form += t * cnp * pnp * pnp + 0.5 * t * (t + 1.0) * cnp * cnp * pnp;
  }
  pcg = SOLVER_PCG_RATE * nvis *
        (cnp * pnp * (mnp + pnp) + 0.5 * cnp * cnp * pnp +
         SOLVER_CG_EXPECTED * 2.0 * mnp * (cnp + pnp));
  if (form > pcg) return 0; /* no need to order the cameras to know */
  if (sbai_camera_order(pb, &perm, &first)) return SBA_ERROR;
  free(perm);
  if (sbai_env_alloc(&env, pb->m - pb->mcon, first)) {
    free(first);
    return SBA_ERROR;
  }
  free(first);
  direct = form + sbai_env_work(&env) * cnp * cnp * cnp / SOLVER_FACTOR_RATE;
  /* the envelope's values as the store lays them out (schur_store.c) */
  envd = (double)env.bstart[env.nb] * cnp * (double)sbai_env_width(pb->cnp);
  nearly_full = sbai_solver_auto_dense(pb, sbai_envelope_fill_of(&env));
  sbai_env_free(&env);
  jacd = nvis * mnp * (cnp + pnp);
  /* a nearly full S (a photo collection) stays with PCG: the Cholesky
     solvers would take the dense one there, whose factorization runs at
     a fraction of the rate the model assumes (measured: 3.8 s a system
     against PCG's 0.18 s on 350 scattered cameras, 230000 points) */
  return !nearly_full && direct <= pcg && envd <= jacd + SOLVER_ENV_SLACK;
}

int sbai_solver_want(const struct sbai_problem *pb,
                     const struct sba_options *o)
{
  int want = o->linear_solver;
  if (want == SBA_SOLVER_AUTO && !pb->direct_only &&
      (double)pb->m * pb->cnp > SOLVER_PCG_FROM && sbai_pcg_applies(pb)) {
    const int d = direct_pays(pb);
    if (d < 0) return SBA_ERROR;
    if (!d) want = SBA_SOLVER_PCG;
  }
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
  case SBA_ERROR:
    return SBA_ERROR;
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
