/*
 * solver_envelope.c: the reduced camera system formed on its block
 * envelope (profile) and factored there by the envelope Cholesky of
 * envchol.c, whose work and storage follow the camera pairs that share
 * points (Triggs et al., section 6.3, profile Cholesky).
 *
 * The envelope depends on the order of the cameras, and a user's
 * numbering is arbitrary (image ids, internet photo collections): in a
 * random order the envelope of a banded S is nearly full.  So the solver
 * orders the free cameras itself (camera_order.c): reverse Cuthill-McKee
 * on the camera graph, or the given order where that is as good
 * (sequences, whose results then stay bit for bit those of the camera
 * order).
 *
 * Copyright (c) 2026 The sba developers.  BSD-2-Clause, see LICENSE.
 */
#include <stdlib.h>

#include "ordering.h"
#include "schur.h"
#include "solver.h"

/* below this many multiply-adds in the factorization (about 0.1 ms),
   threads are not worth starting */
#define ENV_MIN_PARALLEL_FACTOR 2.0e6

struct envsolver {
  struct sbai_schur sc;
  struct sbai_store st;
};

static void env_free(void *state)
{
  struct envsolver *e = state;
  if (!e) return;
  sbai_schur_free(&e->sc);
  sbai_store_free(&e->st);
  free(e);
}

static int env_alloc(void **state, const struct sbai_problem *pb,
                     const struct sba_options *o)
{
  struct envsolver *e = calloc(1, sizeof *e);
  int *first = NULL, *perm = NULL;
  (void)o;
  *state = e;
  if (!e || sbai_camera_order(pb, &perm, &first) ||
      sbai_store_envelope(&e->st, pb->m - pb->mcon, first, pb->cnp) ||
      sbai_schur_init(&e->sc, pb, perm, sbai_schur_maxq(pb))) {
    free(first);
    free(perm);
    env_free(e);
    *state = NULL;
    return SBA_ERROR;
  }
  free(first);
  free(perm);
  return 0;
}

double sbai_envelope_fill_of(const struct sbai_env *env)
{
  const double nb = env->nb;
  const double dense = nb * (nb + 1.0) * (nb + 2.0) / 6.0;
  return dense > 0.0 ? sbai_env_work(env) / dense : 0.0;
}

double sbai_envelope_fill(const void *state)
{
  return sbai_envelope_fill_of(&((const struct envsolver *)state)->st.env);
}

static int env_layout(void *fs, int bs)
{
  return sbai_store_layout(&((struct envsolver *)fs)->st, bs);
}

static const struct sbai_store *env_store(void *fs)
{
  return &((struct envsolver *)fs)->st;
}

static int env_factor_solve(void *fs, double *rhs, int nrhs, int nthreads)
{
  struct envsolver *e = fs;
  const int bs = e->st.bs;
  const size_t n = (size_t)e->st.nb * bs;
  int r;
  const double work = sbai_env_work(&e->st.env) * bs * bs * bs;
  if (sbai_env_factor(&e->st.env, bs, e->st.val,
                      work >= ENV_MIN_PARALLEL_FACTOR ? nthreads : 1))
    return SBAI_NOT_PD;
  for (r = 0; r < nrhs; ++r)
    sbai_env_solve(&e->st.env, bs, e->st.val, rhs + (size_t)r * n);
  return SBAI_OK;
}

static const struct sbai_direct_ops env_ops = {env_layout, env_store,
                                               env_factor_solve};

static int env_solve(void *state, const struct sbai_problem *pb,
                     const struct sbai_normal *ne,
                     const struct sbai_solve_in *in, double *dp,
                     struct sbai_solve_out *out)
{
  struct envsolver *e = state;
  return sbai_direct_solve(&e->sc, &env_ops, e, pb, ne, in, dp, out);
}

const struct sbai_solver_type sbai_solver_envelope = {
    "envelope", SBA_SOLVER_SPARSE, 0, env_alloc, env_solve, env_free};
