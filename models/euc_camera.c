/*
 * euc_camera.c: projections and analytic Jacobians of the Euclidean camera
 * models of eucsbademo (see sba_euc_camera.h for the model and the layouts).
 *
 * Derivation (all by hand; the test tests/test_euc_jacobians.c checks every
 * formula against finite differences).
 *
 * 1. Rotation.  R_j = R(qs) R0 with R0 = R(q0_j) fixed and qs = (w, v),
 *    v = (x, y, z), w = sqrt(1 - |v|^2).  For a unit quaternion
 *        R(qs) = [ 1-2(y^2+z^2)  2(xy-wz)      2(xz+wy)
 *                  2(xy+wz)      1-2(x^2+z^2)  2(yz-wx)
 *                  2(xz-wy)      2(yz+wx)      1-2(x^2+y^2) ].
 *    As w depends on v, dR(qs)/dv_k = P_k + Q dw/dv_k with dw/dv_k = -v_k/w,
 *    P_k the partial derivative of the matrix above in v_k at fixed w, and
 *        Q = dR/dw = 2 [ 0 -z y ; z 0 -x ; -y x 0 ].
 *    Since R0 does not depend on v, dR_j/dv_k = (dR(qs)/dv_k) R0; the code
 *    keeps the three products M_k = (dR(qs)/dv_k) R0 per camera, so that
 *    d Xc / d v_k = M_k X costs 9 multiplications per measurement.
 *    When |v| >= 1 the scalar part is clamped to 0 and qs = (0, v) is not of
 *    unit length; q (0,X) q^-1 then rotates by qs/|qs|, whose matrix is
 *        R(qs) = 2 v v^T / n - I,   n = |v|^2,
 *        dR(qs)/dv_k = 2 (e_k v^T + v e_k^T) / n - 4 v_k v v^T / n^2.
 *    (Both forms agree at |v| = 1.)
 *
 * 2. Camera frame and perspective.  Xc = R_j X + t_j, d Xc/d t = I,
 *    d Xc/d X = R_j.  x' = Xc0/Xc2, y' = Xc1/Xc2; with iz = 1/Xc2,
 *        d(x',y')/d Xc = iz [ 1 0 -x' ; 0 1 -y' ].
 *
 * 3. Distortion (Bouguet).  r2 = x'^2 + y'^2,
 *    rad = 1 + kc0 r2 + kc1 r2^2 + kc4 r2^3,
 *        xd = rad x' + 2 kc2 x'y' + kc3 (r2 + 2x'^2),
 *        yd = rad y' + kc2 (r2 + 2y'^2) + 2 kc3 x'y'.
 *    With dr = kc0 + 2 kc1 r2 + 3 kc4 r2^2 (so d rad/dx' = 2 dr x'),
 *        dxd/dx' = rad + 2 dr x'^2 + 2 kc2 y' + 6 kc3 x'
 *        dxd/dy' = 2 dr x'y' + 2 kc2 x' + 2 kc3 y'  (= dyd/dx')
 *        dyd/dy' = rad + 2 dr y'^2 + 6 kc2 y' + 2 kc3 x'
 *    and in the coefficients (kc0, kc1, kc2, kc3, kc4):
 *        dxd = (r2 x', r2^2 x', 2x'y', r2 + 2x'^2, r2^3 x')
 *        dyd = (r2 y', r2^2 y', r2 + 2y'^2, 2x'y', r2^3 y').
 *    Without distortion (xd, yd) = (x', y').
 *
 * 4. Pixel.  u = fu xd + s yd + u0, v = fu ar yd + v0:
 *        d(u,v)/d(xd,yd) = [ fu s ; 0 fu*ar ],
 *        d(u,v)/d(fu,u0,v0,ar,s) = [ xd 1 0 0 yd ; ar*yd 0 1 fu*yd 0 ].
 *
 * Chain: G = d(u,v)/d(x',y') (2x2), H = d(u,v)/d Xc = G d(x',y')/d Xc
 * (2x3); then d/dt = H, d/dv_k = H (M_k X), d/dX = H R_j.
 *
 * Copyright (c) 2026 The sba developers.  BSD-2-Clause, see LICENSE.
 */
#include "sba_euc_camera.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

/* What one camera contributes to a projection, computed once per camera. */
struct euc_camrec {
  double R[9];   /* R_j = R(qs) R0, row-major */
  double M[27];  /* M_k = dR(qs)/dv_k R0, k = 0..2, each row-major 3x3 */
  double t[3];
  double cal[5]; /* fu u0 v0 ar s */
  double kc[5];
};

int sba_euc_cnp(int kind)
{
  switch (kind) {
  case SBA_EUC_FIXED_K: return 6;
  case SBA_EUC_VAR_K: return 11;
  case SBA_EUC_VAR_KD: return 16;
  default: return -1;
  }
}

int sba_euc_file_cnp(int kind)
{
  int c = sba_euc_cnp(kind);
  return c < 0 ? -1 : c + 1;
}

/* column of qx in a camera's parameter vector */
static int rot_offset(int kind)
{
  return kind == SBA_EUC_FIXED_K ? 0 : (kind == SBA_EUC_VAR_K ? 5 : 10);
}

static int clamp05(int v)
{
  return v < 0 ? 0 : (v > 5 ? 5 : v);
}

int sba_euc_globs_init(struct sba_euc_globs *g, int kind, int m, int n, int nccalib,
                   int ncdist, const double *K)
{
  int j;

  if (!g)
    return -1;
  memset(g, 0, sizeof *g);
  if (sba_euc_cnp(kind) < 0 || m <= 0 || n < 0)
    return -1;
  if (kind == SBA_EUC_FIXED_K && !K)
    return -1;
  g->kind = kind;
  g->cnp = sba_euc_cnp(kind);
  g->pnp = SBA_EUC_PNP;
  g->mnp = SBA_EUC_MNP;
  g->m = m;
  g->n = n;
  g->nccalib = kind == SBA_EUC_FIXED_K ? 0 : clamp05(nccalib);
  g->ncdist = kind == SBA_EUC_VAR_KD ? clamp05(ncdist) : 0;
  if (K)
    memcpy(g->K, K, 5 * sizeof(double));
  g->q0 = malloc((size_t)m * 4 * sizeof(double));
  g->work = malloc((size_t)m * sizeof(struct euc_camrec));
  if (!g->q0 || !g->work) {
    free(g->q0);
    free(g->work);
    memset(g, 0, sizeof *g);
    return -1;
  }
  for (j = 0; j < m; ++j) {
    g->q0[4 * j] = 1.0;
    g->q0[4 * j + 1] = g->q0[4 * j + 2] = g->q0[4 * j + 3] = 0.0;
  }
  return 0;
}

void sba_euc_globs_free(struct sba_euc_globs *g)
{
  if (!g)
    return;
  free(g->q0);
  free(g->work);
  g->q0 = NULL;
  g->work = NULL;
}

/* ---------------------------------------------------------------------- */
/* quaternions */

void sba_euc_quat_mult(const double a[4], const double b[4], double ab[4])
{
  /* (a0, va)(b0, vb) = (a0 b0 - va.vb, a0 vb + b0 va + va x vb) */
  ab[0] = a[0] * b[0] - a[1] * b[1] - a[2] * b[2] - a[3] * b[3];
  ab[1] = a[0] * b[1] + b[0] * a[1] + a[2] * b[3] - a[3] * b[2];
  ab[2] = a[0] * b[2] + b[0] * a[2] + a[3] * b[1] - a[1] * b[3];
  ab[3] = a[0] * b[3] + b[0] * a[3] + a[1] * b[2] - a[2] * b[1];
}

void sba_euc_rotmat_to_quat(const double R[9], double q[4])
{
  double tr = R[0] + R[4] + R[8], s, nrm;
  int i;

  if (tr > 0.0) {
    s = 2.0 * sqrt(1.0 + tr);
    q[0] = 0.25 * s;
    q[1] = (R[7] - R[5]) / s;
    q[2] = (R[2] - R[6]) / s;
    q[3] = (R[3] - R[1]) / s;
  } else if (R[0] > R[4] && R[0] > R[8]) {
    s = 2.0 * sqrt(1.0 + R[0] - R[4] - R[8]);
    q[0] = (R[7] - R[5]) / s;
    q[1] = 0.25 * s;
    q[2] = (R[1] + R[3]) / s;
    q[3] = (R[2] + R[6]) / s;
  } else if (R[4] > R[8]) {
    s = 2.0 * sqrt(1.0 + R[4] - R[0] - R[8]);
    q[0] = (R[2] - R[6]) / s;
    q[1] = (R[1] + R[3]) / s;
    q[2] = 0.25 * s;
    q[3] = (R[5] + R[7]) / s;
  } else {
    s = 2.0 * sqrt(1.0 + R[8] - R[0] - R[4]);
    q[0] = (R[3] - R[1]) / s;
    q[1] = (R[2] + R[6]) / s;
    q[2] = (R[5] + R[7]) / s;
    q[3] = 0.25 * s;
  }
  if (q[0] < 0.0)
    for (i = 0; i < 4; ++i)
      q[i] = -q[i];
  nrm = sqrt(q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3]);
  for (i = 0; i < 4; ++i)
    q[i] /= nrm;
}

void sba_euc_quat_to_rotmat(const double q[4], double R[9])
{
  const double w = q[0], x = q[1], y = q[2], z = q[3];
  const double s = 2.0 / (w * w + x * x + y * y + z * z);

  R[0] = 1.0 - s * (y * y + z * z);
  R[1] = s * (x * y - w * z);
  R[2] = s * (x * z + w * y);
  R[3] = s * (x * y + w * z);
  R[4] = 1.0 - s * (x * x + z * z);
  R[5] = s * (y * z - w * x);
  R[6] = s * (x * z - w * y);
  R[7] = s * (y * z + w * x);
  R[8] = 1.0 - s * (x * x + y * y);
}

static double local_scalar(const double v[3])
{
  const double a = 1.0 - (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]);
  return a > 0.0 ? sqrt(a) : 0.0;
}

void sba_euc_local_to_quat(const double qv[3], const double q0[4], double q[4])
{
  double qs[4], nrm;
  int k;

  qs[0] = local_scalar(qv);
  qs[1] = qv[0];
  qs[2] = qv[1];
  qs[3] = qv[2];
  sba_euc_quat_mult(qs, q0, q);
  nrm = sqrt(q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3]);
  if (nrm > 0.0) {
    if (q[0] < 0.0)
      nrm = -nrm;
    for (k = 0; k < 4; ++k)
      q[k] /= nrm;
  }
}

int sba_euc_cam_from_file(int kind, const double *filecam, double *a,
                      double q0[4])
{
  const int cnp = sba_euc_cnp(kind);
  int ro, k;
  const double *q;
  double nrm;

  if (cnp < 0)
    return -1;
  ro = rot_offset(kind);
  q = filecam + ro;
  nrm = sqrt(q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3]);
  if (!(nrm > 0.0) || !isfinite(nrm))
    return -1;
  if (q[0] < 0.0)
    nrm = -nrm;
  for (k = 0; k < 4; ++k)
    q0[k] = q[k] / nrm;
  for (k = 0; k < ro; ++k)
    a[k] = filecam[k];
  a[ro] = a[ro + 1] = a[ro + 2] = 0.0;
  for (k = 0; k < 3; ++k)
    a[ro + 3 + k] = filecam[ro + 4 + k];
  return 0;
}

void sba_euc_cam_to_file(int kind, const double *a, const double q0[4],
                     double *filecam)
{
  const int ro = rot_offset(kind);
  int k;

  for (k = 0; k < ro; ++k)
    filecam[k] = a[k];
  sba_euc_local_to_quat(a + ro, q0, filecam + ro);
  for (k = 0; k < 3; ++k)
    filecam[ro + 4 + k] = a[ro + 3 + k];
}

/* ---------------------------------------------------------------------- */
/* per-camera set-up */

/* C = A B for row-major 3x3 matrices */
static void mat33_mul(const double *A, const double *B, double *C)
{
  int r, c;
  for (r = 0; r < 3; ++r)
    for (c = 0; c < 3; ++c)
      C[3 * r + c] = A[3 * r] * B[c] + A[3 * r + 1] * B[3 + c] +
                     A[3 * r + 2] * B[6 + c];
}

/* R = R(qs) R0 and, if M != NULL, M_k = dR(qs)/dv_k R0 (section 1). */
static void local_rotation(const double v[3], const double q0[4], double *R,
                           double *M)
{
  const double x = v[0], y = v[1], z = v[2];
  const double nv = x * x + y * y + z * z;
  double R0[9], Rs[9], dRs[27];
  int k, l;

  sba_euc_quat_to_rotmat(q0, R0);
  if (nv < 1.0) {
    const double w = sqrt(1.0 - nv);
    Rs[0] = 1.0 - 2.0 * (y * y + z * z);
    Rs[1] = 2.0 * (x * y - w * z);
    Rs[2] = 2.0 * (x * z + w * y);
    Rs[3] = 2.0 * (x * y + w * z);
    Rs[4] = 1.0 - 2.0 * (x * x + z * z);
    Rs[5] = 2.0 * (y * z - w * x);
    Rs[6] = 2.0 * (x * z - w * y);
    Rs[7] = 2.0 * (y * z + w * x);
    Rs[8] = 1.0 - 2.0 * (x * x + y * y);
    if (M) {
      /* Q = dR/dw; dw/dv_k = -v_k / w */
      const double Q[9] = {0.0,      -2.0 * z, 2.0 * y,
                           2.0 * z,  0.0,      -2.0 * x,
                           -2.0 * y, 2.0 * x,  0.0};
      const double iw = -1.0 / w;
      const double P[27] = {
          /* d/dx at fixed w */
          0.0, 2.0 * y, 2.0 * z, 2.0 * y, -4.0 * x, -2.0 * w, 2.0 * z,
          2.0 * w, -4.0 * x,
          /* d/dy */
          -4.0 * y, 2.0 * x, 2.0 * w, 2.0 * x, 0.0, 2.0 * z, -2.0 * w,
          2.0 * z, -4.0 * y,
          /* d/dz */
          -4.0 * z, -2.0 * w, 2.0 * x, 2.0 * w, -4.0 * z, 2.0 * y, 2.0 * x,
          2.0 * y, 0.0};
      for (k = 0; k < 3; ++k) {
        const double dw = v[k] * iw;
        for (l = 0; l < 9; ++l)
          dRs[9 * k + l] = P[9 * k + l] + Q[l] * dw;
      }
    }
  } else {
    /* clamped scalar part: rotation by (0, v/|v|) */
    const double in = 1.0 / nv;
    for (k = 0; k < 3; ++k)
      for (l = 0; l < 3; ++l)
        Rs[3 * k + l] = 2.0 * v[k] * v[l] * in - (k == l ? 1.0 : 0.0);
    if (M) {
      int r, c;
      for (k = 0; k < 3; ++k)
        for (r = 0; r < 3; ++r)
          for (c = 0; c < 3; ++c)
            dRs[9 * k + 3 * r + c] =
                2.0 * in * ((r == k ? v[c] : 0.0) + (c == k ? v[r] : 0.0)) -
                4.0 * v[k] * v[r] * v[c] * in * in;
    }
  }
  mat33_mul(Rs, R0, R);
  if (M)
    for (k = 0; k < 3; ++k)
      mat33_mul(dRs + 9 * k, R0, M + 9 * k);
}

/* Fills the record of camera j from its parameters aj; the rotation
 * derivatives only if deriv. */
static void camrec_set(const struct sba_euc_globs *g, int j, const double *aj,
                       int deriv, struct euc_camrec *c)
{
  const int kind = g->kind;
  const int ro = rot_offset(kind);
  const double *a0 = g->cam0 ? g->cam0 + (size_t)j * g->cnp : aj;
  int k;

  if (kind == SBA_EUC_FIXED_K) {
    memcpy(c->cal, g->K, sizeof c->cal);
  } else {
    const int nfree = 5 - g->nccalib;
    for (k = 0; k < 5; ++k)
      c->cal[k] = k < nfree ? aj[k] : a0[k];
  }
  if (kind == SBA_EUC_VAR_KD) {
    const int nfree = 5 - g->ncdist;
    for (k = 0; k < 5; ++k)
      c->kc[k] = k < nfree ? aj[5 + k] : a0[5 + k];
  } else {
    for (k = 0; k < 5; ++k)
      c->kc[k] = 0.0;
  }
  local_rotation(aj + ro, g->q0 + 4 * (size_t)j, c->R, deriv ? c->M : NULL);
  c->t[0] = aj[ro + 3];
  c->t[1] = aj[ro + 4];
  c->t[2] = aj[ro + 5];
}

/* ---------------------------------------------------------------------- */
/* one measurement */

/* Projects point X by camera record c into x (2 numbers); if A != NULL also
 * writes d x / d a_j (2 x cnp, row-major) and if B != NULL d x / d X
 * (2 x 3).  kind is passed separately so that the callers' loops, which
 * call this with a constant, get a specialised copy. */
static inline void project(const int kind, const struct sba_euc_globs *g,
                           const struct euc_camrec *c, const double *X,
                           double *x, double *A, double *B)
{
  const double *R = c->R;
  const double Xc0 = R[0] * X[0] + R[1] * X[1] + R[2] * X[2] + c->t[0];
  const double Xc1 = R[3] * X[0] + R[4] * X[1] + R[5] * X[2] + c->t[1];
  const double Xc2 = R[6] * X[0] + R[7] * X[1] + R[8] * X[2] + c->t[2];
  const double iz = 1.0 / Xc2;
  const double xp = Xc0 * iz, yp = Xc1 * iz;
  const double fu = c->cal[0], u0 = c->cal[1], v0 = c->cal[2];
  const double ar = c->cal[3], s = c->cal[4];
  const double fa = fu * ar;
  double xd, yd;
  double r2 = 0.0, r4 = 0.0, r6 = 0.0;
  double D00 = 1.0, D01 = 0.0, D11 = 1.0; /* d(xd,yd)/d(x',y'), symmetric */
  double G00, G01, G10, G11, H0[3], H1[3];

  if (kind == SBA_EUC_VAR_KD) {
    const double *kc = c->kc;
    const double xy = xp * yp;
    double rad, dr;
    r2 = xp * xp + yp * yp;
    r4 = r2 * r2;
    r6 = r4 * r2;
    rad = 1.0 + kc[0] * r2 + kc[1] * r4 + kc[4] * r6;
    xd = rad * xp + 2.0 * kc[2] * xy + kc[3] * (r2 + 2.0 * xp * xp);
    yd = rad * yp + kc[2] * (r2 + 2.0 * yp * yp) + 2.0 * kc[3] * xy;
    if (A || B) {
      dr = kc[0] + 2.0 * kc[1] * r2 + 3.0 * kc[4] * r4;
      D00 = rad + 2.0 * dr * xp * xp + 2.0 * kc[2] * yp + 6.0 * kc[3] * xp;
      D01 = 2.0 * dr * xy + 2.0 * kc[2] * xp + 2.0 * kc[3] * yp;
      D11 = rad + 2.0 * dr * yp * yp + 6.0 * kc[2] * yp + 2.0 * kc[3] * xp;
    }
  } else {
    xd = xp;
    yd = yp;
  }
  x[0] = fu * xd + s * yd + u0;
  x[1] = fa * yd + v0;
  if (!A && !B)
    return;

  /* G = [fu s; 0 fa] D, H = G iz [1 0 -x'; 0 1 -y'] */
  G00 = fu * D00 + s * D01;
  G01 = fu * D01 + s * D11;
  G10 = fa * D01;
  G11 = fa * D11;
  H0[0] = G00 * iz;
  H0[1] = G01 * iz;
  H0[2] = -(H0[0] * xp + H0[1] * yp);
  H1[0] = G10 * iz;
  H1[1] = G11 * iz;
  H1[2] = -(H1[0] * xp + H1[1] * yp);

  if (A) {
    const int cnp = kind == SBA_EUC_FIXED_K ? 6 : (kind == SBA_EUC_VAR_K ? 11 : 16);
    const int ro = kind == SBA_EUC_FIXED_K ? 0 : (kind == SBA_EUC_VAR_K ? 5 : 10);
    double *A1 = A + cnp;
    const double *M = c->M;
    int k;

    if (kind != SBA_EUC_FIXED_K) {
      A[0] = xd;
      A[1] = 1.0;
      A[2] = 0.0;
      A[3] = 0.0;
      A[4] = yd;
      A1[0] = ar * yd;
      A1[1] = 0.0;
      A1[2] = 1.0;
      A1[3] = fu * yd;
      A1[4] = 0.0;
      for (k = 5 - g->nccalib; k < 5; ++k)
        A[k] = A1[k] = 0.0;
    }
    if (kind == SBA_EUC_VAR_KD) {
      const double xy2 = 2.0 * xp * yp;
      const double dxd[5] = {r2 * xp, r4 * xp, xy2, r2 + 2.0 * xp * xp,
                             r6 * xp};
      const double dyd[5] = {r2 * yp, r4 * yp, r2 + 2.0 * yp * yp, xy2,
                             r6 * yp};
      const int nfree = 5 - g->ncdist;
      for (k = 0; k < nfree; ++k) {
        A[5 + k] = fu * dxd[k] + s * dyd[k];
        A1[5 + k] = fa * dyd[k];
      }
      for (; k < 5; ++k)
        A[5 + k] = A1[5 + k] = 0.0;
    }
    for (k = 0; k < 3; ++k) {
      const double *Mk = M + 9 * k;
      const double d0 = Mk[0] * X[0] + Mk[1] * X[1] + Mk[2] * X[2];
      const double d1 = Mk[3] * X[0] + Mk[4] * X[1] + Mk[5] * X[2];
      const double d2 = Mk[6] * X[0] + Mk[7] * X[1] + Mk[8] * X[2];
      A[ro + k] = H0[0] * d0 + H0[1] * d1 + H0[2] * d2;
      A1[ro + k] = H1[0] * d0 + H1[1] * d1 + H1[2] * d2;
    }
    A[ro + 3] = H0[0];
    A[ro + 4] = H0[1];
    A[ro + 5] = H0[2];
    A1[ro + 3] = H1[0];
    A1[ro + 4] = H1[1];
    A1[ro + 5] = H1[2];
  }
  if (B) {
    int k;
    for (k = 0; k < 3; ++k) {
      B[k] = H0[0] * R[k] + H0[1] * R[3 + k] + H0[2] * R[6 + k];
      B[3 + k] = H1[0] * R[k] + H1[1] * R[3 + k] + H1[2] * R[6 + k];
    }
  }
}

/* project() with the kind taken from g (for the per-measurement paths) */
static void project_any(const struct sba_euc_globs *g, const struct euc_camrec *c,
                        const double *X, double *x, double *A, double *B)
{
  switch (g->kind) {
  case SBA_EUC_FIXED_K: project(SBA_EUC_FIXED_K, g, c, X, x, A, B); break;
  case SBA_EUC_VAR_K: project(SBA_EUC_VAR_K, g, c, X, x, A, B); break;
  default: project(SBA_EUC_VAR_KD, g, c, X, x, A, B); break;
  }
}

/* ---------------------------------------------------------------------- */
/* simple-driver callbacks */

void sba_euc_proj_motstr(int j, int i, double *aj, double *bi, double *xij,
                     void *adata)
{
  const struct sba_euc_globs *g = adata;
  struct euc_camrec c;
  (void)i;
  camrec_set(g, j, aj, 0, &c);
  project_any(g, &c, bi, xij, NULL, NULL);
}

void sba_euc_projac_motstr(int j, int i, double *aj, double *bi, double *Aij,
                       double *Bij, void *adata)
{
  const struct sba_euc_globs *g = adata;
  struct euc_camrec c;
  double x[2];
  (void)i;
  camrec_set(g, j, aj, 1, &c);
  project_any(g, &c, bi, x, Aij, Bij);
}

void sba_euc_proj_mot(int j, int i, double *aj, double *xij, void *adata)
{
  const struct sba_euc_globs *g = adata;
  const double *bi = g->p + (size_t)g->m * g->cnp + (size_t)i * g->pnp;
  struct euc_camrec c;
  camrec_set(g, j, aj, 0, &c);
  project_any(g, &c, bi, xij, NULL, NULL);
}

void sba_euc_projac_mot(int j, int i, double *aj, double *Aij, void *adata)
{
  const struct sba_euc_globs *g = adata;
  const double *bi = g->p + (size_t)g->m * g->cnp + (size_t)i * g->pnp;
  struct euc_camrec c;
  double x[2];
  camrec_set(g, j, aj, 1, &c);
  project_any(g, &c, bi, x, Aij, NULL);
}

void sba_euc_proj_str(int j, int i, double *bi, double *xij, void *adata)
{
  const struct sba_euc_globs *g = adata;
  struct euc_camrec c;
  (void)i;
  camrec_set(g, j, g->p + (size_t)j * g->cnp, 0, &c);
  project_any(g, &c, bi, xij, NULL, NULL);
}

void sba_euc_projac_str(int j, int i, double *bi, double *Bij, void *adata)
{
  const struct sba_euc_globs *g = adata;
  struct euc_camrec c;
  double x[2];
  (void)i;
  camrec_set(g, j, g->p + (size_t)j * g->cnp, 0, &c);
  project_any(g, &c, bi, x, NULL, Bij);
}

/* ---------------------------------------------------------------------- */
/* expert-driver callbacks */

/* The loop over all measurements: cameras from cams (cnp each), points from
 * pts (3 each).  hx != NULL: predictions; jac != NULL: Jacobian blocks, A
 * if wantA, B if wantB, in that order, per measurement. */
static inline void expert_loop(const int kind, const struct sba_euc_globs *g,
                               const double *cams, const double *pts,
                               const struct sba_crsm *idx, double *hx,
                               double *jac, int wantA, int wantB)
{
  const int cnp = g->cnp, mnp = g->mnp;
  const size_t stride =
      (size_t)mnp * ((wantA ? cnp : 0) + (wantB ? g->pnp : 0));
  const int m = idx->nc;
  struct euc_camrec *recs = g->work;
  const int cached = recs != NULL && m <= g->m;
  const int deriv = jac != NULL && wantA;
  struct euc_camrec local;
  double xtmp[2];
  int i, k, j;

  if (cached)
    for (j = 0; j < m; ++j)
      camrec_set(g, j, cams + (size_t)j * cnp, deriv, recs + j);

  for (i = 0; i < idx->nr; ++i) {
    const double *X = pts + (size_t)i * 3;
    for (k = idx->rowptr[i]; k < idx->rowptr[i + 1]; ++k) {
      const struct euc_camrec *c;
      const size_t meas = (size_t)idx->val[k];
      j = idx->colidx[k];
      if (cached) {
        c = recs + j;
      } else {
        camrec_set(g, j, cams + (size_t)j * cnp, deriv, &local);
        c = &local;
      }
      if (jac) {
        double *blk = jac + meas * stride;
        double *A = wantA ? blk : NULL;
        double *B = wantB ? blk + (wantA ? (size_t)mnp * cnp : 0) : NULL;
        project(kind, g, c, X, xtmp, A, B);
      } else {
        project(kind, g, c, X, hx + meas * mnp, NULL, NULL);
      }
    }
  }
}

static void expert(const struct sba_euc_globs *g, const double *cams,
                   const double *pts, const struct sba_crsm *idx, double *hx,
                   double *jac, int wantA, int wantB)
{
  switch (g->kind) {
  case SBA_EUC_FIXED_K:
    expert_loop(SBA_EUC_FIXED_K, g, cams, pts, idx, hx, jac, wantA, wantB);
    break;
  case SBA_EUC_VAR_K:
    expert_loop(SBA_EUC_VAR_K, g, cams, pts, idx, hx, jac, wantA, wantB);
    break;
  default:
    expert_loop(SBA_EUC_VAR_KD, g, cams, pts, idx, hx, jac, wantA, wantB);
    break;
  }
}

void sba_euc_func_motstr(double *p, struct sba_crsm *idxij, int *rcidxs,
                     int *rcsubs, double *hx, void *adata)
{
  const struct sba_euc_globs *g = adata;
  (void)rcidxs;
  (void)rcsubs;
  expert(g, p, p + (size_t)idxij->nc * g->cnp, idxij, hx, NULL, 1, 1);
}

void sba_euc_fjac_motstr(double *p, struct sba_crsm *idxij, int *rcidxs,
                     int *rcsubs, double *jac, void *adata)
{
  const struct sba_euc_globs *g = adata;
  (void)rcidxs;
  (void)rcsubs;
  expert(g, p, p + (size_t)idxij->nc * g->cnp, idxij, NULL, jac, 1, 1);
}

void sba_euc_func_mot(double *p, struct sba_crsm *idxij, int *rcidxs,
                  int *rcsubs, double *hx, void *adata)
{
  const struct sba_euc_globs *g = adata;
  (void)rcidxs;
  (void)rcsubs;
  expert(g, p, g->p + (size_t)g->m * g->cnp, idxij, hx, NULL, 1, 0);
}

void sba_euc_fjac_mot(double *p, struct sba_crsm *idxij, int *rcidxs,
                  int *rcsubs, double *jac, void *adata)
{
  const struct sba_euc_globs *g = adata;
  (void)rcidxs;
  (void)rcsubs;
  expert(g, p, g->p + (size_t)g->m * g->cnp, idxij, NULL, jac, 1, 0);
}

void sba_euc_func_str(double *p, struct sba_crsm *idxij, int *rcidxs,
                  int *rcsubs, double *hx, void *adata)
{
  const struct sba_euc_globs *g = adata;
  (void)rcidxs;
  (void)rcsubs;
  expert(g, g->p, p, idxij, hx, NULL, 0, 1);
}

void sba_euc_fjac_str(double *p, struct sba_crsm *idxij, int *rcidxs,
                  int *rcsubs, double *jac, void *adata)
{
  const struct sba_euc_globs *g = adata;
  (void)rcidxs;
  (void)rcsubs;
  expert(g, g->p, p, idxij, NULL, jac, 0, 1);
}
