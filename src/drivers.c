/*
 * drivers.c: the six sba 1.6 compatible drivers.
 *
 * Each checks its arguments (one message naming what is wrong, and
 * SBA_ERROR), builds the index structure from vmask and the whitening
 * factors from covx, and hands the problem to the one LM loop (lm.c).
 * Motion only is the general problem with pnp = 0, structure only with
 * cnp = 0 (sba_internal.h).  The simple drivers wrap their per-measurement
 * callbacks into expert ones that loop over the measurements.
 */
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "sba_internal.h"

enum { MOTSTR, MOT, STR };

/* opts[] (or its defaults) into the options of the LM loop */
static void compat_options(const double *opts, int itmax, int verbose,
                           struct sba_options *o)
{
  sba_options_default(o);
  if (opts) {
    o->tau = opts[0];
    o->eps1 = opts[1];
    o->eps2 = opts[2];
    o->eps3 = opts[3];
    o->eps4 = opts[4];
  }
  o->itmax = itmax;
  o->verbose = verbose;
}

/* Validates sizes and arrays common to all drivers; 0 or SBA_ERROR. */
static int check_args(const char *who, int mode, int n, int ncon, int m,
                      int mcon, const char *vmask, const double *p, int cnp,
                      int pnp, const double *x, int mnp, int have_func,
                      int itmax)
{
  struct sbai_log lg;
#define BAD(...)                                                              \
  do {                                                                        \
    sbai_error(&lg, __VA_ARGS__);                                             \
    return SBA_ERROR;                                                         \
  } while (0)
  sbai_log_init(&lg, who, NULL);
  if (n < 1) BAD("n = %d: need at least one point", n);
  if (m < 1) BAD("m = %d: need at least one camera", m);
  if (ncon < 0 || ncon > n) BAD("ncon = %d is outside 0..n = %d", ncon, n);
  if (mcon < 0 || mcon > m) BAD("mcon = %d is outside 0..m = %d", mcon, m);
  if (mode != STR && cnp < 1) BAD("cnp = %d: must be >= 1", cnp);
  if (mode != MOT && pnp < 1) BAD("pnp = %d: must be >= 1", pnp);
  if (mnp < 1) BAD("mnp = %d: must be >= 1", mnp);
  if (mode == MOT && mcon == m) BAD("all %d cameras are fixed: nothing to adjust", m);
  if (mode == STR && ncon == n) BAD("all %d points are fixed: nothing to adjust", n);
  if (mode == MOTSTR && mcon == m && ncon == n)
    BAD("all cameras and points are fixed: nothing to adjust");
  if (!vmask) BAD("vmask is NULL");
  if (!p) BAD("p is NULL");
  if (!x) BAD("x is NULL");
  if (!have_func) BAD("the projection callback is NULL");
  if (itmax < 0) BAD("itmax = %d is negative", itmax);
  if ((double)m * (mode == STR ? 0 : cnp) + (double)n * (mode == MOT ? 0 : pnp) >
      2147483647.0)
    BAD("too many parameters for an int index");
#undef BAD
  return 0;
}

/* The common body of all drivers: index, weights, then the Jacobian check
   (itmax == 0) or the LM loop. */
static int run(const char *who, int mode, struct sbai_problem *pb,
               const char *vmask, double *p, double *covx, int itmax,
               int verbose, const double *opts, double *info)
{
  struct sba_options o;
  struct sba_result res;
  double nfree;
  int ret;

  compat_options(opts, itmax, verbose, &o);
  sbai_log_init(&pb->log, who, &o);
  if (sbai_options_check(&pb->log, &o)) return SBA_ERROR;
  pb->nparams = (size_t)pb->m * pb->cnp + (size_t)pb->n * pb->pnp;
  if (sbai_index_from_mask(pb, vmask)) {
    sbai_error(&pb->log, "out of memory");
    return SBA_ERROR;
  }
  nfree = (double)(pb->m - pb->mcon) * pb->cnp +
          (double)(pb->n - pb->ncon) * pb->pnp;
  if ((double)pb->nvis * pb->mnp < nfree) {
    sbai_error(&pb->log,
               "%d measurements of %d numbers are fewer than the %.0f free "
               "parameters",
               pb->nvis, pb->mnp, nfree);
    sbai_index_free(pb);
    return SBA_ERROR;
  }
  if (sbai_weights_from_cov(pb, covx)) { /* it says what is wrong */
    sbai_index_free(pb);
    return SBA_ERROR;
  }

  if (itmax == 0) {
    if (!pb->fjac) {
      sbai_say(&pb->log, SBA_MSG_INFO, "%s: no analytic Jacobian to check",
               who);
    } else if (mode == MOTSTR) {
      sba_motstr_chkjac_x(pb->func, pb->fjac, p, &pb->idx, pb->rcidxs,
                          pb->rcsubs, pb->ncon, pb->mcon, pb->cnp, pb->pnp,
                          pb->mnp, pb->adata, pb->adata);
    } else if (mode == MOT) {
      sba_mot_chkjac_x(pb->func, pb->fjac, p, &pb->idx, pb->rcidxs,
                       pb->rcsubs, pb->mcon, pb->cnp, pb->mnp, pb->adata,
                       pb->adata);
    } else {
      sba_str_chkjac_x(pb->func, pb->fjac, p, &pb->idx, pb->rcidxs,
                       pb->rcsubs, pb->ncon, pb->pnp, pb->mnp, pb->adata,
                       pb->adata);
    }
    /* info as after zero iterations: the initial error, reason 3 */
    ret = sbai_levmar(pb, p, &o, &res) == SBA_ERROR ? SBA_ERROR : 0;
    if (ret == 0 && info) memcpy(info, res.info, sizeof res.info);
  } else {
    ret = sbai_levmar(pb, p, &o, &res);
    if (ret == SBA_ERROR)
      sbai_error(&pb->log, "out of memory");
    else if (info)
      memcpy(info, res.info, sizeof res.info);
  }
  free(pb->wfac);
  pb->wfac = NULL;
  sbai_index_free(pb);
  return ret;
}

static void setup(struct sbai_problem *pb, int n, int ncon, int m, int mcon,
                  int cnp, int pnp, int mnp, const double *x)
{
  memset(pb, 0, sizeof *pb);
  pb->n = n;
  pb->ncon = ncon;
  pb->m = m;
  pb->mcon = mcon;
  pb->cnp = cnp;
  pb->pnp = pnp;
  pb->mnp = mnp;
  pb->x = x;
}

/* ---- expert drivers ---- */

SBA_PUBLIC int sba_motstr_levmar_x(
    const int n, const int ncon, const int m, const int mcon, char *vmask,
    double *p, const int cnp, const int pnp, double *x, double *covx,
    const int mnp, sbai_func_t func, sbai_fjac_t fjac, void *adata,
    const int itmax, const int verbose, const double opts[SBA_OPTSSZ],
    double info[SBA_INFOSZ])
{
  static const char who[] = "sba_motstr_levmar_x";
  struct sbai_problem pb;
  if (check_args(who, MOTSTR, n, ncon, m, mcon, vmask, p, cnp, pnp, x, mnp,
                 func != NULL, itmax))
    return SBA_ERROR;
  setup(&pb, n, ncon, m, mcon, cnp, pnp, mnp, x);
  pb.func = func;
  pb.fjac = fjac;
  pb.adata = adata;
  return run(who, MOTSTR, &pb, vmask, p, covx, itmax, verbose, opts, info);
}

SBA_PUBLIC int sba_mot_levmar_x(
    const int n, const int m, const int mcon, char *vmask, double *p,
    const int cnp, double *x, double *covx, const int mnp, sbai_func_t func,
    sbai_fjac_t fjac, void *adata, const int itmax, const int verbose,
    const double opts[SBA_OPTSSZ], double info[SBA_INFOSZ])
{
  static const char who[] = "sba_mot_levmar_x";
  struct sbai_problem pb;
  if (check_args(who, MOT, n, 0, m, mcon, vmask, p, cnp, 0, x, mnp,
                 func != NULL, itmax))
    return SBA_ERROR;
  setup(&pb, n, 0, m, mcon, cnp, 0, mnp, x);
  pb.func = func;
  pb.fjac = fjac;
  pb.adata = adata;
  return run(who, MOT, &pb, vmask, p, covx, itmax, verbose, opts, info);
}

SBA_PUBLIC int sba_str_levmar_x(
    const int n, const int ncon, const int m, char *vmask, double *p,
    const int pnp, double *x, double *covx, const int mnp, sbai_func_t func,
    sbai_fjac_t fjac, void *adata, const int itmax, const int verbose,
    const double opts[SBA_OPTSSZ], double info[SBA_INFOSZ])
{
  static const char who[] = "sba_str_levmar_x";
  struct sbai_problem pb;
  if (check_args(who, STR, n, ncon, m, 0, vmask, p, 0, pnp, x, mnp,
                 func != NULL, itmax))
    return SBA_ERROR;
  setup(&pb, n, ncon, m, 0, 0, pnp, mnp, x);
  pb.func = func;
  pb.fjac = fjac;
  pb.adata = adata;
  return run(who, STR, &pb, vmask, p, covx, itmax, verbose, opts, info);
}

/* ---- simple drivers: per-measurement callbacks wrapped as expert ones ---- */

struct simple {
  int mode, m, cnp, pnp, mnp;
  void (*proj_ms)(int, int, double *, double *, double *, void *);
  void (*projac_ms)(int, int, double *, double *, double *, double *, void *);
  void (*proj_1)(int, int, double *, double *, void *); /* mot or str */
  void (*projac_1)(int, int, double *, double *, void *);
  void *adata;
};

static void simple_func(double *p, struct sba_crsm *idx, int *rcidxs,
                        int *rcsubs, double *hx, void *adata)
{
  const struct simple *s = adata;
  const size_t cams = (size_t)s->m * s->cnp;
  int i, k, j;
  (void)rcidxs;
  (void)rcsubs;
  for (i = 0; i < idx->nr; ++i)
    for (k = idx->rowptr[i]; k < idx->rowptr[i + 1]; ++k) {
      double *xij = hx + (size_t)idx->val[k] * s->mnp;
      j = idx->colidx[k];
      if (s->mode == MOTSTR)
        s->proj_ms(j, i, p + (size_t)j * s->cnp, p + cams + (size_t)i * s->pnp,
                   xij, s->adata);
      else if (s->mode == MOT)
        s->proj_1(j, i, p + (size_t)j * s->cnp, xij, s->adata);
      else
        s->proj_1(j, i, p + (size_t)i * s->pnp, xij, s->adata);
    }
}

static void simple_fjac(double *p, struct sba_crsm *idx, int *rcidxs,
                        int *rcsubs, double *jac, void *adata)
{
  const struct simple *s = adata;
  const size_t cams = (size_t)s->m * s->cnp;
  const size_t stride = (size_t)s->mnp * (s->cnp + s->pnp);
  int i, k, j;
  (void)rcidxs;
  (void)rcsubs;
  for (i = 0; i < idx->nr; ++i)
    for (k = idx->rowptr[i]; k < idx->rowptr[i + 1]; ++k) {
      double *Aij = jac + (size_t)idx->val[k] * stride;
      j = idx->colidx[k];
      if (s->mode == MOTSTR)
        s->projac_ms(j, i, p + (size_t)j * s->cnp,
                     p + cams + (size_t)i * s->pnp, Aij,
                     Aij + (size_t)s->mnp * s->cnp, s->adata);
      else if (s->mode == MOT)
        s->projac_1(j, i, p + (size_t)j * s->cnp, Aij, s->adata);
      else
        s->projac_1(j, i, p + (size_t)i * s->pnp, Aij, s->adata);
    }
}

SBA_PUBLIC int sba_motstr_levmar(
    const int n, const int ncon, const int m, const int mcon, char *vmask,
    double *p, const int cnp, const int pnp, double *x, double *covx,
    const int mnp,
    void (*proj)(int j, int i, double *aj, double *bi, double *xij,
                 void *adata),
    void (*projac)(int j, int i, double *aj, double *bi, double *Aij,
                   double *Bij, void *adata),
    void *adata, const int itmax, const int verbose,
    const double opts[SBA_OPTSSZ], double info[SBA_INFOSZ])
{
  static const char who[] = "sba_motstr_levmar";
  struct sbai_problem pb;
  struct simple s;
  if (check_args(who, MOTSTR, n, ncon, m, mcon, vmask, p, cnp, pnp, x, mnp,
                 proj != NULL, itmax))
    return SBA_ERROR;
  memset(&s, 0, sizeof s);
  s.mode = MOTSTR, s.m = m, s.cnp = cnp, s.pnp = pnp, s.mnp = mnp;
  s.proj_ms = proj, s.projac_ms = projac, s.adata = adata;
  setup(&pb, n, ncon, m, mcon, cnp, pnp, mnp, x);
  pb.func = simple_func;
  pb.fjac = projac ? simple_fjac : NULL;
  pb.adata = &s;
  return run(who, MOTSTR, &pb, vmask, p, covx, itmax, verbose, opts, info);
}

SBA_PUBLIC int sba_mot_levmar(
    const int n, const int m, const int mcon, char *vmask, double *p,
    const int cnp, double *x, double *covx, const int mnp,
    void (*proj)(int j, int i, double *aj, double *xij, void *adata),
    void (*projac)(int j, int i, double *aj, double *Aij, void *adata),
    void *adata, const int itmax, const int verbose,
    const double opts[SBA_OPTSSZ], double info[SBA_INFOSZ])
{
  static const char who[] = "sba_mot_levmar";
  struct sbai_problem pb;
  struct simple s;
  if (check_args(who, MOT, n, 0, m, mcon, vmask, p, cnp, 0, x, mnp,
                 proj != NULL, itmax))
    return SBA_ERROR;
  memset(&s, 0, sizeof s);
  s.mode = MOT, s.m = m, s.cnp = cnp, s.pnp = 0, s.mnp = mnp;
  s.proj_1 = proj, s.projac_1 = projac, s.adata = adata;
  setup(&pb, n, 0, m, mcon, cnp, 0, mnp, x);
  pb.func = simple_func;
  pb.fjac = projac ? simple_fjac : NULL;
  pb.adata = &s;
  return run(who, MOT, &pb, vmask, p, covx, itmax, verbose, opts, info);
}

SBA_PUBLIC int sba_str_levmar(
    const int n, const int ncon, const int m, char *vmask, double *p,
    const int pnp, double *x, double *covx, const int mnp,
    void (*proj)(int j, int i, double *bi, double *xij, void *adata),
    void (*projac)(int j, int i, double *bi, double *Bij, void *adata),
    void *adata, const int itmax, const int verbose,
    const double opts[SBA_OPTSSZ], double info[SBA_INFOSZ])
{
  static const char who[] = "sba_str_levmar";
  struct sbai_problem pb;
  struct simple s;
  if (check_args(who, STR, n, ncon, m, 0, vmask, p, 0, pnp, x, mnp,
                 proj != NULL, itmax))
    return SBA_ERROR;
  memset(&s, 0, sizeof s);
  s.mode = STR, s.m = m, s.cnp = 0, s.pnp = pnp, s.mnp = mnp;
  s.proj_1 = proj, s.projac_1 = projac, s.adata = adata;
  setup(&pb, n, ncon, m, 0, 0, pnp, mnp, x);
  pb.func = simple_func;
  pb.fjac = projac ? simple_fjac : NULL;
  pb.adata = &s;
  return run(who, STR, &pb, vmask, p, covx, itmax, verbose, opts, info);
}
