/*
 * ext.c: the extended interface of sba_ext.h: options with defaults,
 * their validation, and sba_ext_levmar(), the one driver for motion and
 * structure, motion only (pnp = 0) and structure only (cnp = 0), from a
 * dense mask or from sparse point-major observation lists.
 */
#include <math.h>
#include <stdlib.h>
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
      (!(o->robust_scale > 0.0) || !isfinite(o->robust_scale))) {
    sbai_error(lg, "robust_scale = %g is out of range: must be > 0",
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
  return 0;
}

/* the solver AUTO stands for, and PCG only where it applies */
static int choose_solver(const struct sbai_problem *pb, int want)
{
  const int pcg_ok = pb->cnp > 0 && pb->pnp > 0 &&
                     pb->cnp <= SBAI_PCG_MAXB && pb->pnp <= SBAI_PCG_MAXB &&
                     pb->mnp <= SBAI_PCG_MAXB;
  if (want == SBA_SOLVER_AUTO && (double)pb->m * pb->cnp > 3000.0)
    want = SBA_SOLVER_PCG;
  if (want == SBA_SOLVER_PCG && !pcg_ok) want = SBA_SOLVER_AUTO;
  return want; /* AUTO left: schur.c picks dense or envelope */
}

SBA_PUBLIC int sba_ext_levmar(const struct sba_problem *prob, double *p,
                              const struct sba_options *opt,
                              struct sba_result *res)
{
  static const char who[] = "sba_ext_levmar";
  struct sbai_problem pb;
  struct sba_options o;
  struct sba_result r;
  double nfree;
  int i, j, k, ret, nfc, nfp;

  memset(&pb, 0, sizeof pb);
  sbai_log_init(&pb.log, who, opt);
  if (!prob || !p) {
    sbai_error(&pb.log, "%s is NULL", prob ? "p" : "prob");
    return SBA_ERROR;
  }
  if (opt)
    o = *opt;
  else
    sba_options_default(&o);
  if (sbai_options_check(&pb.log, &o)) return SBA_ERROR;
#define BAD(...)                                                              \
  do {                                                                        \
    sbai_error(&pb.log, __VA_ARGS__);                                         \
    return SBA_ERROR;                                                         \
  } while (0)
  if (prob->n < 1) BAD("n = %d: need at least one point", prob->n);
  if (prob->m < 1) BAD("m = %d: need at least one camera", prob->m);
  if (prob->cnp < 0 || prob->pnp < 0 || prob->cnp + prob->pnp < 1)
    BAD("cnp = %d, pnp = %d: need cnp, pnp >= 0, not both 0", prob->cnp,
        prob->pnp);
  if (prob->mnp < 1) BAD("mnp = %d: must be >= 1", prob->mnp);
  if (!prob->x) BAD("x is NULL");
  if (!prob->func) BAD("the projection callback func is NULL");
  if (!prob->vmask == !(prob->obs_ptr && prob->obs_cam))
    BAD("give either vmask or obs_ptr and obs_cam, not %s",
        prob->vmask ? "both" : "neither");
  if ((double)prob->m * prob->cnp + (double)prob->n * prob->pnp >
      2147483647.0)
    BAD("too many parameters for an int index");
#undef BAD

  pb.n = prob->n, pb.m = prob->m;
  pb.cnp = prob->cnp, pb.pnp = prob->pnp, pb.mnp = prob->mnp;
  pb.x = prob->x;
  pb.func = prob->func, pb.fjac = prob->fjac, pb.adata = prob->adata;
  pb.nparams = (size_t)pb.m * pb.cnp + (size_t)pb.n * pb.pnp;
  pb.solver = choose_solver(&pb, o.linear_solver);
  if (prob->vmask) {
    if (sbai_index_from_mask(&pb, prob->vmask)) {
      sbai_error(&pb.log, "out of memory");
      return SBA_ERROR;
    }
  } else if (sbai_index_from_lists(&pb, prob->obs_ptr, prob->obs_cam)) {
    return SBA_ERROR;
  }

  /* a free point needs at least as many measured numbers as parameters */
  for (i = 0; pb.pnp > 0 && i < pb.n; ++i) {
    const int nobs = pb.idx.rowptr[i + 1] - pb.idx.rowptr[i];
    if ((o.pt_fixed && o.pt_fixed[i]) || (double)nobs * pb.mnp >= pb.pnp)
      continue;
    sbai_error(&pb.log,
               "point %d has %d observation%s (%d numbers) for its %d "
               "parameters",
               i, nobs, nobs == 1 ? "" : "s", nobs * pb.mnp, pb.pnp);
    sbai_index_free(&pb);
    return SBA_ERROR;
  }
  for (j = 0, nfc = 0; j < pb.m; ++j) nfc += !(o.cam_fixed && o.cam_fixed[j]);
  for (i = 0, nfp = 0; i < pb.n; ++i) nfp += !(o.pt_fixed && o.pt_fixed[i]);
  nfree = (double)nfc * pb.cnp + (double)nfp * pb.pnp;
  ret = SBA_ERROR;
  if (nfree < 1)
    sbai_error(&pb.log, "every camera and point is fixed: nothing to adjust");
  else if ((double)pb.nvis * pb.mnp < nfree)
    sbai_error(&pb.log,
               "%d measurements of %d numbers are fewer than the %.0f free "
               "parameters",
               pb.nvis, pb.mnp, nfree);
  else if (o.robust_scales) { /* every per-measurement scale must be > 0 */
    for (k = 0; k < pb.nvis; ++k)
      if (!(o.robust_scales[k] > 0.0) || !isfinite(o.robust_scales[k])) break;
    if (k < pb.nvis)
      sbai_error(&pb.log, "robust_scales[%d] = %g is out of range: must be > 0",
                 k, o.robust_scales[k]);
    else
      ret = 0;
  } else
    ret = 0;
  if (ret == 0 && sbai_weights_from_cov(&pb, prob->covx)) ret = SBA_ERROR;
  if (ret == 0) {
    ret = sbai_levmar(&pb, p, &o, &r);
    if (ret == SBA_ERROR)
      sbai_error(&pb.log, "out of memory");
    else if (res)
      *res = r;
  }
  free(pb.wfac);
  sbai_index_free(&pb);
  return ret;
}
