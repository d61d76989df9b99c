/*
 * fuzz_drivers.c: libFuzzer harness of the adjustment drivers.
 *
 * The input decodes into a small problem: a driver (the six of sba.h and
 * sba_ext_levmar), sizes n, m <= 8, cnp, pnp, mnp <= 4 (0 and out-of-range
 * ncon/mcon included, which must be refused), a visibility mask, initial
 * parameters, measurements, covariances (positive definite or garbage),
 * opts, and for sba_ext_levmar its options (damping, robust cost and
 * scales, fixed masks, sparse lists, possibly corrupted, an iteration
 * callback).  The callbacks compute a smooth model of the parameters, whose
 * outputs the rest of the input overwrites here and there with garbage
 * (NaN, infinities, huge and denormal numbers); the Jacobian may be wrong
 * or missing (finite differences).  itmax <= 5, so every run is short.
 *
 * Whatever the input, the library must not crash, leak, hang or trip the
 * sanitizers, and this harness aborts if the results break what the
 * interface promises:
 *   - the return value is SBA_ERROR or an iteration count <= itmax;
 *   - the callbacks only see cameras and points in range, the visible
 *     pairs, and the index structure sba 1.6 documents (idxij point-major,
 *     val[k] == k);
 *   - the fixed cameras and points come back unchanged;
 *   - info[1] (final error) is not above info[0] (initial error).
 *
 * Copyright (c) 2026 The sba developers.  BSD-2-Clause, see LICENSE.
 */
#include "fuzz_common.h" /* first: it sets _GNU_SOURCE */

#include <float.h>
#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "sba.h"
#include "sba_covariance.h"

#define MAXN 8
#define MAXM 8
#define MAXP 4 /* cnp, pnp, mnp */
#define MAXIT 5

enum { MOTSTR, MOT, STR, MOTSTR_X, MOT_X, STR_X, EXT, NMODES };

/* ---- reading the input ---- */
struct bytes {
  const uint8_t *d;
  size_t n, pos;
};

static unsigned u8(struct bytes *b)
{
  return b->pos < b->n ? b->d[b->pos++] : 0u;
}

/* A number: mostly moderate, sometimes raw bits or a special value. */
static double num(struct bytes *b)
{
  unsigned k = u8(b), i;
  uint64_t bits = 0;
  double v;
  if (k < 150) return ((int)u8(b) - 128) / 16.0;
  if (k < 190) return ((int)k - 170) + u8(b) / 256.0;
  if (k < 205) {
    for (i = 0; i < 8; ++i) bits = bits << 8 | u8(b);
    memcpy(&v, &bits, sizeof v);
    return v;
  }
  switch (k) {
  case 205: return NAN;
  case 206: return INFINITY;
  case 207: return -INFINITY;
  case 208: return 1e300;
  case 209: return -1e300;
  case 210: return 1e-300;
  case 211: return DBL_MIN;
  case 212: return 4.9406564584124654e-324; /* smallest denormal */
  case 213: return DBL_MAX;
  case 214: return -DBL_MAX;
  case 215: return -0.0;
  case 216: return 0.0;
  case 217: return 1e150;
  case 218: return -1e150;
  case 219: return 1e-150;
  case 220: return DBL_EPSILON;
  default: return ((int)k - 238) * 1e3;
  }
}

/* ---- the model the callbacks compute ---- */
struct ctx {
  int mode, n, m, cnp, pnp, mnp; /* cnp, pnp as the library sees them */
  int nvis;
  const char *vis;               /* n*m visibility (never NULL here) */
  int rowptr[MAXN + 1], colidx[MAXN * MAXM];
  double C[MAXP * MAXP], D[MAXP * MAXP], q[MAXP];
  int wrongjac;
  /* garbage written over callback outputs */
  struct bytes g;
  unsigned rate;
  /* ext's iteration callback */
  int stop_after, last_iter;
  /* ext's shared blocks (flags & 64): fjac_x writes C_ij after the (A, B)
     blocks, from q (func_x does not read the blocks: the library must
     cope with a Jacobian that is not the model's) */
  int ng, gnp;
};

static void die(const char *what) { fuzz_die("fuzz_drivers", what); }

static double garble(struct ctx *c, double v)
{
  if (c->rate && c->g.pos < c->g.n && u8(&c->g) < c->rate) return num(&c->g);
  return v;
}

/* Constant camera (str) or point (mot) parameters of the model. */
static double cconst(int j, int l) { return 1.0 + 0.5 * j - 0.25 * l; }
static double pconst(int i, int l) { return 0.5 - 0.125 * i + 0.5 * l; }

static void check_pair(const struct ctx *c, int j, int i)
{
  if (j < 0 || j >= c->m || i < 0 || i >= c->n) die("callback index out of range");
  if (!c->vis[i * c->m + j]) die("callback for an invisible (i, j)");
}

/* x_ij = C a + D b + q a0 b0 + (j - i) / 4, a and b the parameters of
   camera j and point i (constants where the driver has none). */
static void model(struct ctx *c, int j, int i, const double *a,
                  const double *b, double *x)
{
  double ac[MAXP], bc[MAXP];
  int k, l;
  check_pair(c, j, i);
  if (!c->cnp) {
    for (l = 0; l < MAXP; ++l) ac[l] = cconst(j, l);
    a = ac;
  }
  if (!c->pnp) {
    for (l = 0; l < MAXP; ++l) bc[l] = pconst(i, l);
    b = bc;
  }
  for (k = 0; k < c->mnp; ++k) {
    double s = 0.25 * (j - i) + c->q[k] * a[0] * b[0];
    for (l = 0; l < (c->cnp ? c->cnp : MAXP); ++l) s += c->C[k * MAXP + l] * a[l];
    for (l = 0; l < (c->pnp ? c->pnp : MAXP); ++l) s += c->D[k * MAXP + l] * b[l];
    x[k] = garble(c, s);
  }
}

static void model_jac(struct ctx *c, int j, int i, const double *a,
                      const double *b, double *A, double *B)
{
  double a0 = c->cnp ? a[0] : cconst(j, 0), b0 = c->pnp ? b[0] : pconst(i, 0);
  double w = c->wrongjac ? 1.0 + c->wrongjac : 1.0;
  int k, l;
  check_pair(c, j, i);
  for (k = 0; k < c->mnp; ++k) {
    for (l = 0; l < c->cnp; ++l)
      A[k * c->cnp + l] =
          garble(c, w * (c->C[k * MAXP + l] + (l == 0 ? c->q[k] * b0 : 0.0)));
    for (l = 0; l < c->pnp; ++l)
      B[k * c->pnp + l] =
          garble(c, (c->D[k * MAXP + l] + (l == 0 ? c->q[k] * a0 : 0.0)));
  }
}

/* simple callbacks */
static void proj_ms(int j, int i, double *aj, double *bi, double *xij, void *d)
{
  model(d, j, i, aj, bi, xij);
}
static void projac_ms(int j, int i, double *aj, double *bi, double *A,
                      double *B, void *d)
{
  model_jac(d, j, i, aj, bi, A, B);
}
static void proj_mot(int j, int i, double *aj, double *xij, void *d)
{
  model(d, j, i, aj, NULL, xij);
}
static void projac_mot(int j, int i, double *aj, double *A, void *d)
{
  model_jac(d, j, i, aj, NULL, A, NULL);
}
static void proj_str(int j, int i, double *bi, double *xij, void *d)
{
  model(d, j, i, NULL, bi, xij);
}
static void projac_str(int j, int i, double *bi, double *B, void *d)
{
  model_jac(d, j, i, NULL, bi, NULL, B);
}

/* expert callbacks: check the index structure, then as the simple ones */
static void check_idx(const struct ctx *c, const struct sba_crsm *idx)
{
  int i, k;
  if (idx->nr != c->n || idx->nc != c->m || idx->nnz != c->nvis)
    die("idxij of the wrong shape");
  for (i = 0; i <= c->n; ++i)
    if (idx->rowptr[i] != c->rowptr[i]) die("idxij rowptr");
  for (k = 0; k < c->nvis; ++k)
    if (idx->colidx[k] != c->colidx[k] || idx->val[k] != k)
      die("idxij colidx or val");
}

static void func_x(double *p, struct sba_crsm *idx, int *rcidxs, int *rcsubs,
                   double *hx, void *d)
{
  struct ctx *c = d;
  const double *pts = p + (size_t)c->m * c->cnp;
  int i, k, j;
  (void)rcidxs, (void)rcsubs;
  check_idx(c, idx);
  for (i = 0; i < c->n; ++i)
    for (k = idx->rowptr[i]; k < idx->rowptr[i + 1]; ++k) {
      j = idx->colidx[k];
      model(c, j, i, p + j * c->cnp, pts + i * c->pnp, hx + k * c->mnp);
    }
}

static void fjac_x(double *p, struct sba_crsm *idx, int *rcidxs, int *rcsubs,
                   double *jac, void *d)
{
  struct ctx *c = d;
  const double *pts = p + (size_t)c->m * c->cnp;
  const int asz = c->mnp * c->cnp, bsz = c->mnp * c->pnp;
  int i, k, j;
  (void)rcidxs, (void)rcsubs;
  check_idx(c, idx);
  for (i = 0; i < c->n; ++i)
    for (k = idx->rowptr[i]; k < idx->rowptr[i + 1]; ++k) {
      double *A = jac + (size_t)k * (asz + bsz);
      j = idx->colidx[k];
      model_jac(c, j, i, p + j * c->cnp, pts + i * c->pnp, A, A + asz);
    }
  if (c->ng) {
    double *C = jac + (size_t)c->nvis * (asz + bsz);
    const size_t len = (size_t)c->nvis * c->mnp * c->gnp;
    size_t t;
    for (t = 0; t < len; ++t) C[t] = garble(c, c->q[t % MAXP] * (1.0 + t % 3));
  }
}

static int iter_cb(const struct sba_iteration *it, void *d)
{
  struct ctx *c = d;
  if (!it || !it->p) die("iteration callback without its data");
  if (it->iteration != c->last_iter + 1 || it->iteration > MAXIT)
    die("iteration callback: iterations out of sequence");
  c->last_iter = it->iteration;
  return c->stop_after && it->iteration >= c->stop_after;
}

static int same(double a, double b)
{
  return a == b || (isnan(a) && isnan(b));
}

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size);

static int debug = -1; /* SBA_FUZZ_DEBUG set: a line per run on stderr */

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
  struct bytes in = {data, size, 0};
  struct ctx c;
  int n, m, cnp, pnp, mnp, ncon, mcon, itmax, verbose, flags, ret = 0;
  int i, j, k, nvis, mode, cnpe, pnpe;
  char vis[MAXN * MAXM];
  char cam_fixed[MAXM], pt_fixed[MAXN], shared_fixed[2];
  int group[MAXM];
  size_t nsh = 0; /* shared parameters after the points (ext, flags & 64) */
  int obs_ptr[MAXN + 1], obs_cam[MAXN * MAXM];
  double opts[SBA_OPTSSZ], info[SBA_INFOSZ];
  double *p = NULL, *p0 = NULL, *x = NULL, *covx = NULL, *rscales = NULL;
  size_t np, q;
  struct sba_options o;
  struct sba_problem prob;
  struct sba_result res;
  int use_cam_fixed = 0, use_pt_fixed = 0, use_shared_fixed = 0;

  memset(&c, 0, sizeof c);
  c.last_iter = -1; /* the callback sees iteration 0 (the start) first */
  mode = (int)(u8(&in) % NMODES);
  n = (int)(u8(&in) % (MAXN + 1));
  m = (int)(u8(&in) % (MAXM + 1));
  cnp = (int)(u8(&in) % (MAXP + 1));
  pnp = (int)(u8(&in) % (MAXP + 1));
  mnp = (int)(u8(&in) % (MAXP + 1));
  ncon = (int)(u8(&in) % (unsigned)(n + 3)) - 1; /* -1 .. n+1 */
  mcon = (int)(u8(&in) % (unsigned)(m + 3)) - 1;
  itmax = (int)(u8(&in) % (MAXIT + 1));
  flags = (int)u8(&in);
  c.rate = u8(&in) / 4; /* garbage rate out of 256 */
  verbose = flags & 32 ? 2 : 0;

  /* cnp, pnp as the library sees them */
  cnpe = mode == STR || mode == STR_X ? 0 : cnp;
  pnpe = mode == MOT || mode == MOT_X ? 0 : pnp;
  c.mode = mode, c.n = n, c.m = m, c.cnp = cnpe, c.pnp = pnpe, c.mnp = mnp;
  c.vis = vis;
  for (k = 0; k < MAXP * MAXP; ++k) c.C[k] = num(&in);
  for (k = 0; k < MAXP * MAXP; ++k) c.D[k] = num(&in);
  for (k = 0; k < MAXP; ++k) c.q[k] = num(&in);
  c.wrongjac = flags & 16 ? (int)(u8(&in) % 3) : 0;

  /* visibility, point-major; the index sba promises */
  memset(vis, 0, sizeof vis);
  for (k = 0; k < n * m; k += 8) {
    unsigned bits = u8(&in);
    for (j = 0; j < 8 && k + j < n * m; ++j) vis[k + j] = (char)(bits >> j & 1u);
  }
  nvis = 0;
  for (i = 0; i < n; ++i) {
    c.rowptr[i] = obs_ptr[i] = nvis;
    for (j = 0; j < m; ++j)
      if (vis[i * m + j]) c.colidx[nvis] = obs_cam[nvis] = j, ++nvis;
  }
  c.rowptr[n] = obs_ptr[n] = nvis;
  c.nvis = nvis;

  /* parameters (at least one element, so that no pointer is NULL) */
  np = (size_t)m * cnpe + (size_t)n * pnpe;
  p = calloc(np + 1, sizeof *p);
  p0 = calloc(np + 1, sizeof *p0);
  x = calloc((size_t)nvis * (mnp ? mnp : 1) + 1, sizeof *x);
  if (!p || !p0 || !x) goto out;
  for (q = 0; q < np; ++q) p[q] = num(&in);
  /* measurements: near the model's predictions at p, or anything */
  if (flags & 128) {
    struct ctx c2 = c;
    const double *pts = p + (size_t)m * cnpe;
    c2.rate = 0;
    for (i = 0; i < n; ++i)
      for (k = c.rowptr[i]; k < c.rowptr[i + 1]; ++k) {
        j = c.colidx[k];
        model(&c2, j, i, p + j * cnpe, pts + i * pnpe, x + k * mnp);
        for (q = 0; q < (size_t)mnp; ++q)
          x[k * mnp + q] += ((int)u8(&in) - 128) / 32.0;
      }
  } else {
    for (q = 0; q < (size_t)nvis * mnp; ++q) x[q] = num(&in);
  }
  if (flags & 1) { /* covariances */
    const size_t cs = (size_t)mnp * mnp;
    covx = calloc((size_t)nvis * cs + 1, sizeof *covx);
    if (!covx) goto out;
    for (k = 0; k < nvis; ++k) {
      double *S = covx + k * cs, L[MAXP * MAXP];
      if (flags & 2) { /* L L^T + I/100: positive definite if L is sane */
        int r, s, t;
        for (r = 0; r < mnp; ++r)
          for (s = 0; s < mnp; ++s) L[r * mnp + s] = s <= r ? num(&in) : 0.0;
        for (r = 0; r < mnp; ++r)
          for (s = 0; s < mnp; ++s) {
            double v = r == s ? 0.01 : 0.0;
            for (t = 0; t < mnp; ++t) v += L[r * mnp + t] * L[s * mnp + t];
            S[r * mnp + s] = v;
          }
      } else {
        for (q = 0; q < cs; ++q) S[q] = num(&in);
      }
    }
  }
  if (flags & 4)
    for (k = 0; k < SBA_OPTSSZ; ++k) opts[k] = num(&in);

  if (mode == EXT) {
    unsigned e = u8(&in);
    sba_options_default(&o);
    if (flags & 4) {
      o.tau = opts[0], o.eps1 = opts[1], o.eps2 = opts[2];
      o.eps3 = opts[3], o.eps4 = opts[4];
    }
    o.itmax = itmax;
    o.verbose = verbose ? 1 : 0;
    o.damping = (int)(e & 3);        /* 2, 3: invalid */
    o.robust = (int)(e >> 2 & 3);    /* 3: invalid */
    if (e & 0x10) o.robust_scale = num(&in);
    if (e & 0x20) {
      rscales = calloc((size_t)nvis + 1, sizeof *rscales);
      if (!rscales) goto out;
      for (k = 0; k < nvis; ++k) rscales[k] = num(&in);
      o.robust_scales = rscales;
    }
    if (e & 0x40) {
      unsigned bits = u8(&in);
      for (j = 0; j < m; ++j) cam_fixed[j] = (char)(bits >> j & 1u);
      o.cam_fixed = cam_fixed;
      use_cam_fixed = 1;
    }
    if (e & 0x80) {
      unsigned bits = u8(&in);
      for (i = 0; i < n; ++i) pt_fixed[i] = (char)(bits >> i & 1u);
      o.pt_fixed = pt_fixed;
      use_pt_fixed = 1;
    }
    e = u8(&in);
    c.stop_after = (int)(e % 4); /* 0: never stop */
    if (e & 4) o.callback = iter_cb, o.cbdata = &c;

    memset(&prob, 0, sizeof prob);
    prob.n = n, prob.m = m, prob.cnp = cnpe, prob.pnp = pnpe, prob.mnp = mnp;
    prob.x = x, prob.covx = covx;
    prob.func = func_x;
    prob.fjac = flags & 8 ? NULL : fjac_x;
    prob.adata = &c;
    switch (e >> 3 & 3) {
    case 0: case 1: prob.vmask = vis; break;
    case 2: prob.obs_ptr = obs_ptr, prob.obs_cam = obs_cam; break;
    default: /* lists, one entry corrupted: must be refused */
      prob.obs_ptr = obs_ptr, prob.obs_cam = obs_cam;
      if (nvis > 0) {
        unsigned w = u8(&in);
        k = (int)(w % (unsigned)nvis);
        obs_cam[k] = (w & 1) ? -1 - (int)(w >> 1 & 3) : m + (int)(w >> 1 & 3);
      }
      break;
    }
    if (flags & 64) { /* shared blocks (sba_ext.h, version 5) */
      unsigned sh = u8(&in);
      const int ng = 1 + (int)(sh & 1), gnp = 1 + (int)(sh >> 1 & 1);
      double *t;
      nsh = (size_t)ng * gnp;
      if (!(t = realloc(p, (np + nsh + 1) * sizeof *p))) goto out;
      p = t;
      if (!(t = realloc(p0, (np + nsh + 1) * sizeof *p0))) goto out;
      p0 = t;
      for (q = np; q < np + nsh; ++q) p[q] = num(&in);
      p[np + nsh] = 0.0;
      for (j = 0; j < m; ++j)
        group[j] = (int)(u8(&in) % (unsigned)(ng + 1)) - 1;
      if ((sh & 4) && m > 0) group[0] = ng; /* out of range: refused */
      if (sh & 8) {
        unsigned bits = u8(&in);
        shared_fixed[0] = (char)(bits & 1u), shared_fixed[1] = (char)(bits >> 1 & 1u);
        o.shared_fixed = shared_fixed;
        use_shared_fixed = 1;
      }
      prob.ng = ng, prob.gnp = gnp, prob.cam_group = group;
      c.ng = ng, c.gnp = gnp;
    }
  }

  /* the rest of the input: garbage for the callbacks */
  c.g.d = data + in.pos, c.g.n = size - in.pos, c.g.pos = 0;
  memcpy(p0, p, (np + nsh + 1) * sizeof *p);
  memset(info, 0, sizeof info);
  {
    double *op = flags & 4 ? opts : NULL;
    int nofj = flags & 8;
    switch (mode) {
    case MOTSTR:
      ret = sba_motstr_levmar(n, ncon, m, mcon, vis, p, cnp, pnp, x, covx, mnp,
                              proj_ms, nofj ? NULL : projac_ms, &c, itmax,
                              verbose, op, info);
      break;
    case MOT:
      ret = sba_mot_levmar(n, m, mcon, vis, p, cnp, x, covx, mnp, proj_mot,
                           nofj ? NULL : projac_mot, &c, itmax, verbose, op,
                           info);
      break;
    case STR:
      ret = sba_str_levmar(n, ncon, m, vis, p, pnp, x, covx, mnp, proj_str,
                           nofj ? NULL : projac_str, &c, itmax, verbose, op,
                           info);
      break;
    case MOTSTR_X:
      ret = sba_motstr_levmar_x(n, ncon, m, mcon, vis, p, cnp, pnp, x, covx,
                                mnp, func_x, nofj ? NULL : fjac_x, &c, itmax,
                                verbose, op, info);
      break;
    case MOT_X:
      ret = sba_mot_levmar_x(n, m, mcon, vis, p, cnp, x, covx, mnp, func_x,
                             nofj ? NULL : fjac_x, &c, itmax, verbose, op,
                             info);
      break;
    case STR_X:
      ret = sba_str_levmar_x(n, ncon, m, vis, p, pnp, x, covx, mnp, func_x,
                             nofj ? NULL : fjac_x, &c, itmax, verbose, op,
                             info);
      break;
    default:
      memset(&res, 0, sizeof res);
      ret = sba_ext_levmar(&prob, p, &o, &res);
      memcpy(info, res.info, sizeof info);
      break;
    }
  }

  if (debug < 0) debug = getenv("SBA_FUZZ_DEBUG") != NULL;
  if (debug)
    fprintf(stderr,
            "fuzz_drivers: mode %d n %d m %d cnp %d pnp %d mnp %d ncon %d "
            "mcon %d itmax %d flags 0x%x nvis %d: ret %d, error %g -> %g, "
            "%g iterations, reason %g\n",
            mode, n, m, cnp, pnp, mnp, ncon, mcon, itmax, flags, nvis, ret,
            info[0], info[1], info[5], info[6]);

  /* what the interface promises */
  if (ret != SBA_ERROR && (ret < 0 || ret > itmax)) die("bad return value");
  /* the callback, when it saw the start, saw the last iteration too */
  if (mode == EXT && o.callback && ret != SBA_ERROR && c.last_iter >= 0 &&
      c.last_iter != ret)
    die("iteration callback: the last iteration not seen");
  if (ret != SBA_ERROR && itmax > 0) {
    if (info[1] > info[0]) die("final error above the initial error");
    if ((int)info[5] != ret) die("info[5] is not the return value");
  }
  if (ret != SBA_ERROR) {
    /* fixed cameras and points are left alone */
    int mfix = mode == EXT ? 0 : (mode == STR || mode == STR_X ? 0 : mcon);
    int nfix = mode == EXT ? 0 : (mode == MOT || mode == MOT_X ? 0 : ncon);
    for (j = 0; j < m; ++j)
      if (j < mfix || (use_cam_fixed && cam_fixed[j]))
        for (k = 0; k < cnpe; ++k)
          if (!same(p[j * cnpe + k], p0[j * cnpe + k]))
            die("a fixed camera was changed");
    for (i = 0; i < n; ++i)
      if (i < nfix || (use_pt_fixed && pt_fixed[i]))
        for (k = 0; k < pnpe; ++k) {
          q = (size_t)m * cnpe + (size_t)i * pnpe + k;
          if (!same(p[q], p0[q])) die("a fixed point was changed");
        }
    for (q = 0; use_shared_fixed && q < nsh; ++q)
      if (shared_fixed[q / (size_t)prob.gnp] && !same(p[np + q], p0[np + q]))
        die("a fixed shared block was changed");
  }

  /* the covariance of what came out (or of the start, after an error):
     it returns 0 or SBA_ERROR, and what it returns is symmetric */
  if (mode == EXT) {
    struct sba_cov_options co;
    struct sba_covariance cov;
    const unsigned f = u8(&in);
    int r;
    sba_cov_options_default(&co);
    co.gauge = (int)(f % 3);
    co.method = (int)((f / 3) % 3);
    co.variance_factor = (int)((f / 9) % 2);
    co.gauge_metric = (int)((f / 18) % 2);
    co.outlier_level = (f / 36) % 2 ? 0.0 : 1e-3;
    o.callback = NULL;
    r = sba_covariance(&prob, p, &o, &co, &cov);
    if (r != 0 && r != SBA_ERROR) die("sba_covariance: bad return value");
    if (r == 0) {
      const int c2 = cov.cnp * cov.cnp;
      int x, a, b2;
      for (x = 0; x < cov.ncameras; ++x)
        for (a = 0; a < cov.cnp; ++a)
          for (b2 = 0; b2 < cov.cnp; ++b2)
            if (!same(cov.camera_block[x * c2 + a * cov.cnp + b2],
                      cov.camera_block[x * c2 + b2 * cov.cnp + a]))
              die("sba_covariance: a camera block is not symmetric");
      for (x = 0; x < cov.nshared; ++x) /* shared blocks (version 6) */
        for (a = 0; a < cov.gnp; ++a)
          for (b2 = 0; b2 < cov.gnp; ++b2)
            if (!same(cov.shared_block[(x * cov.gnp + a) * cov.gnp + b2],
                      cov.shared_block[(x * cov.gnp + b2) * cov.gnp + a]))
              die("sba_covariance: a shared block is not symmetric");
    } else if (cov.camera_block || cov.point_block || cov.statistic ||
               cov.shared_block) {
      die("sba_covariance: an error left a result");
    }
    sba_covariance_free(&cov);
  }

out:
  free(p);
  free(p0);
  free(x);
  free(covx);
  free(rscales);
  return 0;
}
