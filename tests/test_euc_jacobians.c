/*
 * test_euc_jacobians.c: checks the camera models of the Euclidean demo
 * (models/euc_camera.c).
 *
 * - every analytic Jacobian (three camera kinds; simple, motion-only and
 *   structure-only callbacks; expert motstr/mot/str callbacks) against
 *   central finite differences refined by one Richardson step, on random
 *   scenes: random initial rotations, local rotations of norm up to 0.2,
 *   points in front of the cameras, random intrinsics and distortion;
 * - the expert callbacks on a whole dense Jacobian, so that a block written
 *   at the wrong measurement or a dependence on the wrong camera or point
 *   shows, with a shuffled idxij->val;
 * - that the columns of fixed intrinsics (nccalib) and distortion (ncdist)
 *   are zero, and that with cam0 the fixed values come from it;
 * - projections against an independent computation: at qv = 0 with the
 *   rotation matrix of a unit quaternion, at qv != 0 with the quaternion
 *   sandwich q (0,X) q^-1 of the product qs*q0 (also past |qv| = 1);
 * - the quaternion helpers and the camera-file conversions;
 * - and that the comparison itself catches a wrong entry.
 *
 * Copyright (c) 2026 The sba developers.  BSD-2-Clause, see LICENSE.
 */
#include "sba_euc_camera.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

static int nfail = 0;
static double worst_rel = 0.0; /* worst Jacobian disagreement seen */

#define CHECK(cond, ...)                                                      \
  do {                                                                        \
    if (!(cond)) {                                                            \
      ++nfail;                                                                \
      printf("FAIL %s:%d: ", __FILE__, __LINE__);                             \
      printf(__VA_ARGS__);                                                    \
      printf("\n");                                                           \
    }                                                                         \
  } while (0)

/* ---- random numbers (xorshift64*, reproducible) ---- */
static unsigned long long rng_state = 88172645463325252ULL;
static double urand(double lo, double hi)
{
  unsigned long long x = rng_state;
  x ^= x >> 12;
  x ^= x << 25;
  x ^= x >> 27;
  rng_state = x;
  x *= 2685821657736338717ULL;
  return lo + (hi - lo) * ((double)(x >> 11) / 9007199254740992.0);
}

/* ---- independent reference computations ---- */
/* Hamilton product via the left-multiplication matrix of a */
static void ref_qmul(const double a[4], const double b[4], double c[4])
{
  const double L[16] = {a[0], -a[1], -a[2], -a[3], a[1], a[0], -a[3], a[2],
                        a[2], a[3],  a[0],  -a[1], a[3], -a[2], a[1], a[0]};
  int r;
  for (r = 0; r < 4; ++r)
    c[r] = L[4 * r] * b[0] + L[4 * r + 1] * b[1] + L[4 * r + 2] * b[2] +
           L[4 * r + 3] * b[3];
}

/* X rotated by q (0,X) q^-1, q of any nonzero length */
static void ref_rotate_sandwich(const double q[4], const double X[3],
                                double Y[3])
{
  const double n2 = q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3];
  const double qi[4] = {q[0] / n2, -q[1] / n2, -q[2] / n2, -q[3] / n2};
  const double Xq[4] = {0.0, X[0], X[1], X[2]};
  double tmp[4], res[4];
  ref_qmul(q, Xq, tmp);
  ref_qmul(tmp, qi, res);
  Y[0] = res[1];
  Y[1] = res[2];
  Y[2] = res[3];
}

/* rotation matrix of a unit quaternion (the textbook formula) */
static void ref_rotmat_unit(const double q[4], double R[9])
{
  const double a = q[0], b = q[1], c = q[2], d = q[3];
  R[0] = a * a + b * b - c * c - d * d;
  R[1] = 2.0 * (b * c - a * d);
  R[2] = 2.0 * (b * d + a * c);
  R[3] = 2.0 * (b * c + a * d);
  R[4] = a * a - b * b + c * c - d * d;
  R[5] = 2.0 * (c * d - a * b);
  R[6] = 2.0 * (b * d - a * c);
  R[7] = 2.0 * (c * d + a * b);
  R[8] = a * a - b * b - c * c + d * d;
}

/* pixel of a camera-frame point with intrinsics cal (fu u0 v0 ar s) and
 * distortion kc (NULL: none) */
static void ref_pixel(const double Xc[3], const double *cal, const double *kc,
                      double uv[2])
{
  double x = Xc[0] / Xc[2], y = Xc[1] / Xc[2], xd = x, yd = y;
  if (kc) {
    const double r2 = x * x + y * y;
    const double rad = 1.0 + r2 * (kc[0] + r2 * (kc[1] + r2 * kc[4]));
    xd = rad * x + 2.0 * kc[2] * x * y + kc[3] * (r2 + 2.0 * x * x);
    yd = rad * y + kc[2] * (r2 + 2.0 * y * y) + 2.0 * kc[3] * x * y;
  }
  uv[0] = cal[0] * xd + cal[4] * yd + cal[1];
  uv[1] = cal[0] * cal[3] * yd + cal[2];
}

/* ---- a random scene ---- */
struct scene {
  int kind, cnp, m, n, nvis;
  struct sba_euc_globs g;
  double *p;     /* m*cnp + n*3 */
  double *cam0;  /* copy of the camera part */
  char *vmask;
  struct sba_crsm idx; /* own arrays; val shuffled */
  int *meas_i, *meas_j; /* point and camera of measurement val */
};

static void random_unit_quat(double q[4], double maxangle)
{
  double ax[3], nrm, ang;
  do {
    ax[0] = urand(-1, 1);
    ax[1] = urand(-1, 1);
    ax[2] = urand(-1, 1);
    nrm = sqrt(ax[0] * ax[0] + ax[1] * ax[1] + ax[2] * ax[2]);
  } while (nrm < 0.1 || nrm > 1.0);
  ang = urand(-maxangle, maxangle);
  q[0] = cos(0.5 * ang);
  q[1] = sin(0.5 * ang) * ax[0] / nrm;
  q[2] = sin(0.5 * ang) * ax[1] / nrm;
  q[3] = sin(0.5 * ang) * ax[2] / nrm;
}

/* random local rotation vector, 0.02 <= |v| <= vmax */
static void random_qv(double v[3], double vmax)
{
  double nrm, len;
  do {
    v[0] = urand(-1, 1);
    v[1] = urand(-1, 1);
    v[2] = urand(-1, 1);
    nrm = sqrt(v[0] * v[0] + v[1] * v[1] + v[2] * v[2]);
  } while (nrm < 0.1 || nrm > 1.0);
  len = urand(0.02, vmax);
  v[0] *= len / nrm;
  v[1] *= len / nrm;
  v[2] *= len / nrm;
}

static int rot_off(int kind)
{
  return kind == SBA_EUC_FIXED_K ? 0 : (kind == SBA_EUC_VAR_K ? 5 : 10);
}

static void random_intrinsics(double *cal)
{
  cal[0] = urand(400.0, 1000.0);
  cal[1] = urand(200.0, 400.0);
  cal[2] = urand(150.0, 300.0);
  cal[3] = urand(0.9, 1.1);
  cal[4] = urand(-3.0, 3.0);
}

static void random_distortion(double *kc)
{
  kc[0] = urand(-0.3, 0.3);
  kc[1] = urand(-0.1, 0.1);
  kc[2] = urand(-0.02, 0.02);
  kc[3] = urand(-0.02, 0.02);
  kc[4] = urand(-0.05, 0.05);
}

static void scene_make(struct scene *s, int kind, int m, int n, int nccalib,
                       int ncdist, double qvmax)
{
  double K[5];
  int i, j, k, ro;
  int *perm;

  memset(s, 0, sizeof *s);
  s->kind = kind;
  s->cnp = sba_euc_cnp(kind);
  s->m = m;
  s->n = n;
  random_intrinsics(K);
  if (sba_euc_globs_init(&s->g, kind, m, n, nccalib, ncdist, K) != 0) {
    printf("sba_euc_globs_init failed\n");
    exit(1);
  }
  s->p = malloc(sizeof(double) * (size_t)(m * s->cnp + n * 3));
  s->cam0 = malloc(sizeof(double) * (size_t)(m * s->cnp));
  s->vmask = calloc((size_t)(n * m), 1);
  ro = rot_off(kind);
  for (j = 0; j < m; ++j) {
    double *a = s->p + j * s->cnp;
    if (kind != SBA_EUC_FIXED_K)
      random_intrinsics(a);
    if (kind == SBA_EUC_VAR_KD)
      random_distortion(a + 5);
    random_unit_quat(s->g.q0 + 4 * j, 3.0);
    random_qv(a + ro, qvmax);
    a[ro + 3] = urand(-0.5, 0.5);
    a[ro + 4] = urand(-0.5, 0.5);
    a[ro + 5] = urand(4.0, 6.0); /* points within |X| < 1.8: Xc.z > 2 */
  }
  for (i = 0; i < n; ++i) {
    double *X = s->p + m * s->cnp + 3 * i;
    int seen = 0;
    X[0] = urand(-1, 1);
    X[1] = urand(-1, 1);
    X[2] = urand(-1, 1);
    for (j = 0; j < m; ++j)
      if (urand(0, 1) < 0.6) {
        s->vmask[i * m + j] = 1;
        ++seen;
      }
    if (!seen)
      s->vmask[i * m + (i % m)] = 1;
  }
  memcpy(s->cam0, s->p, sizeof(double) * (size_t)(m * s->cnp));
  s->g.cam0 = s->cam0;
  s->g.p = s->p;

  for (k = 0; k < n * m; ++k)
    s->nvis += s->vmask[k] != 0;
  s->idx.nr = n;
  s->idx.nc = m;
  s->idx.nnz = s->nvis;
  s->idx.val = malloc(sizeof(int) * (size_t)s->nvis);
  s->idx.colidx = malloc(sizeof(int) * (size_t)s->nvis);
  s->idx.rowptr = malloc(sizeof(int) * (size_t)(n + 1));
  s->meas_i = malloc(sizeof(int) * (size_t)s->nvis);
  s->meas_j = malloc(sizeof(int) * (size_t)s->nvis);
  perm = malloc(sizeof(int) * (size_t)s->nvis);
  for (k = 0; k < s->nvis; ++k)
    perm[k] = k;
  for (k = s->nvis - 1; k > 0; --k) { /* shuffle */
    int r = (int)urand(0, k + 1), tmp;
    if (r > k)
      r = k;
    tmp = perm[k];
    perm[k] = perm[r];
    perm[r] = tmp;
  }
  k = 0;
  for (i = 0; i < n; ++i) {
    s->idx.rowptr[i] = k;
    for (j = 0; j < m; ++j)
      if (s->vmask[i * m + j]) {
        s->idx.colidx[k] = j;
        s->idx.val[k] = perm[k];
        s->meas_i[perm[k]] = i;
        s->meas_j[perm[k]] = j;
        ++k;
      }
  }
  s->idx.rowptr[n] = k;
  free(perm);
}

static void scene_free(struct scene *s)
{
  sba_euc_globs_free(&s->g);
  free(s->p);
  free(s->cam0);
  free(s->vmask);
  free(s->idx.val);
  free(s->idx.colidx);
  free(s->idx.rowptr);
  free(s->meas_i);
  free(s->meas_j);
}

/* ---- finite differences ---- */
typedef void (*eval_fn)(void *ctx, double *params, double *out);

/* J (nout x np, row-major) by central differences with one Richardson step */
static void fd_jacobian(eval_fn f, void *ctx, const double *params, int np,
                        int nout, double *J)
{
  double *pp = malloc(sizeof(double) * (size_t)np);
  double *fp = malloc(sizeof(double) * (size_t)nout * 4);
  int k, r, e;

  memcpy(pp, params, sizeof(double) * (size_t)np);
  for (k = 0; k < np; ++k) {
    const double h = 1e-3 * (fabs(params[k]) > 0.1 ? fabs(params[k]) : 0.1);
    const double steps[4] = {h, -h, 0.5 * h, -0.5 * h};
    for (e = 0; e < 4; ++e) {
      pp[k] = params[k] + steps[e];
      f(ctx, pp, fp + (size_t)e * nout);
    }
    pp[k] = params[k];
    for (r = 0; r < nout; ++r) {
      const double d1 = (fp[r] - fp[nout + r]) / (2.0 * h);
      const double d2 = (fp[2 * nout + r] - fp[3 * nout + r]) / h;
      J[(size_t)r * np + k] = (4.0 * d2 - d1) / 3.0;
    }
  }
  free(pp);
  free(fp);
}

/* Compares an analytic matrix with its finite-difference estimate; an entry
 * passes if |a - f| <= tol (|f| + 1e-3 max|f|).  Returns the worst ratio
 * |a - f| / (|f| + 1e-3 max|f|) and complains when it exceeds tol. */
static double compare(const char *what, const double *a, const double *f,
                      int nr, int nc, double tol, int report)
{
  double scale = 0.0, worst = 0.0;
  int r, c, wr = 0, wc = 0;
  for (r = 0; r < nr * nc; ++r)
    if (fabs(f[r]) > scale)
      scale = fabs(f[r]);
  for (r = 0; r < nr; ++r)
    for (c = 0; c < nc; ++c) {
      const double av = a[r * nc + c], fv = f[r * nc + c];
      const double den = fabs(fv) + 1e-3 * scale + 1e-300;
      const double e = fabs(av - fv) / den;
      if (!(e <= worst)) { /* also catches NaN */
        worst = e;
        wr = r;
        wc = c;
        if (isnan(e))
          worst = HUGE_VAL;
      }
    }
  if (report) {
    if (worst > worst_rel)
      worst_rel = worst;
    CHECK(worst <= tol, "%s: entry (%d,%d) analytic %.12g, differences %.12g "
                        "(relative %.3g)",
          what, wr, wc, a[wr * nc + wc], f[wr * nc + wc], worst);
  }
  return worst;
}

#define TOL 1e-6

/* ---- simple callbacks ---- */
struct simple_ctx {
  struct sba_euc_globs *g;
  int i, j, mode; /* 0 motstr (params = aj, bi), 1 mot (aj), 2 str (bi) */
};

static void eval_simple(void *vctx, double *params, double *out)
{
  struct simple_ctx *c = vctx;
  if (c->mode == 0)
    sba_euc_proj_motstr(c->j, c->i, params, params + c->g->cnp, out, c->g);
  else if (c->mode == 1)
    sba_euc_proj_mot(c->j, c->i, params, out, c->g);
  else
    sba_euc_proj_str(c->j, c->i, params, out, c->g);
}

static void check_simple(struct scene *s, const char *name)
{
  const int cnp = s->cnp;
  int i, j;
  char what[160];

  for (i = 0; i < s->n; ++i)
    for (j = 0; j < s->m; ++j) {
      double *aj = s->p + j * cnp, *bi = s->p + s->m * cnp + 3 * i;
      double params[SBA_EUC_MAXCNP + 3], J[2 * (SBA_EUC_MAXCNP + 3)];
      double Aij[2 * SBA_EUC_MAXCNP], Bij[6], AB[2 * (SBA_EUC_MAXCNP + 3)];
      double x1[2], x2[2], x3[2], Jm[2 * SBA_EUC_MAXCNP], Js[6];
      struct simple_ctx ctx;
      int r, c;

      if (!s->vmask[i * s->m + j])
        continue;
      ctx.g = &s->g;
      ctx.i = i;
      ctx.j = j;
      memcpy(params, aj, sizeof(double) * (size_t)cnp);
      memcpy(params + cnp, bi, sizeof(double) * 3);

      /* motstr */
      ctx.mode = 0;
      sba_euc_projac_motstr(j, i, aj, bi, Aij, Bij, &s->g);
      for (r = 0; r < 2; ++r) {
        for (c = 0; c < cnp; ++c)
          AB[r * (cnp + 3) + c] = Aij[r * cnp + c];
        for (c = 0; c < 3; ++c)
          AB[r * (cnp + 3) + cnp + c] = Bij[r * 3 + c];
      }
      fd_jacobian(eval_simple, &ctx, params, cnp + 3, 2, J);
      sprintf(what, "%s projac_motstr (i=%d, j=%d)", name, i, j);
      compare(what, AB, J, 2, cnp + 3, TOL, 1);

      /* mot */
      ctx.mode = 1;
      sba_euc_projac_mot(j, i, aj, Jm, &s->g);
      fd_jacobian(eval_simple, &ctx, aj, cnp, 2, J);
      sprintf(what, "%s projac_mot (i=%d, j=%d)", name, i, j);
      compare(what, Jm, J, 2, cnp, TOL, 1);
      for (r = 0; r < 2 * cnp; ++r)
        CHECK(Jm[r] == Aij[r], "%s: projac_mot differs from projac_motstr",
              name);

      /* str */
      ctx.mode = 2;
      sba_euc_projac_str(j, i, bi, Js, &s->g);
      fd_jacobian(eval_simple, &ctx, bi, 3, 2, J);
      sprintf(what, "%s projac_str (i=%d, j=%d)", name, i, j);
      compare(what, Js, J, 2, 3, TOL, 1);

      /* the three projections agree */
      sba_euc_proj_motstr(j, i, aj, bi, x1, &s->g);
      sba_euc_proj_mot(j, i, aj, x2, &s->g);
      sba_euc_proj_str(j, i, bi, x3, &s->g);
      CHECK(x1[0] == x2[0] && x1[1] == x2[1] && x1[0] == x3[0] &&
                x1[1] == x3[1],
            "%s: proj_motstr/mot/str disagree", name);
    }
}

/* ---- expert callbacks, on the dense Jacobian ---- */
struct expert_ctx {
  struct scene *s;
  int mode; /* 0 motstr, 1 mot, 2 str */
};

static void eval_expert(void *vctx, double *params, double *out)
{
  struct expert_ctx *c = vctx;
  struct scene *s = c->s;
  if (c->mode == 0)
    sba_euc_func_motstr(params, &s->idx, NULL, NULL, out, &s->g);
  else if (c->mode == 1)
    sba_euc_func_mot(params, &s->idx, NULL, NULL, out, &s->g);
  else
    sba_euc_func_str(params, &s->idx, NULL, NULL, out, &s->g);
}

static void check_expert(struct scene *s, const char *name, int mode)
{
  const int cnp = s->cnp, m = s->m, n = s->n, nvis = s->nvis;
  const int ncam = mode == 2 ? 0 : m * cnp; /* camera columns in params */
  const int npts = mode == 1 ? 0 : n * 3;   /* point columns */
  const int np = ncam + npts;
  const int bsz = 2 * ((mode == 2 ? 0 : cnp) + (mode == 1 ? 0 : 3));
  double *params = s->p + (mode == 2 ? m * cnp : 0);
  double *hx = malloc(sizeof(double) * (size_t)(2 * nvis));
  double *jac = malloc(sizeof(double) * (size_t)(bsz * nvis));
  double *Jd = calloc((size_t)(2 * nvis) * (size_t)np, sizeof(double));
  double *Jf = malloc(sizeof(double) * (size_t)(2 * nvis) * (size_t)np);
  struct expert_ctx ctx;
  char what[160];
  int e, r, c, k;

  ctx.s = s;
  ctx.mode = mode;
  for (k = 0; k < 2 * nvis; ++k)
    hx[k] = NAN;
  for (k = 0; k < bsz * nvis; ++k)
    jac[k] = NAN;
  eval_expert(&ctx, params, hx);
  if (mode == 0)
    sba_euc_fjac_motstr(params, &s->idx, NULL, NULL, jac, &s->g);
  else if (mode == 1)
    sba_euc_fjac_mot(params, &s->idx, NULL, NULL, jac, &s->g);
  else
    sba_euc_fjac_str(params, &s->idx, NULL, NULL, jac, &s->g);

  for (e = 0; e < nvis; ++e) {
    const int i = s->meas_i[e], j = s->meas_j[e];
    double xr[2];
    const double *blk = jac + (size_t)e * bsz;
    sba_euc_proj_motstr(j, i, s->p + j * cnp, s->p + m * cnp + 3 * i, xr, &s->g);
    CHECK(fabs(hx[2 * e] - xr[0]) <= 1e-12 * fabs(xr[0]) &&
              fabs(hx[2 * e + 1] - xr[1]) <= 1e-12 * fabs(xr[1]),
          "%s expert func (mode %d) measurement %d: %g %g, simple %g %g",
          name, mode, e, hx[2 * e], hx[2 * e + 1], xr[0], xr[1]);
    for (k = 0; k < bsz; ++k)
      CHECK(!isnan(blk[k]), "%s expert fjac (mode %d): entry %d of block "
                            "%d not written", name, mode, k, e);
    /* scatter the blocks into the dense Jacobian */
    for (r = 0; r < 2; ++r) {
      if (mode != 2)
        for (c = 0; c < cnp; ++c)
          Jd[(size_t)(2 * e + r) * np + j * cnp + c] = blk[r * cnp + c];
      if (mode != 1) {
        const double *B = blk + (mode == 0 ? 2 * cnp : 0);
        for (c = 0; c < 3; ++c)
          Jd[(size_t)(2 * e + r) * np + ncam + 3 * i + c] = B[r * 3 + c];
      }
    }
  }
  fd_jacobian(eval_expert, &ctx, params, np, 2 * nvis, Jf);
  /* block by block (each measurement row pair against all parameters), so
   * that the scale of the comparison is that of the measurement */
  for (e = 0; e < nvis; ++e) {
    sprintf(what, "%s expert fjac mode %d, measurement %d", name, mode, e);
    compare(what, Jd + (size_t)(2 * e) * np, Jf + (size_t)(2 * e) * np, 2, np,
            TOL, 1);
  }
  free(hx);
  free(jac);
  free(Jd);
  free(Jf);
}

/* ---- fixed intrinsics and distortion ---- */
static void check_fixed_columns(struct scene *s, const char *name)
{
  const int cnp = s->cnp, m = s->m;
  const int nfc = s->g.nccalib, nfd = s->g.ncdist;
  int i, j, r, c;

  for (i = 0; i < s->n; ++i)
    for (j = 0; j < m; ++j) {
      double *aj = s->p + j * cnp, *bi = s->p + m * cnp + 3 * i;
      double A[2 * SBA_EUC_MAXCNP], B[6], a2[SBA_EUC_MAXCNP], x1[2], x2[2];
      if (!s->vmask[i * m + j])
        continue;
      sba_euc_projac_motstr(j, i, aj, bi, A, B, &s->g);
      for (c = 5 - nfc; c < 5; ++c)
        for (r = 0; r < 2; ++r)
          CHECK(A[r * cnp + c] == 0.0,
                "%s: nccalib=%d but column %d is %g", name, nfc, c,
                A[r * cnp + c]);
      /* du/dfu = xd, du/du0 = 1, dv/dv0 = 1, dv/dar = fu yd, du/ds = yd:
       * each free column has a nonzero entry */
      for (c = 0; c < 5 - nfc; ++c)
        CHECK(A[c] != 0.0 || A[cnp + c] != 0.0,
              "%s: free intrinsic column %d is zero", name, c);
      if (s->kind == SBA_EUC_VAR_KD) {
        for (c = 10 - nfd; c < 10; ++c)
          for (r = 0; r < 2; ++r)
            CHECK(A[r * cnp + c] == 0.0,
                  "%s: ncdist=%d but column %d is %g", name, nfd, c,
                  A[r * cnp + c]);
        for (c = 5; c < 10 - nfd; ++c)
          CHECK(A[c] != 0.0 || A[cnp + c] != 0.0,
                "%s: free distortion column %d is zero", name, c);
      }

      /* with cam0 the fixed values come from cam0, not from aj */
      memcpy(a2, aj, sizeof(double) * (size_t)cnp);
      for (c = 5 - nfc; c < 5; ++c)
        a2[c] *= 1.5;
      if (s->kind == SBA_EUC_VAR_KD)
        for (c = 10 - nfd; c < 10; ++c)
          a2[c] += 0.05;
      sba_euc_proj_motstr(j, i, aj, bi, x1, &s->g);
      sba_euc_proj_motstr(j, i, a2, bi, x2, &s->g);
      CHECK(x1[0] == x2[0] && x1[1] == x2[1],
            "%s: fixed parameters of aj changed the projection", name);
      if (nfc + nfd > 0) {
        /* without cam0 they come from aj */
        s->g.cam0 = NULL;
        sba_euc_proj_motstr(j, i, a2, bi, x2, &s->g);
        CHECK(x1[0] != x2[0] || x1[1] != x2[1],
              "%s: without cam0 the fixed parameters of aj are ignored", name);
        s->g.cam0 = s->cam0;
      }
    }
}

/* ---- projections against an independent computation ---- */
static void check_projection(struct scene *s, const char *name, int qvzero)
{
  const int cnp = s->cnp, m = s->m, ro = rot_off(s->kind);
  int i, j;

  for (j = 0; j < m; ++j) {
    double *aj = s->p + j * cnp;
    const double *q0 = s->g.q0 + 4 * j;
    const double *cal = s->kind == SBA_EUC_FIXED_K ? s->g.K : aj;
    const double *kc = s->kind == SBA_EUC_VAR_KD ? aj + 5 : NULL;
    double qv[3], qs[4], q[4], R[9], qf[4], Rf[9];
    int k;

    if (qvzero) {
      aj[ro] = aj[ro + 1] = aj[ro + 2] = 0.0;
      memcpy(s->cam0 + j * cnp, aj, sizeof(double) * (size_t)cnp);
    }
    memcpy(qv, aj + ro, sizeof qv);
    qs[1] = qv[0];
    qs[2] = qv[1];
    qs[3] = qv[2];
    qs[0] = 1.0 - (qv[0] * qv[0] + qv[1] * qv[1] + qv[2] * qv[2]);
    qs[0] = qs[0] > 0.0 ? sqrt(qs[0]) : 0.0;
    ref_qmul(qs, q0, q);
    ref_rotmat_unit(q0, R);

    /* the helper for the final rotation */
    sba_euc_local_to_quat(qv, q0, qf);
    {
      const double nq = sqrt(q[0] * q[0] + q[1] * q[1] + q[2] * q[2] +
                             q[3] * q[3]);
      const double sg = q[0] < 0.0 ? -1.0 : 1.0;
      CHECK(qf[0] >= 0.0, "%s: sba_euc_local_to_quat scalar part %g < 0", name,
            qf[0]);
      for (k = 0; k < 4; ++k)
        CHECK(fabs(qf[k] - sg * q[k] / nq) <= 1e-14,
              "%s: sba_euc_local_to_quat[%d] = %.17g, expected %.17g", name, k,
              qf[k], sg * q[k] / nq);
      sba_euc_quat_to_rotmat(qf, Rf);
    }

    for (i = 0; i < s->n; ++i) {
      const double *X = s->p + m * cnp + 3 * i;
      double Xc[3], uv[2], x[2], Y[3];
      if (!s->vmask[i * m + j])
        continue;
      if (qvzero) {
        for (k = 0; k < 3; ++k)
          Xc[k] = R[3 * k] * X[0] + R[3 * k + 1] * X[1] + R[3 * k + 2] * X[2] +
                  aj[ro + 3 + k];
      } else {
        ref_rotate_sandwich(q, X, Xc);
        for (k = 0; k < 3; ++k)
          Xc[k] += aj[ro + 3 + k];
      }
      ref_pixel(Xc, cal, kc, uv);
      sba_euc_proj_motstr(j, i, aj, s->p + m * cnp + 3 * i, x, &s->g);
      CHECK(fabs(x[0] - uv[0]) <= 1e-10 * fabs(uv[0]) &&
                fabs(x[1] - uv[1]) <= 1e-10 * fabs(uv[1]),
            "%s: projection (%d,%d) %.15g %.15g, reference %.15g %.15g "
            "(qv %s)", name, i, j, x[0], x[1], uv[0], uv[1],
            qvzero ? "zero" : "nonzero");
      /* the full quaternion of sba_euc_local_to_quat rotates alike */
      for (k = 0; k < 3; ++k)
        Y[k] = Rf[3 * k] * X[0] + Rf[3 * k + 1] * X[1] + Rf[3 * k + 2] * X[2] +
               aj[ro + 3 + k];
      CHECK(fabs(Y[0] - Xc[0]) + fabs(Y[1] - Xc[1]) + fabs(Y[2] - Xc[2]) <=
                1e-12 * (fabs(Xc[0]) + fabs(Xc[1]) + fabs(Xc[2])),
            "%s: rotation of sba_euc_local_to_quat differs", name);
    }
  }
}

/* ---- quaternion and file helpers ---- */
static void check_helpers(void)
{
  int t, k, kind;
  for (t = 0; t < 50; ++t) {
    double a[4], b[4], c1[4], c2[4], R1[9], R2[9], sc = urand(0.5, 2.0);
    random_unit_quat(a, 3.0);
    random_unit_quat(b, 3.0);
    sba_euc_quat_mult(a, b, c1);
    ref_qmul(a, b, c2);
    for (k = 0; k < 4; ++k)
      CHECK(fabs(c1[k] - c2[k]) <= 1e-15, "sba_euc_quat_mult[%d]", k);
    /* rotmat of a scaled quaternion is that of the unit one */
    for (k = 0; k < 4; ++k)
      c2[k] = sc * a[k];
    sba_euc_quat_to_rotmat(c2, R1);
    ref_rotmat_unit(a, R2);
    for (k = 0; k < 9; ++k)
      CHECK(fabs(R1[k] - R2[k]) <= 1e-14, "sba_euc_quat_to_rotmat[%d]", k);
  }
  for (kind = 0; kind < 3; ++kind) {
    const int fc = sba_euc_file_cnp(kind), cnp = sba_euc_cnp(kind), ro = rot_off(kind);
    double file[17], a[SBA_EUC_MAXCNP], q0[4], back[17];
    CHECK(fc == cnp + 1 && fc == (kind == 0 ? 7 : kind == 1 ? 12 : 17),
          "sba_euc_file_cnp(%d) = %d", kind, fc);
    for (k = 0; k < fc; ++k)
      file[k] = urand(-2, 2);
    random_unit_quat(file + ro, 3.0);
    {
      /* a negative scalar part, not quite unit */
      const double flip = (file[ro] > 0.0 ? -1.0 : 1.0) * 1.001;
      for (k = 0; k < 4; ++k)
        file[ro + k] *= flip;
    }
    CHECK(sba_euc_cam_from_file(kind, file, a, q0) == 0, "sba_euc_cam_from_file");
    CHECK(q0[0] >= 0.0 && fabs(q0[0] * q0[0] + q0[1] * q0[1] + q0[2] * q0[2] +
                                   q0[3] * q0[3] - 1.0) < 1e-15,
          "sba_euc_cam_from_file: q0 not unit with w >= 0");
    CHECK(a[ro] == 0.0 && a[ro + 1] == 0.0 && a[ro + 2] == 0.0,
          "sba_euc_cam_from_file: local rotation not zero");
    sba_euc_cam_to_file(kind, a, q0, back);
    for (k = 0; k < fc; ++k) {
      const double want =
          (k >= ro && k < ro + 4) ? -file[k] / 1.001 : file[k];
      CHECK(fabs(back[k] - want) <= 1e-14, "camera file round trip [%d]: "
                                            "%.17g vs %.17g", k, back[k], want);
    }
    file[ro] = file[ro + 1] = file[ro + 2] = file[ro + 3] = 0.0;
    CHECK(sba_euc_cam_from_file(kind, file, a, q0) == -1,
          "sba_euc_cam_from_file accepted a zero quaternion");
  }
  CHECK(sba_euc_cnp(7) == -1 && sba_euc_file_cnp(-1) == -1, "unknown kind");
}

/* ---- the comparison catches errors ---- */
static void check_comparison_can_fail(void)
{
  struct scene s;
  double A[2 * SBA_EUC_MAXCNP + 6], J[2 * (SBA_EUC_MAXCNP + 3)], AB[2 * (SBA_EUC_MAXCNP + 3)];
  double params[SBA_EUC_MAXCNP + 3];
  struct simple_ctx ctx;
  int i = 0, j, r, c, cnp;

  scene_make(&s, SBA_EUC_VAR_KD, 2, 2, 1, 1, 0.2);
  cnp = s.cnp;
  for (j = 0; j < s.m && !s.vmask[i * s.m + j]; ++j)
    ;
  ctx.g = &s.g;
  ctx.i = i;
  ctx.j = j;
  ctx.mode = 0;
  memcpy(params, s.p + j * cnp, sizeof(double) * (size_t)cnp);
  memcpy(params + cnp, s.p + s.m * cnp + 3 * i, sizeof(double) * 3);
  sba_euc_projac_motstr(j, i, params, params + cnp, A, A + 2 * cnp, &s.g);
  for (r = 0; r < 2; ++r) {
    for (c = 0; c < cnp; ++c)
      AB[r * (cnp + 3) + c] = A[r * cnp + c];
    for (c = 0; c < 3; ++c)
      AB[r * (cnp + 3) + cnp + c] = A[2 * cnp + r * 3 + c];
  }
  fd_jacobian(eval_simple, &ctx, params, cnp + 3, 2, J);
  CHECK(compare("unperturbed", AB, J, 2, cnp + 3, TOL, 0) <= TOL,
        "the comparison rejects a correct Jacobian");
  /* a relative error of 1e-4 in one rotation entry must be caught */
  AB[10 + 1] *= 1.0 + 1e-4;
  CHECK(compare("perturbed", AB, J, 2, cnp + 3, TOL, 0) > TOL,
        "the comparison missed a wrong entry");
  AB[10 + 1] = NAN;
  CHECK(compare("nan", AB, J, 2, cnp + 3, TOL, 0) > TOL,
        "the comparison missed a NaN");
  scene_free(&s);
}

int main(void)
{
  static const char *names[3] = {"fixed K", "varying K", "varying K+dist"};
  int kind, trial;

  check_helpers();
  check_comparison_can_fail();

  for (kind = 0; kind < 3; ++kind)
    for (trial = 0; trial < 12; ++trial) {
      struct scene s;
      char name[96];
      const int nccalib = trial % 6, ncdist = (trial / 2) % 6;
      scene_make(&s, kind, 4, 7, nccalib, ncdist, 0.2);
      sprintf(name, "%s trial %d (nccalib %d, ncdist %d)", names[kind], trial,
              s.g.nccalib, s.g.ncdist);
      check_simple(&s, name);
      check_expert(&s, name, 0);
      check_expert(&s, name, 1);
      check_expert(&s, name, 2);
      /* the per-measurement path of the expert callbacks (no scratch) */
      if (trial == 0) {
        void *w = s.g.work;
        s.g.work = NULL;
        check_expert(&s, name, 0);
        check_expert(&s, name, 1);
        check_expert(&s, name, 2);
        s.g.work = w;
      }
      check_fixed_columns(&s, name);
      check_projection(&s, name, 0);
      check_projection(&s, name, 1); /* sets qv = 0 */
      check_simple(&s, name);        /* Jacobians at qv = 0 too */
      scene_free(&s);
    }

  /* past |qv| = 1 the scalar part is clamped: still a rotation, still the
   * right derivatives */
  for (kind = 0; kind < 3; ++kind) {
    struct scene s;
    char name[96];
    int j;
    scene_make(&s, kind, 3, 5, 2, 3, 0.2);
    for (j = 0; j < s.m; ++j) {
      double *v = s.p + j * s.cnp + rot_off(kind);
      const double nv = sqrt(v[0] * v[0] + v[1] * v[1] + v[2] * v[2]);
      v[0] *= 1.3 / nv;
      v[1] *= 1.3 / nv;
      v[2] *= 1.3 / nv;
    }
    memcpy(s.cam0, s.p, sizeof(double) * (size_t)(s.m * s.cnp));
    sprintf(name, "%s, |qv| = 1.3", names[kind]);
    check_projection(&s, name, 0);
    check_simple(&s, name);
    check_expert(&s, name, 0);
    scene_free(&s);
  }

  printf("worst Jacobian disagreement: %.3g (tolerance %g)\n", worst_rel, TOL);
  if (nfail) {
    printf("%d check(s) failed\n", nfail);
    return 1;
  }
  printf("all checks passed\n");
  return 0;
}
