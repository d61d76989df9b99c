/*
 * test_covariance.c: sba_covariance() against an independent dense
 * computation.  For a synthetic scene the test builds the whole Jacobian
 * from the analytic projection derivatives (synth_projac), forms
 * H = J^T Sigma^-1 J over the free parameters and inverts it by its
 * eigendecomposition (LAPACK dsyev): the plain inverse when the gauge is
 * fixed by held cameras, the pseudo-inverse (the 7 eigenvalues of the
 * similarity dropped) when it is free.  Every camera block, point block
 * and some camera-point cross blocks must agree, for the dense and the
 * selected (sparse) inverse, with and without measurement covariances,
 * with the null space given (the test's own eigenvectors) and found
 * numerically, and with one camera held and the similarity's null space
 * given (one dimension, the scale about that camera, remains), and with
 * the inner constraints on the cameras only (the pseudo-inverse projected
 * obliquely along the null space, P C P^T).  The quality control's
 * statistic of each measurement must equal r^T (Sigma - J_k C J_k^T)^-1 r
 * computed from the dense C, its chi-square quantiles known values.
 * Every block symmetric and positive semidefinite.  Also: the result is
 * the same bytes on one and two threads; a singular problem (free gauge,
 * none given), a wrong null space and each bad covariance option are
 * refused with a message naming it.
 *
 * Copyright (c) 2026 The sba developers.  BSD-2-Clause, see LICENSE.
 */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "sba_covariance.h"
#include "synth_scene.h"

void dsyev_(const char *jobz, const char *uplo, const int *n, double *a,
            const int *lda, double *w, double *work, const int *lwork,
            int *info, size_t, size_t);

#define CNP SYNTH_CNP
#define PNP SYNTH_PNP

static synth_scene sc;
static synth_adata ad;
static int nparams;

/* the dense H over all parameters (fixed ones included) at p */
static void dense_h(const double *p, int with_cov, double *H)
{
  const int np = nparams;
  int k, r, c;
  memset(H, 0, (size_t)np * np * sizeof(double));
  for (k = 0; k < sc.nvis; ++k) {
    const int i = sc.meas_i[k], j = sc.meas_j[k];
    double A[12], B[6], J[2][CNP + PNP], Wt[4] = {1, 0, 0, 1};
    int idx[CNP + PNP];
    synth_projac(p + j * CNP, p + sc.m * CNP + i * PNP, A, B);
    for (r = 0; r < 2; ++r) {
      for (c = 0; c < CNP; ++c) J[r][c] = A[r * CNP + c];
      for (c = 0; c < PNP; ++c) J[r][CNP + c] = B[r * PNP + c];
    }
    for (c = 0; c < CNP; ++c) idx[c] = j * CNP + c;
    for (c = 0; c < PNP; ++c) idx[CNP + c] = sc.m * CNP + i * PNP + c;
    if (with_cov) { /* Sigma^-1 of the 2x2 */
      const double *S = sc.covx + 4 * k;
      const double det = S[0] * S[3] - S[1] * S[2];
      Wt[0] = S[3] / det, Wt[1] = -S[1] / det;
      Wt[2] = -S[2] / det, Wt[3] = S[0] / det;
    }
    for (r = 0; r < CNP + PNP; ++r)
      for (c = 0; c < CNP + PNP; ++c) {
        double v = 0.0;
        int s, t;
        for (s = 0; s < 2; ++s)
          for (t = 0; t < 2; ++t) v += J[s][r] * Wt[s * 2 + t] * J[t][c];
        H[(size_t)idx[r] * np + idx[c]] += v;
      }
  }
}

/* C := the (pseudo-)inverse of H restricted to the free parameters (zero
   elsewhere), dropping the `drop` smallest eigenvalues; the null vectors
   (of length np) into N when not NULL.  Returns the smallest kept
   eigenvalue over the largest. */
static double dense_inverse(const double *H, const char *freep, int drop,
                            double *C, double *N)
{
  const int np = nparams;
  int nf = 0, a, b, s, info = 0, lwork = -1;
  int *map = malloc(np * sizeof(int));
  double *A, *w, wq, *work, ratio;
  for (a = 0; a < np; ++a)
    if (freep[a]) map[nf++] = a;
  A = malloc((size_t)nf * nf * sizeof(double));
  w = malloc(nf * sizeof(double));
  for (a = 0; a < nf; ++a)
    for (b = 0; b < nf; ++b) A[a * nf + b] = H[(size_t)map[a] * np + map[b]];
  dsyev_("V", "L", &nf, A, &nf, w, &wq, &lwork, &info, 1, 1);
  lwork = (int)wq;
  work = malloc(lwork * sizeof(double));
  dsyev_("V", "L", &nf, A, &nf, w, work, &lwork, &info, 1, 1);
  CHECK(info == 0, "dsyev info %d", info);
  memset(C, 0, (size_t)np * np * sizeof(double));
  for (s = drop; s < nf; ++s)
    for (a = 0; a < nf; ++a)
      for (b = 0; b < nf; ++b)
        C[(size_t)map[a] * np + map[b]] +=
            A[s * nf + a] * A[s * nf + b] / w[s];
  if (N) {
    memset(N, 0, (size_t)drop * np * sizeof(double));
    for (s = 0; s < drop; ++s)
      for (a = 0; a < nf; ++a) N[(size_t)s * np + map[a]] = A[s * nf + a];
  }
  ratio = w[drop] / w[nf - 1];
  free(map);
  free(A);
  free(w);
  free(work);
  return ratio;
}

static void problem(struct sba_problem *pr, int with_cov)
{
  memset(pr, 0, sizeof *pr);
  pr->n = sc.n, pr->m = sc.m;
  pr->cnp = CNP, pr->pnp = PNP, pr->mnp = 2;
  pr->vmask = sc.vmask;
  pr->x = sc.x;
  pr->covx = with_cov ? sc.covx : NULL;
  pr->func = synth_func_motstr;
  pr->fjac = synth_fjac_motstr;
  pr->adata = &ad;
}

/* the largest |a - b| over |b|'s largest entry, over a block */
static double blk_err(const double *got, const double *C, int r0, int c0,
                      int nr, int nc, double scale)
{
  double e = 0.0;
  int a, b;
  for (a = 0; a < nr; ++a)
    for (b = 0; b < nc; ++b) {
      const double d = fabs(got[a * nc + b] -
                            C[(size_t)(r0 + a) * nparams + c0 + b]);
      if (d > e) e = d;
    }
  return e / scale;
}

/* a block's scale: the largest diagonal entry of C among its rows and
   columns' parameters */
static double blk_scale(const double *C, int r0, int nr, int c0, int nc)
{
  double s = 0.0;
  int a;
  for (a = 0; a < nr; ++a)
    if (C[(size_t)(r0 + a) * (nparams + 1)] > s)
      s = C[(size_t)(r0 + a) * (nparams + 1)];
  for (a = 0; a < nc; ++a)
    if (C[(size_t)(c0 + a) * (nparams + 1)] > s)
      s = C[(size_t)(c0 + a) * (nparams + 1)];
  return s > 0.0 ? s : 1.0;
}

/* statistic of measurement k from the dense C: r^T (Sigma - J C J^T)^-1 r */
static double dense_stat(const double *p, const double *C, int with_cov,
                         int k)
{
  const int i = sc.meas_i[k], j = sc.meas_j[k];
  double A[12], B[6], J[2][CNP + PNP], x[2], r[2], M[4], det;
  int idx[CNP + PNP], a, b, s, t;
  synth_projac(p + j * CNP, p + sc.m * CNP + i * PNP, A, B);
  synth_proj(p + j * CNP, p + sc.m * CNP + i * PNP, x);
  r[0] = sc.x[2 * k] - x[0], r[1] = sc.x[2 * k + 1] - x[1];
  for (a = 0; a < 2; ++a) {
    for (b = 0; b < CNP; ++b) J[a][b] = A[a * CNP + b];
    for (b = 0; b < PNP; ++b) J[a][CNP + b] = B[a * PNP + b];
  }
  for (b = 0; b < CNP; ++b) idx[b] = j * CNP + b;
  for (b = 0; b < PNP; ++b) idx[CNP + b] = sc.m * CNP + i * PNP + b;
  for (a = 0; a < 2; ++a)
    for (b = 0; b < 2; ++b) {
      double v = with_cov ? sc.covx[4 * k + a * 2 + b] : (a == b);
      for (s = 0; s < CNP + PNP; ++s)
        for (t = 0; t < CNP + PNP; ++t)
          v -= J[a][s] * C[(size_t)idx[s] * nparams + idx[t]] * J[b][t];
      M[a * 2 + b] = v;
    }
  det = M[0] * M[3] - M[1] * M[2];
  return (r[0] * (M[3] * r[0] - M[1] * r[1]) +
          r[1] * (-M[2] * r[0] + M[0] * r[1])) /
         det;
}

/* C := P C P^T, P = I - N (N^T M N)^-1 N^T M, M the cameras' parameters:
   the covariance of the solution with the inner constraints on the
   cameras only, from the pseudo-inverse C (any generalized inverse gives
   the same) */
static void camera_metric(double *C, const double *N)
{
  const int np = nparams, mc = sc.m * CNP;
  double G[49], Gi[49], *P = malloc((size_t)np * np * sizeof(double));
  double *T = malloc((size_t)np * np * sizeof(double));
  int a, b, s, t, r;
  for (a = 0; a < 7; ++a) /* N^T M N */
    for (b = 0; b < 7; ++b) {
      double d = 0.0;
      for (r = 0; r < mc; ++r) d += N[a * np + r] * N[b * np + r];
      G[a * 7 + b] = d;
    }
  for (a = 0; a < 49; ++a) Gi[a] = (a % 8 == 0); /* Gauss-Jordan */
  for (a = 0; a < 7; ++a) {
    const double piv = G[a * 7 + a];
    for (b = 0; b < 7; ++b) G[a * 7 + b] /= piv, Gi[a * 7 + b] /= piv;
    for (s = 0; s < 7; ++s)
      if (s != a) {
        const double f = G[s * 7 + a];
        for (b = 0; b < 7; ++b)
          G[s * 7 + b] -= f * G[a * 7 + b], Gi[s * 7 + b] -= f * Gi[a * 7 + b];
      }
  }
  for (r = 0; r < np; ++r) /* P = I - N Gi N^T M */
    for (t = 0; t < np; ++t) {
      double d = 0.0;
      if (t < mc)
        for (a = 0; a < 7; ++a)
          for (b = 0; b < 7; ++b)
            d += N[a * np + r] * Gi[a * 7 + b] * N[b * np + t];
      P[(size_t)r * np + t] = (r == t) - d;
    }
  for (r = 0; r < np; ++r) /* T = P C */
    for (t = 0; t < np; ++t) {
      double d = 0.0;
      for (s = 0; s < np; ++s) d += P[(size_t)r * np + s] * C[(size_t)s * np + t];
      T[(size_t)r * np + t] = d;
    }
  for (r = 0; r < np; ++r) /* C = T P^T */
    for (t = 0; t < np; ++t) {
      double d = 0.0;
      for (s = 0; s < np; ++s) d += T[(size_t)r * np + s] * P[(size_t)t * np + s];
      C[(size_t)r * np + t] = d;
    }
  free(P);
  free(T);
}

/* one configuration: gauge (0 fixed by cameras 0 and 1, 1 null space
   given, 2 numeric, 3 camera 0 held and the null space given, 4 the null
   space given with the cameras' metric), method, covariances */
static void one_case(const double *p, int gauge, int method, int with_cov)
{
  const int np = nparams;
  struct sba_problem pr;
  struct sba_options o;
  struct sba_cov_options co;
  struct sba_covariance cov;
  double *H = malloc((size_t)np * np * sizeof(double));
  double *C = malloc((size_t)np * np * sizeof(double));
  double *N = malloc((size_t)7 * np * sizeof(double));
  char *freep = malloc(np), *camfix = calloc(sc.m, 1), tag[96];
  int crc[4] = {2, 3, 4, 2}, crp[4] = {0, 5, 17, 29};
  double worst = 0.0, ratio, sworst = 0.0;
  int a, j, i, k, ret;

  sprintf(tag, "gauge %d method %d cov %d", gauge, method, with_cov);
  problem(&pr, with_cov);
  sba_options_default(&o);
  sba_cov_options_default(&co);
  for (a = 0; a < np; ++a) freep[a] = 1;
  dense_h(p, with_cov, H);
  dense_inverse(H, freep, 7, C, N); /* the similarity's null space */
  if (gauge == 0 || gauge == 3) { /* two cameras held, or one */
    camfix[0] = 1, camfix[1] = gauge == 0;
    for (a = 0; a < (gauge == 0 ? 2 : 1) * CNP; ++a) freep[a] = 0;
    o.cam_fixed = camfix;
  }
  /* gauge 3: camera 0 held leaves a scale about it free */
  ratio = dense_inverse(H, freep, gauge == 0 ? 0 : gauge == 3 ? 1 : 7, C,
                        NULL);
  CHECK(ratio > 1e-14, "%s: the dense test problem is ill-posed (%g)", tag,
        ratio);
  co.method = method;
  co.gauge = gauge == 0 ? SBA_GAUGE_FIXED
             : gauge == 2 ? SBA_GAUGE_NUMERIC
                          : SBA_GAUGE_NULLSPACE;
  co.gauge_metric = gauge == 4 ? SBA_GAUGE_METRIC_CAMERAS
                               : SBA_GAUGE_METRIC_ALL;
  if (gauge == 4) camera_metric(C, N);
  co.nullspace = N, co.nullity = 7;
  co.cross_cam = crc, co.cross_pt = crp, co.ncross = 4;
  ret = sba_covariance(&pr, p, &o, &co, &cov);
  CHECK(ret == 0, "%s: sba_covariance returned %d", tag, ret);
  if (ret == 0) {
    CHECK(cov.nullity == (gauge == 0 ? 0 : gauge == 3 ? 1 : 7),
          "%s: nullity %d", tag, cov.nullity);
    CHECK(cov.method == (method == SBA_COV_SPARSE ? SBA_COV_SPARSE
                                                   : SBA_COV_DENSE),
          "%s: method %d", tag, cov.method);
    CHECK(cov.ncameras == sc.m && cov.npoints == sc.n, "%s: %d, %d blocks",
          tag, cov.ncameras, cov.npoints);
    CHECK(cov.redundancy == 2L * sc.nvis - (cov.parameters - cov.nullity),
          "%s: redundancy %ld", tag, cov.redundancy);
    for (j = 0; j < sc.m; ++j) {
      const int r0 = j * CNP;
      const double e = blk_err(cov.camera_block + j * CNP * CNP, C, r0, r0,
                               CNP, CNP, blk_scale(C, r0, CNP, r0, CNP));
      if (e > worst) worst = e;
    }
    for (i = 0; i < sc.n; ++i) {
      const int r0 = sc.m * CNP + i * PNP;
      const double e = blk_err(cov.point_block + i * PNP * PNP, C, r0, r0,
                               PNP, PNP, blk_scale(C, r0, PNP, r0, PNP));
      if (e > worst) worst = e;
    }
    for (k = 0; k < 4; ++k) {
      const int r0 = crc[k] * CNP, c0 = sc.m * CNP + crp[k] * PNP;
      const double e = blk_err(cov.cross_block + k * CNP * PNP, C, r0, c0,
                               CNP, PNP, blk_scale(C, r0, CNP, c0, PNP));
      if (e > worst) worst = e;
    }
    CHECK(worst < 1e-7, "%s: blocks differ from the dense inverse by %g",
          tag, worst);
    for (k = 0; k < sc.nvis; ++k) {
      const double t = dense_stat(p, C, with_cov, k);
      const double e = fabs(cov.statistic[k] - t) / (fabs(t) + 1e-3);
      if (!(e <= sworst)) sworst = isnan(e) ? HUGE_VAL : e;
    }
    CHECK(sworst < 1e-6, "%s: statistics differ from the dense ones by %g",
          tag, sworst);
    /* positive semidefinite blocks: the smallest eigenvalue of each
       (dsyev) at least -1e-12 of the largest */
    for (j = 0; j < sc.m + sc.n; ++j) {
      const int d = j < sc.m ? CNP : PNP;
      const double *b0 = j < sc.m ? cov.camera_block + j * CNP * CNP
                                  : cov.point_block + (j - sc.m) * PNP * PNP;
      double A[36], w[6], work[64];
      int lw = 64, info = 0;
      memcpy(A, b0, (size_t)d * d * sizeof(double));
      dsyev_("N", "L", &d, A, &d, w, work, &lw, &info, 1, 1);
      if (info || w[0] < -1e-12 * fabs(w[d - 1])) {
        CHECK(0, "%s: block %d is not positive semidefinite (%g, %g)", tag,
              j, w[0], w[d - 1]);
        break;
      }
    }
    /* symmetric blocks */
    for (j = 0; j < sc.m; ++j)
      for (a = 0; a < CNP * CNP; ++a) {
        const double *b = cov.camera_block + j * CNP * CNP;
        if (b[a] != b[(a % CNP) * CNP + a / CNP]) {
          CHECK(0, "%s: camera %d's block is not symmetric", tag, j);
          j = sc.m;
          break;
        }
      }
  }
  sba_covariance_free(&cov);
  free(H);
  free(C);
  free(N);
  free(freep);
  free(camfix);
}

/* one and two threads: the same bytes */
static void threads_case(const double *p)
{
  struct sba_problem pr;
  struct sba_options o;
  struct sba_cov_options co;
  struct sba_covariance c1, c2;
  int r1, r2, method;
  for (method = SBA_COV_DENSE; method <= SBA_COV_SPARSE; ++method) {
    problem(&pr, 1);
    sba_options_default(&o);
    sba_cov_options_default(&co);
    co.gauge = SBA_GAUGE_NUMERIC;
    co.method = method;
    o.nthreads = 1;
    r1 = sba_covariance(&pr, p, &o, &co, &c1);
    o.nthreads = 2;
    r2 = sba_covariance(&pr, p, &o, &co, &c2);
    CHECK(r1 == 0 && r2 == 0, "threads: %d %d", r1, r2);
    if (r1 == 0 && r2 == 0) {
      CHECK(!memcmp(c1.camera_block, c2.camera_block,
                    sizeof(double) * CNP * CNP * sc.m) &&
                !memcmp(c1.point_block, c2.point_block,
                        sizeof(double) * PNP * PNP * sc.n) &&
                !memcmp(c1.statistic, c2.statistic,
                        sizeof(double) * sc.nvis),
            "threads: one and two threads differ");
    }
    sba_covariance_free(&c1);
    sba_covariance_free(&c2);
  }
}

/* a point at nearly infinite depth (its V_i of condition ~1e-16) is
   listed as not determined, its block NaN, and the rest comes out finite
   and close to the covariance without it */
static void far_point(const double *p0)
{
  struct sba_problem pr;
  struct sba_options o;
  struct sba_cov_options co;
  struct sba_covariance cov, ref;
  double *p = malloc(nparams * sizeof(double)), *x = sc.x, d;
  double *xs = malloc(2 * sc.nvis * sizeof(double));
  char camfix[64] = {1, 1};
  int k, a, r1, r2, finite = 1;
  memcpy(p, p0, nparams * sizeof(double));
  memcpy(xs, sc.x, 2 * sc.nvis * sizeof(double));
  problem(&pr, 0);
  sba_options_default(&o);
  o.cam_fixed = camfix;
  sba_cov_options_default(&co);
  r2 = sba_covariance(&pr, p, &o, &co, &ref); /* before */
  d = sqrt(0.01 + 0.04 + 1.0);
  p[sc.m * CNP + 0] = 1e8 * 0.1 / d; /* point 0 far away */
  p[sc.m * CNP + 1] = 1e8 * 0.2 / d;
  p[sc.m * CNP + 2] = 1e8 * 1.0 / d;
  for (k = 0; k < sc.nvis; ++k)
    if (sc.meas_i[k] == 0)
      synth_proj(p + sc.meas_j[k] * CNP, p + sc.m * CNP, x + 2 * k);
  r1 = sba_covariance(&pr, p, &o, &co, &cov);
  CHECK(r1 == 0 && r2 == 0, "far point: %d %d", r1, r2);
  if (r1 == 0 && r2 == 0) {
    CHECK(cov.ndeficient == 1 && cov.deficient[0] == 0,
          "far point: %d deficient, the first %d", cov.ndeficient,
          cov.ndeficient ? cov.deficient[0] : -1);
    CHECK(isnan(cov.point_block[0]), "far point: its block is not NaN");
    for (a = PNP * PNP; a < sc.n * PNP * PNP; ++a)
      finite &= isfinite(cov.point_block[a]);
    for (a = 0; a < sc.m * CNP * CNP; ++a)
      finite &= isfinite(cov.camera_block[a]);
    CHECK(finite, "far point: other blocks not finite");
    /* the other blocks barely change: one point of 30 less */
    CHECK(fabs(cov.camera_block[3 * CNP * CNP] /
                   ref.camera_block[3 * CNP * CNP] - 1.0) < 0.5,
          "far point: camera 3's variance %g against %g",
          cov.camera_block[3 * CNP * CNP], ref.camera_block[3 * CNP * CNP]);
  }
  sba_covariance_free(&cov);
  sba_covariance_free(&ref);
  memcpy(sc.x, xs, 2 * sc.nvis * sizeof(double));
  free(xs);
  free(p);
}

/* a gross outlier (60 px) is flagged by the quality control, without
   and with a robust cost (Cauchy: its weight ~1e-3, tested by its
   deleted residual), and with the robust cost few others are */
static void robust_outlier(const double *p0)
{
  struct sba_problem pr;
  struct sba_options o;
  struct sba_cov_options co;
  struct sba_covariance cov;
  double *p = malloc(nparams * sizeof(double));
  double *xs = malloc(2 * sc.nvis * sizeof(double));
  char camfix[64] = {1, 1};
  int k, bad = -1, robust, r;
  memcpy(xs, sc.x, 2 * sc.nvis * sizeof(double));
  for (k = 0; k < sc.nvis && bad < 0; ++k) { /* a point seen 4+ times */
    int views = 0, q;
    for (q = 0; q < sc.nvis; ++q) views += sc.meas_i[q] == sc.meas_i[k];
    if (views >= 4 && sc.meas_j[k] >= 2) bad = k;
  }
  CHECK(bad >= 0, "robust_outlier: no point seen 4 times");
  if (bad < 0) return;
  sc.x[2 * bad] += 60.0;
  for (robust = 0; robust < 2; ++robust) {
    problem(&pr, 0);
    sba_options_default(&o);
    o.cam_fixed = camfix;
    o.itmax = 200;
    if (robust) o.robust = SBA_ROBUST_CAUCHY, o.robust_scale = 2.0;
    memcpy(p, p0, nparams * sizeof(double));
    CHECK(sba_ext_levmar(&pr, p, &o, NULL) > 0, "robust_outlier: adjust");
    sba_cov_options_default(&co);
    co.points = SBA_COV_NONE;
    r = sba_covariance(&pr, p, &o, &co, &cov);
    CHECK(r == 0, "robust_outlier %d: %d", robust, r);
    if (r == 0) {
      CHECK(cov.outlier[bad] && cov.statistic[bad] > 100.0,
            "robust_outlier %d: the outlier's statistic %g (threshold %g)",
            robust, cov.statistic[bad], cov.threshold);
      /* least squares smears the outlier over its neighbours (17 of
         them flagged here); the robust fit does not */
      CHECK(!robust || cov.noutliers <= 1 + sc.nvis / 50,
            "robust_outlier %d: %ld measurements flagged", robust,
            cov.noutliers);
    }
    sba_covariance_free(&cov);
  }
  memcpy(sc.x, xs, 2 * sc.nvis * sizeof(double));
  free(xs);
  free(p);
}

static char lastmsg[512];
static void grab(int level, const char *text, void *data)
{
  (void)data;
  if (level == SBA_MSG_ERROR) snprintf(lastmsg, sizeof lastmsg, "%s", text);
}

static void refusals(const double *p)
{
  struct sba_problem pr;
  struct sba_options o;
  struct sba_cov_options co;
  struct sba_covariance cov;
  double *N = calloc((size_t)7 * nparams, sizeof(double));
  int ret, a;
  problem(&pr, 0);
  sba_options_default(&o);
  o.message = grab;
  sba_cov_options_default(&co);
  lastmsg[0] = 0;
  ret = sba_covariance(&pr, p, &o, &co, &cov); /* gauge free, not given */
  CHECK(ret == SBA_ERROR && (strstr(lastmsg, "singular") ||
                             strstr(lastmsg, "rank deficient")),
        "free gauge without a null space: %d, \"%s\"", ret, lastmsg);
  CHECK(cov.camera_block == NULL, "a refused call leaves blocks");
  for (a = 0; a < 7; ++a) N[(size_t)a * nparams + a] = 1.0; /* wrong */
  co.gauge = SBA_GAUGE_NULLSPACE, co.nullspace = N, co.nullity = 7;
  lastmsg[0] = 0;
  ret = sba_covariance(&pr, p, &o, &co, &cov);
  CHECK(ret == SBA_ERROR && strstr(lastmsg, "not in the null space"),
        "a wrong null space: %d, \"%s\"", ret, lastmsg);
  co.gauge = SBA_GAUGE_FIXED;
  co.points = SBA_COV_LIST, co.npoint_list = 1, co.point_list = &sc.n;
  lastmsg[0] = 0;
  ret = sba_covariance(&pr, p, &o, &co, &cov);
  CHECK(ret == SBA_ERROR && strstr(lastmsg, "point_list[0]"),
        "a point out of range: %d, \"%s\"", ret, lastmsg);
  { /* each bad covariance option is refused, its message naming it */
    static const struct { int what; const char *name; } bad[] = {
        {0, "outlier_level"}, {1, "max_nullity"}, {2, "max_nullity"},
        {3, "nullity"},       {4, "gauge_metric"}, {5, "method"},
        {6, "variance_factor"}, {7, "ncross"},    {8, "rank_tol"},
        {9, "camera_list"}};
    size_t b;
    for (b = 0; b < sizeof bad / sizeof bad[0]; ++b) {
      sba_cov_options_default(&co);
      switch (bad[b].what) {
      case 0: co.outlier_level = 1e-20; break;
      case 1: co.gauge = SBA_GAUGE_NUMERIC, co.max_nullity = 0; break;
      case 2: co.gauge = SBA_GAUGE_NUMERIC, co.max_nullity = 2000000000; break;
      case 3: co.gauge = SBA_GAUGE_NULLSPACE, co.nullspace = N; break;
      case 4: co.gauge_metric = 5; break;
      case 5: co.method = 9; break;
      case 6: co.variance_factor = 2; break;
      case 7: co.ncross = 3; break;
      case 8: co.rank_tol = 0.0; break;
      default: co.cameras = SBA_COV_LIST, co.ncamera_list = -1; break;
      }
      lastmsg[0] = 0;
      ret = sba_covariance(&pr, p, &o, &co, &cov);
      CHECK(ret == SBA_ERROR && strstr(lastmsg, bad[b].name) &&
                !cov.camera_block,
            "bad option %s: %d, \"%s\"", bad[b].name, ret, lastmsg);
    }
  }
  free(N);
}

static void quantiles(void)
{
  /* reference values from SciPy 1.10's scipy.stats.chi2.ppf */
  const struct { double q, k, x; } t[] = {
      {0.999, 2, 13.815510557964274}, {0.975, 10, 20.483177350807388},
      {0.025, 10, 3.2469727802368413}, {0.5, 1, 0.45493642311957283},
      {0.95, 3, 7.8147279032511765},   {0.001, 2, 0.0020010006671670},
      {0.99, 100, 135.80672317102676}};
  size_t k;
  for (k = 0; k < sizeof t / sizeof t[0]; ++k) {
    const double x = sba_chi2_quantile(t[k].q, t[k].k);
    CHECK(fabs(x - t[k].x) < 1e-9 * t[k].x, "chi2 quantile %g, %g: %.15g "
          "instead of %.15g", t[k].q, t[k].k, x, t[k].x);
  }
  { /* large dof: the normal limit, mean k, variance 2k */
    const double k = 1e6, x = sba_chi2_quantile(0.5, k);
    CHECK(fabs(x - (k - 2.0 / 3.0)) < 0.01, "chi2 median of 1e6: %.6f", x);
  }
  CHECK(isnan(sba_chi2_quantile(1.0, 2)) && isnan(sba_chi2_quantile(0.5, 0)),
        "chi2 quantile outside its domain is not NaN");
}

int main(void)
{
  synth_params sp;
  struct sba_problem pr;
  struct sba_options o;
  double *p;
  int gauge, method, cov;
  synth_begin("test_covariance");
  synth_default_params(&sp, 30, 6, 7);
  sp.noise = 0.5;
  sp.with_cov = 1;
  if (synth_make_scene(&sc, &sp)) {
    printf("test_covariance: cannot make the scene\n");
    return 1;
  }
  synth_adata_init(&ad, &sc, SYNTH_MOTSTR);
  nparams = sc.m * CNP + sc.n * PNP;
  p = malloc(nparams * sizeof(double));
  memcpy(p, sc.pstart, nparams * sizeof(double));
  problem(&pr, 1);
  sba_options_default(&o);
  o.itmax = 200;
  { /* at the optimum, as a user would ask */
    char *camfix = calloc(sc.m, 1);
    camfix[0] = camfix[1] = 1;
    memcpy(p, sc.ptrue, 2 * CNP * sizeof(double));
    o.cam_fixed = camfix;
    CHECK(sba_ext_levmar(&pr, p, &o, NULL) > 0, "the adjustment failed");
    free(camfix);
  }
  for (gauge = 0; gauge < 5; ++gauge)
    for (method = SBA_COV_DENSE; method <= SBA_COV_SPARSE; ++method)
      for (cov = 0; cov < 2; ++cov) one_case(p, gauge, method, cov);
  threads_case(p);
  far_point(p);
  robust_outlier(p);
  refusals(p);
  quantiles();
  free(p);
  synth_free_scene(&sc);
  return synth_finish("test_covariance");
}
