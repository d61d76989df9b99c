/*
 * ext.c: the extended interface of sba_ext.h: options with defaults,
 * their validation, and sba_ext_levmar(), the one driver for motion and
 * structure, motion only (pnp = 0) and structure only (cnp = 0), from a
 * dense mask or from sparse point-major observation lists.  Its checks and
 * its path to the LM loop are those of every driver (front.c).
 */
#include <math.h>
#include <string.h>

#include "sba_internal.h"

SBA_PUBLIC void sba_options_default(struct sba_options *o)
{
  if (!o) return;
  memset(o, 0, sizeof *o);
  o->tau = SBA_INIT_MU;
  o->eps1 = o->eps2 = o->eps3 = SBA_STOP_THRESH;
  o->eps4 = 0.0;
  o->itmax = 100;
  o->verbose = 0;
  o->damping = SBA_DAMP_ADDITIVE;
  o->robust = SBA_ROBUST_NONE;
  o->robust_scale = 1.0;
  o->linear_solver = SBA_SOLVER_AUTO;
  o->pcg_eta = 0.1;
  o->pcg_maxit = 500;
  o->stall_tol = 1e-4; /* measured: docs/api.md, "stall_tol" */
  o->stall_window = 10;
  o->backtrack = 0;
}

int sbai_options_check(const struct sbai_log *lg,
                       const struct sba_options *o)
{
  const double e[4] = {o->eps1, o->eps2, o->eps3, o->eps4};
  int k;
  if (!(o->tau > 0.0) || !isfinite(o->tau)) {
    sbai_error(lg, "tau = %g is out of range: must be > 0 (opts[0])", o->tau);
    return SBA_ERROR;
  }
  for (k = 0; k < 4; ++k)
    if (!(e[k] >= 0.0) || !isfinite(e[k])) {
      sbai_error(lg, "eps%d = %g is out of range: must be >= 0 (opts[%d])",
                 k + 1, e[k], k + 1);
      return SBA_ERROR;
    }
  if (o->itmax < 0) {
    sbai_error(lg, "itmax = %d is negative", o->itmax);
    return SBA_ERROR;
  }
  if (o->damping != SBA_DAMP_ADDITIVE && o->damping != SBA_DAMP_MARQUARDT) {
    sbai_error(lg, "damping = %d is not one of SBA_DAMP_*", o->damping);
    return SBA_ERROR;
  }
  if (o->robust != SBA_ROBUST_NONE && o->robust != SBA_ROBUST_HUBER &&
      o->robust != SBA_ROBUST_CAUCHY) {
    sbai_error(lg, "robust = %d is not one of SBA_ROBUST_*", o->robust);
    return SBA_ERROR;
  }
  if (o->robust != SBA_ROBUST_NONE && !o->robust_scales &&
      !sbai_scale_ok(o->robust_scale)) {
    sbai_error(lg,
               "robust_scale = %g is out of range: must be > 0, its square "
               "a normal finite number",
               o->robust_scale);
    return SBA_ERROR;
  }
  if (o->linear_solver < SBA_SOLVER_AUTO ||
      o->linear_solver > SBA_SOLVER_CHOLMOD) {
    sbai_error(lg, "linear_solver = %d is not one of SBA_SOLVER_*",
               o->linear_solver);
    return SBA_ERROR;
  }
  if (!(o->pcg_eta > 0.0 && o->pcg_eta < 1.0)) {
    sbai_error(lg, "pcg_eta = %g is out of range: must be in (0, 1)",
               o->pcg_eta);
    return SBA_ERROR;
  }
  if (o->nthreads < 0) {
    sbai_error(lg, "nthreads = %d is negative", o->nthreads);
    return SBA_ERROR;
  }
  if (o->pcg_maxit < 1) {
    sbai_error(lg, "pcg_maxit = %d: must be >= 1", o->pcg_maxit);
    return SBA_ERROR;
  }
  if (!(o->stall_tol >= 0.0 && o->stall_tol < 1.0)) {
    sbai_error(lg, "stall_tol = %g is out of range: must be in [0, 1)",
               o->stall_tol);
    return SBA_ERROR;
  }
  if (o->stall_window < 1) {
    sbai_error(lg, "stall_window = %d: must be >= 1", o->stall_window);
    return SBA_ERROR;
  }
  return 0;
}

SBA_PUBLIC int sba_ext_levmar(const struct sba_problem *prob, double *p,
                              const struct sba_options *opt,
                              struct sba_result *res)
{
  struct sbai_front how;
  struct sba_options o;
  if (opt)
    o = *opt;
  else
    sba_options_default(&o);
  memset(&how, 0, sizeof how);
  how.who = "sba_ext_levmar";
  how.mode = SBAI_FRONT_EXT;
  return sbai_adjust(prob, p, &o, &how, res);
}
