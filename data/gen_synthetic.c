/* SPDX-License-Identifier: BSD-2-Clause */
/*
 * gen_synthetic - writes the small synthetic scene of data/ in the demo's
 * file formats (see data/README.md).
 *
 *   cc -std=c99 -O2 -Imodels -Iinclude data/gen_synthetic.c models/euc_io.c -lm \
 *      -o gen_synthetic && ./gen_synthetic data/synth
 *
 * writes PREFIX-calib.txt, PREFIX-cams.txt, PREFIX-pts.txt (the perturbed
 * initial estimates with noisy measurements: the input of a BA run) and
 * PREFIX-true-cams.txt, PREFIX-true-pts.txt (the true cameras and points,
 * with the same noisy measurements).
 *
 * Scene: NCAM cameras on a horizontal arc of radius 6 around the origin,
 * from -40 to +40 degrees, 0.2 to 0.8 above it, each looking at the
 * origin, with one K (fu 800, ar 1, u0 320, v0 240, no skew; 640x480
 * images).  NPTS points uniform in the cube [-1, 1]^3.  Each point is
 * tracked over a run of 2 to 6 consecutive cameras in whose image it falls
 * (with a 10 px margin) and in front of which it lies.  Measurements get
 * Gaussian noise of SIGMA px per coordinate.  The initial estimates are the
 * truth perturbed: rotations by a random rotation of about ROT_SIGMA rad
 * per axis, translations by T_SIGMA, points by X_SIGMA per coordinate; the
 * program checks that all points stay in front of the cameras that see them
 * in the initial estimate too.
 *
 * Everything comes from one seeded generator of its own (splitmix64 and the
 * Box-Muller transform), so the output does not depend on the C library's
 * rand().
 *
 * Copyright (c) 2026 The sba developers.  BSD-2-Clause, see LICENSE.
 */
#include "sba_euc_camera.h"
#include "sba_euc_io.h"

#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#define NCAM 10
#define NPTS 300
#define SEED 20260101u
#define SIGMA 0.5      /* measurement noise, px */
#define ROT_SIGMA 0.004 /* initial rotation error, rad per axis */
#define T_SIGMA 0.02   /* initial translation error, scene units */
#define X_SIGMA 0.02   /* initial point error, scene units */
#define WIDTH 640
#define HEIGHT 480
#define MARGIN 10.0
#define PREC 10        /* significant digits in the files */

static const double K[9] = { 800, 0, 320, 0, 800, 240, 0, 0, 1 };

static uint64_t rng_state = SEED;

static uint64_t next_u64(void)
{
  uint64_t z = (rng_state += UINT64_C(0x9E3779B97F4A7C15));
  z = (z ^ (z >> 30)) * UINT64_C(0xBF58476D1CE4E5B9);
  z = (z ^ (z >> 27)) * UINT64_C(0x94D049BB133111EB);
  return z ^ (z >> 31);
}

/* uniform in (0, 1] */
static double uniform(void)
{
  return ((double)(next_u64() >> 11) + 1.0) / 9007199254740992.0;
}

static double gauss(void)
{
  const double pi = 3.14159265358979323846;
  double u1 = uniform(), u2 = uniform();
  return sqrt(-2.0 * log(u1)) * cos(2.0 * pi * u2);
}

static void normalize3(double v[3])
{
  double n = sqrt(v[0] * v[0] + v[1] * v[1] + v[2] * v[2]);
  v[0] /= n;
  v[1] /= n;
  v[2] /= n;
}

static void cross3(const double a[3], const double b[3], double c[3])
{
  c[0] = a[1] * b[2] - a[2] * b[1];
  c[1] = a[2] * b[0] - a[0] * b[2];
  c[2] = a[0] * b[1] - a[1] * b[0];
}




/* cam = q(4) t(3); gives the pixel and the depth of X */
static void project(const double cam[7], const double X[3], double uv[2],
                    double *depth)
{
  double R[9], Xc[3];
  int r;

  sba_euc_quat_to_rotmat(cam, R);
  for (r = 0; r < 3; ++r)
    Xc[r] = R[3 * r] * X[0] + R[3 * r + 1] * X[1] + R[3 * r + 2] * X[2] +
            cam[4 + r];
  uv[0] = K[0] * Xc[0] / Xc[2] + K[1] * Xc[1] / Xc[2] + K[2];
  uv[1] = K[4] * Xc[1] / Xc[2] + K[5];
  *depth = Xc[2];
}

static int in_view(const double cam[7], const double X[3])
{
  double uv[2], d;
  project(cam, X, uv, &d);
  return d > 0.5 && uv[0] >= MARGIN && uv[0] <= WIDTH - MARGIN &&
         uv[1] >= MARGIN && uv[1] <= HEIGHT - MARGIN;
}

static int report(int rc, const char *err)
{
  if (rc != 0)
    fprintf(stderr, "gen_synthetic: %s\n", err);
  return rc;
}

int main(int argc, char **argv)
{
  static double cams[NCAM * 7], cams0[NCAM * 7], X[NPTS * 3], X0[NPTS * 3];
  static double x[NPTS * NCAM * 2];
  static char vmask[NPTS * NCAM];
  const double pi = 3.14159265358979323846;
  char path[1024], err[512];
  int i, j, k, nvis = 0;
  double se0 = 0.0;

  if (argc != 2) {
    fprintf(stderr, "usage: gen_synthetic OUTPREFIX\n");
    return 2;
  }

  /* True cameras: centres on the arc, looking at the origin, y down. */
  for (j = 0; j < NCAM; ++j) {
    double th = (-40.0 + 80.0 * j / (NCAM - 1)) * pi / 180.0;
    double C[3], xa[3], ya[3], za[3], R[9], down[3] = { 0, 1, 0 };
    double *c = cams + 7 * j;
    C[0] = 6.0 * sin(th);
    C[1] = -0.5 - 0.3 * cos(3.0 * th); /* a little above, varying */
    C[2] = -6.0 * cos(th);
    for (k = 0; k < 3; ++k)
      za[k] = -C[k];
    normalize3(za);
    cross3(down, za, xa);
    normalize3(xa);
    cross3(za, xa, ya);
    for (k = 0; k < 3; ++k) {
      R[k] = xa[k];
      R[3 + k] = ya[k];
      R[6 + k] = za[k];
    }
    sba_euc_rotmat_to_quat(R, c);
    for (k = 0; k < 3; ++k)
      c[4 + k] = -(R[3 * k] * C[0] + R[3 * k + 1] * C[1] +
                   R[3 * k + 2] * C[2]);
  }

  /* Points and their tracks. */
  for (i = 0; i < NPTS; ++i) {
    double *P = X + 3 * i;
    int start, len, seen;
    do {
      for (k = 0; k < 3; ++k)
        P[k] = 2.0 * uniform() - 1.0;
      start = (int)(uniform() * (NCAM - 1));
      if (start > NCAM - 2)
        start = NCAM - 2;
      len = 2 + (int)(uniform() * 5);
      if (len > 6)
        len = 6;
      memset(vmask + (size_t)i * NCAM, 0, NCAM);
      seen = 0;
      for (j = start; j < start + len && j < NCAM; ++j)
        if (in_view(cams + 7 * j, P)) {
          vmask[i * NCAM + j] = 1;
          ++seen;
        }
    } while (seen < 2);
  }

  /* Noisy measurements, in sba's order. */
  for (i = 0; i < NPTS; ++i)
    for (j = 0; j < NCAM; ++j)
      if (vmask[i * NCAM + j]) {
        double uv[2], d;
        project(cams + 7 * j, X + 3 * i, uv, &d);
        x[2 * nvis] = uv[0] + SIGMA * gauss();
        x[2 * nvis + 1] = uv[1] + SIGMA * gauss();
        ++nvis;
      }

  /* Perturbed initial estimates. */
  for (j = 0; j < NCAM; ++j) {
    double w[3], a, dq[4], q[4];
    for (k = 0; k < 3; ++k)
      w[k] = ROT_SIGMA * gauss();
    a = sqrt(w[0] * w[0] + w[1] * w[1] + w[2] * w[2]);
    dq[0] = cos(0.5 * a);
    for (k = 0; k < 3; ++k)
      dq[1 + k] = a > 0.0 ? sin(0.5 * a) * w[k] / a : 0.0;
    sba_euc_quat_mult(dq, cams + 7 * j, q);
    if (q[0] < 0.0)
      for (k = 0; k < 4; ++k)
        q[k] = -q[k];
    memcpy(cams0 + 7 * j, q, sizeof q);
    for (k = 0; k < 3; ++k)
      cams0[7 * j + 4 + k] = cams[7 * j + 4 + k] + T_SIGMA * gauss();
  }
  for (i = 0; i < 3 * NPTS; ++i)
    X0[i] = X[i] + X_SIGMA * gauss();

  /* Check the initial estimate and report its error. */
  k = 0;
  for (i = 0; i < NPTS; ++i)
    for (j = 0; j < NCAM; ++j)
      if (vmask[i * NCAM + j]) {
        double uv[2], d, du, dv;
        project(cams0 + 7 * j, X0 + 3 * i, uv, &d);
        if (d <= 0.0) {
          fprintf(stderr, "gen_synthetic: point %d behind camera %d in the "
                  "initial estimate\n", i, j);
          return 1;
        }
        du = uv[0] - x[2 * k];
        dv = uv[1] - x[2 * k + 1];
        se0 += du * du + dv * dv;
        ++k;
      }
  fprintf(stderr, "gen_synthetic: %d cameras, %d points, %d measurements; "
          "initial mean squared error %.6g px^2\n", NCAM, NPTS, nvis,
          se0 / nvis);

  snprintf(path, sizeof path, "%s-calib.txt", argv[1]);
  if (report(sba_eucio_write_calib(path, K, 0, err, sizeof err), err))
    return 1;
  snprintf(path, sizeof path, "%s-cams.txt", argv[1]);
  if (report(sba_eucio_write_cameras(path, cams0, NCAM, 7, PREC, err,
                                 sizeof err), err))
    return 1;
  snprintf(path, sizeof path, "%s-pts.txt", argv[1]);
  if (report(sba_eucio_write_points(path, NPTS, NCAM, X0, vmask, x, NULL, PREC,
                                err, sizeof err), err))
    return 1;
  snprintf(path, sizeof path, "%s-true-cams.txt", argv[1]);
  if (report(sba_eucio_write_cameras(path, cams, NCAM, 7, PREC, err,
                                 sizeof err), err))
    return 1;
  snprintf(path, sizeof path, "%s-true-pts.txt", argv[1]);
  if (report(sba_eucio_write_points(path, NPTS, NCAM, X, vmask, x, NULL, PREC,
                                err, sizeof err), err))
    return 1;
  return 0;
}
