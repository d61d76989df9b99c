/*
 * similarity_gauge.c: the 7 generators of a similarity of the scene in
 * the demo's camera parameters (sba_similarity_gauge.h).
 *
 * Copyright (c) 2026 The sba developers.  BSD-2-Clause, see LICENSE.
 */
#include <math.h>
#include <string.h>

#include "sba_bal_camera.h"
#include "sba_similarity_gauge.h"

/* the generators' action on a point X: dX for generator g */
static void point_motion(const double X[3], int g, double d[3])
{
  d[0] = d[1] = d[2] = 0.0;
  if (g < 3) { /* translation along axis g */
    d[g] = 1.0;
  } else if (g < 6) { /* rotation about axis g - 3: e x X */
    const int a = g - 3, b = (a + 1) % 3, c = (a + 2) % 3;
    d[b] = -X[c];
    d[c] = X[b];
  } else { /* scale */
    d[0] = X[0], d[1] = X[1], d[2] = X[2];
  }
}

/* the translation's change dt = s t - R c for generator g (rotation: 0) */
static void translation_motion(const double R[9], const double t[3], int g,
                               double dt[3])
{
  int r;
  for (r = 0; r < 3; ++r)
    dt[r] = g < 3 ? -R[r * 3 + g] : g == 6 ? t[r] : 0.0;
}

static void points(const double *X, int n, int g, double *N)
{
  int i;
  for (i = 0; i < n; ++i) point_motion(X + 3 * i, g, N + 3 * i);
}

void sba_bal_similarity_gauge(const double *p, int m, int n, double *N)
{
  const size_t len = (size_t)m * SBA_BAL_CNP + (size_t)n * SBA_BAL_PNP;
  int g, j, r, c;
  memset(N, 0, SBA_SIMILARITY_DOF * len * sizeof(double));
  for (j = 0; j < m; ++j) {
    const double *a = p + (size_t)j * SBA_BAL_CNP, *w = a;
    const double th2 = w[0] * w[0] + w[1] * w[1] + w[2] * w[2];
    const double th = sqrt(th2);
    double R[9], K[9], K2[9], Jinv[9], coef;
    sba_bal_rotmat(w, R);
    /* J_r^-1(w) = I + [w]/2 + (1/th^2 - (1 + cos th)/(2 th sin th)) [w]^2 */
    coef = th < 1e-4 ? 1.0 / 12.0 + th2 / 720.0
                     : 1.0 / th2 - (1.0 + cos(th)) / (2.0 * th * sin(th));
    K[0] = 0, K[1] = -w[2], K[2] = w[1];
    K[3] = w[2], K[4] = 0, K[5] = -w[0];
    K[6] = -w[1], K[7] = w[0], K[8] = 0;
    for (r = 0; r < 3; ++r)
      for (c = 0; c < 3; ++c)
        K2[r * 3 + c] = K[r * 3 + 0] * K[0 * 3 + c] +
                        K[r * 3 + 1] * K[1 * 3 + c] +
                        K[r * 3 + 2] * K[2 * 3 + c];
    for (r = 0; r < 9; ++r)
      Jinv[r] = (r % 4 == 0 ? 1.0 : 0.0) + 0.5 * K[r] + coef * K2[r];
    for (g = 0; g < SBA_SIMILARITY_DOF; ++g) {
      double *v = N + g * len + (size_t)j * SBA_BAL_CNP;
      translation_motion(R, a + 3, g, v + 3);
      if (g >= 3 && g < 6) /* dw = -J_r^-1 e_(g-3) */
        for (r = 0; r < 3; ++r) v[r] = -Jinv[r * 3 + (g - 3)];
    }
  }
  for (g = 0; g < SBA_SIMILARITY_DOF; ++g)
    points(p + (size_t)m * SBA_BAL_CNP, n, g, N + g * len + (size_t)m * SBA_BAL_CNP);
}

void sba_euc_similarity_gauge(const struct sba_euc_globs *g, const double *p,
                          double *N)
{
  const int cnp = g->cnp, ni = cnp - 6;
  const size_t len = (size_t)g->m * cnp + (size_t)g->n * SBA_EUC_PNP;
  int k, j, r;
  memset(N, 0, SBA_SIMILARITY_DOF * len * sizeof(double));
  for (j = 0; j < g->m; ++j) {
    const double *a = p + (size_t)j * cnp, *v = a + ni;
    const double vv = v[0] * v[0] + v[1] * v[1] + v[2] * v[2];
    const double w = sqrt(vv < 1.0 ? 1.0 - vv : 0.0);
    double q[4], R[9], R0[9];
    sba_euc_local_to_quat(v, g->q0 + 4 * (size_t)j, q);
    sba_euc_quat_to_rotmat(q, R);
    sba_euc_quat_to_rotmat(g->q0 + 4 * (size_t)j, R0);
    for (k = 0; k < SBA_SIMILARITY_DOF; ++k) {
      double *d = N + k * len + (size_t)j * cnp;
      translation_motion(R, a + ni + 3, k, d + ni + 3);
      if (k >= 3 && k < 6) { /* u = -R0 e / 2, dv = w u + v x u */
        double u[3];
        for (r = 0; r < 3; ++r) u[r] = -0.5 * R0[r * 3 + (k - 3)];
        d[ni + 0] = w * u[0] + v[1] * u[2] - v[2] * u[1];
        d[ni + 1] = w * u[1] + v[2] * u[0] - v[0] * u[2];
        d[ni + 2] = w * u[2] + v[0] * u[1] - v[1] * u[0];
      }
    }
  }
  for (k = 0; k < SBA_SIMILARITY_DOF; ++k)
    points(p + (size_t)g->m * cnp, g->n, k,
           N + k * len + (size_t)g->m * cnp);
}
