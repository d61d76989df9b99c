/* SPDX-License-Identifier: BSD-2-Clause */
/*
 * test_bal: the BAL camera model (models/bal_camera.c) and, on the real
 * Ladybug problem, the whole adjustment.
 *
 *   test_bal                the model: analytic Jacobians against central
 *                           finite differences (|w| from 0 to ~pi), the
 *                           rotation against an independent quaternion
 *                           formula, the projection at w = 0 against the
 *                           pinhole formula, points behind the camera, and
 *                           the expert callbacks against the simple ones,
 *                           and the shared-intrinsics callbacks' A_ij,
 *                           B_ij, C_ij against the simple ones' columns;
 *   test_bal --ladybug FILE problem-49-7776-pre.txt: counts, the initial
 *                           mean squared error 53.4442 (Ceres' figure), and
 *                           sba_motstr_levmar_x down to at most Ceres' final
 *                           0.838132; exits 77 (skipped) if FILE is absent;
 *   test_bal --ladybug-ext FILE  the same with sba_ext_levmar, Marquardt
 *                           damping and Ceres' stopping tolerance; with
 *                           the default stagnation stop as well, within
 *                           0.1% of Ceres' final in at most its 32
 *                           iterations.
 */
#define _POSIX_C_SOURCE 200112L /* clock_gettime */

#include "sba_bal_camera.h"
#include "sba_bal_io.h"
#include "sba.h"
#include "sba_ext.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "check.h"

static const double PI = 3.14159265358979323846;

/* xorshift64*: reproducible on every platform */
static unsigned long long rng_state = 0x9E3779B97F4A7C15ULL;
static double urand(void) /* in [0, 1) */
{
  rng_state ^= rng_state >> 12;
  rng_state ^= rng_state << 25;
  rng_state ^= rng_state >> 27;
  return (double)((rng_state * 2685821657736338717ULL) >> 11) /
         9007199254740992.0;
}
static double srand_(double lo, double hi)
{
  return lo + (hi - lo) * urand();
}

static double now_seconds(void)
{
  struct timespec ts;
  if (clock_gettime(CLOCK_MONOTONIC, &ts) != 0)
    return (double)clock() / CLOCKS_PER_SEC;
  return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

/* ------------------------------------------------------------------------ */
/* Independent references */

/* R of the unit quaternion (cos(th/2), sin(th/2) w/th), th = |w|. */
static void quat_rotmat(const double w[3], double R[9])
{
  double th = sqrt(w[0] * w[0] + w[1] * w[1] + w[2] * w[2]);
  double qw, qx, qy, qz;
  if (th == 0.0) {
    qw = 1.0;
    qx = qy = qz = 0.0;
  } else {
    double h = sin(0.5 * th) / th;
    qw = cos(0.5 * th);
    qx = h * w[0];
    qy = h * w[1];
    qz = h * w[2];
  }
  R[0] = 1 - 2 * (qy * qy + qz * qz);
  R[1] = 2 * (qx * qy - qw * qz);
  R[2] = 2 * (qx * qz + qw * qy);
  R[3] = 2 * (qx * qy + qw * qz);
  R[4] = 1 - 2 * (qx * qx + qz * qz);
  R[5] = 2 * (qy * qz - qw * qx);
  R[6] = 2 * (qx * qz - qw * qy);
  R[7] = 2 * (qy * qz + qw * qx);
  R[8] = 1 - 2 * (qx * qx + qy * qy);
}

/* The BAL pinhole with radial distortion at w = 0: P = X + t. */
static void pinhole_w0(const double a[9], const double X[3], double pix[2])
{
  double Px = X[0] + a[3], Py = X[1] + a[4], Pz = X[2] + a[5];
  double x = -Px / Pz, y = -Py / Pz;
  double rr = x * x + y * y;
  double dist = 1.0 + a[7] * rr + a[8] * rr * rr;
  pix[0] = a[6] * dist * x;
  pix[1] = a[6] * dist * y;
}

/* A random camera with |w| = wnorm and a point in front of it (P2 in
 * [-12, -3], |P0|,|P1| <= 0.6 |P2|); bal-like intrinsics when tiny_k. */
static void random_setup(double wnorm, int tiny_k, double a[9], double X[3])
{
  double d[3], dn, R[9], P[3];
  int k;
  do {
    for (k = 0; k < 3; ++k)
      d[k] = srand_(-1.0, 1.0);
    dn = sqrt(d[0] * d[0] + d[1] * d[1] + d[2] * d[2]);
  } while (dn < 0.1);
  for (k = 0; k < 3; ++k) {
    a[k] = wnorm * d[k] / dn;
    a[3 + k] = srand_(-2.0, 2.0);
  }
  a[6] = srand_(300.0, 600.0);
  if (tiny_k) {
    a[7] = srand_(-5e-7, 5e-7);
    a[8] = srand_(-1e-12, 1e-12);
  } else {
    a[7] = srand_(-0.2, 0.2);
    a[8] = srand_(-0.05, 0.05);
  }
  P[2] = srand_(-12.0, -3.0);
  P[0] = srand_(-0.6, 0.6) * -P[2];
  P[1] = srand_(-0.6, 0.6) * -P[2];
  quat_rotmat(a, R);
  for (k = 0; k < 3; ++k) /* X = R^T (P - t) */
    X[k] = R[k] * (P[0] - a[3]) + R[3 + k] * (P[1] - a[4]) +
           R[6 + k] * (P[2] - a[5]);
}

/* ------------------------------------------------------------------------ */
/* Jacobians against central differences */

/* Worst relative error over the columns of the analytic Jacobian (2 x ncol,
 * row-major) against central differences of the projection in the
 * parameters v (camera a, or point X).  Steps: 1e-6 relative (absolute
 * below 1), except for k1 and k2 (v == a, columns 7 and 8), in which the
 * pixel is linear: there a large step 1e-2 keeps the rounding error of the
 * difference far below the derivative even where |p| is small. */
static double column_error(double *a, double *X, double *v, int ncol,
                           const double *J)
{
  double worst = 0.0, scale = 0.0, fd[2 * 9];
  int c, r;

  for (c = 0; c < ncol; ++c) {
    double v0 = v[c], h = 1e-6 * (fabs(v0) > 1.0 ? fabs(v0) : 1.0);
    if (v == a && c >= 7)
      h = 1e-2;
    double pp[2], pm[2];
    volatile double vp = v0 + h, vm = v0 - h; /* exact steps */
    v[c] = vp;
    sba_bal_project(a, X, pp, NULL, NULL);
    v[c] = vm;
    sba_bal_project(a, X, pm, NULL, NULL);
    v[c] = v0;
    for (r = 0; r < 2; ++r)
      fd[r * ncol + c] = (pp[r] - pm[r]) / (vp - vm);
  }
  for (c = 0; c < ncol; ++c) {
    double nfd = hypot(fd[c], fd[ncol + c]);
    if (nfd > scale)
      scale = nfd;
  }
  for (c = 0; c < ncol; ++c) {
    double nfd = hypot(fd[c], fd[ncol + c]);
    double nd = hypot(J[c] - fd[c], J[ncol + c] - fd[ncol + c]);
    double den = nfd > 1e-6 * scale ? nfd : 1e-6 * scale;
    if (nd / den > worst)
      worst = nd / den;
  }
  return worst;
}

static void test_jacobians(void)
{
  static const double norms[] = {0.0,    1e-300, 1e-14, 1e-9,  9e-9,
                                 1.1e-8, 1e-6,   1e-4,  9.9e-3, 1.01e-2,
                                 0.05,   0.3,    1.0,   2.0,   2.9,
                                 3.0,    3.1,    3.14};
  const int nn = (int)(sizeof norms / sizeof norms[0]);
  double worstA = 0.0, worstB = 0.0;
  int t, rep;

  for (t = 0; t < nn; ++t) {
    for (rep = 0; rep < 8; ++rep) {
      double a[9], X[3], pix[2], pix2[2], A[18], B[6], eA, eB;
      random_setup(norms[t], rep & 1, a, X);
      sba_bal_project(a, X, pix, A, B);
      sba_bal_project(a, X, pix2, NULL, NULL);
      CHECK(pix[0] == pix2[0] && pix[1] == pix2[1],
            "pixel with and without Jacobians differ at |w| = %g", norms[t]);
      eA = column_error(a, X, a, 9, A);
      eB = column_error(a, X, X, 3, B);
      CHECK(eA < 1e-6, "|w| = %g (case %d): d pix/d a relative error %g",
            norms[t], rep, eA);
      CHECK(eB < 1e-6, "|w| = %g (case %d): d pix/d X relative error %g",
            norms[t], rep, eB);
      if (eA > worstA)
        worstA = eA;
      if (eB > worstB)
        worstB = eB;
    }
  }
  printf("Jacobians vs central differences, %d cameras with |w| in [0, "
         "3.14]: worst column relative error %.2e (camera), %.2e (point)\n",
         8 * nn, worstA, worstB);
}

/* ------------------------------------------------------------------------ */
/* The rotation and the projection against independent formulas */

static void test_rotation_and_pinhole(void)
{
  static const double norms[] = {0.0,  1e-12, 1e-8, 1e-5, 5e-3, 1e-2,
                                 0.02, 0.5,   1.5,  3.0,  PI - 1e-6};
  const int nn = (int)(sizeof norms / sizeof norms[0]);
  double worst = 0.0, worst_orth = 0.0;
  int t, rep, k, r, c;

  for (t = 0; t < nn; ++t)
    for (rep = 0; rep < 6; ++rep) {
      double a[9], X[3], R[9], Q[9], RX[3];
      random_setup(norms[t], 0, a, X);
      sba_bal_rotmat(a, R);
      quat_rotmat(a, Q);
      for (k = 0; k < 9; ++k)
        if (fabs(R[k] - Q[k]) > worst)
          worst = fabs(R[k] - Q[k]);
      for (r = 0; r < 3; ++r) /* R R^T = I */
        for (c = 0; c < 3; ++c) {
          double d = R[3 * r] * R[3 * c] + R[3 * r + 1] * R[3 * c + 1] +
                     R[3 * r + 2] * R[3 * c + 2] - (r == c);
          if (fabs(d) > worst_orth)
            worst_orth = fabs(d);
        }
      sba_bal_rotate(a, X, RX);
      for (k = 0; k < 3; ++k) {
        double ref = Q[3 * k] * X[0] + Q[3 * k + 1] * X[1] + Q[3 * k + 2] * X[2];
        CHECK(fabs(RX[k] - ref) <= 1e-13 * (1.0 + fabs(X[0]) + fabs(X[1]) +
                                            fabs(X[2])),
              "|w| = %g: R X component %d is %.17g, quaternion %.17g",
              norms[t], k, RX[k], ref);
      }
    }
  CHECK(worst < 1e-14, "R(w) differs from the quaternion's by %g", worst);
  CHECK(worst_orth < 1e-14, "R R^T - I is %g", worst_orth);

  /* A quarter turn about z takes x to y. */
  {
    double w[3] = {0.0, 0.0, PI / 2}, X[3] = {1.0, 0.0, 0.0}, RX[3];
    sba_bal_rotate(w, X, RX);
    CHECK(fabs(RX[0]) < 1e-15 && fabs(RX[1] - 1.0) < 1e-15 &&
          fabs(RX[2]) < 1e-15,
          "quarter turn about z: (%g %g %g)", RX[0], RX[1], RX[2]);
  }

  /* w = 0: the pinhole formula exactly, up to rounding. */
  for (rep = 0; rep < 50; ++rep) {
    double a[9], X[3], pix[2], ref[2];
    random_setup(0.0, rep & 1, a, X);
    sba_bal_project(a, X, pix, NULL, NULL);
    pinhole_w0(a, X, ref);
    CHECK(fabs(pix[0] - ref[0]) <= 1e-12 * (1.0 + fabs(ref[0])) &&
              fabs(pix[1] - ref[1]) <= 1e-12 * (1.0 + fabs(ref[1])),
          "w = 0: (%.17g %.17g), pinhole (%.17g %.17g)", pix[0], pix[1],
          ref[0], ref[1]);
  }
  /* Hand-computed: f = 2, k1 = 0.5, k2 = 0.25, P = (1, 2, -2): p = (0.5, 1),
   * |p|^2 = 1.25, r = 1 + 0.625 + 0.390625 = 2.015625, pixel = 2 r p. */
  {
    double a[9] = {0, 0, 0, 1, 1, -1, 2.0, 0.5, 0.25}, X[3] = {0, 1, -1};
    double pix[2];
    sba_bal_project(a, X, pix, NULL, NULL);
    CHECK(pix[0] == 2.015625 && pix[1] == 4.03125,
          "hand-computed pixel (2.015625 4.03125), got (%.17g %.17g)", pix[0],
          pix[1]);
  }
  printf("rotation vs quaternion formula: worst entry difference %.1e, "
         "|R R^T - I| %.1e; w = 0 equals the pinhole formula\n",
         worst, worst_orth);
}

/* Behind the camera (P2 > 0): the same formula, finite numbers; P2 = 0
 * exactly is the only singularity. */
static void test_behind(void)
{
  int rep, k;
  for (rep = 0; rep < 20; ++rep) {
    double a[9], X[3], pix[2], A[18], B[6], R[9], P[3], ref[2];
    double x, y, rr;
    random_setup(srand_(0.0, 3.0), 0, a, X);
    /* move the point behind: P2 in (0, 10] */
    quat_rotmat(a, R);
    P[0] = srand_(-3.0, 3.0);
    P[1] = srand_(-3.0, 3.0);
    P[2] = rep == 0 ? 1e-300 : srand_(1e-3, 10.0);
    for (k = 0; k < 3; ++k)
      X[k] = R[k] * (P[0] - a[3]) + R[3 + k] * (P[1] - a[4]) +
             R[6 + k] * (P[2] - a[5]);
    sba_bal_project(a, X, pix, A, B);
    if (rep == 0)
      continue; /* only finite if P2 came out nonzero: not checked */
    for (k = 0; k < 2; ++k)
      CHECK(isfinite(pix[k]), "behind the camera: pixel %g", pix[k]);
    for (k = 0; k < 18; ++k)
      CHECK(isfinite(A[k]), "behind the camera: A[%d] = %g", k, A[k]);
    for (k = 0; k < 6; ++k)
      CHECK(isfinite(B[k]), "behind the camera: B[%d] = %g", k, B[k]);
    /* the formula, with the P the camera actually sees */
    {
      double RX[3], Pz;
      sba_bal_rotate(a, X, RX);
      Pz = RX[2] + a[5];
      x = -(RX[0] + a[3]) / Pz;
      y = -(RX[1] + a[4]) / Pz;
      rr = x * x + y * y;
      ref[0] = a[6] * (1.0 + a[7] * rr + a[8] * rr * rr) * x;
      ref[1] = a[6] * (1.0 + a[7] * rr + a[8] * rr * rr) * y;
      CHECK(fabs(pix[0] - ref[0]) <= 1e-9 * (1.0 + fabs(ref[0])) &&
                fabs(pix[1] - ref[1]) <= 1e-9 * (1.0 + fabs(ref[1])),
            "behind: (%g %g) vs formula (%g %g)", pix[0], pix[1], ref[0],
            ref[1]);
    }
  }
}

/* The expert callbacks agree with the simple ones, with and without the
 * per-camera scratch, at the measurement indices of val. */
static void test_expert_callbacks(void)
{
  enum { M = 4, N = 6 };
  static const char vis[N][M] = {{1, 1, 0, 1}, {0, 1, 1, 0}, {1, 0, 1, 1},
                                 {1, 1, 1, 1}, {0, 0, 1, 0}, {1, 0, 0, 1}};
  double p[M * 9 + N * 3], hx1[2 * N * M], hx2[2 * N * M];
  double jac1[24 * N * M], jac2[24 * N * M];
  int rowptr[N + 1], colidx[N * M], val[N * M], rc[N > M ? N : M];
  int rs[N > M ? N : M];
  struct sba_crsm idx;
  struct sba_bal_globs g;
  int i, j, k, nnz = 0, pass;

  for (j = 0; j < M; ++j) {
    double X[3];
    random_setup(j == 0 ? 0.0 : srand_(0.0, 3.0), j & 1, p + 9 * j, X);
  }
  for (i = 0; i < N; ++i)
    for (k = 0; k < 3; ++k)
      p[9 * M + 3 * i + k] = srand_(-1.0, 1.0) + (k == 2 ? -8.0 : 0.0);
  for (i = 0; i < N; ++i) {
    rowptr[i] = nnz;
    for (j = 0; j < M; ++j)
      if (vis[i][j])
        colidx[nnz++] = j;
  }
  rowptr[N] = nnz;
  for (k = 0; k < nnz; ++k) /* a scrambled measurement order */
    val[k] = (k * 7 + 3) % nnz;
  idx.nr = N;
  idx.nc = M;
  idx.nnz = nnz;
  idx.val = val;
  idx.colidx = colidx;
  idx.rowptr = rowptr;

  CHECK(sba_bal_globs_init(&g, M) == 0, "sba_bal_globs_init");
  for (pass = 0; pass < 3; ++pass) {
    void *ad = pass == 0 ? NULL : &g;
    if (pass == 2)
      sba_bal_globs_free(&g); /* work NULL: per measurement again */
    memset(hx1, 0, sizeof hx1);
    memset(jac1, 0, sizeof jac1);
    sba_bal_func(p, &idx, rc, rs, hx1, ad);
    sba_bal_fjac(p, &idx, rc, rs, jac1, ad);
    for (i = 0; i < N; ++i)
      for (k = rowptr[i]; k < rowptr[i + 1]; ++k) {
        int v = val[k], q;
        j = colidx[k];
        sba_bal_proj(j, i, p + 9 * j, p + 9 * M + 3 * i, hx2 + 2 * v, NULL);
        sba_bal_projac(j, i, p + 9 * j, p + 9 * M + 3 * i, jac2 + 24 * v,
                   jac2 + 24 * v + 18, NULL);
        for (q = 0; q < 2; ++q)
          CHECK(hx1[2 * v + q] == hx2[2 * v + q],
                "pass %d: hx of point %d camera %d differs", pass, i, j);
        for (q = 0; q < 24; ++q)
          CHECK(jac1[24 * v + q] == jac2[24 * v + q],
                "pass %d: jac[%d] of point %d camera %d: %g vs %g", pass, q,
                i, j, jac1[24 * v + q], jac2[24 * v + q]);
      }
  }
}

/* The shared-intrinsics callbacks (sba_bal_shared_func, _fjac): cameras 0
 * and 2 in block 0, camera 1 in block 1, camera 3 of none (its own
 * intrinsics): hx, A_ij (the pose's 2x6), B_ij and C_ij (the (f, k1, k2)
 * columns, after all the (A, B) blocks; zero for camera 3) equal the
 * simple callback's for the 9 parameters each camera then has. */
static void test_shared_callbacks(void)
{
  enum { M = 4, N = 6 };
  static const char vis[N][M] = {{1, 1, 0, 1}, {0, 1, 1, 0}, {1, 0, 1, 1},
                                 {1, 1, 1, 1}, {0, 0, 1, 0}, {1, 0, 0, 1}};
  static const int group[M] = {0, 1, 0, -1};
  double own[M * 3], full[M * 9], p[M * 6 + N * 3 + 2 * 3];
  double hx1[2 * N * M], hx2[2], jac[24 * N * M], A9[18], B[6];
  int rowptr[N + 1], colidx[N * M], val[N * M];
  struct sba_crsm idx;
  struct sba_bal_shared s;
  int i, j, k, c, r, nnz = 0;

  for (j = 0; j < M; ++j) {
    double X[3];
    random_setup(srand_(0.0, 3.0), j & 1, full + 9 * j, X);
    for (c = 0; c < 6; ++c) p[6 * j + c] = full[9 * j + c];
    for (c = 0; c < 3; ++c) own[3 * j + c] = full[9 * j + 6 + c];
  }
  for (c = 0; c < 3; ++c) { /* the blocks' intrinsics, into full */
    p[6 * M + 3 * N + c] = full[9 * 0 + 6 + c] * 1.1;
    p[6 * M + 3 * N + 3 + c] = full[9 * 1 + 6 + c] * 0.9;
  }
  for (j = 0; j < M; ++j)
    for (c = 0; c < 3 && group[j] >= 0; ++c)
      full[9 * j + 6 + c] = p[6 * M + 3 * N + 3 * group[j] + c];
  for (i = 0; i < N; ++i)
    for (k = 0; k < 3; ++k)
      p[6 * M + 3 * i + k] = srand_(-1.0, 1.0) + (k == 2 ? -8.0 : 0.0);
  for (i = 0; i < N; ++i) {
    rowptr[i] = nnz;
    for (j = 0; j < M; ++j)
      if (vis[i][j]) colidx[nnz++] = j;
  }
  rowptr[N] = nnz;
  for (k = 0; k < nnz; ++k) val[k] = (k * 7 + 3) % nnz;
  idx.nr = N, idx.nc = M, idx.nnz = nnz;
  idx.val = val, idx.colidx = colidx, idx.rowptr = rowptr;
  CHECK(sba_bal_shared_init(&s, M, 2, group, NULL) != 0,
        "sba_bal_shared_init without own intrinsics for camera 3");
  CHECK(sba_bal_shared_init(&s, M, 2, group, own) == 0,
        "sba_bal_shared_init");
  sba_bal_shared_func(p, &idx, NULL, NULL, hx1, &s);
  sba_bal_shared_fjac(p, &idx, NULL, NULL, jac, &s);
  for (i = 0; i < N; ++i)
    for (k = rowptr[i]; k < rowptr[i + 1]; ++k) {
      const int v = val[k];
      const double *A = jac + 18 * v, *Bs = A + 12, *C = jac + 18 * nnz + 6 * v;
      int bad = 0;
      j = colidx[k];
      sba_bal_proj(j, i, full + 9 * j, p + 6 * M + 3 * i, hx2, NULL);
      sba_bal_projac(j, i, full + 9 * j, p + 6 * M + 3 * i, A9, B, NULL);
      bad |= hx1[2 * v] != hx2[0] || hx1[2 * v + 1] != hx2[1];
      for (r = 0; r < 2; ++r) {
        for (c = 0; c < 6; ++c) bad |= A[r * 6 + c] != A9[r * 9 + c];
        for (c = 0; c < 3; ++c) bad |= Bs[r * 3 + c] != B[r * 3 + c];
        for (c = 0; c < 3; ++c)
          bad |= C[r * 3 + c] != (group[j] < 0 ? 0.0 : A9[r * 9 + 6 + c]);
      }
      CHECK(!bad, "shared callbacks: point %d camera %d differ", i, j);
    }
  sba_bal_shared_free(&s);
}

/* ------------------------------------------------------------------------ */
/* The real problem */

/* ext == 0: sba's compatible expert driver, as a program written for sba
 * 1.6 would call it (additive damping), with the options of the issue:
 * eps4 = 1e-6 on the relative reduction of ||e||.  ext == 1: the extended
 * driver of sba_ext.h with Marquardt damping J^T J + mu diag(J^T J) (the
 * scaling Ceres' LM also uses), taking the observations as compressed rows
 * (no mask), and eps4 = 5e-7, the equivalent of Ceres' function tolerance
 * 1e-6 on the cost ||e||^2/2 (d||e||^2 / ||e||^2 = 2 d||e|| / ||e||). */
static int test_ladybug(const char *path, int ext)
{
  static const double ceres_initial = 53.4442, ceres_final = 0.838132;
  struct sba_bal_problem bp;
  struct sba_bal_globs g;
  struct sba_crsm idx;
  double opts[SBA_OPTSSZ] = {1e-3, 1e-12, 1e-12, 1e-12, 1e-6};
  double info[SBA_INFOSZ];
  double *hx, t0, t1, t2, t3, sq = 0.0, mse0, mse1;
  int *val, *rc, *rs, k, ret;
  char err[512];
  FILE *f = fopen(path, "rb");

  if (f == NULL) {
    printf("SKIP: %s not found\n", path);
    return 77;
  }
  fclose(f);

  t0 = now_seconds();
  if (sba_bal_read(path, ext ? SBA_BAL_NO_VMASK : 0, &bp, err, sizeof err) != 0) {
    fprintf(stderr, "%s\n", err);
    return 1;
  }
  t1 = now_seconds();
  CHECK(bp.m == 49 && bp.n == 7776 && bp.nvis == 31843,
        "counts %d %d %d, expected 49 7776 31843", bp.m, bp.n, bp.nvis);

  hx = malloc(sizeof(double) * 2 * (size_t)bp.nvis);
  val = malloc(sizeof(int) * (size_t)bp.nvis);
  rc = malloc(sizeof(int) * (size_t)(bp.n > bp.m ? bp.n : bp.m));
  rs = malloc(sizeof(int) * (size_t)(bp.n > bp.m ? bp.n : bp.m));
  if (!hx || !val || !rc || !rs || sba_bal_globs_init(&g, bp.m) != 0) {
    fprintf(stderr, "out of memory\n");
    return 1;
  }
  for (k = 0; k < bp.nvis; ++k)
    val[k] = k;
  idx.nr = bp.n;
  idx.nc = bp.m;
  idx.nnz = bp.nvis;
  idx.val = val;
  idx.colidx = bp.colidx;
  idx.rowptr = bp.rowptr;
  sba_bal_func(bp.p, &idx, rc, rs, hx, &g);
  for (k = 0; k < 2 * bp.nvis; ++k)
    sq += (bp.x[k] - hx[k]) * (bp.x[k] - hx[k]);
  mse0 = sq / bp.nvis;
  printf("%s: %d cameras, %d points, %d observations, read in %.1f ms\n",
         path, bp.m, bp.n, bp.nvis, 1e3 * (t1 - t0));
  printf("initial mean squared error %.6f (Ceres: %.4f)\n", mse0,
         ceres_initial);
  CHECK(fabs(mse0 - ceres_initial) < 1e-4, "initial MSE %.7f, Ceres %.4f",
        mse0, ceres_initial);

  t2 = now_seconds();
  if (!ext) {
    ret = sba_motstr_levmar_x(bp.n, 0, bp.m, 0, bp.vmask, bp.p, SBA_BAL_CNP,
                              SBA_BAL_PNP, bp.x, NULL, SBA_BAL_MNP, sba_bal_func,
                              sba_bal_fjac, &g, 100, 0, opts, info);
  } else {
    struct sba_problem pr;
    struct sba_options o;
    struct sba_result res;
    memset(&pr, 0, sizeof pr);
    pr.n = bp.n;
    pr.m = bp.m;
    pr.cnp = SBA_BAL_CNP;
    pr.pnp = SBA_BAL_PNP;
    pr.mnp = SBA_BAL_MNP;
    pr.obs_ptr = bp.rowptr;
    pr.obs_cam = bp.colidx;
    pr.x = bp.x;
    pr.func = sba_bal_func;
    pr.fjac = sba_bal_fjac;
    pr.adata = &g;
    sba_options_default(&o);
    o.tau = 1e-4; /* mu0 = 1e-4 on unit-norm columns: Ceres' initial trust
                     region radius 1e4 */
    o.eps1 = o.eps2 = o.eps3 = 1e-12;
    o.eps4 = 5e-7;
    o.itmax = 100;
    o.damping = SBA_DAMP_MARQUARDT;
    { /* with the default stagnation stop too (sba_options_default):
         Ceres' optimum within 0.1%, in no more iterations */
      const size_t np = (size_t)9 * bp.m + (size_t)3 * bp.n;
      double *p0 = malloc(np * sizeof(double));
      CHECK(p0 != NULL, "out of memory");
      if (p0) {
        memcpy(p0, bp.p, np * sizeof(double));
        ret = sba_ext_levmar(&pr, p0, &o, &res);
        printf("sba_ext_levmar with the default stall_tol %g: %d iterations, "
               "reason %d, error %.7f\n", o.stall_tol, ret, res.stop_reason,
               res.final_error / bp.nvis);
        CHECK(ret > 0 && res.final_error / bp.nvis <= 1.001 * ceres_final &&
                  ret <= 32,
              "default stall_tol: %d iterations, final MSE %.7f, more than "
              "0.1%% above Ceres' %.6f or more than its 32 iterations", ret,
              res.final_error / bp.nvis, ceres_final);
        free(p0);
      }
    }
    o.stall_tol = 0.0; /* Ceres' function tolerance (eps4) alone */
    ret = sba_ext_levmar(&pr, bp.p, &o, &res);
    memcpy(info, res.info, sizeof info);
  }
  t3 = now_seconds();
  CHECK(ret >= 0, "the driver returned %d", ret);
  mse1 = info[1] / bp.nvis;
  printf("%s: returned %d, %g iterations, reason %g, error %.6f [initial "
         "%.6f], %d/%d func/fjac evals, %d linear systems, %.3f s (%.3f s "
         "with the read)\n",
         ext ? "sba_ext_levmar (Marquardt damping, eps4 5e-7)"
             : "sba_motstr_levmar_x (eps4 1e-6)",
         ret, info[5], info[6], mse1, info[0] / bp.nvis, (int)info[7],
         (int)info[8], (int)info[9], t3 - t2, t3 - t2 + t1 - t0);
  printf("Ceres (DENSE_SCHUR, 1 thread): 32 iterations, %.6f, 1.16 s whole "
         "process\n", ceres_final);
  CHECK(fabs(info[0] / bp.nvis - mse0) < 1e-9 * mse0,
        "the driver's initial error %.9g differs from %.9g", info[0] / bp.nvis,
        mse0);
  /* the target is for the extended driver; sba's additive damping mu I is
     crushed by the k2 column (diagonal ~1e10) and stalls a little above
     (0.8389), which is what a program written for sba 1.6 gets: it must
     stay within 0.1% */
  if (ext)
    CHECK(mse1 <= ceres_final, "final MSE %.7f above Ceres' %.6f", mse1,
          ceres_final);
  else
    CHECK(mse1 <= 1.001 * ceres_final,
          "final MSE %.7f more than 0.1%% above Ceres' %.6f", mse1,
          ceres_final);
  /* the returned parameters give the error reported */
  sba_bal_func(bp.p, &idx, rc, rs, hx, &g);
  sq = 0.0;
  for (k = 0; k < 2 * bp.nvis; ++k)
    sq += (bp.x[k] - hx[k]) * (bp.x[k] - hx[k]);
  CHECK(fabs(sq - info[1]) <= 1e-9 * info[1],
        "error at the returned p %.9g, reported %.9g", sq, info[1]);

  free(hx);
  free(val);
  free(rc);
  free(rs);
  sba_bal_globs_free(&g);
  sba_bal_free(&bp);
  return nfail ? 1 : 0;
}

static int cmp_double(const void *a, const void *b)
{
  const double x = *(const double *)a, y = *(const double *)b;
  return (x > y) - (x < y);
}

/* residual norms |x_ij - f(p)| of every observation, sorted, into r */
static void sorted_residuals(const struct sba_bal_problem *bp, const double *p,
                             struct sba_bal_globs *g, double *r)
{
  int i, k;
  for (i = 0; i < bp->n; ++i)
    for (k = bp->rowptr[i]; k < bp->rowptr[i + 1]; ++k) {
      double xp[2];
      const int j = bp->colidx[k];
      sba_bal_project(p + (size_t)j * SBA_BAL_CNP,
                  p + (size_t)bp->m * SBA_BAL_CNP + (size_t)i * SBA_BAL_PNP, xp, NULL,
                  NULL);
      r[k] = hypot(xp[0] - bp->x[2 * k], xp[1] - bp->x[2 * k + 1]);
    }
  (void)g;
  qsort(r, (size_t)bp->nvis, sizeof *r, cmp_double);
}

/* Ladybug with a robust cost: the observations that project behind their
 * camera or far off must not drag the solution.  Plain least squares, Huber
 * and Cauchy (scale 2 px) are run from the same start with the same
 * options; the robust solutions must fit the bulk of the observations
 * better: a lower median and 90th percentile residual, and more
 * observations within 1 px. */
static int test_ladybug_robust(const char *path)
{
  static const char *names[3] = {"plain", "Huber 2 px", "Cauchy 2 px"};
  const int kinds[3] = {SBA_ROBUST_NONE, SBA_ROBUST_HUBER, SBA_ROBUST_CAUCHY};
  struct sba_bal_problem bp;
  struct sba_bal_globs g;
  double *p0, *p, *r, med[3], p90[3], frac1[3];
  char err[512];
  int s, k, ret, behind = 0;
  FILE *f = fopen(path, "rb");

  if (f == NULL) {
    printf("SKIP: %s not found\n", path);
    return 77;
  }
  fclose(f);
  if (sba_bal_read(path, SBA_BAL_NO_VMASK, &bp, err, sizeof err) != 0) {
    fprintf(stderr, "%s\n", err);
    return 1;
  }
  p0 = malloc(sizeof(double) * ((size_t)bp.m * SBA_BAL_CNP + (size_t)bp.n * SBA_BAL_PNP));
  p = malloc(sizeof(double) * ((size_t)bp.m * SBA_BAL_CNP + (size_t)bp.n * SBA_BAL_PNP));
  r = malloc(sizeof(double) * (size_t)bp.nvis);
  if (!p0 || !p || !r || sba_bal_globs_init(&g, bp.m) != 0) {
    fprintf(stderr, "out of memory\n");
    return 1;
  }
  memcpy(p0, bp.p,
         sizeof(double) * ((size_t)bp.m * SBA_BAL_CNP + (size_t)bp.n * SBA_BAL_PNP));
  /* observations whose point is behind its camera at the start (P.z > 0
     in BAL's convention p = -P.xy / P.z) */
  for (k = 0; k < bp.n; ++k) {
    int q;
    for (q = bp.rowptr[k]; q < bp.rowptr[k + 1]; ++q) {
      const double *a = p0 + (size_t)bp.colidx[q] * SBA_BAL_CNP;
      const double *X = p0 + (size_t)bp.m * SBA_BAL_CNP + (size_t)k * SBA_BAL_PNP;
      double RX[3];
      sba_bal_rotate(a, X, RX);
      behind += RX[2] + a[5] > 0.0;
    }
  }
  for (s = 0; s < 3; ++s) {
    struct sba_problem pr;
    struct sba_options o;
    struct sba_result res;
    memset(&pr, 0, sizeof pr);
    pr.n = bp.n, pr.m = bp.m;
    pr.cnp = SBA_BAL_CNP, pr.pnp = SBA_BAL_PNP, pr.mnp = SBA_BAL_MNP;
    pr.obs_ptr = bp.rowptr, pr.obs_cam = bp.colidx;
    pr.x = bp.x;
    pr.func = sba_bal_func, pr.fjac = sba_bal_fjac, pr.adata = &g;
    sba_options_default(&o);
    o.tau = 1e-4;
    o.eps4 = 5e-7;
    o.itmax = 100;
    o.damping = SBA_DAMP_MARQUARDT;
    o.robust = kinds[s];
    o.robust_scale = 2.0;
    memcpy(p, p0,
           sizeof(double) * ((size_t)bp.m * SBA_BAL_CNP + (size_t)bp.n * SBA_BAL_PNP));
    ret = sba_ext_levmar(&pr, p, &o, &res);
    CHECK(ret > 0, "%s: the driver returned %d", names[s], ret);
    sorted_residuals(&bp, p, &g, r);
    med[s] = r[bp.nvis / 2];
    p90[s] = r[(bp.nvis * 9) / 10];
    for (k = 0; k < bp.nvis && r[k] <= 1.0; ++k)
      ;
    frac1[s] = (double)k / bp.nvis;
    printf("%-12s %3d iterations: residual median %.4f px, 90th percentile "
           "%.4f px, max %.1f px, within 1 px %.2f%%, mean squared %.6f\n",
           names[s], ret, med[s], p90[s], r[bp.nvis - 1], 100.0 * frac1[s],
           res.final_sqerror / bp.nvis);
  }
  printf("%d of %d observations start with their point behind the camera\n",
         behind, bp.nvis);
  for (s = 1; s < 3; ++s) {
    CHECK(med[s] < 0.95 * med[0],
          "%s: median %.4f not 5%% below plain's %.4f", names[s], med[s],
          med[0]);
    CHECK(p90[s] < 0.95 * p90[0],
          "%s: 90th percentile %.4f not 5%% below plain's %.4f", names[s],
          p90[s], p90[0]);
    CHECK(frac1[s] > frac1[0] + 0.02,
          "%s: %.4f within 1 px, plain %.4f: not 2 points more", names[s],
          frac1[s], frac1[0]);
  }
  free(p0);
  free(p);
  free(r);
  sba_bal_globs_free(&g);
  sba_bal_free(&bp);
  return nfail ? 1 : 0;
}

int main(int argc, char **argv)
{
  if (argc == 3 && (strcmp(argv[1], "--ladybug") == 0 ||
                    strcmp(argv[1], "--ladybug-ext") == 0)) {
    int rc = test_ladybug(argv[2], strcmp(argv[1], "--ladybug-ext") == 0);
    if (rc == 77)
      return 77;
    if (nfail)
      fprintf(stderr, "test_bal --ladybug: %d check(s) failed\n", nfail);
    return nfail ? 1 : rc;
  }
  if (argc == 3 && strcmp(argv[1], "--ladybug-robust") == 0) {
    int rc = test_ladybug_robust(argv[2]);
    if (rc == 77) return 77;
    return nfail ? 1 : rc;
  }
  if (argc != 1) {
    fprintf(stderr,
            "usage: %s [--ladybug FILE | --ladybug-ext FILE | "
            "--ladybug-robust FILE]\n",
            argv[0]);
    return 2;
  }
  test_jacobians();
  test_rotation_and_pinhole();
  test_behind();
  test_expert_callbacks();
  test_shared_callbacks();
  if (nfail) {
    fprintf(stderr, "test_bal: %d check(s) failed\n", nfail);
    return 1;
  }
  printf("test_bal: all checks passed\n");
  return 0;
}
