/*
 * test_covariance_shared.c: sba_covariance() with shared parameter blocks
 * (sba_ext.h's ng, gnp, cam_group: intrinsics K = (f, cx, cy) shared by
 * groups of cameras, shared_scene.c) against an independent dense
 * computation.  The test builds the whole Jacobian J of the scene from the
 * model's analytic derivatives, the shared columns C_ij = dx_ij/dK
 * included, forms J^T J over the free parameters and inverts it by its
 * eigendecomposition (LAPACK dsyev): the plain inverse when held cameras
 * fix the gauge, the pseudo-inverse (the similarity's 7 eigenvalues
 * dropped) when it is free, and P C P^T with P the projector along the
 * null space onto the inner constraints on the cameras' and shared
 * parameters.  Every camera, point and shared block, the cross blocks of
 * each camera with its own shared block and some camera-point cross
 * blocks must agree within 1e-7 (relative to the block's scale; 3e-7 with
 * the null space found numerically, whose rounding the projection
 * amplifies on this scene of f's variance 1e10 times a rotation's), for the
 * dense and the selected inverse, with the gauge fixed, given, found
 * numerically, one camera held and the rest of the gauge given, and the
 * cameras' metric; each with and without a held shared block (its blocks
 * zero); the same with the offset model, where each block shifts the
 * points its cameras see (x = proj(a_j, X_i + g_h)): its null space has
 * shared coordinates (13 dimensions: the similarity, which scales the
 * shifts, and each block's shift against its cameras' translations), the
 * test's dense count of the free problem's null space equal to the
 * library's nullity; and motion only (the points known: S = U block diagonal, its
 * border Y and G), the gauge fixed.  The quality control's statistic of
 * each measurement must equal r^T (I - J_k C J_k^T)^-1 r from the dense
 * C, J_k with its C_ij block.
 * One and two threads give the same bytes.  Bad shared options are
 * refused with a message naming them.
 *
 * Copyright (c) 2026 The sba developers.  BSD-2-Clause, see LICENSE.
 */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "sba_covariance.h"
#include "shared_scene.h"

void dsyev_(const char *jobz, const char *uplo, const int *n, double *a,
            const int *lda, double *w, double *work, const int *lwork,
            int *info, size_t, size_t);

static struct shared_setup S;
static int np, mc, goff, mot; /* mot: motion only, the points S.pts */
static int offs;                /* the offset model (model_at) */

/* The model at p of camera j, point i: shared_scene's (K shared), or
   with offs the offset model, x = that of camera j, point X_i + g_h, K the
   fixed one (a group's cameras see the points shifted by its block: the
   shifts trade with the points', a null space with shared coordinates);
   x, and A, B, C when A is not NULL (C zero for a camera of none) */
static void model_at(const double *p, int i, int j, double *x, double *A,
                     double *B, double *C)
{
  static const double none[GNP] = {SYNTH_F, SYNTH_CX, SYNTH_CY};
  const int h = S.group[j];
  const double *X = mot ? S.pts + 3 * i : p + mc + 3 * i;
  int c;
  if (offs) {
    double Xe[3], Bs[6];
    for (c = 0; c < 3; ++c) Xe[c] = X[c] + (h < 0 ? 0.0 : p[goff + h * GNP + c]);
    shared_project(p + 6 * j, Xe, none, x, A, A ? Bs : NULL, A ? C : NULL);
    for (c = 0; A && c < 6; ++c) {
      if (B) B[c] = Bs[c];
      C[c] = h < 0 ? 0.0 : Bs[c];
    }
    return;
  }
  shared_project(p + 6 * j, X, h < 0 ? none : p + goff + h * GNP, x, A, B, C);
  for (c = 0; A && h < 0 && c < 6; ++c) C[c] = 0.0;
}

/* the offset model's callbacks for the library */
static void offs_func(double *p, struct sba_crsm *idx, int *ri, int *rs,
                      double *hx, void *adata)
{
  int i, k;
  (void)ri, (void)rs, (void)adata;
  for (i = 0; i < idx->nr; ++i)
    for (k = idx->rowptr[i]; k < idx->rowptr[i + 1]; ++k)
      model_at(p, i, idx->colidx[k], hx + 2 * idx->val[k], NULL, NULL, NULL);
}

static void offs_fjac(double *p, struct sba_crsm *idx, int *ri, int *rs,
                      double *jac, void *adata)
{
  double x[2];
  int i, k;
  (void)ri, (void)rs, (void)adata;
  for (i = 0; i < idx->nr; ++i)
    for (k = idx->rowptr[i]; k < idx->rowptr[i + 1]; ++k) {
      double *J = jac + 18 * (size_t)idx->val[k];
      model_at(p, i, idx->colidx[k], x, J, J + 12,
               jac + 18 * (size_t)idx->nnz + 6 * (size_t)idx->val[k]);
    }
}

/* the rows of J of a measurement of point i by camera j (2 x np, zero
   outside its blocks) */
static void jrow(const double *p, int i, int j, double *J)
{
  const int h = S.group[j];
  double x[2], A[12], B[6], C[6];
  int r, c;
  model_at(p, i, j, x, A, B, C);
  memset(J, 0, 2 * (size_t)np * sizeof(double));
  for (r = 0; r < 2; ++r) {
    for (c = 0; c < 6; ++c) J[r * np + 6 * j + c] = A[r * 6 + c];
    for (c = 0; c < 3 && !mot; ++c) J[r * np + mc + 3 * i + c] = B[r * 3 + c];
    for (c = 0; h >= 0 && c < GNP; ++c)
      J[r * np + goff + h * GNP + c] = C[r * GNP + c];
  }
}

/* the residual of measurement k */
static void resid(const double *p, int k, int i, int j, double *r)
{
  double x[2];
  model_at(p, i, j, x, NULL, NULL, NULL);
  r[0] = S.x[2 * k] - x[0], r[1] = S.x[2 * k + 1] - x[1];
}

/* H = J^T J over all parameters */
static void dense_h(const double *p, double *H)
{
  double *J = malloc(2 * (size_t)np * sizeof(double));
  int i, k, a, b, r;
  memset(H, 0, (size_t)np * np * sizeof(double));
  for (i = 0; i < S.sc.n; ++i)
    for (k = S.obs_ptr[i]; k < S.obs_ptr[i + 1]; ++k) {
      jrow(p, i, S.obs_cam[k], J);
      for (a = 0; a < np; ++a)
        for (r = 0; r < 2; ++r) {
          const double ja = J[r * np + a];
          if (ja == 0.0) continue;
          for (b = 0; b < np; ++b) H[(size_t)a * np + b] += ja * J[r * np + b];
        }
    }
  free(J);
}

/* in_m(r): parameter r counts in the metric (all, or the cameras' and
   shared ones) */
static int in_m(int r, int cams)
{
  return !cams || r < mc || r >= goff;
}

/* C := P C P^T, P = I - N (N^T M N)^-1 N^T M the projector along the k
   null vectors N onto their inner constraints N^T M dp = 0, M = I on all
   parameters (cams 0: orthogonal) or on the cameras' and shared ones */
static void project_along(double *C, const double *N, int k, int cams)
{
  double G[256], Gi[256], *P = malloc((size_t)np * np * sizeof(double));
  double *T = malloc((size_t)np * np * sizeof(double));
  int a, b, s, t, r;
  for (a = 0; a < k; ++a)
    for (b = 0; b < k; ++b) {
      double d = 0.0;
      for (r = 0; r < np; ++r)
        if (in_m(r, cams)) d += N[a * np + r] * N[b * np + r];
      G[a * k + b] = d;
    }
  for (a = 0; a < k * k; ++a) Gi[a] = (a % (k + 1) == 0); /* Gauss-Jordan */
  for (a = 0; a < k; ++a) {
    const double piv = G[a * k + a];
    for (b = 0; b < k; ++b) G[a * k + b] /= piv, Gi[a * k + b] /= piv;
    for (s = 0; s < k; ++s)
      if (s != a) {
        const double f = G[s * k + a];
        for (b = 0; b < k; ++b)
          G[s * k + b] -= f * G[a * k + b], Gi[s * k + b] -= f * Gi[a * k + b];
      }
  }
  for (r = 0; r < np; ++r)
    for (t = 0; t < np; ++t) {
      double d = 0.0;
      if (in_m(t, cams))
        for (a = 0; a < k; ++a)
          for (b = 0; b < k; ++b)
            d += N[a * np + r] * Gi[a * k + b] * N[b * np + t];
      P[(size_t)r * np + t] = (r == t) - d;
    }
  for (r = 0; r < np; ++r)
    for (t = 0; t < np; ++t) {
      double d = 0.0;
      for (s = 0; s < np; ++s) d += P[(size_t)r * np + s] * C[(size_t)s * np + t];
      T[(size_t)r * np + t] = d;
    }
  for (r = 0; r < np; ++r)
    for (t = 0; t < np; ++t) {
      double d = 0.0;
      for (s = 0; s < np; ++s) d += T[(size_t)r * np + s] * P[(size_t)t * np + s];
      C[(size_t)r * np + t] = d;
    }
  free(P);
  free(T);
}

/* the eigenvalues of the Jacobi-scaled H on the free parameters below
   1e-10: its null space's dimension */
static int scaled_nullity(const double *H, const char *freep)
{
  int nf = 0, a, b, info = 0, lwork = -1, cnt = 0;
  int *map = malloc(np * sizeof(int));
  double *A, *w, *d, wq, *work;
  for (a = 0; a < np; ++a)
    if (freep[a]) map[nf++] = a;
  A = malloc((size_t)nf * nf * sizeof(double));
  w = malloc(nf * sizeof(double));
  d = malloc(nf * sizeof(double));
  for (a = 0; a < nf; ++a) d[a] = 1.0 / sqrt(H[(size_t)map[a] * (np + 1)]);
  for (a = 0; a < nf; ++a)
    for (b = 0; b < nf; ++b)
      A[a * nf + b] = H[(size_t)map[a] * np + map[b]] * d[a] * d[b];
  dsyev_("N", "L", &nf, A, &nf, w, &wq, &lwork, &info, 1, 1);
  lwork = (int)wq;
  work = malloc(lwork * sizeof(double));
  dsyev_("N", "L", &nf, A, &nf, w, work, &lwork, &info, 1, 1);
  for (a = 0; a < nf; ++a) cnt += w[a] < 1e-10;
  free(map);
  free(A);
  free(w);
  free(d);
  free(work);
  return cnt;
}

/* C := the (pseudo-)inverse of H on the free parameters (zero elsewhere),
   with the `drop` smallest eigenvalues of the Jacobi-scaled H, D^-1/2 H
   D^-1/2, dropped (f's variance is ~1e10 times a rotation's: unscaled,
   the null vectors would carry errors of ~1e-6).  G = D^-1/2 (scaled H)^+
   D^-1/2 is a generalized inverse of H, the null vectors N = D^-1/2 v
   (into N when not NULL), and the pseudo-inverse P G P^T with P the
   orthogonal projector onto N's complement.  Returns the smallest kept
   eigenvalue of the scaled H over its largest. */
static double dense_inverse(const double *H, const char *freep, int drop,
                            double *C, double *N)
{
  int nf = 0, a, b, s, info = 0, lwork = -1;
  int *map = malloc(np * sizeof(int));
  double *A, *w, *d, wq, *work, ratio, *Nd;
  for (a = 0; a < np; ++a)
    if (freep[a]) map[nf++] = a;
  A = malloc((size_t)nf * nf * sizeof(double));
  w = malloc(nf * sizeof(double));
  d = malloc(nf * sizeof(double));
  Nd = calloc((size_t)(drop + 1) * np, sizeof(double));
  for (a = 0; a < nf; ++a) d[a] = 1.0 / sqrt(H[(size_t)map[a] * (np + 1)]);
  for (a = 0; a < nf; ++a)
    for (b = 0; b < nf; ++b)
      A[a * nf + b] = H[(size_t)map[a] * np + map[b]] * d[a] * d[b];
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
            d[a] * A[s * nf + a] * A[s * nf + b] * d[b] / w[s];
  for (s = 0; s < drop; ++s)
    for (a = 0; a < nf; ++a) Nd[(size_t)s * np + map[a]] = A[s * nf + a] * d[a];
  if (drop) project_along(C, Nd, drop, 0);
  if (N) memcpy(N, Nd, (size_t)drop * np * sizeof(double));
  ratio = w[drop] / w[nf - 1];
  free(map);
  free(A);
  free(w);
  free(d);
  free(Nd);
  free(work);
  return ratio;
}

/* the largest |got - C| of a block over the block's scale, the largest
   diagonal entry of C among its rows' and columns' parameters */
static double blk_err(const double *got, const double *C, int r0, int nr,
                      int c0, int nc)
{
  double e = 0.0, s = 0.0;
  int a, b;
  for (a = 0; a < nr; ++a)
    if (C[(size_t)(r0 + a) * (np + 1)] > s) s = C[(size_t)(r0 + a) * (np + 1)];
  for (a = 0; a < nc; ++a)
    if (C[(size_t)(c0 + a) * (np + 1)] > s) s = C[(size_t)(c0 + a) * (np + 1)];
  for (a = 0; a < nr; ++a)
    for (b = 0; b < nc; ++b) {
      const double d = fabs(got[a * nc + b] - C[(size_t)(r0 + a) * np + c0 + b]);
      if (!(d <= e)) e = isnan(d) ? HUGE_VAL : d;
    }
  return e / (s > 0.0 ? s : 1.0);
}

/* r^T (I - J_k C J_k^T)^-1 r from the dense C */
static double dense_stat(const double *p, const double *C, int k)
{
  double *J = malloc(2 * (size_t)np * sizeof(double)), M[4], r[2], det;
  int i, a, b, s, t;
  for (i = 0; k >= S.obs_ptr[i + 1]; ++i) {}
  jrow(p, i, S.obs_cam[k], J);
  resid(p, k, i, S.obs_cam[k], r);
  for (a = 0; a < 2; ++a)
    for (b = 0; b < 2; ++b) {
      double v = a == b;
      for (s = 0; s < np; ++s) {
        if (J[a * np + s] == 0.0) continue;
        for (t = 0; t < np; ++t)
          v -= J[a * np + s] * C[(size_t)s * np + t] * J[b * np + t];
      }
      M[a * 2 + b] = v;
    }
  free(J);
  det = M[0] * M[3] - M[1] * M[2];
  return (r[0] * (M[3] * r[0] - M[1] * r[1]) +
          r[1] * (-M[2] * r[0] + M[0] * r[1])) / det;
}

/* gauge: 0 fixed by cameras 0 and 1, 1 null space given (pseudo-inverse),
   2 numeric, 3 camera 0 held and the null space given, 4 the null space
   given with the cameras' metric; method; held: shared block 0 held */
static void one_case(const double *p, int gauge, int method, int held)
{
  struct sba_problem pr;
  struct sba_options o;
  struct sba_cov_options co;
  struct sba_covariance cov;
  const int m = S.sc.m, n = S.sc.n, nvis = S.sc.nvis;
  double *H = malloc((size_t)np * np * sizeof(double));
  double *C = malloc((size_t)np * np * sizeof(double));
  double *N = malloc((size_t)16 * np * sizeof(double));
  double *Nf = malloc((size_t)16 * np * sizeof(double));
  char *freep = malloc(np), *camfix = calloc(m, 1), gfix[8] = {0}, tag[96];
  int crc[4] = {2, 3, 4, 2}, crp[4] = {0, 5, 17, 29};
  /* the gauge's dimension: a similarity (7, the shifts scaled with the
     scene), and with the offset model 3 for each block, its shift against
     its cameras' translations (t_j -= R_j d); what remains with cameras
     or a block held, the dense eigenvalues say (K model: 0, 1, 7) */
  const int full = offs ? 7 + 3 * S.ng : 7;
  int nul;
  double worst = 0.0, sworst = 0.0, ratio, e;
  int a, j, i, k, h, x, ret;

  sprintf(tag, "%sgauge %d method %d held %d", offs ? "offsets, " : "",
          gauge, method, held);
  shared_problem(&S, &pr, 1);
  if (offs) pr.func = offs_func, pr.fjac = offs_fjac;
  sba_options_default(&o);
  sba_cov_options_default(&co);
  for (a = 0; a < np; ++a) freep[a] = 1;
  dense_h(p, H);
  if (!mot) {
    const int k0 = scaled_nullity(H, freep);
    CHECK(k0 == full, "%s: the dense null space has %d dimensions, not %d",
          tag, k0, full);
    dense_inverse(H, freep, full, C, N); /* its vectors */
  }
  if (gauge == 0 || gauge == 3) { /* offsets: two of each block, and m-1 */
    camfix[0] = 1, camfix[1] = gauge == 0;
    camfix[2] = camfix[3] = camfix[m - 1] = offs && gauge == 0;
    for (a = 0; a < 6 * m; ++a) freep[a] = !camfix[a / 6];
    o.cam_fixed = camfix;
  }
  if (held) {
    gfix[0] = 1;
    for (a = 0; a < GNP; ++a) freep[goff + a] = 0;
    o.shared_fixed = gfix;
  }
  nul = mot ? 0 : scaled_nullity(H, freep);
  CHECK(offs ? (gauge != 0 || nul == 0)
             : nul == (gauge == 0 ? 0 : gauge == 3 ? 1 : 7),
        "%s: the dense null space of the free parameters has %d "
        "dimensions", tag, nul);
  ratio = dense_inverse(H, freep, nul, C, Nf);
  CHECK(ratio > 1e-14, "%s: the dense test problem is ill-posed (%g)", tag,
        ratio);
  if (gauge == 4) { /* the cameras' metric; held parameters stay 0 */
    /* the null space of the free problem: N itself where it vanishes on
       the held parameters (the K model: a similarity moves no K), else
       the free problem's own (the offsets) */
    double big = 0.0, held_max = 0.0;
    for (a = 0; a < full * np; ++a) {
      if (fabs(N[a]) > big) big = fabs(N[a]);
      if (!freep[a % np] && fabs(N[a]) > held_max) held_max = fabs(N[a]);
    }
    if (held_max <= 1e-8 * big) project_along(C, N, full, 1);
    else project_along(C, Nf, nul, 1);
    for (a = 0; a < np; ++a)
      for (k = 0; k < np; ++k)
        if (!freep[a] || !freep[k]) C[(size_t)a * np + k] = 0.0;
  }
  co.method = method;
  co.gauge = gauge == 0   ? SBA_GAUGE_FIXED
             : gauge == 2 ? SBA_GAUGE_NUMERIC
                          : SBA_GAUGE_NULLSPACE;
  co.gauge_metric = gauge == 4 ? SBA_GAUGE_METRIC_CAMERAS
                               : SBA_GAUGE_METRIC_ALL;
  co.nullspace = N, co.nullity = full;
  co.cross_cam = crc, co.cross_pt = crp, co.ncross = mot ? 0 : 4;
  ret = sba_covariance(&pr, p, &o, &co, &cov);
  CHECK(ret == 0, "%s: sba_covariance returned %d", tag, ret);
  if (ret == 0) {
    long nfree = 0;
    for (a = 0; a < np; ++a) nfree += freep[a];
    CHECK(cov.nullity == nul, "%s: nullity %d", tag, cov.nullity);
    CHECK(cov.parameters == nfree, "%s: %ld free parameters, not %ld", tag,
          cov.parameters, nfree);
    CHECK(cov.gnp == GNP && cov.nshared == S.ng && cov.shared_block &&
              cov.camera_shared,
          "%s: gnp %d, %d shared blocks", tag, cov.gnp, cov.nshared);
    for (j = 0; j < m; ++j) {
      const int r0 = 6 * j;
      e = blk_err(cov.camera_block + j * 36, C, r0, 6, r0, 6);
      if (e > worst) worst = e;
      if ((h = S.group[j]) >= 0) {
        e = blk_err(cov.camera_shared + j * 6 * GNP, C, r0, 6,
                    goff + h * GNP, GNP);
        if (e > worst) worst = e;
      } else {
        for (a = 0; a < 6 * GNP; ++a)
          CHECK(cov.camera_shared[j * 6 * GNP + a] == 0.0,
                "%s: camera %d of no group has a shared cross block", tag, j);
      }
    }
    for (i = 0; i < n && !mot; ++i) {
      const int r0 = mc + 3 * i;
      e = blk_err(cov.point_block + i * 9, C, r0, 3, r0, 3);
      if (e > worst) worst = e;
    }
    for (x = 0; x < S.ng && cov.shared_block; ++x) {
      const int r0 = goff + cov.shared[x] * GNP;
      e = blk_err(cov.shared_block + x * GNP * GNP, C, r0, GNP, r0, GNP);
      if (e > worst) worst = e;
    }
    for (k = 0; k < 4 && !mot; ++k) {
      e = blk_err(cov.cross_block + k * 18, C, 6 * crc[k], 6,
                  mc + 3 * crp[k], 3);
      if (e > worst) worst = e;
    }
    /* the numeric null space: the eigenvectors of the scaled K, formed
       from the points' elimination in floating point, are good to ~1e-7
       on this scene (f's variance 1e10 times a rotation's) */
    CHECK(worst < (gauge == 2 ? 3e-7 : 1e-7),
          "%s: blocks differ from the dense inverse by %g", tag, worst);
    if (held)
      for (a = 0; a < GNP * GNP; ++a)
        CHECK(cov.shared_block[a] == 0.0, "%s: a held block is not zero",
              tag);
    for (k = 0; k < nvis; ++k) {
      const double t = dense_stat(p, C, k);
      e = fabs(cov.statistic[k] - t) / (fabs(t) + 1e-3);
      if (!(e <= sworst)) sworst = isnan(e) ? HUGE_VAL : e;
    }
    CHECK(sworst < 1e-6, "%s: statistics differ from the dense ones by %g",
          tag, sworst);
    CHECK(cov.redundancy == 2L * nvis - (cov.parameters - cov.nullity),
          "%s: redundancy %ld", tag, cov.redundancy);
  }
  sba_covariance_free(&cov);
  free(H);
  free(C);
  free(N);
  free(Nf);
  free(freep);
  free(camfix);
}

/* one and two threads: the same bytes (blocks, shared blocks, the
   statistics), for both inverses, the numeric gauge */
static void threads_case(const double *p)
{
  struct sba_problem pr;
  struct sba_options o;
  struct sba_cov_options co;
  struct sba_covariance c1, c2;
  const int m = S.sc.m, n = S.sc.n;
  int r1, r2, method;
  for (method = SBA_COV_DENSE; method <= SBA_COV_SPARSE; ++method) {
    shared_problem(&S, &pr, 1);
    sba_options_default(&o);
    sba_cov_options_default(&co);
    co.gauge = SBA_GAUGE_NUMERIC, co.method = method;
    o.nthreads = 1;
    r1 = sba_covariance(&pr, p, &o, &co, &c1);
    o.nthreads = 2;
    r2 = sba_covariance(&pr, p, &o, &co, &c2);
    CHECK(r1 == 0 && r2 == 0, "threads: %d %d", r1, r2);
    if (r1 == 0 && r2 == 0)
      CHECK(!memcmp(c1.camera_block, c2.camera_block, sizeof(double) * 36 * m) &&
                !memcmp(c1.point_block, c2.point_block, sizeof(double) * 9 * n) &&
                !memcmp(c1.shared_block, c2.shared_block,
                        sizeof(double) * GNP * GNP * S.ng) &&
                !memcmp(c1.camera_shared, c2.camera_shared,
                        sizeof(double) * 6 * GNP * m) &&
                !memcmp(c1.statistic, c2.statistic,
                        sizeof(double) * S.sc.nvis),
            "threads: one and two threads differ (method %d)", method);
    sba_covariance_free(&c1);
    sba_covariance_free(&c2);
  }
}

static char lastmsg[512];
static void grab(int level, const char *text, void *data)
{
  (void)data;
  if (level == SBA_MSG_ERROR) snprintf(lastmsg, sizeof lastmsg, "%s", text);
}

/* bad shared options refused with their names; a list of one block; a
   free gauge not given refused (the bordered matrix is singular) */
static void refusals(const double *p)
{
  struct sba_problem pr;
  struct sba_options o;
  struct sba_cov_options co;
  struct sba_covariance cov;
  char *camfix = calloc(S.sc.m, 1);
  int bad = 7, ret, j;
  shared_problem(&S, &pr, 1);
  sba_options_default(&o);
  o.message = grab;
  sba_cov_options_default(&co);
  co.shared = 5;
  lastmsg[0] = 0;
  ret = sba_covariance(&pr, p, &o, &co, &cov);
  CHECK(ret == SBA_ERROR && strstr(lastmsg, "shared = 5") && !cov.shared,
        "shared = 5: %d, \"%s\"", ret, lastmsg);
  co.shared = SBA_COV_LIST, co.shared_list = &bad, co.nshared_list = 1;
  lastmsg[0] = 0;
  ret = sba_covariance(&pr, p, &o, &co, &cov);
  CHECK(ret == SBA_ERROR && strstr(lastmsg, "shared_list[0] = 7"),
        "shared_list: %d, \"%s\"", ret, lastmsg);
  /* a list of one block */
  sba_cov_options_default(&co);
  j = S.ng - 1;
  co.shared = SBA_COV_LIST, co.shared_list = &j, co.nshared_list = 1;
  camfix[0] = camfix[1] = 1;
  o.cam_fixed = camfix;
  ret = sba_covariance(&pr, p, &o, &co, &cov);
  CHECK(ret == 0 && cov.nshared == 1 && cov.shared[0] == S.ng - 1,
        "shared_list of one: %d, %d blocks", ret, cov.nshared);
  sba_covariance_free(&cov);
  /* the gauge free and not given: the bordered matrix is singular */
  o.cam_fixed = NULL;
  lastmsg[0] = 0;
  ret = sba_covariance(&pr, p, &o, NULL, &cov);
  CHECK(ret == SBA_ERROR && (strstr(lastmsg, "singular") ||
                             strstr(lastmsg, "rank deficient")),
        "free gauge with shared blocks: %d, \"%s\"", ret, lastmsg);
  free(camfix);
}

int main(void)
{
  struct sba_problem pr;
  struct sba_options o;
  double *p;
  char *camfix;
  int gauge, method, held, a;
  synth_begin("test_covariance_shared");
  /* 40 points, 8 cameras, two groups and a camera of none */
  if (shared_setup_make(&S, 60, 8, 2, 1, 0, 0.5, 13)) {
    printf("test_covariance_shared: cannot make the scene\n");
    return 1;
  }
  mc = S.sc.m * 6, goff = mc + S.sc.n * 3, np = (int)S.plen;
  p = malloc(np * sizeof(double));
  memcpy(p, S.pstart, np * sizeof(double));
  memcpy(p, S.ptrue, 12 * sizeof(double));
  shared_problem(&S, &pr, 1);
  sba_options_default(&o);
  o.itmax = 200;
  camfix = calloc(S.sc.m, 1);
  camfix[0] = camfix[1] = 1;
  o.cam_fixed = camfix;
  CHECK(sba_ext_levmar(&pr, p, &o, NULL) > 0, "the adjustment failed");
  free(camfix);
  for (gauge = 0; gauge < 5; ++gauge)
    for (method = SBA_COV_DENSE; method <= SBA_COV_SPARSE; ++method)
      for (held = 0; held < 2; ++held) one_case(p, gauge, method, held);
  refusals(p);
  threads_case(p);
  /* the offset model: null vectors with shared coordinates, at p with
     small shifts */
  offs = 1;
  for (a = 0; a < S.ng * GNP; ++a) p[goff + a] = 0.01 * (a + 1);
  for (gauge = 0; gauge < 5; ++gauge)
    for (method = SBA_COV_DENSE; method <= SBA_COV_SPARSE; ++method)
      for (held = 0; held < 2; ++held) one_case(p, gauge, method, held);
  offs = 0;
  free(p);
  shared_setup_free(&S);
  /* motion only: the gauge fixed by the points */
  if (shared_setup_make(&S, 40, 8, 2, 1, 1, 0.5, 17)) {
    printf("test_covariance_shared: cannot make the scene\n");
    return 1;
  }
  mot = 1, mc = S.sc.m * 6, goff = mc, np = (int)S.plen;
  p = malloc(np * sizeof(double));
  memcpy(p, S.pstart, np * sizeof(double));
  shared_problem(&S, &pr, 1);
  sba_options_default(&o);
  o.itmax = 200;
  CHECK(sba_ext_levmar(&pr, p, &o, NULL) > 0, "motion only: adjust");
  for (held = 0; held < 2; ++held) one_case(p, 0, SBA_COV_DENSE, held);
  free(p);
  shared_setup_free(&S);
  return synth_finish("test_covariance_shared");
}
