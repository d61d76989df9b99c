/*
 * front.c: the one front door of the library.
 *
 * Every driver, the six compatible ones of drivers.c and sba_ext_levmar
 * (ext.c), describes its call as a struct sba_problem plus the little that
 * differs between them (struct sbai_front: its name, its kind, sba 1.6's
 * fixed prefixes ncon and mcon) and comes here.  The arguments and the
 * options are checked, the index of the measurements and the whitening
 * factors are built, and the one LM loop (lm.c) runs.
 *
 * Each check is written once.  Which driver meets which check:
 * - all drivers: n, m, mnp, x, func, p, the int range of the parameter
 *   count, the options, too few measurements for the free parameters,
 *   the covariances;
 * - the compatible drivers only (sba 1.6's contract): ncon and mcon in
 *   range, cnp and/or pnp >= 1 by the driver's kind, nothing left free
 *   by mcon/ncon, vmask given;
 * - sba_ext_levmar only: prob given, cnp and pnp >= 0 and not both 0,
 *   exactly one of vmask and the lists (checked by index.c), a free point
 *   with fewer measured numbers than parameters, every camera and point
 *   fixed by cam_fixed/pt_fixed, robust_scales out of range.
 * sba_rcs_pattern (rcs_pattern.c) comes through the first half,
 * sbai_front_open, with the checks of sba_ext_levmar that need no numbers.
 * The compatible drivers keep sba 1.6's results exactly: they fix by
 * ncon/mcon, never by masks, and always factor the reduced camera system
 * (PCG is sba_ext_levmar's choice only).
 */
#include <math.h>
#include <stdint.h>
#include <stdlib.h>
#include <string.h>

#include "sba_internal.h"

/* The sizes and arrays of the call, before anything is allocated.
   0, or SBA_ERROR with the message. */
static int check_args(const struct sbai_log *lg, const struct sba_problem *pr,
                      const double *p, const struct sbai_front *how)
{
  const int pattern = how->mode == SBAI_FRONT_PATTERN;
  const int ext = how->mode == SBAI_FRONT_EXT || pattern;
#define BAD(...)                                                              \
  do {                                                                        \
    sbai_error(lg, __VA_ARGS__);                                              \
    return SBA_ERROR;                                                         \
  } while (0)
  if (!pr) BAD("prob is NULL");
  if (pr->n < 1) BAD("n = %d: need at least one point", pr->n);
  if (pr->m < 1) BAD("m = %d: need at least one camera", pr->m);
  if (ext) {
    if (pr->cnp < 0 || pr->pnp < 0 || (pr->cnp == 0 && pr->pnp == 0))
      BAD("cnp = %d, pnp = %d: need cnp, pnp >= 0, not both 0", pr->cnp,
          pr->pnp);
  } else {
    if (how->ncon < 0 || how->ncon > pr->n)
      BAD("ncon = %d is outside 0..n = %d", how->ncon, pr->n);
    if (how->mcon < 0 || how->mcon > pr->m)
      BAD("mcon = %d is outside 0..m = %d", how->mcon, pr->m);
    if (how->mode != SBAI_FRONT_STR && pr->cnp < 1)
      BAD("cnp = %d: must be >= 1", pr->cnp);
    if (how->mode != SBAI_FRONT_MOT && pr->pnp < 1)
      BAD("pnp = %d: must be >= 1", pr->pnp);
  }
  if (pr->mnp < 1) BAD("mnp = %d: must be >= 1", pr->mnp);
  if (ext) {
    if (pr->vmask ? pr->obs_ptr || pr->obs_cam : !(pr->obs_ptr && pr->obs_cam))
      BAD("give either vmask or obs_ptr and obs_cam, not %s",
          pr->vmask                      ? "both"
          : pr->obs_ptr || pr->obs_cam ? "one of obs_ptr and obs_cam"
                                       : "neither");
  } else {
    if (how->mode == SBAI_FRONT_MOT && how->mcon == pr->m)
      BAD("all %d cameras are fixed: nothing to adjust", pr->m);
    if (how->mode == SBAI_FRONT_STR && how->ncon == pr->n)
      BAD("all %d points are fixed: nothing to adjust", pr->n);
    if (how->mode == SBAI_FRONT_MOTSTR && how->mcon == pr->m &&
        how->ncon == pr->n)
      BAD("all cameras and points are fixed: nothing to adjust");
    if (!pr->vmask) BAD("vmask is NULL");
  }
  if (!pattern) { /* sba_rcs_pattern reads no numbers */
    if (!p) BAD("p is NULL");
    if (!pr->x) BAD("x is NULL");
    if (!pr->func)
      BAD("the projection callback%s is NULL", ext ? " func" : "");
  }
  if (ext && pr->ng != 0) { /* shared blocks (sba_ext.h, version 5) */
    int j;
    if (pr->ng < 0) BAD("ng = %d: must be >= 0", pr->ng);
    if (pr->gnp < 1) BAD("gnp = %d: shared blocks need gnp >= 1", pr->gnp);
    if (pr->cnp < 1)
      BAD("ng = %d shared blocks with cnp = 0: shared blocks belong to "
          "cameras (to adjust points and shared blocks only, give the "
          "cameras and hold them all fixed with cam_fixed)", pr->ng);
    if (!pr->cam_group) BAD("ng = %d but cam_group is NULL", pr->ng);
    for (j = 0; j < pr->m; ++j)
      if (pr->cam_group[j] < -1 || pr->cam_group[j] >= pr->ng)
        BAD("cam_group[%d] = %d is outside -1..ng-1 = %d", j,
            pr->cam_group[j], pr->ng - 1);
    if (!sbai_blocks_ok(pr->gnp, pr->pnp, pr->mnp) ||
        !sbai_blocks_ok(pr->gnp, pr->cnp, pr->mnp) ||
        (double)pr->ng * pr->gnp > 46340.0)
      BAD("ng = %d, gnp = %d: shared blocks too large (the border of S is "
          "dense, (ng gnp)^2 must fit an int)", pr->ng, pr->gnp);
  }
  if ((double)pr->m * pr->cnp + (double)pr->n * pr->pnp +
          (ext && pr->ng > 0 ? (double)pr->ng * pr->gnp : 0.0) >
      2147483647.0)
    BAD("too many parameters for an int index");
  if (!sbai_blocks_ok(pr->cnp, pr->pnp, pr->mnp))
    BAD("cnp = %d, pnp = %d, mnp = %d: blocks too large (a product of two "
        "exceeds an int)",
        pr->cnp, pr->pnp, pr->mnp);
#undef BAD
  return 0;
}

/* With the index built: enough measurements for what is free.  0, or
   SBA_ERROR with the message. */
static int check_counts(const struct sbai_problem *pb,
                        const struct sba_options *o, int ext)
{
  const struct sbai_log *lg = &pb->log;
  double nfree;
  int i, j, k, nfc, nfp;

  /* sba_ext_levmar: a free point needs at least as many measured numbers
     as parameters (sba 1.6 lets such a point float on the damping) */
  for (i = 0; ext && pb->pnp > 0 && i < pb->n; ++i) {
    const int nobs = pb->idx.rowptr[i + 1] - pb->idx.rowptr[i];
    if ((o->pt_fixed && o->pt_fixed[i]) || (double)nobs * pb->mnp >= pb->pnp)
      continue;
    sbai_error(lg,
               "point %d has %d observation%s (%d numbers) for its %d "
               "parameters",
               i, nobs, nobs == 1 ? "" : "s", nobs * pb->mnp, pb->pnp);
    return SBA_ERROR;
  }
  for (j = pb->mcon, nfc = 0; j < pb->m; ++j)
    nfc += !(o->cam_fixed && o->cam_fixed[j]);
  for (i = pb->ncon, nfp = 0; i < pb->n; ++i)
    nfp += !(o->pt_fixed && o->pt_fixed[i]);
  nfree = (double)nfc * pb->cnp + (double)nfp * pb->pnp;
  for (k = 0; k < pb->ng; ++k) nfree += pb->gfix && pb->gfix[k] ? 0 : pb->gnp;
  /* (the compatible drivers refused this already, by mcon and ncon) */
  if (nfree < 1) {
    sbai_error(lg, "every camera and point is fixed: nothing to adjust");
    return SBA_ERROR;
  }
  if ((double)pb->nvis * pb->mnp < nfree) {
    sbai_error(lg,
               "%d measurements of %d numbers are fewer than the %.0f free "
               "parameters",
               pb->nvis, pb->mnp, nfree);
    return SBA_ERROR;
  }
  for (k = 0; o->robust_scales && k < pb->nvis; ++k)
    if (!sbai_scale_ok(o->robust_scales[k])) {
      sbai_error(lg,
                 "robust_scales[%d] = %g is out of range: must be > 0, its "
                 "square a normal finite number",
                 k, o->robust_scales[k]);
      return SBA_ERROR;
    }
  return 0;
}

/* every number of v[0 .. len-1] finite; else a message naming the first
   that is not: name[first + q], number q % per of what (q / per) */
static int all_finite(const struct sbai_log *lg, const char *name,
                      const double *v, size_t len, size_t first, size_t per,
                      const char *what)
{
  size_t q;
  for (q = 0; q < len; ++q)
    if (!isfinite(v[q])) {
      sbai_error(lg, "%s[%llu] = %g is not finite (%s %llu, its number %llu)",
                 name, (unsigned long long)(first + q), v[q], what,
                 (unsigned long long)(q / per),
                 (unsigned long long)(q % per));
      return SBA_ERROR;
    }
  return 0;
}

/* the numbers of the call, before anything is changed: measurements,
   covariances and initial parameters must be finite */
static int check_numbers(const struct sbai_problem *pb,
                         const struct sba_problem *prob, const double *p)
{
  const struct sbai_log *lg = &pb->log;
  const size_t mnp = (size_t)pb->mnp, nx = (size_t)pb->nvis * mnp;
  const size_t mc = (size_t)pb->m * pb->cnp;
  /* the largest arrays of the call, nvis blocks of mnp (cnp + pnp) or mnp^2
     doubles, must be addressable */
  if ((double)pb->nvis * pb->mnp *
          ((double)pb->cnp + pb->pnp + pb->gnp + pb->mnp) >
      (double)(SIZE_MAX / sizeof(double) / 4)) {
    sbai_error(lg, "%d measurements of %d numbers: the Jacobian is too "
               "large to address", pb->nvis, pb->mnp);
    return SBA_ERROR;
  }
  if (all_finite(lg, "x", pb->x, nx, 0, mnp, "measurement") ||
      (prob->covx && all_finite(lg, "covx", prob->covx, nx * mnp, 0,
                                mnp * mnp, "measurement")) ||
      (mc && all_finite(lg, "p", p, mc, 0, (size_t)pb->cnp, "camera")) ||
      (pb->pnp && all_finite(lg, "p", p + mc, pb->goff - mc, mc,
                             (size_t)pb->pnp, "point")) ||
      (pb->ng && all_finite(lg, "p", p + pb->goff, pb->nparams - pb->goff,
                            pb->goff, (size_t)pb->gnp, "shared block")))
    return SBA_ERROR;
  return 0;
}

/* sba 1.6's drivers with itmax == 0 check the analytic Jacobian (the
   report of sba_*_chkjac_x on stdout) instead of iterating */
static void check_jacobian(struct sbai_problem *pb, double *p, int mode)
{
  if (!pb->fjac) {
    sbai_say(&pb->log, SBA_MSG_INFO, "%s: no analytic Jacobian to check",
             pb->log.who);
  } else if (mode == SBAI_FRONT_MOTSTR) {
    sba_motstr_chkjac_x(pb->func, pb->fjac, p, &pb->idx, pb->rcidxs,
                        pb->rcsubs, pb->ncon, pb->mcon, pb->cnp, pb->pnp,
                        pb->mnp, pb->adata, pb->adata);
  } else if (mode == SBAI_FRONT_MOT) {
    sba_mot_chkjac_x(pb->func, pb->fjac, p, &pb->idx, pb->rcidxs, pb->rcsubs,
                     pb->mcon, pb->cnp, pb->mnp, pb->adata, pb->adata);
  } else {
    sba_str_chkjac_x(pb->func, pb->fjac, p, &pb->idx, pb->rcidxs, pb->rcsubs,
                     pb->ncon, pb->pnp, pb->mnp, pb->adata, pb->adata);
  }
}

int sbai_front_open(struct sbai_problem *pb, const struct sba_problem *prob,
                    const double *p, const struct sba_options *o,
                    const struct sbai_front *how)
{
  const int ext = how->mode == SBAI_FRONT_EXT ||
                  how->mode == SBAI_FRONT_PATTERN;

  memset(pb, 0, sizeof *pb);
  sbai_log_init(&pb->log, how->who, o);
  if (check_args(&pb->log, prob, p, how)) return SBA_ERROR;
  if (sbai_options_check(&pb->log, o)) return SBA_ERROR;

  pb->n = prob->n, pb->m = prob->m;
  pb->ncon = ext ? 0 : how->ncon, pb->mcon = ext ? 0 : how->mcon;
  pb->cnp = prob->cnp, pb->pnp = prob->pnp, pb->mnp = prob->mnp;
  pb->nparams = (size_t)pb->m * pb->cnp + (size_t)pb->n * pb->pnp;
  pb->goff = pb->nparams;
  if (ext && prob->ng > 0) {
    pb->ng = prob->ng, pb->gnp = prob->gnp, pb->cam_group = prob->cam_group;
    pb->gfix = o->shared_fixed;
    pb->nparams += (size_t)pb->ng * pb->gnp;
  }
  pb->x = prob->x;
  pb->func = prob->func, pb->fjac = prob->fjac, pb->adata = prob->adata;
  pb->direct_only = !ext; /* the compatible drivers: exact steps, as sba
                            1.6's (solver.c resolves AUTO) */
  if (prob->vmask) {
    if (sbai_index_from_mask(pb, prob->vmask)) {
      sbai_error(&pb->log, "out of memory");
      return SBA_ERROR;
    }
  } else if (sbai_index_from_lists(pb, prob->obs_ptr, prob->obs_cam)) {
    return SBA_ERROR; /* it says what is wrong */
  }
  pb->coff = (size_t)pb->nvis * pb->mnp * (pb->cnp + pb->pnp);
  if (check_counts(pb, o, ext)) {
    sbai_front_close(pb);
    return SBA_ERROR;
  }
  return 0;
}

void sbai_front_close(struct sbai_problem *pb)
{
  free(pb->wfac);
  pb->wfac = NULL;
  sbai_index_free(pb);
}

int sbai_front_numbers(struct sbai_problem *pb, const struct sba_problem *prob,
                       const double *p)
{
  if (check_numbers(pb, prob, p)) return SBA_ERROR;
  return sbai_weights_from_cov(pb, prob->covx);
}

int sbai_adjust(const struct sba_problem *prob, double *p,
                const struct sba_options *o, const struct sbai_front *how,
                struct sba_result *res)
{
  struct sbai_problem pb;
  struct sba_result r;
  int ret;

  if (sbai_front_open(&pb, prob, p, o, how)) return SBA_ERROR;
  ret = SBA_ERROR;
  if (check_numbers(&pb, prob, p) == 0 &&
      sbai_weights_from_cov(&pb, prob->covx) == 0) {
    if (how->mode != SBAI_FRONT_EXT && o->itmax == 0)
      check_jacobian(&pb, p, how->mode);
    /* itmax == 0: info as after zero iterations, the initial error */
    ret = sbai_levmar(&pb, p, o, &r); /* it says what went wrong */
    if (ret != SBA_ERROR && res) *res = r;
  }
  sbai_front_close(&pb);
  return ret;
}
