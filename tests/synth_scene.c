/*
 * synth_scene.c: synthetic scenes, a test camera model with analytic
 * Jacobians, callbacks for all drivers and an independent dense LM step.
 *
 * Derivation of the rotation Jacobian.  With theta = |w|,
 *   a(theta) = sin(theta)/theta,  b(theta) = (1 - cos(theta))/theta^2,
 * Rodrigues' formula is R = I + a [w]x + b [w]x^2 and, since
 * [w]x^2 = w w^T - theta^2 I,
 *   R X = X + a (w x X) + b (w (w.X) - theta^2 X).
 * Let ca = a'(theta)/theta and cb = b'(theta)/theta, so that
 * d a/dw = ca w^T and d b/dw = cb w^T.  Using d(w x X)/dw = -[X]x,
 * d(w (w.X))/dw = (w.X) I + w X^T and d(theta^2)/dw = 2 w^T:
 *   d(R X)/dw = ca (w x X) w^T - a [X]x
 *             + cb (w (w.X) - theta^2 X) w^T
 *             + b ((w.X) I + w X^T - 2 X w^T).
 * This has no singularity at w = 0; a, b, ca, cb come from their Taylor
 * series for theta < 0.1:
 *   a  = 1 - t^2/6 + t^4/120 - t^6/5040 + t^8/362880
 *   b  = 1/2 - t^2/24 + t^4/720 - t^6/40320 + t^8/3628800
 *   ca = -1/3 + t^2/30 - t^4/840 + t^6/45360 - t^8/3991680
 *   cb = -1/12 + t^2/180 - t^4/6720 + t^6/453600 - t^8/47900160
 * and from the closed forms ca = (t cos t - sin t)/t^3,
 * cb = (t sin t - 2 (1 - cos t))/t^4 otherwise, with 1 - cos t computed
 * as 2 sin^2(t/2).
 * The projection x = f (Xc0, Xc1)/Xc2 + c has
 *   dx/dXc = f/Z [[1, 0, -Xc0/Z], [0, 1, -Xc1/Z]]
 * hence A = dx/dXc [d(RX)/dw | I] and B = dx/dXc R.
 *
 * Copyright (c) 2026 The sba developers.  BSD-2-Clause, see LICENSE.
 */
#define _POSIX_C_SOURCE 200809L
#include "synth_scene.h"

#include <sys/types.h>
#include <sys/wait.h>
#include <unistd.h>
#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

/* ------------------------------------------------------------------ */
/* checks */

int synth_nchecks = 0, synth_nfails = 0;

void synth_check(int ok, const char *file, int line, const char *fmt, ...)
{
  va_list ap;
  synth_nchecks++;
  if (ok) return;
  synth_nfails++;
  printf("FAIL %s:%d: ", file, line);
  va_start(ap, fmt);
  vprintf(fmt, ap);
  va_end(ap);
  printf("\n");
  fflush(stdout);
}

static const char *g_name = "test";
static int g_finished = 0;

static void exit_guard(void)
{
  if (g_finished) return;
  printf("%s: FAILED: the process exited before the end of the test (an "
         "exit() inside the library or LAPACK?) after %d checks\n", g_name,
         synth_nchecks);
  fflush(stdout);
  _Exit(1);
}

void synth_begin(const char *name)
{
  g_name = name;
  atexit(exit_guard);
}

int synth_isolated(const char *what, void (*fn)(void *), void *arg)
{
  pid_t pid;
  int status = 0, r;
  fflush(stdout);
  fflush(stderr);
  pid = fork();
  if (pid < 0) {
    CHECK(0, "%s: fork failed", what);
    return 2;
  }
  if (pid == 0) {
    synth_nfails = 0;
    fn(arg);
    fflush(stdout);
    g_finished = 1;
    _exit(synth_nfails ? 43 : 42);
  }
  if (waitpid(pid, &status, 0) < 0) status = -1;
  if (WIFEXITED(status) && WEXITSTATUS(status) == 42) r = 0;
  else if (WIFEXITED(status) && WEXITSTATUS(status) == 43) r = 1;
  else r = 2;
  if (r == 2) {
    if (WIFSIGNALED(status))
      CHECK(0, "%s: the child process died of signal %d", what,
            WTERMSIG(status));
    else
      CHECK(0, "%s: the child process exited prematurely (status %d): an "
            "exit() inside the library or LAPACK?", what,
            WIFEXITED(status) ? WEXITSTATUS(status) : -1);
  } else {
    CHECK(r == 0, "%s: checks failed in the child process (see above)", what);
  }
  return r;
}

int synth_finish(const char *name)
{
  g_finished = 1;
  if (synth_nfails == 0) {
    printf("%s: all %d checks passed\n", name, synth_nchecks);
    return 0;
  }
  printf("%s: %d of %d checks FAILED\n", name, synth_nfails, synth_nchecks);
  return 1;
}

/* ------------------------------------------------------------------ */
/* random numbers: splitmix64 */

void synth_rng_seed(synth_rng *r, unsigned long long seed) { r->s = seed; }

unsigned long long synth_rng_next(synth_rng *r)
{
  unsigned long long z;
  r->s += 0x9E3779B97F4A7C15ULL;
  z = r->s;
  z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ULL;
  z = (z ^ (z >> 27)) * 0x94D049BB133111EBULL;
  return z ^ (z >> 31);
}

double synth_uniform(synth_rng *r)
{
  return (double)(synth_rng_next(r) >> 11) * (1.0 / 9007199254740992.0);
}

double synth_sym(synth_rng *r) { return 2.0 * synth_uniform(r) - 1.0; }

/* ------------------------------------------------------------------ */
/* camera model */

static void rot_coefs(double th, double *a, double *b, double *ca, double *cb)
{
  if (th < 0.1) {
    double t2 = th * th, t4 = t2 * t2, t6 = t4 * t2, t8 = t4 * t4;
    *a = 1.0 - t2 / 6.0 + t4 / 120.0 - t6 / 5040.0 + t8 / 362880.0;
    *b = 0.5 - t2 / 24.0 + t4 / 720.0 - t6 / 40320.0 + t8 / 3628800.0;
    *ca = -1.0 / 3.0 + t2 / 30.0 - t4 / 840.0 + t6 / 45360.0 -
          t8 / 3991680.0;
    *cb = -1.0 / 12.0 + t2 / 180.0 - t4 / 6720.0 + t6 / 453600.0 -
          t8 / 47900160.0;
  } else {
    double s = sin(th), c = cos(th), h = sin(0.5 * th);
    double omc = 2.0 * h * h; /* 1 - cos(th) without cancellation */
    *a = s / th;
    *b = omc / (th * th);
    *ca = (th * c - s) / (th * th * th);
    *cb = (th * s - 2.0 * omc) / (th * th * th * th);
  }
}

void synth_rodrigues(const double w[3], double R[9])
{
  double th = sqrt(w[0] * w[0] + w[1] * w[1] + w[2] * w[2]);
  double a, b, ca, cb, t2 = th * th;
  int r, c;
  rot_coefs(th, &a, &b, &ca, &cb);
  for (r = 0; r < 3; r++)
    for (c = 0; c < 3; c++)
      R[3 * r + c] = (r == c ? 1.0 - b * t2 : 0.0) + b * w[r] * w[c];
  R[1] -= a * w[2];
  R[2] += a * w[1];
  R[3] += a * w[2];
  R[5] -= a * w[0];
  R[6] -= a * w[1];
  R[7] += a * w[0];
}

static void rotate(const double w[3], const double X[3], double out[3])
{
  double th = sqrt(w[0] * w[0] + w[1] * w[1] + w[2] * w[2]);
  double a, b, ca, cb, wx[3], wd;
  int k;
  rot_coefs(th, &a, &b, &ca, &cb);
  wx[0] = w[1] * X[2] - w[2] * X[1];
  wx[1] = w[2] * X[0] - w[0] * X[2];
  wx[2] = w[0] * X[1] - w[1] * X[0];
  wd = w[0] * X[0] + w[1] * X[1] + w[2] * X[2];
  for (k = 0; k < 3; k++)
    out[k] = X[k] + a * wx[k] + b * (w[k] * wd - th * th * X[k]);
}

void synth_proj(const double a[6], const double b[3], double x[2])
{
  double Xc[3];
  rotate(a, b, Xc);
  Xc[0] += a[3];
  Xc[1] += a[4];
  Xc[2] += a[5];
  x[0] = SYNTH_F * Xc[0] / Xc[2] + SYNTH_CX;
  x[1] = SYNTH_F * Xc[1] / Xc[2] + SYNTH_CY;
}

void synth_projac(const double a[6], const double b[3], double A[12],
                  double B[6])
{
  const double *w = a, *X = b;
  double th = sqrt(w[0] * w[0] + w[1] * w[1] + w[2] * w[2]);
  double ra, rb, ca, cb, wx[3], wd, Xc[3], D[9], R[9], P[6], Z;
  double u[3];
  int r, c, k;
  rot_coefs(th, &ra, &rb, &ca, &cb);
  wx[0] = w[1] * X[2] - w[2] * X[1];
  wx[1] = w[2] * X[0] - w[0] * X[2];
  wx[2] = w[0] * X[1] - w[1] * X[0];
  wd = w[0] * X[0] + w[1] * X[1] + w[2] * X[2];
  for (k = 0; k < 3; k++) {
    u[k] = w[k] * wd - th * th * X[k]; /* w (w.X) - theta^2 X */
    Xc[k] = X[k] + ra * wx[k] + rb * u[k] + a[3 + k];
  }
  /* D = ca wx w^T - a [X]x + cb u w^T + b ((w.X) I + w X^T - 2 X w^T) */
  for (r = 0; r < 3; r++)
    for (c = 0; c < 3; c++)
      D[3 * r + c] = ca * wx[r] * w[c] + cb * u[r] * w[c] +
                     rb * ((r == c ? wd : 0.0) + w[r] * X[c] -
                           2.0 * X[r] * w[c]);
  /* -a [X]x, [X]x = [[0,-X2,X1],[X2,0,-X0],[-X1,X0,0]] */
  D[1] += ra * X[2];
  D[2] -= ra * X[1];
  D[3] -= ra * X[2];
  D[5] += ra * X[0];
  D[6] += ra * X[1];
  D[7] -= ra * X[0];
  Z = Xc[2];
  P[0] = SYNTH_F / Z;
  P[1] = 0.0;
  P[2] = -SYNTH_F * Xc[0] / (Z * Z);
  P[3] = 0.0;
  P[4] = SYNTH_F / Z;
  P[5] = -SYNTH_F * Xc[1] / (Z * Z);
  if (A) {
    for (r = 0; r < 2; r++) {
      for (c = 0; c < 3; c++) {
        A[6 * r + c] = P[3 * r] * D[c] + P[3 * r + 1] * D[3 + c] +
                       P[3 * r + 2] * D[6 + c];
        A[6 * r + 3 + c] = P[3 * r + c];
      }
    }
  }
  if (B) {
    synth_rodrigues(w, R);
    for (r = 0; r < 2; r++)
      for (c = 0; c < 3; c++)
        B[3 * r + c] = P[3 * r] * R[c] + P[3 * r + 1] * R[3 + c] +
                       P[3 * r + 2] * R[6 + c];
  }
}

static double fd_step(double v)
{
  double d = SBA_DELTA_SCALE * fabs(v);
  return d > SBA_MIN_DELTA ? d : SBA_MIN_DELTA;
}

void synth_projac_fd(const double a[6], const double b[3], double A[12],
                     double B[6], int central)
{
  double x0[2], x1[2], ap[6], bp[3], d;
  int k;
  synth_proj(a, b, x0);
  if (A) {
    for (k = 0; k < 6; k++) {
      memcpy(ap, a, sizeof ap);
      d = fd_step(a[k]);
      ap[k] = a[k] + d;
      synth_proj(ap, b, x1);
      if (central) {
        ap[k] = a[k] - d;
        synth_proj(ap, b, x0);
      }
      A[k] = (x1[0] - x0[0]) / (central ? 2 * d : d);
      A[6 + k] = (x1[1] - x0[1]) / (central ? 2 * d : d);
    }
  }
  if (B) {
    for (k = 0; k < 3; k++) {
      memcpy(bp, b, sizeof bp);
      d = fd_step(b[k]);
      bp[k] = b[k] + d;
      synth_proj(a, bp, x1);
      if (central) {
        bp[k] = b[k] - d;
        synth_proj(a, bp, x0);
      }
      B[k] = (x1[0] - x0[0]) / (central ? 2 * d : d);
      B[3 + k] = (x1[1] - x0[1]) / (central ? 2 * d : d);
    }
  }
}

int synth_selftest(void)
{
  static const double ths[] = {0.0, 1e-7, 3e-3, 0.0999999, 0.1000001,
                               0.3, 1.2, 2.0, 3.0};
  int nfail = 0, it, k, r, c;
  synth_rng rng;
  synth_rng_seed(&rng, 12345);
  for (it = 0; it < (int)(sizeof ths / sizeof ths[0]); it++) {
    double dir[3], nd, a[6], b[3], A[12], B[6], R[9], x1[2], x2[2];
    double maxerr = 0.0, orth = 0.0;
    for (k = 0; k < 3; k++) dir[k] = synth_sym(&rng);
    nd = sqrt(dir[0] * dir[0] + dir[1] * dir[1] + dir[2] * dir[2]);
    for (k = 0; k < 3; k++) a[k] = ths[it] * dir[k] / nd;
    a[3] = 0.3 * synth_sym(&rng);
    a[4] = 0.3 * synth_sym(&rng);
    a[5] = 6.0 + synth_sym(&rng);
    for (k = 0; k < 3; k++) b[k] = synth_sym(&rng);
    synth_projac(a, b, A, B);
    /* central differences, h = 1e-6 */
    for (k = 0; k < 9; k++) {
      double ap[6], bp[3], h = 1e-6, num[2];
      memcpy(ap, a, sizeof ap);
      memcpy(bp, b, sizeof bp);
      if (k < 6) ap[k] += h; else bp[k - 6] += h;
      synth_proj(ap, bp, x1);
      if (k < 6) ap[k] -= 2 * h; else bp[k - 6] -= 2 * h;
      synth_proj(ap, bp, x2);
      num[0] = (x1[0] - x2[0]) / (2 * h);
      num[1] = (x1[1] - x2[1]) / (2 * h);
      for (r = 0; r < 2; r++) {
        double an = k < 6 ? A[6 * r + k] : B[3 * r + k - 6];
        double e = fabs(an - num[r]) / (1.0 + fabs(num[r]));
        if (e > maxerr) maxerr = e;
      }
    }
    /* R orthonormal with det +1 */
    synth_rodrigues(a, R);
    for (r = 0; r < 3; r++)
      for (c = 0; c < 3; c++) {
        double s = R[r] * R[c] + R[3 + r] * R[3 + c] + R[6 + r] * R[6 + c];
        double e = fabs(s - (r == c ? 1.0 : 0.0));
        if (e > orth) orth = e;
      }
    if (maxerr > 1e-6 || orth > 1e-14) {
      printf("synth_selftest: theta=%g Jacobian error %g, R^T R - I %g\n",
             ths[it], maxerr, orth);
      nfail++;
    }
  }
  /* the series and the closed forms agree at the switch */
  {
    double a1, b1, c1, d1, a2, b2, c2, d2;
    rot_coefs(0.0999999999, &a1, &b1, &c1, &d1);
    rot_coefs(0.1000000001, &a2, &b2, &c2, &d2);
    if (fabs(a1 - a2) > 1e-10 || fabs(b1 - b2) > 1e-10 ||
        fabs(c1 - c2) > 1e-10 || fabs(d1 - d2) > 1e-10) {
      printf("synth_selftest: rotation coefficients discontinuous\n");
      nfail++;
    }
  }
  /* the finite-difference helper is close to the analytic Jacobian */
  {
    double a[6] = {0.1, -0.2, 0.05, 0.2, -0.1, 7.0}, b[3] = {0.5, -0.4, 0.3};
    double A[12], B[6], Af[12], Bf[6], e = 0.0;
    synth_projac(a, b, A, B);
    synth_projac_fd(a, b, Af, Bf, 0);
    for (k = 0; k < 12; k++)
      if (fabs(A[k] - Af[k]) / (1 + fabs(A[k])) > e)
        e = fabs(A[k] - Af[k]) / (1 + fabs(A[k]));
    for (k = 0; k < 6; k++)
      if (fabs(B[k] - Bf[k]) / (1 + fabs(B[k])) > e)
        e = fabs(B[k] - Bf[k]) / (1 + fabs(B[k]));
    if (e > 1e-2) {
      printf("synth_selftest: forward differences off by %g\n", e);
      nfail++;
    }
  }
  return nfail;
}

/* ------------------------------------------------------------------ */
/* scenes */

void synth_default_params(synth_params *sp, int n, int m,
                          unsigned long long seed)
{
  memset(sp, 0, sizeof *sp);
  sp->n = n;
  sp->m = m;
  sp->seed = seed;
  sp->arc = 1.6;
  sp->dist = 8.0;
  sp->box = 1.5;
  sp->vis_prob = 0.6;
  sp->min_views = 3;
  sp->min_pts = 6;
  sp->rot_pert = 0.02;
  sp->tr_pert = 0.1;
  sp->pt_pert = 0.1;
}

void synth_free_scene(synth_scene *sc)
{
  free(sc->vmask);
  free(sc->ptrue);
  free(sc->pstart);
  free(sc->x);
  free(sc->covx);
  free(sc->meas_i);
  free(sc->meas_j);
  memset(sc, 0, sizeof *sc);
}

int synth_make_scene(synth_scene *sc, const synth_params *sp)
{
  int n = sp->n, m = sp->m, i, j, k, cnt, nvis;
  size_t plen = (size_t)m * 6 + (size_t)n * 3;
  synth_rng rng;
  memset(sc, 0, sizeof *sc);
  sc->n = n;
  sc->m = m;
  synth_rng_seed(&rng, sp->seed);
  sc->vmask = calloc((size_t)n * m, 1);
  sc->ptrue = malloc(plen * sizeof(double));
  sc->pstart = malloc(plen * sizeof(double));
  if (!sc->vmask || !sc->ptrue || !sc->pstart) goto fail;
  /* cameras on an arc, looking at the origin */
  for (j = 0; j < m; j++) {
    double psi = m > 1 ? -0.5 * sp->arc + sp->arc * j / (m - 1) : 0.0;
    double *a = sc->ptrue + 6 * j, R[9], C[3];
    a[0] = 0.05 * synth_sym(&rng);
    a[1] = psi;
    a[2] = 0.05 * synth_sym(&rng);
    synth_rodrigues(a, R);
    C[0] = sp->dist * sin(psi);
    C[1] = 0.5 * synth_sym(&rng);
    C[2] = -sp->dist * cos(psi);
    if (sp->one_centre) C[0] = C[1] = 0.0, C[2] = -sp->dist;
    for (k = 0; k < 3; k++)
      a[3 + k] = -(R[3 * k] * C[0] + R[3 * k + 1] * C[1] + R[3 * k + 2] * C[2]);
  }
  for (i = 0; i < n; i++)
    for (k = 0; k < 3; k++)
      sc->ptrue[6 * m + 3 * i + k] = sp->box * synth_sym(&rng);
  /* visibility */
  for (i = 0; i < n; i++) {
    for (j = 0; j < m; j++)
      if (synth_uniform(&rng) < sp->vis_prob || (sp->cam0_all && j == 0) ||
          i < sp->npts_all)
        sc->vmask[i * m + j] = 1;
    for (;;) {
      for (cnt = 0, j = 0; j < m; j++) cnt += sc->vmask[i * m + j] != 0;
      if (cnt >= sp->min_views || cnt >= m) break;
      sc->vmask[i * m + (int)(synth_uniform(&rng) * m)] = 1;
    }
  }
  for (j = 0; j < m; j++) {
    for (;;) {
      for (cnt = 0, i = 0; i < n; i++) cnt += sc->vmask[i * m + j] != 0;
      if (cnt >= sp->min_pts || cnt >= n) break;
      sc->vmask[(int)(synth_uniform(&rng) * n) * m + j] = 1;
    }
  }
  for (nvis = 0, k = 0; k < n * m; k++) nvis += sc->vmask[k] != 0;
  sc->nvis = nvis;
  sc->x = malloc((size_t)nvis * 2 * sizeof(double));
  sc->meas_i = malloc((size_t)nvis * sizeof(int));
  sc->meas_j = malloc((size_t)nvis * sizeof(int));
  if (!sc->x || !sc->meas_i || !sc->meas_j) goto fail;
  if (sp->with_cov) {
    sc->covx = malloc((size_t)nvis * 4 * sizeof(double));
    if (!sc->covx) goto fail;
  }
  for (k = 0, i = 0; i < n; i++) {
    for (j = 0; j < m; j++) {
      double Xc[3], *a = sc->ptrue + 6 * j, *b = sc->ptrue + 6 * m + 3 * i;
      if (!sc->vmask[i * m + j]) continue;
      rotate(a, b, Xc);
      if (Xc[2] + a[5] < 1.0) goto fail; /* behind or too close */
      sc->meas_i[k] = i;
      sc->meas_j[k] = j;
      synth_proj(a, b, sc->x + 2 * k);
      if (sp->noise > 0) {
        sc->x[2 * k] += sp->noise * synth_sym(&rng);
        sc->x[2 * k + 1] += sp->noise * synth_sym(&rng);
      }
      if (sc->covx) {
        double l11 = 0.5 + synth_uniform(&rng), l22 = 0.5 + synth_uniform(&rng);
        double l21 = 0.5 * synth_sym(&rng), *S = sc->covx + 4 * k;
        S[0] = l11 * l11;
        S[1] = S[2] = l11 * l21;
        S[3] = l21 * l21 + l22 * l22;
      }
      k++;
    }
  }
  /* perturbed start */
  memcpy(sc->pstart, sc->ptrue, plen * sizeof(double));
  for (j = 0; j < m; j++) {
    for (k = 0; k < 3; k++) sc->pstart[6 * j + k] += sp->rot_pert * synth_sym(&rng);
    for (k = 3; k < 6; k++) sc->pstart[6 * j + k] += sp->tr_pert * synth_sym(&rng);
  }
  for (k = 6 * m; k < (int)plen; k++) sc->pstart[k] += sp->pt_pert * synth_sym(&rng);
  return 0;
fail:
  synth_free_scene(sc);
  return -1;
}

size_t synth_plen(const synth_scene *sc, int mode)
{
  if (mode == SYNTH_MOT) return (size_t)sc->m * 6;
  if (mode == SYNTH_STR) return (size_t)sc->n * 3;
  return (size_t)sc->m * 6 + (size_t)sc->n * 3;
}

void synth_pvec(const synth_scene *sc, int mode, const double *full,
                double *out)
{
  if (mode == SYNTH_STR)
    memcpy(out, full + 6 * sc->m, (size_t)sc->n * 3 * sizeof(double));
  else
    memcpy(out, full, synth_plen(sc, mode) * sizeof(double));
}

void synth_start(const synth_scene *sc, int mode, int mcon, int ncon,
                 int reset_fixed, double *out)
{
  synth_pvec(sc, mode, sc->pstart, out);
  if (!reset_fixed) return;
  if (mode != SYNTH_STR && mcon > 0)
    memcpy(out, sc->ptrue, (size_t)mcon * 6 * sizeof(double));
  if (mode != SYNTH_MOT && ncon > 0)
    memcpy(out + (mode == SYNTH_MOTSTR ? 6 * sc->m : 0),
           sc->ptrue + 6 * sc->m, (size_t)ncon * 3 * sizeof(double));
}

/* ------------------------------------------------------------------ */
/* callbacks */

void synth_adata_init(synth_adata *ad, const synth_scene *sc, int mode)
{
  memset(ad, 0, sizeof *ad);
  ad->sc = sc;
  ad->mode = mode;
  ad->cams = sc->ptrue;
  ad->pts = sc->ptrue + 6 * sc->m;
}

static int is_good(const synth_adata *ad, const double *v, size_t off,
                   size_t len)
{
  int g;
  for (g = 0; g < ad->ngood; g++)
    if (memcmp(ad->good[g] + off, v, len * sizeof(double)) == 0) return 1;
  return 0;
}

/* the expert callbacks' NaN decision (whole parameter vector) */
static int want_nan(const synth_adata *ad, const double *p)
{
  if (ad->nan_mode == 1) return 1;
  if (ad->nan_mode == 2)
    return !is_good(ad, p, 0, synth_plen(ad->sc, ad->mode));
  return 0;
}

static void verify_idx(synth_adata *ad, const struct sba_crsm *idx)
{
  const synth_scene *sc = ad->sc;
  int i, k, nxt = 0, prevj;
  if (idx->nr != sc->n || idx->nc != sc->m || idx->nnz != sc->nvis ||
      idx->rowptr[0] != 0 || idx->rowptr[sc->n] != sc->nvis) {
    ad->idx_errors++;
    return;
  }
  for (i = 0; i < sc->n; i++) {
    prevj = -1;
    for (k = idx->rowptr[i]; k < idx->rowptr[i + 1]; k++) {
      int j = idx->colidx[k];
      if (j <= prevj || j >= sc->m || !sc->vmask[i * sc->m + j] ||
          idx->val[k] != nxt || sc->meas_i[nxt] != i || sc->meas_j[nxt] != j)
        ad->idx_errors++;
      prevj = j;
      nxt++;
    }
  }
}

static void expert_func(int mode, double *p, struct sba_crsm *idx, double *hx,
                        void *adata)
{
  synth_adata *ad = adata;
  const synth_scene *sc = ad->sc;
  int i, k, nan = want_nan(ad, p);
  ad->nfunc++;
  if (ad->check_idx) verify_idx(ad, idx);
  for (i = 0; i < idx->nr; i++) {
    for (k = idx->rowptr[i]; k < idx->rowptr[i + 1]; k++) {
      int j = idx->colidx[k], v = idx->val[k];
      const double *a = mode == SYNTH_STR ? ad->cams + 6 * j : p + 6 * j;
      const double *b = mode == SYNTH_MOT    ? ad->pts + 3 * i
                        : mode == SYNTH_STR ? p + 3 * i
                                            : p + 6 * sc->m + 3 * i;
      synth_proj(a, b, hx + 2 * v);
      if (nan) hx[2 * v] = hx[2 * v + 1] = ad->use_inf ? HUGE_VAL : NAN;
    }
  }
}

static void expert_fjac(int mode, double *p, struct sba_crsm *idx,
                        double *jac, void *adata)
{
  synth_adata *ad = adata;
  const synth_scene *sc = ad->sc;
  int i, k;
  ad->njac++;
  if (ad->check_idx) verify_idx(ad, idx);
  for (i = 0; i < idx->nr; i++) {
    for (k = idx->rowptr[i]; k < idx->rowptr[i + 1]; k++) {
      int j = idx->colidx[k], v = idx->val[k];
      const double *a = mode == SYNTH_STR ? ad->cams + 6 * j : p + 6 * j;
      const double *b = mode == SYNTH_MOT    ? ad->pts + 3 * i
                        : mode == SYNTH_STR ? p + 3 * i
                                            : p + 6 * sc->m + 3 * i;
      if (mode == SYNTH_MOTSTR) {
        double *blk = jac + 18 * v;
        synth_projac(a, b, blk, blk + 12);
        if (ad->wrong_jac == 1 || (ad->wrong_jac == 2 && i == 0))
          blk[12] = -blk[12];
      } else if (mode == SYNTH_MOT) {
        double *blk = jac + 12 * v;
        synth_projac(a, b, blk, NULL);
        if (ad->wrong_jac == 1 || (ad->wrong_jac == 2 && j == 0))
          blk[1] = -blk[1];
      } else {
        double *blk = jac + 6 * v;
        synth_projac(a, b, NULL, blk);
        if (ad->wrong_jac == 1 || (ad->wrong_jac == 2 && i == 0))
          blk[0] = -blk[0];
      }
    }
  }
}

void synth_func_motstr(double *p, struct sba_crsm *idxij, int *rcidxs,
                       int *rcsubs, double *hx, void *adata)
{
  (void)rcidxs;
  (void)rcsubs;
  expert_func(SYNTH_MOTSTR, p, idxij, hx, adata);
}
void synth_fjac_motstr(double *p, struct sba_crsm *idxij, int *rcidxs,
                       int *rcsubs, double *jac, void *adata)
{
  (void)rcidxs;
  (void)rcsubs;
  expert_fjac(SYNTH_MOTSTR, p, idxij, jac, adata);
}
void synth_func_mot(double *p, struct sba_crsm *idxij, int *rcidxs,
                    int *rcsubs, double *hx, void *adata)
{
  (void)rcidxs;
  (void)rcsubs;
  expert_func(SYNTH_MOT, p, idxij, hx, adata);
}
void synth_fjac_mot(double *p, struct sba_crsm *idxij, int *rcidxs,
                    int *rcsubs, double *jac, void *adata)
{
  (void)rcidxs;
  (void)rcsubs;
  expert_fjac(SYNTH_MOT, p, idxij, jac, adata);
}
void synth_func_str(double *p, struct sba_crsm *idxij, int *rcidxs,
                    int *rcsubs, double *hx, void *adata)
{
  (void)rcidxs;
  (void)rcsubs;
  expert_func(SYNTH_STR, p, idxij, hx, adata);
}
void synth_fjac_str(double *p, struct sba_crsm *idxij, int *rcidxs,
                    int *rcsubs, double *jac, void *adata)
{
  (void)rcidxs;
  (void)rcsubs;
  expert_fjac(SYNTH_STR, p, idxij, jac, adata);
}

/* simple callbacks: NaN mode 2 compares the camera / point at hand */
static int simple_nan(const synth_adata *ad, int j, int i, const double *aj,
                      const double *bi)
{
  int m = ad->sc->m;
  if (ad->nan_mode == 1) return 1;
  if (ad->nan_mode != 2) return 0;
  if (ad->mode == SYNTH_MOTSTR)
    return !is_good(ad, aj, 6 * (size_t)j, 6) ||
           !is_good(ad, bi, 6 * (size_t)m + 3 * (size_t)i, 3);
  if (ad->mode == SYNTH_MOT) return !is_good(ad, aj, 6 * (size_t)j, 6);
  return !is_good(ad, bi, 3 * (size_t)i, 3);
}

void synth_proj_motstr(int j, int i, double *aj, double *bi, double *xij,
                       void *adata)
{
  synth_adata *ad = adata;
  ad->nfunc++;
  synth_proj(aj, bi, xij);
  if (simple_nan(ad, j, i, aj, bi))
    xij[0] = xij[1] = ad->use_inf ? HUGE_VAL : NAN;
}
void synth_projac_motstr(int j, int i, double *aj, double *bi, double *Aij,
                         double *Bij, void *adata)
{
  synth_adata *ad = adata;
  (void)j;
  ad->njac++;
  synth_projac(aj, bi, Aij, Bij);
  if (ad->wrong_jac == 1 || (ad->wrong_jac == 2 && i == 0)) Bij[0] = -Bij[0];
}
void synth_proj_mot(int j, int i, double *aj, double *xij, void *adata)
{
  synth_adata *ad = adata;
  ad->nfunc++;
  synth_proj(aj, ad->pts + 3 * i, xij);
  if (simple_nan(ad, j, i, aj, NULL))
    xij[0] = xij[1] = ad->use_inf ? HUGE_VAL : NAN;
}
void synth_projac_mot(int j, int i, double *aj, double *Aij, void *adata)
{
  synth_adata *ad = adata;
  ad->njac++;
  synth_projac(aj, ad->pts + 3 * i, Aij, NULL);
  if (ad->wrong_jac == 1 || (ad->wrong_jac == 2 && j == 0))
    Aij[1] = -Aij[1];
}
void synth_proj_str(int j, int i, double *bi, double *xij, void *adata)
{
  synth_adata *ad = adata;
  ad->nfunc++;
  synth_proj(ad->cams + 6 * j, bi, xij);
  if (simple_nan(ad, j, i, NULL, bi))
    xij[0] = xij[1] = ad->use_inf ? HUGE_VAL : NAN;
}
void synth_projac_str(int j, int i, double *bi, double *Bij, void *adata)
{
  synth_adata *ad = adata;
  ad->njac++;
  synth_projac(ad->cams + 6 * j, bi, NULL, Bij);
  if (ad->wrong_jac == 1 || (ad->wrong_jac == 2 && i == 0)) Bij[0] = -Bij[0];
}

int synth_run(int mode, int expert, int analytic, const synth_scene *sc,
              int mcon, int ncon, double *p, double *covx, synth_adata *ad,
              int itmax, int verbose, const double *opts, double *info)
{
  int n = sc->n, m = sc->m;
  if (expert) {
    switch (mode) {
    case SYNTH_MOTSTR:
      return sba_motstr_levmar_x(n, ncon, m, mcon, sc->vmask, p, 6, 3, sc->x,
                                 covx, 2, synth_func_motstr,
                                 analytic ? synth_fjac_motstr : NULL, ad,
                                 itmax, verbose, opts, info);
    case SYNTH_MOT:
      return sba_mot_levmar_x(n, m, mcon, sc->vmask, p, 6, sc->x, covx, 2,
                              synth_func_mot, analytic ? synth_fjac_mot : NULL,
                              ad, itmax, verbose, opts, info);
    default:
      return sba_str_levmar_x(n, ncon, m, sc->vmask, p, 3, sc->x, covx, 2,
                              synth_func_str, analytic ? synth_fjac_str : NULL,
                              ad, itmax, verbose, opts, info);
    }
  }
  switch (mode) {
  case SYNTH_MOTSTR:
    return sba_motstr_levmar(n, ncon, m, mcon, sc->vmask, p, 6, 3, sc->x, covx,
                             2, synth_proj_motstr,
                             analytic ? synth_projac_motstr : NULL, ad, itmax,
                             verbose, opts, info);
  case SYNTH_MOT:
    return sba_mot_levmar(n, m, mcon, sc->vmask, p, 6, sc->x, covx, 2,
                          synth_proj_mot, analytic ? synth_projac_mot : NULL,
                          ad, itmax, verbose, opts, info);
  default:
    return sba_str_levmar(n, ncon, m, sc->vmask, p, 3, sc->x, covx, 2,
                          synth_proj_str, analytic ? synth_projac_str : NULL,
                          ad, itmax, verbose, opts, info);
  }
}

/* ------------------------------------------------------------------ */
/* dense computations */

static void meas_params(const synth_scene *sc, int mode, const double *p,
                        const synth_adata *ad, int k, const double **a,
                        const double **b)
{
  int i = sc->meas_i[k], j = sc->meas_j[k];
  *a = mode == SYNTH_STR ? ad->cams + 6 * j : p + 6 * j;
  *b = mode == SYNTH_MOT    ? ad->pts + 3 * i
       : mode == SYNTH_STR ? p + 3 * i
                           : p + 6 * sc->m + 3 * i;
}

/* W = Sigma^-1 for a 2x2 covariance, long double */
static void weight2(const double *S, long double W[4])
{
  if (!S) {
    W[0] = W[3] = 1.0L;
    W[1] = W[2] = 0.0L;
  } else {
    long double det = (long double)S[0] * S[3] - (long double)S[1] * S[2];
    W[0] = S[3] / det;
    W[3] = S[0] / det;
    W[1] = -(long double)S[1] / det;
    W[2] = -(long double)S[2] / det;
  }
}

double synth_weighted_error(const synth_scene *sc, int mode, const double *p,
                            const double *covx, const synth_adata *ad)
{
  long double sum = 0.0L, W[4];
  int k;
  for (k = 0; k < sc->nvis; k++) {
    const double *a, *b;
    double hx[2];
    long double e0, e1;
    meas_params(sc, mode, p, ad, k, &a, &b);
    synth_proj(a, b, hx);
    e0 = (long double)sc->x[2 * k] - hx[0];
    e1 = (long double)sc->x[2 * k + 1] - hx[1];
    weight2(covx ? covx + 4 * k : NULL, W);
    sum += e0 * (W[0] * e0 + W[1] * e1) + e1 * (W[2] * e0 + W[3] * e1);
  }
  return (double)sum;
}

int synth_dense_lm_step(const synth_scene *sc, int mode, int mcon, int ncon,
                        const double *covx, const synth_adata *ad,
                        const double *p0, double tau, int fd, double *p1,
                        double *err0, double *dp2, double *mu)
{
  int n = sc->n, m = sc->m, nf = 0, i, j, k, r, c, q;
  int *camcol = malloc((size_t)m * sizeof(int));
  int *ptcol = malloc((size_t)n * sizeof(int));
  int *colp = NULL; /* index into p of each free column */
  long double *H = NULL, *g = NULL, maxd = 0.0L, err = 0.0L, s;
  size_t poff = mode == SYNTH_MOTSTR ? 6 * (size_t)m : 0;
  int ret = -1;
  if (!camcol || !ptcol) goto done;
  for (j = 0; j < m; j++) {
    camcol[j] = (mode != SYNTH_STR && j >= mcon) ? nf : -1;
    if (camcol[j] >= 0) nf += 6;
  }
  for (i = 0; i < n; i++) {
    ptcol[i] = (mode != SYNTH_MOT && i >= ncon) ? nf : -1;
    if (ptcol[i] >= 0) nf += 3;
  }
  colp = malloc((size_t)(nf > 0 ? nf : 1) * sizeof(int));
  H = calloc((size_t)nf * nf + 1, sizeof(long double));
  g = calloc((size_t)nf + 1, sizeof(long double));
  if (!colp || !H || !g) goto done;
  for (j = 0; j < m; j++)
    if (camcol[j] >= 0)
      for (c = 0; c < 6; c++) colp[camcol[j] + c] = 6 * j + c;
  for (i = 0; i < n; i++)
    if (ptcol[i] >= 0)
      for (c = 0; c < 3; c++) colp[ptcol[i] + c] = (int)poff + 3 * i + c;

  for (k = 0; k < sc->nvis; k++) {
    const double *a, *b;
    double hx[2], A[12], B[6];
    long double W[4], e[2], Jr[2][9], WJ[2][9], We[2];
    int cols[9], nc = 0;
    i = sc->meas_i[k];
    j = sc->meas_j[k];
    meas_params(sc, mode, p0, ad, k, &a, &b);
    synth_proj(a, b, hx);
    if (fd) synth_projac_fd(a, b, A, B, fd == 2);
    else synth_projac(a, b, A, B);
    e[0] = (long double)sc->x[2 * k] - hx[0];
    e[1] = (long double)sc->x[2 * k + 1] - hx[1];
    weight2(covx ? covx + 4 * k : NULL, W);
    if (camcol[j] >= 0)
      for (c = 0; c < 6; c++) {
        cols[nc] = camcol[j] + c;
        Jr[0][nc] = A[c];
        Jr[1][nc] = A[6 + c];
        nc++;
      }
    if (ptcol[i] >= 0)
      for (c = 0; c < 3; c++) {
        cols[nc] = ptcol[i] + c;
        Jr[0][nc] = B[c];
        Jr[1][nc] = B[3 + c];
        nc++;
      }
    We[0] = W[0] * e[0] + W[1] * e[1];
    We[1] = W[2] * e[0] + W[3] * e[1];
    err += e[0] * We[0] + e[1] * We[1];
    for (c = 0; c < nc; c++) {
      WJ[0][c] = W[0] * Jr[0][c] + W[1] * Jr[1][c];
      WJ[1][c] = W[2] * Jr[0][c] + W[3] * Jr[1][c];
      g[cols[c]] += Jr[0][c] * We[0] + Jr[1][c] * We[1];
    }
    for (r = 0; r < nc; r++)
      for (c = 0; c < nc; c++)
        H[(size_t)cols[r] * nf + cols[c]] +=
            Jr[0][r] * WJ[0][c] + Jr[1][r] * WJ[1][c];
  }
  for (q = 0; q < nf; q++)
    if (H[(size_t)q * nf + q] > maxd) maxd = H[(size_t)q * nf + q];
  *mu = (double)(tau * maxd);
  for (q = 0; q < nf; q++) H[(size_t)q * nf + q] += tau * maxd;
  /* Cholesky H = L L^T in place (lower triangle) */
  for (c = 0; c < nf; c++) {
    s = H[(size_t)c * nf + c];
    for (q = 0; q < c; q++) s -= H[(size_t)c * nf + q] * H[(size_t)c * nf + q];
    if (!(s > 0.0L)) goto done;
    H[(size_t)c * nf + c] = sqrtl(s);
    for (r = c + 1; r < nf; r++) {
      s = H[(size_t)r * nf + c];
      for (q = 0; q < c; q++) s -= H[(size_t)r * nf + q] * H[(size_t)c * nf + q];
      H[(size_t)r * nf + c] = s / H[(size_t)c * nf + c];
    }
  }
  for (r = 0; r < nf; r++) { /* L y = g */
    s = g[r];
    for (q = 0; q < r; q++) s -= H[(size_t)r * nf + q] * g[q];
    g[r] = s / H[(size_t)r * nf + r];
  }
  for (r = nf - 1; r >= 0; r--) { /* L^T dp = y */
    s = g[r];
    for (q = r + 1; q < nf; q++) s -= H[(size_t)q * nf + r] * g[q];
    g[r] = s / H[(size_t)r * nf + r];
  }
  memcpy(p1, p0, synth_plen(sc, mode) * sizeof(double));
  s = 0.0L;
  for (q = 0; q < nf; q++) {
    p1[colp[q]] = (double)(p0[colp[q]] + g[q]);
    s += g[q] * g[q];
  }
  *dp2 = (double)s;
  *err0 = (double)err;
  ret = 0;
done:
  free(camcol);
  free(ptcol);
  free(colp);
  free(H);
  free(g);
  return ret;
}

double synth_grad_inf(const synth_scene *sc, int mode, int mcon, int ncon,
                      const double *covx, const synth_adata *ad,
                      const double *p)
{
  size_t plen = synth_plen(sc, mode), poff = mode == SYNTH_MOTSTR ? 6 * (size_t)sc->m : 0;
  long double *g = calloc(plen + 1, sizeof(long double)), W[4], We[2], mx = 0.0L;
  int k, c;
  if (!g) return -1.0;
  for (k = 0; k < sc->nvis; k++) {
    const double *a, *b;
    double hx[2], A[12], B[6];
    int i = sc->meas_i[k], j = sc->meas_j[k];
    long double e0, e1;
    meas_params(sc, mode, p, ad, k, &a, &b);
    synth_proj(a, b, hx);
    synth_projac(a, b, A, B);
    e0 = (long double)sc->x[2 * k] - hx[0];
    e1 = (long double)sc->x[2 * k + 1] - hx[1];
    weight2(covx ? covx + 4 * k : NULL, W);
    We[0] = W[0] * e0 + W[1] * e1;
    We[1] = W[2] * e0 + W[3] * e1;
    if (mode != SYNTH_STR && j >= mcon)
      for (c = 0; c < 6; c++)
        g[6 * (size_t)j + c] += A[c] * We[0] + A[6 + c] * We[1];
    if (mode != SYNTH_MOT && i >= ncon)
      for (c = 0; c < 3; c++)
        g[poff + 3 * (size_t)i + c] += B[c] * We[0] + B[3 + c] * We[1];
  }
  for (k = 0; k < (int)plen; k++)
    if (fabsl(g[k]) > mx) mx = fabsl(g[k]);
  free(g);
  return (double)mx;
}

double synth_dist(const double *a, const double *b, size_t len)
{
  long double s = 0.0L;
  size_t k;
  for (k = 0; k < len; k++)
    s += ((long double)a[k] - b[k]) * ((long double)a[k] - b[k]);
  return (double)sqrtl(s);
}

double synth_norm(const double *a, size_t len)
{
  long double s = 0.0L;
  size_t k;
  for (k = 0; k < len; k++) s += (long double)a[k] * a[k];
  return (double)sqrtl(s);
}

int synth_build_idxij(const synth_scene *sc, struct sba_crsm *idx)
{
  int i, k;
  sba_crsm_alloc(idx, sc->n, sc->m, sc->nvis);
  if (!idx->val || !idx->colidx || !idx->rowptr) return -1;
  for (k = 0, i = 0; i < sc->n; i++) {
    idx->rowptr[i] = k;
    while (k < sc->nvis && sc->meas_i[k] == i) {
      idx->colidx[k] = sc->meas_j[k];
      idx->val[k] = k;
      k++;
    }
  }
  idx->rowptr[sc->n] = k;
  return 0;
}

double synth_systems_per_solve(const synth_scene *sc, int mode, int mcon,
                               int ncon)
{
  return mode == SYNTH_MOT   ? (double)(sc->m - mcon)
         : mode == SYNTH_STR ? (double)(sc->n - ncon)
                             : 1.0;
}
