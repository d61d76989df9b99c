/*
 * drivers.c: the six sba 1.6 compatible drivers.
 *
 * Each puts its arguments in a struct sba_problem and goes through the
 * front door (front.c), which checks them with sba 1.6's refusals (one
 * message naming what is wrong, and SBA_ERROR), builds the index structure
 * from vmask and the whitening factors from covx, checks the Jacobian when
 * itmax == 0 and otherwise runs the one LM loop (lm.c).  Motion only is the
 * general problem with pnp = 0, structure only with cnp = 0
 * (sba_internal.h); the first ncon points and mcon cameras are fixed.  The
 * simple drivers wrap their per-measurement callbacks into expert ones that
 * loop over the measurements.
 */
#include <stdlib.h>
#include <string.h>

#include "sba_internal.h"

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
  o->stall_tol = 0.0; /* sba 1.6's tests only: the same iterates */
}

/* the arguments every compatible driver has, as a struct sba_problem */
static void setup(struct sba_problem *pr, int n, int m, int cnp, int pnp,
                  int mnp, const char *vmask, const double *x,
                  const double *covx)
{
  memset(pr, 0, sizeof *pr);
  pr->n = n;
  pr->m = m;
  pr->cnp = cnp;
  pr->pnp = pnp;
  pr->mnp = mnp;
  pr->vmask = vmask;
  pr->x = x;
  pr->covx = covx;
}

/* a simple driver's per-measurement callbacks */
struct simple {
  int mode, m, cnp, pnp, mnp;
  void (*proj_ms)(int, int, double *, double *, double *, void *);
  void (*projac_ms)(int, int, double *, double *, double *, double *, void *);
  void (*proj_1)(int, int, double *, double *, void *); /* mot or str */
  void (*projac_1)(int, int, double *, double *, void *);
  void *adata;
  long nproj, njac; /* calls of proj and projac, as sba 1.6 counts */
};

/* The common body of all drivers: the front door (front.c) with sba's
   fixed prefixes and options, info from its result, its counts as sba 1.6
   counts them (docs/api.md, "opts and info"): a simple driver's info[7]
   and info[8] are calls of the per-measurement proj and projac (s; with
   finite differences, info[8] is the Jacobian evaluations times the
   measurements, the blocks approximated); the motion-only and
   structure-only drivers' info[9] is one linear system per free camera
   or point block solved. */
static int run(const char *who, int mode, const struct sba_problem *pr,
               int ncon, int mcon, double *p, int itmax, int verbose,
               const double *opts, double *info, const struct simple *s)
{
  struct sba_options o;
  struct sba_result res;
  struct sbai_front how;
  int ret;

  compat_options(opts, itmax, verbose, &o);
  how.who = who;
  how.mode = mode;
  how.ncon = ncon;
  how.mcon = mcon;
  ret = sbai_adjust(pr, p, &o, &how, &res);
  if (ret == SBA_ERROR || !info) return ret;
  memcpy(info, res.info, sizeof res.info);
  if (mode == SBAI_FRONT_MOT)
    info[9] *= (double)(pr->m - mcon);
  else if (mode == SBAI_FRONT_STR)
    info[9] *= (double)(pr->n - ncon);
  if (s) {
    info[7] = (double)s->nproj;
    info[8] = s->projac_ms || s->projac_1
                  ? (double)s->njac
                  : info[8] * (double)res.measurements;
  }
  return ret;
}

/* ---- expert drivers ---- */

SBA_PUBLIC int sba_motstr_levmar_x(
    const int n, const int ncon, const int m, const int mcon, char *vmask,
    double *p, const int cnp, const int pnp, double *x, double *covx,
    const int mnp, sbai_func_t func, sbai_fjac_t fjac, void *adata,
    const int itmax, const int verbose, const double opts[SBA_OPTSSZ],
    double info[SBA_INFOSZ])
{
  struct sba_problem pr;
  setup(&pr, n, m, cnp, pnp, mnp, vmask, x, covx);
  pr.func = func;
  pr.fjac = fjac;
  pr.adata = adata;
  return run("sba_motstr_levmar_x", SBAI_FRONT_MOTSTR, &pr, ncon, mcon, p,
             itmax, verbose, opts, info, NULL);
}

SBA_PUBLIC int sba_mot_levmar_x(
    const int n, const int m, const int mcon, char *vmask, double *p,
    const int cnp, double *x, double *covx, const int mnp, sbai_func_t func,
    sbai_fjac_t fjac, void *adata, const int itmax, const int verbose,
    const double opts[SBA_OPTSSZ], double info[SBA_INFOSZ])
{
  struct sba_problem pr;
  setup(&pr, n, m, cnp, 0, mnp, vmask, x, covx);
  pr.func = func;
  pr.fjac = fjac;
  pr.adata = adata;
  return run("sba_mot_levmar_x", SBAI_FRONT_MOT, &pr, 0, mcon, p, itmax,
             verbose, opts, info, NULL);
}

SBA_PUBLIC int sba_str_levmar_x(
    const int n, const int ncon, const int m, char *vmask, double *p,
    const int pnp, double *x, double *covx, const int mnp, sbai_func_t func,
    sbai_fjac_t fjac, void *adata, const int itmax, const int verbose,
    const double opts[SBA_OPTSSZ], double info[SBA_INFOSZ])
{
  struct sba_problem pr;
  setup(&pr, n, m, 0, pnp, mnp, vmask, x, covx);
  pr.func = func;
  pr.fjac = fjac;
  pr.adata = adata;
  return run("sba_str_levmar_x", SBAI_FRONT_STR, &pr, ncon, 0, p, itmax,
             verbose, opts, info, NULL);
}

/* ---- simple drivers: per-measurement callbacks wrapped as expert ones ---- */


static void simple_func(double *p, struct sba_crsm *idx, int *rcidxs,
                        int *rcsubs, double *hx, void *adata)
{
  struct simple *s = adata;
  const size_t cams = (size_t)s->m * s->cnp;
  int i, k, j;
  (void)rcidxs;
  (void)rcsubs;
  s->nproj += idx->nnz;
  for (i = 0; i < idx->nr; ++i)
    for (k = idx->rowptr[i]; k < idx->rowptr[i + 1]; ++k) {
      double *xij = hx + (size_t)idx->val[k] * s->mnp;
      j = idx->colidx[k];
      if (s->mode == SBAI_FRONT_MOTSTR)
        s->proj_ms(j, i, p + (size_t)j * s->cnp, p + cams + (size_t)i * s->pnp,
                   xij, s->adata);
      else if (s->mode == SBAI_FRONT_MOT)
        s->proj_1(j, i, p + (size_t)j * s->cnp, xij, s->adata);
      else
        s->proj_1(j, i, p + (size_t)i * s->pnp, xij, s->adata);
    }
}

static void simple_fjac(double *p, struct sba_crsm *idx, int *rcidxs,
                        int *rcsubs, double *jac, void *adata)
{
  struct simple *s = adata;
  const size_t cams = (size_t)s->m * s->cnp;
  const size_t stride = (size_t)s->mnp * (s->cnp + s->pnp);
  int i, k, j;
  (void)rcidxs;
  (void)rcsubs;
  s->njac += idx->nnz;
  for (i = 0; i < idx->nr; ++i)
    for (k = idx->rowptr[i]; k < idx->rowptr[i + 1]; ++k) {
      double *Aij = jac + (size_t)idx->val[k] * stride;
      j = idx->colidx[k];
      if (s->mode == SBAI_FRONT_MOTSTR)
        s->projac_ms(j, i, p + (size_t)j * s->cnp,
                     p + cams + (size_t)i * s->pnp, Aij,
                     Aij + (size_t)s->mnp * s->cnp, s->adata);
      else if (s->mode == SBAI_FRONT_MOT)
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
  struct sba_problem pr;
  struct simple s;
  memset(&s, 0, sizeof s);
  s.mode = SBAI_FRONT_MOTSTR, s.m = m, s.cnp = cnp, s.pnp = pnp, s.mnp = mnp;
  s.proj_ms = proj, s.projac_ms = projac, s.adata = adata;
  setup(&pr, n, m, cnp, pnp, mnp, vmask, x, covx);
  pr.func = proj ? simple_func : NULL;
  pr.fjac = projac ? simple_fjac : NULL;
  pr.adata = &s;
  return run("sba_motstr_levmar", SBAI_FRONT_MOTSTR, &pr, ncon, mcon, p,
             itmax, verbose, opts, info, &s);
}

SBA_PUBLIC int sba_mot_levmar(
    const int n, const int m, const int mcon, char *vmask, double *p,
    const int cnp, double *x, double *covx, const int mnp,
    void (*proj)(int j, int i, double *aj, double *xij, void *adata),
    void (*projac)(int j, int i, double *aj, double *Aij, void *adata),
    void *adata, const int itmax, const int verbose,
    const double opts[SBA_OPTSSZ], double info[SBA_INFOSZ])
{
  struct sba_problem pr;
  struct simple s;
  memset(&s, 0, sizeof s);
  s.mode = SBAI_FRONT_MOT, s.m = m, s.cnp = cnp, s.pnp = 0, s.mnp = mnp;
  s.proj_1 = proj, s.projac_1 = projac, s.adata = adata;
  setup(&pr, n, m, cnp, 0, mnp, vmask, x, covx);
  pr.func = proj ? simple_func : NULL;
  pr.fjac = projac ? simple_fjac : NULL;
  pr.adata = &s;
  return run("sba_mot_levmar", SBAI_FRONT_MOT, &pr, 0, mcon, p, itmax,
             verbose, opts, info, &s);
}

SBA_PUBLIC int sba_str_levmar(
    const int n, const int ncon, const int m, char *vmask, double *p,
    const int pnp, double *x, double *covx, const int mnp,
    void (*proj)(int j, int i, double *bi, double *xij, void *adata),
    void (*projac)(int j, int i, double *bi, double *Bij, void *adata),
    void *adata, const int itmax, const int verbose,
    const double opts[SBA_OPTSSZ], double info[SBA_INFOSZ])
{
  struct sba_problem pr;
  struct simple s;
  memset(&s, 0, sizeof s);
  s.mode = SBAI_FRONT_STR, s.m = m, s.cnp = 0, s.pnp = pnp, s.mnp = mnp;
  s.proj_1 = proj, s.projac_1 = projac, s.adata = adata;
  setup(&pr, n, m, 0, pnp, mnp, vmask, x, covx);
  pr.func = proj ? simple_func : NULL;
  pr.fjac = projac ? simple_fjac : NULL;
  pr.adata = &s;
  return run("sba_str_levmar", SBAI_FRONT_STR, &pr, ncon, 0, p, itmax,
             verbose, opts, info, &s);
}
