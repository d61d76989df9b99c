/*
 * bal_camera.c: projection and analytic Jacobians of the BAL camera model
 * (see sba_bal_camera.h for the model and the layouts).
 *
 * Derivation (by hand; tests/test_bal.c checks every formula against
 * central finite differences).
 *
 * 1. Rotation (Rodrigues).  With q = |w|^2, th = sqrt(q) and [w]x the
 *    cross-product matrix of w,
 *        R(w) X = X + s (w x X) + c w x (w x X),
 *        s = sin(th)/th,  c = (1 - cos th)/q,
 *    i.e. R = cos(th) I + s [w]x + c w w^T.  s and c depend on w through
 *    th only, with d th / d w = w^T / th, so with
 *        sig = s'(th)/th = (th cos th - sin th) / (th q),
 *        gam = c'(th)/th = (th sin th - 2 (1 - cos th)) / q^2,
 *    u = w x X, v = w x u = w (w.X) - X q, and
 *        d(w x X)/dw = -[X]x,  d(w x (w x X))/dw = (w.X) I + w X^T - 2 X w^T,
 *    the Jacobian of the rotated point is
 *        J = d(R X)/dw = -s [X]x + c ((w.X) I + w X^T - 2 X w^T)
 *                        + (sig u + gam v) w^T.
 *    Small angles: for q < 1e-4 the four coefficients come from their Taylor
 *    series in q (to q^3, whose remainder is below 1e-21 there), which stay
 *    exact down to w = 0 (s = 1, c = 1/2, sig = -1/3, gam = -1/12: there
 *    R X = X + w x X to first order and J = -[X]x); the closed forms are
 *    used above, with 1 - cos th = sin^2 th / (1 + cos th) when cos th > 0
 *    so that it keeps its relative accuracy.
 *        s   = 1 - q/6 + q^2/120 - q^3/5040
 *        c   = 1/2 - q/24 + q^2/720 - q^3/40320
 *        sig = -1/3 + q/30 - q^2/840 + q^3/45360
 *        gam = -1/12 + q/180 - q^2/6720 + q^3/453600
 *    (term by term derivatives of sin th/th = sum (-1)^k th^2k/(2k+1)! and
 *    (1 - cos th)/th^2 = sum (-1)^k th^2k/(2k+2)!, divided by th).
 *
 * 2. Camera frame and perspective.  P = R X + t: dP/dt = I, dP/dX = R,
 *    dP/dw = J.  p = -(P0, P1)/P2; with iz = 1/P2,
 *        dp/dP = -iz [ 1 0 p0 ; 0 1 p1 ].
 *
 * 3. Distortion and focal length.  r2 = |p|^2, r = 1 + k1 r2 + k2 r2^2,
 *    pix = f r p:
 *        d pix / d(f, k1, k2) = (r p, f r2 p, f r2^2 p),
 *        D = d pix / dp = f r I + 2 f (k1 + 2 k2 r2) p p^T   (symmetric).
 *
 * Chain: M = d pix / dP = D dp/dP (2x3); then d/dt = M, d/dX = M R and
 * d/dw = M J, computed row by row: for a row m of M,
 *    m J = -s (m x X) + c ((w.X) m + (m.w) X - 2 (m.X) w)
 *          + (sig (m.u) + gam (m.v)) w
 * (using m^T [X]x = (m x X)^T).
 *
 * Copyright (c) 2026 The sba developers.  BSD-2-Clause, see LICENSE.
 */
#include "sba_bal_camera.h"

#include <math.h>
#include <stdlib.h>

/* A camera's rotation: R (row-major) and the coefficients of section 1.
 * Record layout (SBA_BAL_CAMREC doubles): R[9], s, c, sig, gam. */
#define REC_S 9
#define REC_C 10
#define REC_SIG 11
#define REC_GAM 12

int sba_bal_globs_init(struct sba_bal_globs *g, int m)
{
  if (g == NULL)
    return -1;
  g->m = 0;
  g->work = NULL;
  if (m <= 0)
    return -1;
  g->work = malloc(sizeof(double) * SBA_BAL_CAMREC * (size_t)m);
  if (g->work == NULL)
    return -1;
  g->m = m;
  return 0;
}

void sba_bal_globs_free(struct sba_bal_globs *g)
{
  if (g == NULL)
    return;
  free(g->work);
  g->work = NULL;
  g->m = 0;
}

static void rot_record(const double *w, double *rec)
{
  double q = w[0] * w[0] + w[1] * w[1] + w[2] * w[2];
  double s, c, sig, gam, cs;

  if (q < 1e-4) {
    s = 1.0 - q * (1.0 / 6 - q * (1.0 / 120 - q * (1.0 / 5040)));
    c = 0.5 - q * (1.0 / 24 - q * (1.0 / 720 - q * (1.0 / 40320)));
    sig = -1.0 / 3 + q * (1.0 / 30 - q * (1.0 / 840 - q * (1.0 / 45360)));
    gam = -1.0 / 12 + q * (1.0 / 180 - q * (1.0 / 6720 - q * (1.0 / 453600)));
    cs = 1.0 - c * q;
  } else {
    double th = sqrt(q), sn = sin(th), omc;
    cs = cos(th);
    omc = cs > 0.0 ? sn * sn / (1.0 + cs) : 1.0 - cs;
    s = sn / th;
    c = omc / q;
    sig = (th * cs - sn) / (th * q);
    gam = (th * sn - 2.0 * omc) / (q * q);
  }
  rec[0] = cs + c * w[0] * w[0];
  rec[1] = -s * w[2] + c * w[0] * w[1];
  rec[2] = s * w[1] + c * w[0] * w[2];
  rec[3] = s * w[2] + c * w[0] * w[1];
  rec[4] = cs + c * w[1] * w[1];
  rec[5] = -s * w[0] + c * w[1] * w[2];
  rec[6] = -s * w[1] + c * w[0] * w[2];
  rec[7] = s * w[0] + c * w[1] * w[2];
  rec[8] = cs + c * w[2] * w[2];
  rec[REC_S] = s;
  rec[REC_C] = c;
  rec[REC_SIG] = sig;
  rec[REC_GAM] = gam;
}

void sba_bal_rotmat(const double w[3], double R[9])
{
  double rec[SBA_BAL_CAMREC];
  int k;
  rot_record(w, rec);
  for (k = 0; k < 9; ++k)
    R[k] = rec[k];
}

void sba_bal_rotate(const double w[3], const double X[3], double RX[3])
{
  double R[SBA_BAL_CAMREC];
  rot_record(w, R);
  RX[0] = R[0] * X[0] + R[1] * X[1] + R[2] * X[2];
  RX[1] = R[3] * X[0] + R[4] * X[1] + R[5] * X[2];
  RX[2] = R[6] * X[0] + R[7] * X[1] + R[8] * X[2];
}

/* The pixel only. */
static void proj_rec(const double *a, const double *X, const double *R,
                     double *pix)
{
  double P0 = R[0] * X[0] + R[1] * X[1] + R[2] * X[2] + a[3];
  double P1 = R[3] * X[0] + R[4] * X[1] + R[5] * X[2] + a[4];
  double P2 = R[6] * X[0] + R[7] * X[1] + R[8] * X[2] + a[5];
  double iz = -1.0 / P2;
  double p0 = P0 * iz, p1 = P1 * iz;
  double r2 = p0 * p0 + p1 * p1;
  double fr = a[6] * (1.0 + r2 * (a[7] + a[8] * r2));
  pix[0] = fr * p0;
  pix[1] = fr * p1;
}

/* One row m of d pix / dP times J (section 1), into Aw[0..2]. */
static void row_times_J(const double *m, const double *w, const double *X,
                        const double *u, const double *v, double wX,
                        const double *rec, double *Aw)
{
  double s = rec[REC_S], c = rec[REC_C];
  double mw = m[0] * w[0] + m[1] * w[1] + m[2] * w[2];
  double mX = m[0] * X[0] + m[1] * X[1] + m[2] * X[2];
  double mu = m[0] * u[0] + m[1] * u[1] + m[2] * u[2];
  double mv = m[0] * v[0] + m[1] * v[1] + m[2] * v[2];
  double kw = rec[REC_SIG] * mu + rec[REC_GAM] * mv - 2.0 * c * mX;
  double cwX = c * wX, cmw = c * mw;
  Aw[0] = -s * (m[1] * X[2] - m[2] * X[1]) + cwX * m[0] + cmw * X[0] +
          kw * w[0];
  Aw[1] = -s * (m[2] * X[0] - m[0] * X[2]) + cwX * m[1] + cmw * X[1] +
          kw * w[1];
  Aw[2] = -s * (m[0] * X[1] - m[1] * X[0]) + cwX * m[2] + cmw * X[2] +
          kw * w[2];
}

/* Pixel and Jacobians given the camera's rotation record. */
static void projac_rec(const double *a, const double *X, const double *R,
                       double *pix, double *A, double *B)
{
  const double *w = a;
  double f = a[6], k1 = a[7], k2 = a[8];
  double P0 = R[0] * X[0] + R[1] * X[1] + R[2] * X[2] + a[3];
  double P1 = R[3] * X[0] + R[4] * X[1] + R[5] * X[2] + a[4];
  double P2 = R[6] * X[0] + R[7] * X[1] + R[8] * X[2] + a[5];
  double iz = 1.0 / P2;
  double p0 = -P0 * iz, p1 = -P1 * iz;
  double r2 = p0 * p0 + p1 * p1;
  double r = 1.0 + r2 * (k1 + k2 * r2);
  double fr = f * r, g = 2.0 * f * (k1 + 2.0 * k2 * r2);
  double D00 = fr + g * p0 * p0, D01 = g * p0 * p1, D11 = fr + g * p1 * p1;
  double M[6], u[3], v[3], wX, q;

  if (pix != NULL) {
    pix[0] = fr * p0;
    pix[1] = fr * p1;
  }
  /* M = D dp/dP = -iz [ D00 D01 D00 p0 + D01 p1 ; D01 D11 D01 p0 + D11 p1 ] */
  M[0] = -iz * D00;
  M[1] = -iz * D01;
  M[2] = -iz * (D00 * p0 + D01 * p1);
  M[3] = -iz * D01;
  M[4] = -iz * D11;
  M[5] = -iz * (D01 * p0 + D11 * p1);

  /* d/dw */
  u[0] = w[1] * X[2] - w[2] * X[1];
  u[1] = w[2] * X[0] - w[0] * X[2];
  u[2] = w[0] * X[1] - w[1] * X[0];
  wX = w[0] * X[0] + w[1] * X[1] + w[2] * X[2];
  q = w[0] * w[0] + w[1] * w[1] + w[2] * w[2];
  v[0] = w[0] * wX - X[0] * q;
  v[1] = w[1] * wX - X[1] * q;
  v[2] = w[2] * wX - X[2] * q;
  row_times_J(M, w, X, u, v, wX, R, A);
  row_times_J(M + 3, w, X, u, v, wX, R, A + 9);
  /* d/dt */
  A[3] = M[0];
  A[4] = M[1];
  A[5] = M[2];
  A[12] = M[3];
  A[13] = M[4];
  A[14] = M[5];
  /* d/d(f, k1, k2) */
  A[6] = r * p0;
  A[7] = f * r2 * p0;
  A[8] = A[7] * r2;
  A[15] = r * p1;
  A[16] = f * r2 * p1;
  A[17] = A[16] * r2;
  /* d/dX = M R */
  B[0] = M[0] * R[0] + M[1] * R[3] + M[2] * R[6];
  B[1] = M[0] * R[1] + M[1] * R[4] + M[2] * R[7];
  B[2] = M[0] * R[2] + M[1] * R[5] + M[2] * R[8];
  B[3] = M[3] * R[0] + M[4] * R[3] + M[5] * R[6];
  B[4] = M[3] * R[1] + M[4] * R[4] + M[5] * R[7];
  B[5] = M[3] * R[2] + M[4] * R[5] + M[5] * R[8];
}

void sba_bal_project(const double a[SBA_BAL_CNP], const double X[SBA_BAL_PNP],
                 double pix[SBA_BAL_MNP], double *A, double *B)
{
  double rec[SBA_BAL_CAMREC];
  rot_record(a, rec);
  if (A != NULL && B != NULL)
    projac_rec(a, X, rec, pix, A, B);
  else
    proj_rec(a, X, rec, pix);
}

/* ------------------------------------------------------------------------ */
/* Simple driver callbacks */

void sba_bal_proj(int j, int i, double *aj, double *bi, double *xij, void *adata)
{
  double rec[SBA_BAL_CAMREC];
  (void)j;
  (void)i;
  (void)adata;
  rot_record(aj, rec);
  proj_rec(aj, bi, rec, xij);
}

void sba_bal_projac(int j, int i, double *aj, double *bi, double *Aij,
                double *Bij, void *adata)
{
  double rec[SBA_BAL_CAMREC];
  (void)j;
  (void)i;
  (void)adata;
  rot_record(aj, rec);
  projac_rec(aj, bi, rec, NULL, Aij, Bij);
}

/* ------------------------------------------------------------------------ */
/* Expert driver callbacks */

/* hx of every measurement of idxij: cameras a (SBA_BAL_CNP numbers each),
 * their rotation records recs (NULL: each made on the fly), points X */
static void project_all(const struct sba_crsm *idxij, const double *a,
                        const double *recs, const double *X, double *hx)
{
  double rec[SBA_BAL_CAMREC];
  int i, k;

  for (i = 0; i < idxij->nr; ++i, X += SBA_BAL_PNP) {
    for (k = idxij->rowptr[i]; k < idxij->rowptr[i + 1]; ++k) {
      const int j = idxij->colidx[k];
      const double *aj = a + (size_t)j * SBA_BAL_CNP;
      const double *R = recs ? recs + (size_t)j * SBA_BAL_CAMREC : rec;
      if (!recs)
        rot_record(aj, rec);
      proj_rec(aj, X, R, hx + (size_t)idxij->val[k] * SBA_BAL_MNP);
    }
  }
}

/* The rotation records of all m cameras in g's scratch, or NULL when there
 * is no (large enough) scratch. */
static const double *camera_records(const double *p, int m, void *adata)
{
  struct sba_bal_globs *g = adata;
  int j;

  if (g == NULL || g->work == NULL || g->m < m)
    return NULL;
  for (j = 0; j < m; ++j)
    rot_record(p + (size_t)j * SBA_BAL_CNP, g->work + (size_t)j * SBA_BAL_CAMREC);
  return g->work;
}

void sba_bal_func(double *p, struct sba_crsm *idxij, int *rcidxs, int *rcsubs,
              double *hx, void *adata)
{
  const int m = idxij->nc;

  (void)rcidxs;
  (void)rcsubs;
  project_all(idxij, p, camera_records(p, m, adata),
              p + (size_t)m * SBA_BAL_CNP, hx);
}

void sba_bal_fjac(double *p, struct sba_crsm *idxij, int *rcidxs, int *rcsubs,
              double *jac, void *adata)
{
  const int n = idxij->nr, m = idxij->nc;
  const int *rowptr = idxij->rowptr, *colidx = idxij->colidx;
  const int *val = idxij->val;
  const double *recs = camera_records(p, m, adata);
  const double *X = p + (size_t)m * SBA_BAL_CNP;
  const size_t blk = SBA_BAL_MNP * (SBA_BAL_CNP + SBA_BAL_PNP);
  double rec[SBA_BAL_CAMREC];
  int i, k;

  (void)rcidxs;
  (void)rcsubs;
  for (i = 0; i < n; ++i, X += SBA_BAL_PNP) {
    for (k = rowptr[i]; k < rowptr[i + 1]; ++k) {
      const int j = colidx[k];
      const double *a = p + (size_t)j * SBA_BAL_CNP;
      const double *R = recs ? recs + (size_t)j * SBA_BAL_CAMREC : rec;
      double *A = jac + (size_t)val[k] * blk;
      if (!recs)
        rot_record(a, rec);
      projac_rec(a, X, R, NULL, A, A + SBA_BAL_MNP * SBA_BAL_CNP);
    }
  }
}

/* ------------------------------------------------------------------------ */
/* Shared intrinsics */

int sba_bal_shared_init(struct sba_bal_shared *s, int m, int ng,
                        const int *group, const double *own)
{
  int j;
  if (s == NULL)
    return -1;
  s->m = 0, s->ng = 0, s->group = NULL, s->own = NULL, s->work = NULL;
  if (m <= 0 || ng < 0 || group == NULL)
    return -1;
  for (j = 0; j < m; ++j)
    if (group[j] < -1 || group[j] >= ng || (group[j] < 0 && own == NULL))
      return -1;
  s->work = malloc(sizeof(double) * (SBA_BAL_CAMREC + SBA_BAL_CNP) *
                   (size_t)m);
  if (s->work == NULL)
    return -1;
  s->m = m, s->ng = ng, s->group = group, s->own = own;
  return 0;
}

void sba_bal_shared_free(struct sba_bal_shared *s)
{
  if (s == NULL)
    return;
  free(s->work);
  s->work = NULL;
  s->m = 0;
}

/* every camera's 9 parameters (pose from p, intrinsics from its block or
   its own) and rotation record in s's scratch; NULL when s does not fit */
static const double *shared_cameras(const double *p, int m, int n,
                                    const struct sba_bal_shared *s)
{
  const double *g = p + (size_t)m * 6 + (size_t)n * SBA_BAL_PNP;
  double *a;
  int j, c;
  if (s == NULL || s->work == NULL || s->m != m)
    return NULL;
  a = s->work + (size_t)m * SBA_BAL_CAMREC;
  for (j = 0; j < m; ++j) {
    const int h = s->group[j];
    const double *in = h < 0 ? s->own + (size_t)j * 3 : g + (size_t)h * 3;
    double *aj = a + (size_t)j * SBA_BAL_CNP;
    for (c = 0; c < 6; ++c) aj[c] = p[(size_t)j * 6 + c];
    for (c = 0; c < 3; ++c) aj[6 + c] = in[c];
    rot_record(aj, s->work + (size_t)j * SBA_BAL_CAMREC);
  }
  return a;
}

void sba_bal_shared_func(double *p, struct sba_crsm *idxij, int *rcidxs,
                         int *rcsubs, double *hx, void *adata)
{
  const struct sba_bal_shared *s = adata;
  const int n = idxij->nr, m = idxij->nc;
  const double *a = shared_cameras(p, m, n, s);
  (void)rcidxs;
  (void)rcsubs;
  if (a == NULL)
    return;
  project_all(idxij, a, s->work, p + (size_t)m * 6, hx);
}

void sba_bal_shared_fjac(double *p, struct sba_crsm *idxij, int *rcidxs,
                         int *rcsubs, double *jac, void *adata)
{
  const struct sba_bal_shared *s = adata;
  const int n = idxij->nr, m = idxij->nc;
  const double *a = shared_cameras(p, m, n, s);
  const double *X = p + (size_t)m * 6;
  const size_t blk = SBA_BAL_MNP * (6 + SBA_BAL_PNP);
  double *C0 = jac + (size_t)idxij->nnz * blk;
  int i, k, r, c;
  (void)rcidxs;
  (void)rcsubs;
  if (a == NULL)
    return;
  for (i = 0; i < n; ++i, X += SBA_BAL_PNP)
    for (k = idxij->rowptr[i]; k < idxij->rowptr[i + 1]; ++k) {
      const int j = idxij->colidx[k], v = idxij->val[k];
      double A9[SBA_BAL_MNP * SBA_BAL_CNP];
      double *A = jac + (size_t)v * blk, *C = C0 + (size_t)v * 6;
      projac_rec(a + (size_t)j * SBA_BAL_CNP, X,
                 s->work + (size_t)j * SBA_BAL_CAMREC, NULL, A9,
                 A + SBA_BAL_MNP * 6);
      for (r = 0; r < SBA_BAL_MNP; ++r) {
        for (c = 0; c < 6; ++c) A[r * 6 + c] = A9[r * SBA_BAL_CNP + c];
        for (c = 0; c < 3; ++c)
          C[r * 3 + c] = s->group[j] < 0 ? 0.0 : A9[r * SBA_BAL_CNP + 6 + c];
      }
    }
}
