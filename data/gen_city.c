/* SPDX-License-Identifier: BSD-2-Clause */
/*
 * gen_city - writes a city-scale synthetic bundle adjustment problem in the
 * BAL format ("Bundle Adjustment in the Large"; see data/README.md and
 * ../shared/data/README.md for the format and the camera model).
 *
 *   gen_city NCAMS NPOINTS [--seed S] [--noise PX] [--outliers FRACTION]
 *            [--one-camera] [--out FILE]
 *
 * Scene (world frame: x, y horizontal, z up, metres):
 * - a winding street: a smooth 2D path whose curvature is a random
 *   (Ornstein-Uhlenbeck like) process, at most 1/25 m^-1;
 * - NCAMS cameras along it, ~1 m apart (0.9..1.1), at eye height 1.6 m,
 *   each looking ahead along the street with a small random yaw (0.05 rad)
 *   and pitch (0.03 rad); per camera focal f uniform in [500, 1000] px,
 *   k1 in [-0.05, 0.05], k2 in [-0.01, 0.01] (--one-camera: camera 0's
 *   for all, as from one physical camera; the other numbers unchanged); images 1000 x 750 px with the
 *   origin at the centre;
 * - NPOINTS points on the facades on both sides: vertical surfaces at a
 *   lateral offset from the path that is constant over 15 m "buildings" and
 *   uniform in [5, 10] m per building, at heights 0..15 m;
 * - each point is seen by the cameras that have it in front, within 30 m
 *   and inside the image (with and without the distortion); of those (ordered along the street) it keeps a
 *   run of T consecutive ones, T = 2 + a geometric number of mean 3 (a
 *   feature track that breaks), so the mean track length is about 5;
 *   points seen by fewer than 2 cameras are dropped and replaced;
 * - measurements: true projection plus Gaussian noise (--noise, default
 *   1 px per coordinate); a fraction (--outliers, default 0.03) of them
 *   replaced by a uniform random pixel in the image;
 * - written parameters are the *initial estimate*: each rotation composed
 *   with a random rotation of 0.01 rad per axis, each camera centre moved
 *   by 0.1 m per coordinate (t = -R C follows), each point by 0.2 m per coordinate, each focal
 *   scaled by 1 + N(0, 0.01); k1, k2 are the true ones.
 *
 * BAL order is header, observations (sorted by point, then camera),
 * cameras, points.  The header needs the observation count, so the points
 * are generated twice from per-point random streams (the first pass only
 * counts): memory is O(NCAMS + NPOINTS), with no observation buffer.
 * Statistics go to stderr.
 *
 * Everything comes from splitmix64 (and Box-Muller), seeded by --seed
 * (default 1): the output is the same on every run and every platform with
 * IEEE doubles and a correctly rounding printf.
 *
 * Copyright (c) 2026 The sba developers.  BSD-2-Clause, see LICENSE.
 */
#include <errno.h>
#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#define PI 3.14159265358979323846

#define DS 0.5            /* path sampling step, m */
#define CURV_MAX (1.0 / 25.0)
#define CURV_CORR 20.0    /* curvature correlation length, m */
#define CURV_SIGMA 0.02   /* stationary std of the curvature, 1/m */
#define EYE 1.6
#define YAW_SIGMA 0.05
#define PITCH_SIGMA 0.03
#define HALF_W 500.0
#define HALF_H 375.0
#define MAX_RANGE 30.0
#define BLOCK_LEN 15.0
#define OFF_MIN 5.0
#define OFF_MAX 10.0
#define HEIGHT_MAX 15.0
#define TRACK_P 0.25      /* geometric: extra length mean (1-p)/p = 3 */
#define ROT_SIGMA 0.01
#define T_SIGMA 0.1
#define X_SIGMA 0.2
#define F_SIGMA 0.01

typedef struct { uint64_t s; } rng_t;

static uint64_t mix64(uint64_t z)
{
  z = (z ^ (z >> 30)) * UINT64_C(0xBF58476D1CE4E5B9);
  z = (z ^ (z >> 27)) * UINT64_C(0x94D049BB133111EB);
  return z ^ (z >> 31);
}

static uint64_t next_u64(rng_t *r)
{
  return mix64(r->s += UINT64_C(0x9E3779B97F4A7C15));
}

/* uniform in [0, 1) */
static double unif(rng_t *r)
{
  return (double)(next_u64(r) >> 11) * (1.0 / 9007199254740992.0);
}

static double unif2(rng_t *r, double a, double b)
{
  return a + (b - a) * unif(r);
}

static double gauss(rng_t *r)
{
  double u1 = 1.0 - unif(r), u2 = unif(r); /* u1 in (0, 1] */
  return sqrt(-2.0 * log(u1)) * cos(2.0 * PI * u2);
}

/* Independent stream number k of the seed. */
static rng_t stream(uint64_t seed, uint64_t k)
{
  rng_t r;
  r.s = mix64(seed ^ UINT64_C(0x5851F42D4C957F2D)) ^ mix64(k * 2 + 1);
  return r;
}

/* ---- rotations ---- */

/* R (row-major) = exp([w]x), Rodrigues. */
static void aa_to_R(const double w[3], double R[9])
{
  double th = sqrt(w[0] * w[0] + w[1] * w[1] + w[2] * w[2]);
  double a, b, c;
  if (th < 1e-12) {
    a = 1.0; b = 1.0; c = 0.5;
  } else {
    a = cos(th); b = sin(th) / th; c = (1.0 - a) / (th * th);
  }
  R[0] = a + c * w[0] * w[0];
  R[1] = c * w[0] * w[1] - b * w[2];
  R[2] = c * w[0] * w[2] + b * w[1];
  R[3] = c * w[1] * w[0] + b * w[2];
  R[4] = a + c * w[1] * w[1];
  R[5] = c * w[1] * w[2] - b * w[0];
  R[6] = c * w[2] * w[0] - b * w[1];
  R[7] = c * w[2] * w[1] + b * w[0];
  R[8] = a + c * w[2] * w[2];
}

/* Angle-axis of a rotation matrix, via the quaternion (Shepperd), robust
 * for all angles in [0, pi]. */
static void R_to_aa(const double R[9], double w[3])
{
  double q[4], tr = R[0] + R[4] + R[8], n, ang, s;
  if (tr >= R[0] && tr >= R[4] && tr >= R[8]) {
    s = 2.0 * sqrt(1.0 + tr);
    q[0] = 0.25 * s;
    q[1] = (R[7] - R[5]) / s;
    q[2] = (R[2] - R[6]) / s;
    q[3] = (R[3] - R[1]) / s;
  } else if (R[0] >= R[4] && R[0] >= R[8]) {
    s = 2.0 * sqrt(1.0 + R[0] - R[4] - R[8]);
    q[0] = (R[7] - R[5]) / s;
    q[1] = 0.25 * s;
    q[2] = (R[1] + R[3]) / s;
    q[3] = (R[2] + R[6]) / s;
  } else if (R[4] >= R[8]) {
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
  if (q[0] < 0) { q[0] = -q[0]; q[1] = -q[1]; q[2] = -q[2]; q[3] = -q[3]; }
  n = sqrt(q[1] * q[1] + q[2] * q[2] + q[3] * q[3]);
  if (n < 1e-300) {
    w[0] = w[1] = w[2] = 0.0;
    return;
  }
  ang = 2.0 * atan2(n, q[0]);
  w[0] = q[1] * ang / n;
  w[1] = q[2] * ang / n;
  w[2] = q[3] * ang / n;
}

static void matmul3(const double A[9], const double B[9], double C[9])
{
  int i, j;
  for (i = 0; i < 3; i++)
    for (j = 0; j < 3; j++)
      C[3 * i + j] = A[3 * i] * B[j] + A[3 * i + 1] * B[3 + j]
                     + A[3 * i + 2] * B[6 + j];
}

/* ---- cameras ---- */

typedef struct {
  double R[9], t[3], f, k1, k2;   /* truth */
  double s;                        /* arc length along the street */
  double aa0[3], R0[9], t0[3], f0; /* initial estimate (written) */
} cam_t;

/* BAL projection; returns 0 if behind the camera (P.z >= 0). */
static int project(const double R[9], const double t[3], double f,
                   double k1, double k2, const double X[3], double uv[2],
                   double *depth)
{
  double P[3], px, py, r2, rd;
  int i;
  for (i = 0; i < 3; i++)
    P[i] = R[3 * i] * X[0] + R[3 * i + 1] * X[1] + R[3 * i + 2] * X[2]
           + t[i];
  if (depth) *depth = sqrt(P[0] * P[0] + P[1] * P[1] + P[2] * P[2]);
  if (!(P[2] < 0.0)) return 0;
  px = -P[0] / P[2];
  py = -P[1] / P[2];
  r2 = px * px + py * py;
  rd = 1.0 + k1 * r2 + k2 * r2 * r2;
  uv[0] = f * rd * px;
  uv[1] = f * rd * py;
  return 1;
}

/* ---- the street ---- */

typedef struct {
  size_t n;          /* samples, every DS metres */
  double *x, *y, *h; /* position, heading */
} path_t;

static void path_at(const path_t *p, double s, double *x, double *y,
                    double *h)
{
  double u = s / DS, fr;
  size_t k;
  if (u < 0) u = 0;
  k = (size_t)u;
  if (k >= p->n - 1) k = p->n - 2;
  fr = u - (double)k;
  *x = p->x[k] + fr * (p->x[k + 1] - p->x[k]);
  *y = p->y[k] + fr * (p->y[k + 1] - p->y[k]);
  *h = p->h[k] + fr * (p->h[k + 1] - p->h[k]);
}

typedef struct {
  uint64_t seed;
  int ncams;
  cam_t *cams;
  path_t path;
  double s_lo, s_hi; /* where points are placed */
  int *vis;          /* scratch: visible cameras of a point */
} scene_t;

/* Facade offset of building `block` on side `side` (+1 left, -1 right). */
static double facade_offset(const scene_t *sc, long block, int side)
{
  rng_t r = stream(sc->seed ^ UINT64_C(0xFACADE),
                   (uint64_t)(block * 2 + (side > 0)) + (UINT64_C(1) << 40));
  return unif2(&r, OFF_MIN, OFF_MAX);
}

/* Generates point candidate k: its true position and track (increasing
 * camera indices); returns the track length (0: dropped).  Leaves *r ready
 * for the measurement and perturbation draws of the second pass. */
static int gen_point(const scene_t *sc, rng_t *r, double X[3], int *track)
{
  double s = unif2(r, sc->s_lo, sc->s_hi), x, y, h, off, uv[2], d;
  int side = unif(r) < 0.5 ? -1 : 1, lo, hi, mid, nv = 0, i, T, j0;
  long block = (long)floor(s / BLOCK_LEN);
  path_at(&sc->path, s, &x, &y, &h);
  off = facade_offset(sc, block, side);
  X[0] = x - side * off * sin(h);
  X[1] = y + side * off * cos(h);
  X[2] = unif2(r, 0.0, HEIGHT_MAX);
  T = 2;
  while (unif(r) >= TRACK_P) T++;
  /* first camera with s >= s_point - MAX_RANGE - 2 */
  lo = 0; hi = sc->ncams;
  while (lo < hi) {
    mid = lo + (hi - lo) / 2;
    if (sc->cams[mid].s < s - MAX_RANGE - 2.0) lo = mid + 1; else hi = mid;
  }
  for (i = lo; i < sc->ncams && sc->cams[i].s <= s + 5.0; i++) {
    const cam_t *c = &sc->cams[i];
    if (!project(c->R, c->t, c->f, c->k1, c->k2, X, uv, &d)) continue;
    if (d > MAX_RANGE) continue;
    if (fabs(uv[0]) >= HALF_W || fabs(uv[1]) >= HALF_H) continue;
    /* the undistorted point too: k1, k2 < 0 fold far rays back in */
    if (!project(c->R, c->t, c->f, 0.0, 0.0, X, uv, NULL)
        || fabs(uv[0]) >= HALF_W || fabs(uv[1]) >= HALF_H)
      continue;
    sc->vis[nv++] = i;
  }
  if (nv < 2) return 0;
  if (T > nv) T = nv;
  j0 = (int)(unif(r) * (nv - T + 1));
  if (j0 > nv - T) j0 = nv - T;
  for (i = 0; i < T; i++) track[i] = sc->vis[j0 + i];
  return T;
}

static int one_camera; /* --one-camera: every camera camera 0's f, k1, k2 */

static int build_scene(scene_t *sc, uint64_t seed, int ncams)
{
  rng_t r = stream(seed, UINT64_C(0xC0FFEE) << 32);
  double s = 0.0, kappa = 0.0, a = exp(-DS / CURV_CORR);
  double b = CURV_SIGMA * sqrt(1.0 - a * a), len;
  size_t k;
  int i;
  sc->seed = seed;
  sc->ncams = ncams;
  sc->cams = calloc((size_t)ncams, sizeof *sc->cams);
  sc->vis = malloc((size_t)ncams * sizeof *sc->vis);
  if (!sc->cams || !sc->vis) return -1;
  for (i = 0; i < ncams; i++) {
    sc->cams[i].s = s;
    s += unif2(&r, 0.9, 1.1);
  }
  len = sc->cams[ncams - 1].s + MAX_RANGE + 15.0;
  sc->path.n = (size_t)ceil(len / DS) + 2;
  sc->path.x = malloc(sc->path.n * sizeof(double));
  sc->path.y = malloc(sc->path.n * sizeof(double));
  sc->path.h = malloc(sc->path.n * sizeof(double));
  if (!sc->path.x || !sc->path.y || !sc->path.h) return -1;
  sc->path.x[0] = sc->path.y[0] = 0.0;
  sc->path.h[0] = unif2(&r, -PI, PI);
  for (k = 1; k < sc->path.n; k++) {
    double hm;
    kappa = a * kappa + b * gauss(&r);
    if (kappa > CURV_MAX) kappa = CURV_MAX;
    if (kappa < -CURV_MAX) kappa = -CURV_MAX;
    sc->path.h[k] = sc->path.h[k - 1] + kappa * DS;
    hm = 0.5 * (sc->path.h[k] + sc->path.h[k - 1]);
    sc->path.x[k] = sc->path.x[k - 1] + DS * cos(hm);
    sc->path.y[k] = sc->path.y[k - 1] + DS * sin(hm);
  }
  for (i = 0; i < ncams; i++) {
    cam_t *c = &sc->cams[i];
    double x, y, h, yaw, pitch, dv[3], rt[3], up[3], n, C[3], w[3], dR[9];
    int j;
    path_at(&sc->path, c->s, &x, &y, &h);
    yaw = h + YAW_SIGMA * gauss(&r);
    pitch = PITCH_SIGMA * gauss(&r);
    dv[0] = cos(yaw) * cos(pitch);
    dv[1] = sin(yaw) * cos(pitch);
    dv[2] = sin(pitch);
    /* right = d x z_up, up = right x d; rows of R: right, up, -d */
    rt[0] = dv[1]; rt[1] = -dv[0]; rt[2] = 0.0;
    n = sqrt(rt[0] * rt[0] + rt[1] * rt[1]);
    rt[0] /= n; rt[1] /= n;
    up[0] = rt[1] * dv[2] - rt[2] * dv[1];
    up[1] = rt[2] * dv[0] - rt[0] * dv[2];
    up[2] = rt[0] * dv[1] - rt[1] * dv[0];
    for (j = 0; j < 3; j++) {
      c->R[j] = rt[j]; c->R[3 + j] = up[j]; c->R[6 + j] = -dv[j];
    }
    C[0] = x; C[1] = y; C[2] = EYE;
    for (j = 0; j < 3; j++)
      c->t[j] = -(c->R[3 * j] * C[0] + c->R[3 * j + 1] * C[1]
                  + c->R[3 * j + 2] * C[2]);
    c->f = unif2(&r, 500.0, 1000.0);
    c->k1 = unif2(&r, -0.05, 0.05);
    c->k2 = unif2(&r, -0.01, 0.01);
    if (one_camera && i > 0) { /* drawn all the same: the rest unchanged */
      c->f = sc->cams[0].f;
      c->k1 = sc->cams[0].k1;
      c->k2 = sc->cams[0].k2;
    }
    /* initial estimate */
    for (j = 0; j < 3; j++) w[j] = ROT_SIGMA * gauss(&r);
    aa_to_R(w, dR);
    matmul3(dR, c->R, c->R0);
    R_to_aa(c->R0, c->aa0);
    aa_to_R(c->aa0, c->R0); /* exactly what a reader will use */
    /* perturb the centre, not t = -R C: far from the world origin a small
     * rotation of R alone would move the camera by metres */
    for (j = 0; j < 3; j++) C[j] += T_SIGMA * gauss(&r);
    for (j = 0; j < 3; j++)
      c->t0[j] = -(c->R0[3 * j] * C[0] + c->R0[3 * j + 1] * C[1]
                   + c->R0[3 * j + 2] * C[2]);
    c->f0 = c->f * (1.0 + F_SIGMA * gauss(&r));
  }
  sc->s_lo = sc->cams[0].s + 5.0;
  sc->s_hi = sc->cams[ncams - 1].s + MAX_RANGE;
  return 0;
}

static void usage(void)
{
  fprintf(stderr,
          "usage: gen_city NCAMS NPOINTS [--seed S] [--noise PX] "
          "[--outliers FRACTION] [--one-camera] [--out FILE]\n");
  exit(2);
}

static long parse_long(const char *s, long min, long max)
{
  char *e;
  long v;
  errno = 0;
  v = strtol(s, &e, 10);
  if (errno || e == s || *e || v < min || v > max) {
    fprintf(stderr, "gen_city: bad integer '%s' (want %ld..%ld)\n", s, min,
            max);
    exit(2);
  }
  return v;
}

static double parse_double(const char *s, double min, double max)
{
  char *e;
  double v;
  errno = 0;
  v = strtod(s, &e);
  if (errno || e == s || *e || !(v >= min && v <= max)) {
    fprintf(stderr, "gen_city: bad number '%s' (want %g..%g)\n", s, min,
            max);
    exit(2);
  }
  return v;
}

int main(int argc, char **argv)
{
  int ncams, npoints, i, j, T, tmin = 0, tmax = 0, cmin, cmax;
  uint64_t seed = 1, k, cand;
  double noise = 1.0, outfrac = 0.03, X[3], X0[3], uv[2], e2_true = 0.0,
         e2_init = 0.0, e2_init_in = 0.0;
  const char *outname = NULL;
  FILE *out = stdout;
  scene_t sc;
  int *track, *camobs;
  long long nobs = 0, nout = 0, n;
  clock_t t0 = clock();

  if (argc < 3) usage();
  ncams = (int)parse_long(argv[1], 2, 100000000L);
  npoints = (int)parse_long(argv[2], 1, 1000000000L);
  for (i = 3; i < argc; i += 2) {
    if (!strcmp(argv[i], "--one-camera")) {
      one_camera = 1;
      --i; /* no value */
      continue;
    }
    if (i + 1 >= argc) usage();
    if (!strcmp(argv[i], "--seed")) {
      char *e;
      errno = 0;
      seed = (uint64_t)strtoull(argv[i + 1], &e, 10);
      if (errno || e == argv[i + 1] || *e || argv[i + 1][0] == '-') {
        fprintf(stderr, "gen_city: bad seed '%s'\n", argv[i + 1]);
        return 2;
      }
    } else if (!strcmp(argv[i], "--noise")) {
      noise = parse_double(argv[i + 1], 0.0, 1e6);
    } else if (!strcmp(argv[i], "--outliers")) {
      outfrac = parse_double(argv[i + 1], 0.0, 1.0);
    } else if (!strcmp(argv[i], "--out")) {
      outname = argv[i + 1];
    } else {
      usage();
    }
  }

  memset(&sc, 0, sizeof sc);
  track = malloc((size_t)ncams * sizeof *track);
  camobs = calloc((size_t)ncams, sizeof *camobs);
  if (!track || !camobs || build_scene(&sc, seed, ncams)) {
    fprintf(stderr, "gen_city: out of memory\n");
    return 1;
  }

  /* pass 1: count the observations */
  for (k = 0, n = 0; n < npoints; k++) {
    rng_t r = stream(seed, k);
    if (k > (uint64_t)npoints * 100 + 10000) {
      fprintf(stderr, "gen_city: too few points visible (%lld of %d after "
              "%llu candidates); more cameras?\n", n, npoints,
              (unsigned long long)k);
      return 1;
    }
    T = gen_point(&sc, &r, X, track);
    if (T == 0) continue;
    nobs += T;
    n++;
  }
  cand = k;

  if (outname) {
    out = fopen(outname, "w");
    if (!out) {
      fprintf(stderr, "gen_city: cannot write %s: %s\n", outname,
              strerror(errno));
      return 1;
    }
  }
  setvbuf(out, NULL, _IOFBF, 1 << 20);
  fprintf(out, "%d %d %lld\n", ncams, npoints, nobs);

  /* pass 2: the observations, and the perturbed points kept for later */
  {
    double *pts = malloc((size_t)npoints * 3 * sizeof *pts);
    if (!pts) {
      fprintf(stderr, "gen_city: out of memory\n");
      return 1;
    }
    for (k = 0, n = 0; n < npoints; k++) {
      rng_t r = stream(seed, k);
      T = gen_point(&sc, &r, X, track);
      if (T == 0) continue;
      for (j = 0; j < 3; j++) X0[j] = X[j] + X_SIGMA * gauss(&r);
      for (i = 0; i < T; i++) {
        const cam_t *c = &sc.cams[track[i]];
        double m[2], p0[2], ex, ey;
        int outlier;
        project(c->R, c->t, c->f, c->k1, c->k2, X, uv, NULL);
        m[0] = uv[0] + noise * gauss(&r);
        m[1] = uv[1] + noise * gauss(&r);
        outlier = unif(&r) < outfrac;
        if (outlier) {
          m[0] = unif2(&r, -HALF_W, HALF_W);
          m[1] = unif2(&r, -HALF_H, HALF_H);
          nout++;
        } else {
          e2_true += (m[0] - uv[0]) * (m[0] - uv[0])
                     + (m[1] - uv[1]) * (m[1] - uv[1]);
        }
        if (project(c->R0, c->t0, c->f0, c->k1, c->k2, X0, p0, NULL)) {
          ex = m[0] - p0[0];
          ey = m[1] - p0[1];
          e2_init += ex * ex + ey * ey;
          if (!outlier) e2_init_in += ex * ex + ey * ey;
        } else {
          fprintf(stderr, "gen_city: warning: point %lld behind camera %d "
                  "in the initial estimate\n", n, track[i]);
        }
        camobs[track[i]]++;
        fprintf(out, "%d %lld %.6f %.6f\n", track[i], n, m[0], m[1]);
      }
      if (n == 0 || T < tmin) tmin = T;
      if (n == 0 || T > tmax) tmax = T;
      memcpy(pts + 3 * n, X0, sizeof X0);
      n++;
    }
    for (i = 0; i < ncams; i++) {
      const cam_t *c = &sc.cams[i];
      fprintf(out, "%.16e\n%.16e\n%.16e\n", c->aa0[0], c->aa0[1], c->aa0[2]);
      fprintf(out, "%.16e\n%.16e\n%.16e\n", c->t0[0], c->t0[1], c->t0[2]);
      fprintf(out, "%.16e\n%.16e\n%.16e\n", c->f0, c->k1, c->k2);
    }
    for (n = 0; n < npoints; n++)
      fprintf(out, "%.10e\n%.10e\n%.10e\n", pts[3 * n], pts[3 * n + 1],
              pts[3 * n + 2]);
    free(pts);
  }
  if (fflush(out) || ferror(out) || (outname && fclose(out))) {
    fprintf(stderr, "gen_city: write error\n");
    return 1;
  }

  cmin = cmax = camobs[0];
  for (i = 1; i < ncams; i++) {
    if (camobs[i] < cmin) cmin = camobs[i];
    if (camobs[i] > cmax) cmax = camobs[i];
  }
  fprintf(stderr,
          "gen_city: seed %llu: %d cameras, %d points, %lld observations\n"
          "  track length: mean %.3f, min %d, max %d; candidates %llu "
          "(%.1f%% seen by < 2 cameras)\n"
          "  observations per camera: min %d, max %d, mean %.1f\n"
          "  street %.0f m; outliers %lld (%.2f%%); noise %g px\n"
          "  mean squared error per observation, px^2: truth (inliers) %.4f;"
          " initial %.2f (inliers %.2f)\n"
          "  %.2f s\n",
          (unsigned long long)seed, ncams, npoints, nobs,
          (double)nobs / npoints, tmin, tmax, (unsigned long long)cand,
          100.0 * (double)(cand - (uint64_t)npoints) / (double)cand, cmin,
          cmax, (double)nobs / ncams, sc.cams[ncams - 1].s, nout,
          100.0 * (double)nout / (double)nobs, noise,
          nobs > nout ? e2_true / (double)(nobs - nout) : 0.0,
          e2_init / (double)nobs,
          nobs > nout ? e2_init_in / (double)(nobs - nout) : 0.0,
          (double)(clock() - t0) / CLOCKS_PER_SEC);
  free(sc.cams); free(sc.vis); free(sc.path.x); free(sc.path.y);
  free(sc.path.h); free(track); free(camobs);
  return 0;
}
