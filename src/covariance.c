/*
 * covariance.c: sba_covariance(), the covariance of the free parameters
 * through the reduced camera system, with the gauge and the quality
 * control (sba_covariance.h gives the mathematics).
 *
 * The steps:
 *   1. the problem as sba_ext_levmar makes it (front.c), linearized at p
 *      (lm.c): whitened, robustly weighted Jacobian blocks, U_j, V_i;
 *   2. held cameras and points, and camera parameters that no measurement
 *      sees, decoupled (an identity in their place; their blocks are 0);
 *   3. S = U - W V^-1 W^T formed by schur.c with no damping;
 *   4. the gauge: a null space N (given, or the eigenvectors of the
 *      Jacobi-scaled S of eigenvalue ~0), orthonormalized into Q; nullity
 *      camera parameters chosen by QR with column pivoting of the scaled
 *      Q^T, and their diagonal of S doubled (E Lambda E^T, Lambda their
 *      diagonal of J^T J);
 *   5. S factored and inverted (selinv.c: all of S^-1, or on L's pattern);
 *      X = G Q by solves, M = Q^T X;
 *   6. the blocks of G: cameras' Z_jj, points' V_i^-1 + Y_i^T Z Y_i
 *      (Y_ij = W_ij V_i^-1), cross blocks -(S^-1 W_i V_i^-1)_j by solves;
 *      each projected, C_xy = G_xy - Q_x X_y^T - X_x Q_y^T + Q_x M Q_y^T;
 *   7. the variance inflation check, and the quality control per
 *      measurement with its leverage J_ij C J_ij^T.
 * With shared blocks (covariance_border.c) S has the border E, F0 (formed
 * after step 3); the gauge is K's ([S E; E^T F0]), G's solves are
 * bordered, and every block of step 6 gains the border's low-rank term;
 * the shared blocks are F^-1's, and the leverage takes C_ij.
 * The per-point work is independent from point to point and each result
 * is written by one thread: the result does not depend on the threads.
 *
 * Copyright (c) 2026 The sba developers.  BSD-2-Clause, see LICENSE.
 */
#define _POSIX_C_SOURCE 199309L
#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#ifdef _OPENMP
#include <omp.h>
#endif

#include "covariance_state.h"
#include "lapack.h"

#define DENSE_MAX 1500      /* camera parameters of S inverted in full */
#define NULL_CHECK 1e-6     /* ||J v||^2 / v^T D v of a given null vector */

SBA_PUBLIC void sba_cov_options_default(struct sba_cov_options *co)
{
  memset(co, 0, sizeof *co);
  co->cameras = SBA_COV_ALL;
  co->points = SBA_COV_ALL;
  co->gauge = SBA_GAUGE_FIXED;
  co->gauge_metric = SBA_GAUGE_METRIC_CAMERAS;
  co->max_nullity = 16;
  co->null_tol = 1e-10;
  co->rank_tol = 1e-12;
  co->point_tol = 1e-8;
  co->method = SBA_COV_AUTO;
  co->outlier_level = 1e-3;
  co->shared = SBA_COV_ALL;
}

SBA_PUBLIC void sba_covariance_free(struct sba_covariance *cov)
{
  if (!cov) return;
  free(cov->camera);
  free(cov->camera_block);
  free(cov->point);
  free(cov->point_block);
  free(cov->cross_cam);
  free(cov->cross_pt);
  free(cov->cross_block);
  free(cov->normalized);
  free(cov->statistic);
  free(cov->outlier);
  free(cov->dof);
  free(cov->deficient);
  free(cov->shared);
  free(cov->shared_block);
  free(cov->camera_shared);
  memset(cov, 0, sizeof *cov);
}

static double now(void)
{
  struct timespec ts;
  clock_gettime(CLOCK_MONOTONIC, &ts);
  return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

static void cov_free(struct cov *c)
{
  sbai_linear_free(&c->lin);
  if (c->have_sc) sbai_schur_free(&c->sc);
  if (c->have_st) sbai_store_free(&c->st);
  if (c->have_zst) sbai_store_free(&c->zst);
  if (c->have_si) sbai_selinv_free(&c->si);
  free(c->kptr);
  free(c->rows);
  free(c->freep);
  free(c->held);
  free(c->hdiag);
  free(c->Q);
  free(c->X);
  free(c->M);
  free(c->cblk);
  free(c->pblk);
  free(c->E);
  free(c->F0);
  free(c->Xs);
  free(c->XF);
  free(c->Fl);
  free(c->Fi);
  free(c->sblk);
  free(c->csblk);
  sbai_front_close(&c->pb);
}

/* verbose 2: the time of the phase that just ended */
static void phase(struct cov *c, const char *what)
{
  const double t = now();
  sbai_say(&c->pb.log, SBA_MSG_DEBUG, "sba_covariance: %s: %.3f s", what,
           t - c->tphase);
  c->tphase = t;
}

/* a list of n indices of kind ("camera", "point"), each in 0 .. lim-1:
   0 or SBA_ERROR with a message naming the entry */
static int check_list(const struct sbai_log *lg, const char *kind,
                      const int *list, int n, int lim)
{
  const char *noun = strcmp(kind, "shared") ? kind : "shared block";
  int k;
  if (n < 0 || (n && !list)) {
    sbai_error(lg, "%s_list: %d %ss and %s", kind, n, noun,
               list ? "a list" : "no list");
    return SBA_ERROR;
  }
  for (k = 0; k < n; ++k)
    if (list[k] < 0 || list[k] >= lim) {
      sbai_error(lg, "%s_list[%d] = %d is not a %s (0 .. %d)", kind, k,
                 list[k], noun, lim - 1);
      return SBA_ERROR;
    }
  return 0;
}

/* the options of the covariance, checked: 0 or SBA_ERROR with a message */
static int check_cov_options(const struct sbai_log *lg,
                             const struct sba_problem *prob,
                             const struct sba_cov_options *co)
{
  int k;
  if (co->cameras < SBA_COV_NONE || co->cameras > SBA_COV_LIST ||
      co->points < SBA_COV_NONE || co->points > SBA_COV_LIST) {
    sbai_error(lg, "cameras = %d, points = %d: each must be SBA_COV_NONE, "
               "ALL or LIST", co->cameras, co->points);
    return SBA_ERROR;
  }
  if ((co->cameras == SBA_COV_LIST &&
       check_list(lg, "camera", co->camera_list, co->ncamera_list, prob->m)) ||
      (co->points == SBA_COV_LIST &&
       check_list(lg, "point", co->point_list, co->npoint_list, prob->n)))
    return SBA_ERROR;
  if (prob->ng > 0 &&
      (co->shared < SBA_COV_NONE || co->shared > SBA_COV_LIST)) {
    sbai_error(lg, "shared = %d: SBA_COV_NONE, ALL or LIST", co->shared);
    return SBA_ERROR;
  }
  if (prob->ng > 0 && co->shared == SBA_COV_LIST &&
      check_list(lg, "shared", co->shared_list, co->nshared_list, prob->ng))
    return SBA_ERROR;
  if (co->ncross < 0 || (co->ncross && (!co->cross_cam || !co->cross_pt))) {
    sbai_error(lg, "ncross = %d needs cross_cam and cross_pt", co->ncross);
    return SBA_ERROR;
  }
  for (k = 0; k < co->ncross; ++k)
    if (co->cross_cam[k] < 0 || co->cross_cam[k] >= prob->m ||
        co->cross_pt[k] < 0 || co->cross_pt[k] >= prob->n) {
      sbai_error(lg, "cross block %d: camera %d, point %d out of range", k,
                 co->cross_cam[k], co->cross_pt[k]);
      return SBA_ERROR;
    }
  if (co->ncross && (prob->cnp == 0 || prob->pnp == 0)) {
    sbai_error(lg, "cross blocks need cameras and points (cnp, pnp > 0)");
    return SBA_ERROR;
  }
  if (co->variance_factor != 0 && co->variance_factor != 1) {
    sbai_error(lg, "variance_factor = %d: 0 or 1", co->variance_factor);
    return SBA_ERROR;
  }
  if (co->gauge < SBA_GAUGE_FIXED || co->gauge > SBA_GAUGE_NUMERIC) {
    sbai_error(lg, "gauge = %d: SBA_GAUGE_FIXED, NULLSPACE or NUMERIC",
               co->gauge);
    return SBA_ERROR;
  }
  if (co->gauge == SBA_GAUGE_NULLSPACE &&
      (co->nullity < 1 || co->nullity > 1024 || !co->nullspace)) {
    sbai_error(lg, "SBA_GAUGE_NULLSPACE needs nullspace and nullity 1 .. "
               "1024 (nullity = %d)", co->nullity);
    return SBA_ERROR;
  }
  if (co->gauge != SBA_GAUGE_FIXED && (prob->cnp == 0 || prob->pnp == 0)) {
    sbai_error(lg, "a free gauge needs cameras and points (cnp, pnp > 0)");
    return SBA_ERROR;
  }
  if (co->gauge_metric != SBA_GAUGE_METRIC_ALL &&
      co->gauge_metric != SBA_GAUGE_METRIC_CAMERAS) {
    sbai_error(lg, "gauge_metric = %d: SBA_GAUGE_METRIC_ALL or CAMERAS",
               co->gauge_metric);
    return SBA_ERROR;
  }
  if (co->gauge == SBA_GAUGE_NUMERIC &&
      (co->max_nullity < 1 || co->max_nullity > 1024)) {
    sbai_error(lg, "max_nullity = %d: 1 .. 1024", co->max_nullity);
    return SBA_ERROR;
  }
  if (!(co->null_tol > 0.0 && co->null_tol < 1.0) ||
      !(co->rank_tol > 0.0 && co->rank_tol < 1.0) ||
      !(co->point_tol >= 0.0 && co->point_tol < 1.0)) {
    sbai_error(lg, "null_tol = %g, rank_tol = %g, point_tol = %g: each in "
               "(0, 1) (point_tol may be 0)", co->null_tol, co->rank_tol,
               co->point_tol);
    return SBA_ERROR;
  }
  if (co->method < SBA_COV_AUTO || co->method > SBA_COV_SPARSE) {
    sbai_error(lg, "method = %d: SBA_COV_AUTO, DENSE or SPARSE", co->method);
    return SBA_ERROR;
  }
#ifndef SBA_HAVE_CHOLMOD
  if (co->method == SBA_COV_SPARSE) {
    sbai_error(lg, "SBA_COV_SPARSE needs CHOLMOD, which this library was "
               "built without");
    return SBA_ERROR;
  }
#endif
  if (!(co->outlier_level == 0.0 ||
        (co->outlier_level >= 1e-12 && co->outlier_level < 1.0))) {
    sbai_error(lg, "outlier_level = %g: 0 (none), or in [1e-12, 1)",
               co->outlier_level);
    return SBA_ERROR;
  }
  return 0;
}

/* step 2: held and unseen parameters decoupled; freep, hdiag */
static int decouple(struct cov *c)
{
  struct sbai_problem *pb = &c->pb;
  const int cnp = pb->cnp, pnp = pb->pnp;
  const char *cf = c->o->cam_fixed, *pf = c->o->pt_fixed;
  double *U = c->lin.ne.U, *V = c->lin.ne.V;
  int j, i, a;
  c->freep = calloc(c->np + 1, 1);
  c->hdiag = calloc(c->np + 1, sizeof(double));
  c->held = calloc((size_t)pb->n + 1, 1);
  if (!c->freep || !c->hdiag || !c->held) return SBA_ERROR;
  for (a = 0; a < cnp; ++a) { /* parameter a seen by some free camera? */
    int seen = 0;
    for (j = 0; j < pb->m && !seen; ++j)
      seen = !(cf && cf[j]) && U[((size_t)j * cnp + a) * cnp + a] != 0.0;
    for (j = 0; j < pb->m; ++j) {
      double *Uj = U + (size_t)j * cnp * cnp;
      const size_t q = (size_t)j * cnp + a;
      if (cf && cf[j]) {
        int b;
        for (b = 0; b < cnp; ++b) Uj[a * cnp + b] = a == b ? 1.0 : 0.0;
      } else if (!seen) {
        Uj[a * cnp + a] = 1.0; /* its row and column are zero */
      } else if (!(Uj[a * cnp + a] > 0.0)) {
        sbai_error(&pb->log, "camera %d parameter %d has no effect on the "
                   "camera's measurements (while it has on other "
                   "cameras'): its variance is infinite; hold the camera "
                   "fixed", j, a);
        return SBAI_NOT_PD;
      } else {
        c->freep[q] = 1;
        c->hdiag[q] = Uj[a * cnp + a];
      }
    }
  }
  for (i = 0; pnp && i < pb->n; ++i) {
    double *Vi = V + (size_t)i * pnp * pnp;
    for (a = 0; a < pnp; ++a) {
      const size_t q = c->mc + (size_t)i * pnp + a;
      if (pf && pf[i]) {
        int b;
        for (b = 0; b < pnp; ++b) Vi[a * pnp + b] = a == b ? 1.0 : 0.0;
      } else {
        c->freep[q] = 1;
        c->hdiag[q] = Vi[a * pnp + a];
      }
    }
  }
  for (i = 0; i < pb->ng; ++i) /* shared: free where held by none and */
    for (a = 0; a < pb->gnp; ++a) { /* seen (else decoupled in the border) */
      const double d = c->lin.ne.G[((size_t)i * pb->gnp + a) * pb->gnp + a];
      const size_t q = pb->goff + (size_t)i * pb->gnp + a;
      if (!(pb->gfix && pb->gfix[i]) && d > 0.0) {
        c->freep[q] = 1;
        c->hdiag[q] = d;
      }
    }
  return 0;
}

/* the name of parameter q for messages */
static void param_name(const struct cov *c, size_t q, char *buf, size_t len)
{
  if (q < c->mc)
    snprintf(buf, len, "camera %llu parameter %llu",
             (unsigned long long)(q / c->pb.cnp),
             (unsigned long long)(q % c->pb.cnp));
  else if (c->pb.ng && q >= c->pb.goff)
    snprintf(buf, len, "shared block %llu parameter %llu",
             (unsigned long long)((q - c->pb.goff) / c->pb.gnp),
             (unsigned long long)((q - c->pb.goff) % c->pb.gnp));
  else
    snprintf(buf, len, "point %llu parameter %llu",
             (unsigned long long)((q - c->mc) / c->pb.pnp),
             (unsigned long long)((q - c->mc) % c->pb.pnp));
}

/* out[v] = ||J q_v||^2 and ref[v] = sum ||A_ij a_j||^2 + ||B_ij b_i||^2
   + ||C_ij g_h||^2 (the size of its terms, which cancel for a null
   vector) for Q's k
   columns, over the measurements of every point, or of every s-th point
   of a large problem (about 20000 points: each camera sees some, and a
   vector that is not a null vector fails on nearly every measurement) */
static void jq_norms(const struct cov *c, double *out, double *ref)
{
  const struct sbai_problem *pb = &c->pb;
  const int cnp = pb->cnp, pnp = pb->pnp, mnp = pb->mnp, nv = c->k;
  const int step = pb->n > 40000 ? pb->n / 20000 : 1;
  int i, k, r, t, v;
  for (v = 0; v < nv; ++v) out[v] = ref[v] = 0.0;
  for (i = 0; i < pb->n; i += step)
    for (k = pb->idx.rowptr[i]; k < pb->idx.rowptr[i + 1]; ++k) {
      const double *A = JA(c, k), *B = JB(c, k), *C = JC(c, k);
      const int h = sbai_cov_group(c, k), gnp = h < 0 ? 0 : pb->gnp;
      for (v = 0; v < nv; ++v) {
        const double *q = c->Q + (size_t)v * c->np;
        const double *va = q + (size_t)pb->idx.colidx[k] * cnp;
        const double *vb = q + c->mc + (size_t)i * pnp;
        const double *vg = q + pb->goff + (size_t)(h < 0 ? 0 : h) * gnp;
        for (r = 0; r < mnp; ++r) {
          double da = 0.0, db = 0.0, dg = 0.0;
          for (t = 0; t < cnp; ++t) da += A[r * cnp + t] * va[t];
          for (t = 0; t < pnp; ++t) db += B[r * pnp + t] * vb[t];
          for (t = 0; t < gnp; ++t) dg += C[r * gnp + t] * vg[t];
          out[v] += (da + db + dg) * (da + db + dg);
          ref[v] += da * da + db * db + dg * dg;
        }
      }
    }
}

/* parameter q counts in the gauge's metric: every free one, or the free
   cameras' and shared blocks' (SBA_GAUGE_METRIC_CAMERAS) */
static int in_metric(const struct cov *c, size_t q)
{
  return c->freep[q] &&
         (c->co->gauge_metric != SBA_GAUGE_METRIC_CAMERAS || q < c->mc ||
          (c->pb.ng && q >= c->pb.goff));
}

/* Q's columns orthonormal in the gauge's metric (Gram-Schmidt twice),
   zero at held parameters.  0, or column index + 1 of a column dependent
   on the previous ones there */
static int orthonormalize(struct cov *c)
{
  const size_t np = c->np;
  int a, b, pass;
  for (a = 0; a < c->k; ++a) {
    double *qa = c->Q + (size_t)a * np, n0 = 0.0, n1 = 0.0;
    size_t q;
    for (q = 0; q < np; ++q) {
      if (!c->freep[q]) qa[q] = 0.0;
      if (in_metric(c, q)) n0 += qa[q] * qa[q];
    }
    for (pass = 0; pass < 2; ++pass)
      for (b = 0; b < a; ++b) {
        const double *qb = c->Q + (size_t)b * np;
        double d = 0.0;
        for (q = 0; q < np; ++q)
          if (in_metric(c, q)) d += qa[q] * qb[q];
        for (q = 0; q < np; ++q) qa[q] -= d * qb[q];
      }
    for (q = 0; q < np; ++q)
      if (in_metric(c, q)) n1 += qa[q] * qa[q];
    if (!(n1 > 1e-16 * n0) || !(n1 > 0.0)) return a + 1;
    n1 = 1.0 / sqrt(n1);
    for (q = 0; q < np; ++q) qa[q] *= n1;
  }
  return 0;
}

/* the full null vectors from the cameras' part a (and the shared part g)
   of S's (K's) null vectors: b_i = -V_i^-1 (sum_j W_ij^T a_j + Z_i g) */
static void extend_to_points(struct cov *c, double *v)
{
  const struct sbai_problem *pb = &c->pb;
  const int cnp = pb->cnp, pnp = pb->pnp, mnp = pb->mnp;
  int i, k, r, t, u;
  for (i = 0; i < pb->n; ++i) {
    const double *Vi = c->sc.Vinv + (size_t)i * pnp * pnp;
    double w[16], *b = v + c->mc + (size_t)i * pnp;
    for (u = 0; u < pnp; ++u) w[u] = 0.0;
    for (k = pb->idx.rowptr[i]; k < pb->idx.rowptr[i + 1]; ++k) {
      const double *A = JA(c, k), *B = JB(c, k), *C = JC(c, k);
      const double *a = v + (size_t)pb->idx.colidx[k] * cnp;
      const int h = sbai_cov_group(c, k), gnp = h < 0 ? 0 : pb->gnp;
      const double *g = v + pb->goff + (size_t)(h < 0 ? 0 : h) * gnp;
      for (r = 0; r < mnp; ++r) {
        double d = 0.0;
        for (t = 0; t < cnp; ++t) d += A[r * cnp + t] * a[t];
        for (t = 0; t < gnp; ++t) d += C[r * gnp + t] * g[t];
        for (u = 0; u < pnp; ++u) w[u] += B[r * pnp + u] * d;
      }
    }
    for (u = 0; u < pnp; ++u) {
      double d = 0.0;
      for (t = 0; t < pnp; ++t) d += Vi[u * pnp + t] * w[t];
      b[u] = -d;
    }
  }
}

/* The eigenvalues w (increasing) and eigenvectors (into a's columns) of
   the symmetric n x n a (lower triangle, column-major) by LAPACK dsyev,
   its workspace asked for first.  0, -1 when out of memory, or dsyev's
   info. */
static int lapack_eigen(int n, double *a, double *w)
{
  const int lwq = -1;
  double wq = 0.0, *work;
  int info = 0, lwork;
  dsyev_("V", "L", &n, a, &n, w, &wq, &lwq, &info, 1, 1);
  lwork = info == 0 && wq > 0.0 && wq < 1e9 ? (int)wq : 3 * n;
  work = malloc(((size_t)lwork + 1) * sizeof(double));
  if (!work) return -1;
  dsyev_("V", "L", &n, a, &n, w, work, &lwork, &info, 1, 1);
  free(work);
  return info;
}

/* X (n x b, column-major) orthonormal by Gram-Schmidt twice; a column
   that vanishes is replaced by a unit vector.  Returns 0, or the index +
   1 of the first column that vanished */
static int orth_columns(double *X, size_t n, int b)
{
  int a, e, pass, first = 0;
  size_t q;
  for (a = 0; a < b; ++a) {
    double *x = X + (size_t)a * n, nn = 0.0;
    for (pass = 0; pass < 2; ++pass)
      for (e = 0; e < a; ++e) {
        const double *y = X + (size_t)e * n;
        double d = 0.0;
        for (q = 0; q < n; ++q) d += x[q] * y[q];
        for (q = 0; q < n; ++q) x[q] -= d * y[q];
      }
    for (q = 0; q < n; ++q) nn += x[q] * x[q];
    if (!(nn > 0.0)) {
      x[(size_t)a % n] = 1.0;
      nn = 1.0;
      if (!first) first = a + 1;
    }
    nn = 1.0 / sqrt(nn);
    for (q = 0; q < n; ++q) x[q] *= nn;
  }
  return first;
}

/* the numeric null space where S is sparse: subspace iteration with the
   factored Jacobi-scaled S + sigma I (K + sigma I with shared blocks, by
   border_solve), sigma = 10 null_tol, on max_nullity + 4 vectors, then
   Rayleigh-Ritz with the same inverse: Ritz values 1 / (lambda + sigma) */
static int numeric_nullspace_sparse(struct cov *c)
{
  const int nb = c->st.nb, bs = c->st.bs, nc = nb * bs;
  const size_t ns = c->ns, nsd = ns ? ns : 1;
  const int n = nc + (int)ns;
  const int b = c->co->max_nullity + 4 < n ? c->co->max_nullity + 4 : n;
  const double sigma = 10.0 * c->co->null_tol;
  const struct sbai_log *lg = &c->pb.log;
  struct sbai_selinv si;
  double *d = malloc(((size_t)n + 1) * sizeof(double));
  double *X = malloc(((size_t)n * b + 1) * sizeof(double));
  double *Y = malloc(((size_t)n * b + 1) * sizeof(double));
  double *T = malloc(((size_t)b * b + 1) * sizeof(double));
  double *w = malloc(((size_t)b + 1) * sizeof(double));
  double *ya = malloc(((size_t)nc * b + 1) * sizeof(double));
  double *yg = malloc((ns * b + 1) * sizeof(double));
  double *Xp = malloc((ns * nc + 1) * sizeof(double));
  double *Fp = malloc((ns * nsd + 1) * sizeof(double));
  unsigned long long r = 0x9e3779b97f4a7c15ULL;
  int J, a, e, it, st, bad, kk, info = 0, ret = SBA_ERROR;
  size_t q, x;
  if (!d || !X || !Y || !T || !w || !ya || !yg || !Xp || !Fp) goto nomem;
  for (J = 0; J < nb; ++J) { /* S + sigma D: the diagonal times 1 + sigma */
    int ld;
    double *blk = sbai_store_block(&c->st, J, J, &ld);
    for (a = 0; a < bs; ++a) {
      d[J * bs + a] = blk[a * ld + a];
      blk[a * ld + a] *= 1.0 + sigma;
    }
  }
  st = sbai_selinv_factor(&si, &c->st, 0, &bad);
  for (J = 0; J < nb; ++J) { /* S again */
    int ld;
    double *blk = sbai_store_block(&c->st, J, J, &ld);
    for (a = 0; a < bs; ++a) blk[a * ld + a] = d[J * bs + a];
  }
  if (st != SBAI_OK) {
    sbai_selinv_free(&si);
    if (st == SBAI_FATAL) goto nomem;
    sbai_error(lg, "the scaled S + %g I is not positive definite: the "
               "problem is not a least-squares one here", sigma);
    goto done;
  }
  if (ns) { /* the border: Xp = (S + sigma D)^-1 E, Fp = F0 + sigma D -
               E^T Xp, factored */
    memcpy(Xp, c->E, ns * nc * sizeof(double));
    if (sbai_selinv_solve(&si, Xp, (int)ns) != SBAI_OK) {
      sbai_selinv_free(&si);
      goto nomem;
    }
    for (q = 0; q < ns; ++q) {
      d[nc + q] = c->F0[q * (ns + 1)];
      for (x = 0; x < ns; ++x) {
        double v = c->F0[q * ns + x];
        int t;
        for (t = 0; t < nc; ++t) v -= c->E[q * nc + t] * Xp[x * nc + t];
        Fp[q * ns + x] = v + (q == x ? sigma * d[nc + q] : 0.0);
      }
    }
    if (sbai_chol_lower(Fp, (int)ns)) {
      sbai_selinv_free(&si);
      sbai_error(lg, "the scaled K + %g I is not positive definite: the "
                 "problem is not a least-squares one here", sigma);
      goto done;
    }
  }
  for (q = 0; q < (size_t)n; ++q) d[q] = d[q] > 0.0 ? sqrt(d[q]) : 1.0;
  for (q = 0; q < (size_t)n * b; ++q) { /* deterministic start */
    r ^= r << 13, r ^= r >> 7, r ^= r << 17;
    X[q] = (double)(r >> 11) / 9007199254740992.0 - 0.5;
  }
  orth_columns(X, (size_t)n, b);
  for (it = 0; it <= 12; ++it) {
    /* Y = (S^ + sigma I)^-1 X = D^1/2 (S + sigma D)^-1 D^1/2 X */
    for (q = 0; q < (size_t)n * b; ++q) {
      const size_t v = q / n, t = q % n;
      if (t < (size_t)nc) ya[v * nc + t] = X[q] * d[t];
      else yg[v * ns + t - nc] = X[q] * d[t];
    }
    if (sbai_cov_border_solve(&si, (size_t)nc, ns, c->E, Xp, Fp, ya, yg, b) !=
        SBAI_OK) {
      sbai_selinv_free(&si);
      goto nomem;
    }
    for (q = 0; q < (size_t)n * b; ++q) {
      const size_t v = q / n, t = q % n;
      Y[q] = d[t] * (t < (size_t)nc ? ya[v * nc + t] : yg[v * ns + t - nc]);
    }
    if (it == 12) break;
    memcpy(X, Y, (size_t)n * b * sizeof(double));
    orth_columns(X, (size_t)n, b);
  }
  sbai_selinv_free(&si);
  for (a = 0; a < b; ++a) /* T = X^T Y, Ritz values 1 / (lambda + sigma) */
    for (e = 0; e < b; ++e) {
      double s = 0.0;
      for (q = 0; q < (size_t)n; ++q) s += X[(size_t)a * n + q] * Y[(size_t)e * n + q];
      T[(size_t)e * b + a] = s;
    }
  if ((info = lapack_eigen(b, T, w)) < 0) goto nomem;
  if (info) {
    sbai_error(lg, "LAPACK dsyev failed (info %d)", info);
    goto done;
  }
  /* w increasing: the null space at the end, 1/w - sigma <= null_tol */
  for (kk = 0; kk < b && 1.0 / w[b - 1 - kk] - sigma <= c->co->null_tol;
       ++kk) {}
  if (kk > c->co->max_nullity) {
    sbai_error(lg, "the null space found numerically has more than "
               "max_nullity = %d dimensions: the problem is rank deficient "
               "beyond its gauge", c->co->max_nullity);
    goto done;
  }
  c->k = kk;
  if (kk) {
    c->Q = calloc(c->np * kk + 1, sizeof(double));
    if (!c->Q) goto nomem;
    for (e = 0; e < kk; ++e) { /* Ritz vector X t, unscaled: D^-1/2 */
      const double *t = T + (size_t)(b - 1 - e) * b;
      double *v = c->Q + (size_t)e * c->np;
      for (q = 0; q < (size_t)n; ++q) {
        double s = 0.0;
        for (a = 0; a < b; ++a) s += X[(size_t)a * n + q] * t[a];
        v[q < (size_t)nc ? q : c->goff + q - nc] = s / d[q];
      }
      extend_to_points(c, v);
    }
  }
  ret = 0;
  goto done;
nomem:
  sbai_error(lg, "out of memory");
done:
  free(d);
  free(X);
  free(Y);
  free(T);
  free(w);
  free(ya);
  free(yg);
  free(Xp);
  free(Fp);
  return ret;
}

/* step 4, numerically: the eigenvectors of the Jacobi-scaled dense S
   (unit diagonal) with eigenvalues below null_tol.  0 or SBA_ERROR. */
static int numeric_nullspace(struct cov *c)
{
  const int nc = c->st.nb * c->st.bs, n = nc + (int)c->ns;
  const struct sbai_log *lg = &c->pb.log;
  double *A = NULL, *w = NULL, *d = NULL;
  int a, b, info = 0, ret = SBA_ERROR, kk;
  if (c->st.kind != SBAI_STORE_DENSE) return numeric_nullspace_sparse(c);
  A = malloc(((size_t)n * n + 1) * sizeof(double));
  w = malloc(((size_t)n + 1) * sizeof(double));
  d = malloc(((size_t)n + 1) * sizeof(double));
  if (!A || !w || !d) goto nomem;
  for (a = 0; a < n; ++a) { /* K = [S E; E^T F0] (S alone without ns) */
    const double s = a < nc ? c->st.val[(size_t)a * nc + a]
                            : c->F0[(size_t)(a - nc) * (c->ns + 1)];
    d[a] = s > 0.0 ? 1.0 / sqrt(s) : 1.0;
  }
  for (b = 0; b < n; ++b) /* column-major lower = K's row-major upper */
    for (a = b; a < n; ++a)
      A[(size_t)b * n + a] =
          d[a] * d[b] *
          (b >= nc   ? c->F0[(size_t)(b - nc) * c->ns + (size_t)(a - nc)]
           : a >= nc ? c->E[(size_t)(a - nc) * nc + (size_t)b]
                     : c->st.val[(size_t)b * nc + a]);
  if ((info = lapack_eigen(n, A, w)) < 0) goto nomem;
  if (info) {
    sbai_error(lg, "LAPACK dsyev failed (info %d)", info);
    goto done;
  }
  for (kk = 0; kk < n && w[kk] <= c->co->null_tol; ++kk) {}
  for (a = 0; a < n && a < kk + 3; ++a)
    sbai_say(lg, SBA_MSG_DEBUG, "sba_covariance: eigenvalue %d of the "
             "scaled %s: %.3e%s", a, c->ns ? "K" : "S", w[a],
             a < kk ? " (null)" : "");
  if (kk > c->co->max_nullity) {
    sbai_error(lg, "the null space found numerically has %d dimensions, "
               "more than max_nullity = %d: the problem is rank deficient "
               "beyond its gauge", kk, c->co->max_nullity);
    goto done;
  }
  c->k = kk;
  if (kk) {
    c->Q = calloc(c->np * kk + 1, sizeof(double));
    if (!c->Q) goto nomem;
    for (b = 0; b < kk; ++b) {
      double *v = c->Q + (size_t)b * c->np;
      for (a = 0; a < n; ++a)
        v[a < nc ? (size_t)a : c->goff + (size_t)(a - nc)] =
            A[(size_t)b * n + a] * d[a];
      extend_to_points(c, v);
    }
  }
  ret = 0;
  goto done;
nomem:
  sbai_error(lg, "out of memory");
done:
  free(A);
  free(w);
  free(d);
  return ret;
}

/* step 4: Q orthonormal, and the gauge fixed on k camera parameters by
   adding their diagonal of J^T J to S's.  0 or SBA_ERROR. */
static int fix_gauge(struct cov *c)
{
  const struct sbai_log *lg = &c->pb.log;
  const int k = c->k, ncp = (int)c->mc;
  double *Bt = NULL, *tau = NULL, *work = NULL, *jnorm = NULL, wq = 0.0;
  int *jpvt = NULL, a, info = 0, lwork, lwq = -1, ret = SBA_ERROR, bad;
  size_t q;
  char name[64];

  if ((bad = orthonormalize(c))) {
    sbai_error(lg, "null space vector %d is a combination of the previous "
               "ones (or zero on the free parameters)", bad - 1);
    return SBA_ERROR;
  }
  for (q = 0, a = 0; q < c->mc; ++q) a += c->freep[q];
  if (k < 0 || k > a) { /* (k >= 0: GCC -O2 -fsanitize=thread cannot tell) */
    sbai_error(lg, "a gauge of %d dimensions cannot be fixed on %d free "
               "camera parameters", k, a);
    return SBA_ERROR;
  }
  jnorm = malloc(((size_t)2 * k + 1) * sizeof(double));
  if (!jnorm) goto nomem;
  jq_norms(c, jnorm, jnorm + k);
  for (a = 0; a < k; ++a) /* each must be a null vector of J */
    if (!(jnorm[k + a] > 0.0)) {
      sbai_error(lg, "null space vector %d moves only parameters that no "
                 "measurement sees (on the points checked)", a);
      goto done;
    } else if (!(jnorm[a] <= NULL_CHECK * jnorm[k + a])) {
      sbai_error(lg, "null space vector %d is not in the null space of J: "
                 "||J v||^2 is %g times the sum of its terms' squares",
                 a, jnorm[a] / jnorm[k + a]);
      goto done;
    }
  /* QR with column pivoting of (D^1/2 Q_cameras)^T: k well-conditioned
     camera parameters */
  Bt = malloc(((size_t)k * ncp + 1) * sizeof(double));
  tau = malloc(((size_t)k + 1) * sizeof(double));
  jpvt = calloc((size_t)ncp + 1, sizeof(int));
  if (!Bt || !tau || !jpvt) goto nomem;
  for (q = 0; q < (size_t)ncp; ++q)
    for (a = 0; a < k; ++a)
      Bt[q * k + a] = c->Q[(size_t)a * c->np + q] * sqrt(c->hdiag[q]);
  dgeqp3_(&k, &ncp, Bt, &k, jpvt, tau, &wq, &lwq, &info);
  lwork = info == 0 && wq > 0.0 && wq < 1e9 ? (int)wq : 3 * ncp + 1;
  work = malloc(((size_t)lwork + 1) * sizeof(double));
  if (!work) goto nomem;
  dgeqp3_(&k, &ncp, Bt, &k, jpvt, tau, work, &lwork, &info);
  if (info || !(fabs(Bt[(size_t)(k - 1) * k + (k - 1)]) >
                1e-8 * fabs(Bt[0]))) {
    sbai_error(lg, "the gauge cannot be fixed on the cameras' parameters "
               "(the null space has no well-conditioned %d of them)", k);
    goto done;
  }
  for (a = 0; a < k; ++a) { /* S_qq += (J^T J)_qq */
    const int pq = jpvt[a] - 1, J = pq / c->pb.cnp, r = pq % c->pb.cnp;
    int ld;
    double *blk = sbai_store_block(&c->st, J, J, &ld);
    blk[r * ld + r] += c->hdiag[pq];
    param_name(c, (size_t)pq, name, sizeof name);
    sbai_say(lg, SBA_MSG_DEBUG, "sba_covariance: gauge fixed on %s", name);
  }
  ret = 0;
  goto done;
nomem:
  sbai_error(lg, "out of memory");
done:
  free(jnorm);
  free(Bt);
  free(tau);
  free(jpvt);
  free(work);
  return ret;
}

/* sum over the free cameras j of point i: W_ij y_j, W_ij = A^T B (the
   cameras' part of H x for a point part x = y) into ra (cnp per camera,
   added) */
static void add_w(const struct cov *c, int i, const double *y, double *ra,
                  size_t ld, double sign)
{
  const struct sbai_problem *pb = &c->pb;
  const int cnp = pb->cnp, pnp = pb->pnp, mnp = pb->mnp;
  int k, r, t, u;
  for (k = pb->idx.rowptr[i]; k < pb->idx.rowptr[i + 1]; ++k) {
    const double *A = JA(c, k), *B = JB(c, k);
    double *out = ra + (size_t)pb->idx.colidx[k] * cnp;
    for (r = 0; r < mnp; ++r) {
      double d = 0.0;
      for (u = 0; u < pnp; ++u) d += B[r * pnp + u] * y[u];
      for (t = 0; t < cnp; ++t) out[t] += sign * A[r * cnp + t] * d;
    }
  }
  (void)ld;
}

/* some of the nrhs vectors x has a point part */
static int any_point_part(const struct cov *c, const double *x, int nrhs)
{
  size_t q;
  int v;
  for (v = 0; v < nrhs; ++v)
    for (q = c->mc; q < c->goff; ++q)
      if (x[(size_t)v * c->np + q] != 0.0) return 1;
  return 0;
}

/* x := G x for nrhs vectors of length np (one after the other): the
   Schur solve with the factored S (and its border), each pass over the
   measurements serving every vector.  0 or SBA_ERROR. */
static int g_solve(struct cov *c, double *x, int nrhs, int points)
{
  const struct sbai_problem *pb = &c->pb;
  const int cnp = pb->cnp, pnp = pb->pnp, mnp = pb->mnp;
  const size_t np = c->np, mc = c->mc, ns = c->ns, go = c->goff;
  double *ra = malloc((mc * nrhs + 1) * sizeof(double));
  double *rg = malloc((ns * nrhs + 1) * sizeof(double));
  double *y = malloc(((size_t)pnp * nrhs + 1) * sizeof(double));
  const int has_b = any_point_part(c, x, nrhs);
  int v, i, k, r, t, u;
  if (!ra || !rg || !y) {
    free(ra);
    free(rg);
    free(y);
    return SBA_ERROR;
  }
  for (v = 0; v < nrhs; ++v) { /* a - sum_i W_i V_i^-1 b_i, g - Z^T V^-1 b */
    memcpy(ra + (size_t)v * mc, x + (size_t)v * np, mc * sizeof(double));
    memcpy(rg + (size_t)v * ns, x + (size_t)v * np + go, ns * sizeof(double));
  }
  for (i = 0; has_b && i < pb->n; ++i) {
    const double *Vi = c->sc.Vinv + (size_t)i * pnp * pnp;
    for (v = 0; v < nrhs; ++v) {
      const double *b = x + (size_t)v * np + mc + (size_t)i * pnp;
      for (u = 0; u < pnp; ++u) {
        double d = 0.0;
        for (t = 0; t < pnp; ++t) d += Vi[u * pnp + t] * b[t];
        y[v * pnp + u] = d;
      }
      if (ns) sbai_cov_add_zt(c, i, y + v * pnp, rg + (size_t)v * ns, -1.0);
    }
    for (k = pb->idx.rowptr[i]; k < pb->idx.rowptr[i + 1]; ++k) {
      const double *A = JA(c, k), *B = JB(c, k);
      const size_t off = (size_t)pb->idx.colidx[k] * cnp;
      for (v = 0; v < nrhs; ++v) {
        double *out = ra + (size_t)v * mc + off;
        for (r = 0; r < mnp; ++r) {
          double d = 0.0;
          for (u = 0; u < pnp; ++u) d += B[r * pnp + u] * y[v * pnp + u];
          for (t = 0; t < cnp; ++t) out[t] -= A[r * cnp + t] * d;
        }
      }
    }
  }
  if (sbai_cov_border_solve(&c->si, mc, ns, c->E, c->Xs, c->Fl, ra, rg,
                            nrhs) != SBAI_OK) {
    free(ra);
    free(rg);
    free(y);
    return SBA_ERROR;
  }
  /* b_i := V_i^-1 (b_i - W_i^T a - Z_i g) */
  for (i = 0; i < pb->n && points; ++i) {
    const double *Vi = c->sc.Vinv + (size_t)i * pnp * pnp;
    for (v = 0; v < nrhs; ++v) {
      memcpy(y + v * pnp, x + (size_t)v * np + mc + (size_t)i * pnp,
             (size_t)pnp * sizeof(double));
      if (ns) sbai_cov_add_z(c, i, rg + (size_t)v * ns, y + v * pnp, -1.0);
    }
    for (k = pb->idx.rowptr[i]; k < pb->idx.rowptr[i + 1]; ++k) {
      const double *A = JA(c, k), *B = JB(c, k);
      const size_t off = (size_t)pb->idx.colidx[k] * cnp;
      for (v = 0; v < nrhs; ++v) {
        const double *a = ra + (size_t)v * mc + off;
        for (r = 0; r < mnp; ++r) {
          double d = 0.0;
          for (t = 0; t < cnp; ++t) d += A[r * cnp + t] * a[t];
          for (u = 0; u < pnp; ++u) y[v * pnp + u] -= B[r * pnp + u] * d;
        }
      }
    }
    for (v = 0; v < nrhs; ++v) {
      double *b = x + (size_t)v * np + mc + (size_t)i * pnp;
      for (u = 0; u < pnp; ++u) {
        double d = 0.0;
        for (t = 0; t < pnp; ++t) d += Vi[u * pnp + t] * y[v * pnp + t];
        b[u] = d;
      }
    }
  }
  for (v = 0; v < nrhs; ++v) {
    memcpy(x + (size_t)v * np, ra + (size_t)v * mc, mc * sizeof(double));
    memcpy(x + (size_t)v * np + go, rg + (size_t)v * ns, ns * sizeof(double));
  }
  free(ra);
  free(rg);
  free(y);
  return 0;
}

/* blk (nx x ny, row-major) of G at parameters x0.., y0.. := that of C:
   the projection on the complement of the null space, and zero at the
   parameters that are not free */
void sbai_cov_project(const struct cov *c, size_t x0, int nx, size_t y0,
                      int ny, double *blk)
{
  const size_t np = c->np;
  const int k = c->k;
  int a, b, s, t;
  for (a = 0; a < nx && k; ++a)
    for (b = 0; b < ny; ++b) {
      double d = 0.0;
      for (s = 0; s < k; ++s) {
        const double qa = c->Q[s * np + x0 + a], xa = c->X[s * np + x0 + a];
        const double qb = c->Q[s * np + y0 + b], xb = c->X[s * np + y0 + b];
        double mq = 0.0;
        for (t = 0; t < k; ++t) mq += c->M[s * k + t] * c->Q[t * np + y0 + b];
        d += -qa * xb - xa * qb + qa * mq;
      }
      blk[a * ny + b] += d;
    }
  for (a = 0; a < nx; ++a)
    for (b = 0; b < ny; ++b)
      if (!c->freep[x0 + a] || !c->freep[y0 + b]) blk[a * ny + b] = 0.0;
  if (x0 == y0) /* a diagonal block: exactly symmetric */
    for (a = 0; a < nx; ++a)
      for (b = a + 1; b < nx; ++b)
        blk[a * nx + b] = blk[b * nx + a] =
            0.5 * (blk[a * nx + b] + blk[b * nx + a]);
}

/* block (J, K) of S^-1 (row-major, cnp x cnp) into out */
static void zblock(const struct cov *c, int J, int K, double *out)
{
  const int bs = c->pb.cnp;
  int a, b, ld;
  if (c->si.dense) {
    sbai_selinv_block(&c->si, J, K, out);
    return;
  }
  if (J <= K) {
    const double *z = sbai_store_block(&c->zst, J, K, &ld);
    for (a = 0; a < bs; ++a)
      for (b = 0; b < bs; ++b) out[a * bs + b] = z[a * ld + b];
  } else {
    const double *z = sbai_store_block(&c->zst, K, J, &ld);
    for (a = 0; a < bs; ++a)
      for (b = 0; b < bs; ++b) out[a * bs + b] = z[b * ld + a];
  }
}

/* sparse: S^-1 on S's block pattern, in a block-sparse store */
static int gather_z(struct cov *c)
{
  const int nb = c->pb.m, bs = c->pb.cnp;
  int K, t;
  if (sbai_store_bsparse(&c->zst, nb, c->kptr, c->rows, bs)) return SBA_ERROR;
  c->have_zst = 1;
  if (sbai_store_layout(&c->zst, bs)) return SBA_ERROR;
  for (K = 0; K < nb; ++K)
    for (t = c->kptr[K]; t < c->kptr[K + 1]; ++t) {
      const int J = c->rows[t];
      double blk[16 * 16], *z;
      int ld, a, b;
      if (bs > 16) return SBA_ERROR;
      sbai_selinv_block(&c->si, J, K, blk);
      z = sbai_store_block(&c->zst, J, K, &ld);
      for (a = 0; a < bs; ++a)
        for (b = 0; b < bs; ++b) z[a * ld + b] = blk[a * bs + b];
    }
  return 0;
}

static void sym_eigen(double *a, int k, double *w, double *v);

/* The normalized residual nr (mnp) of a measurement with whitened
   residual r = e / sw (e the weighted one, w = sw^2 its robust weight)
   and leverage L = J_ij C J_ij^T (C in units of sigma^2 = 1; L is
   overwritten).  The statistic is that of the deleted residual, exact for
   fixed weights: d = (I - w L)^-1 r, the prediction error of the
   measurement by the others, has covariance I + L (I - w L)^-1, so

     t = r^T [(I + (1 - w) L) (I - w L)]^-1 r / sigma^2

   (for w = 1 the familiar r^T (I - L)^-1 r; a heavily down-weighted
   outlier is still tested, by its prediction from the others).  Where
   that matrix is singular (a point seen twice leaves one degree of
   freedom to its four numbers) the test is made in its range, with the
   pseudo-inverse: nr holds r's coordinates in the matrix's eigenvectors,
   each over the square root of its eigenvalue and sigma (0 along the
   eigenvalues below 1e-8, the null directions), *t = ||nr||^2, and the
   degrees of freedom, the eigenvalues kept, are returned (0: no
   redundancy at all, nr NaN). */
static int normalize(double *L, int mnp, const double *e, double sw,
                     double sigma2, double *nr, double *t)
{
  const double w = sw * sw;
  double M[16 * 16], A[16 * 16], E[16 * 16], lam[16], s = 0.0;
  int r, u, v, dof = 0;
  for (r = 0; r < mnp; ++r) nr[r] = NAN;
  for (r = 0; r < mnp; ++r) /* A = I - w L, M = (I + (1 - w) L) A */
    for (u = 0; u < mnp; ++u)
      A[r * mnp + u] = (r == u) - w * L[r * mnp + u];
  for (r = 0; r < mnp; ++r)
    for (u = 0; u < mnp; ++u) {
      double d = A[r * mnp + u];
      for (v = 0; v < mnp; ++v) d += (1.0 - w) * L[r * mnp + v] * A[v * mnp + u];
      M[r * mnp + u] = d;
    }
  for (r = 0; r < mnp; ++r) /* they commute: symmetric up to rounding */
    for (u = r + 1; u < mnp; ++u)
      M[r * mnp + u] = M[u * mnp + r] = 0.5 * (M[r * mnp + u] + M[u * mnp + r]);
  for (r = 0; r < mnp * mnp; ++r)
    if (!isfinite(M[r])) return 0;
  sym_eigen(M, mnp, lam, E);
  for (r = 0; r < mnp; ++r) {
    double d = 0.0;
    for (u = 0; u < mnp; ++u) d += E[u * mnp + r] * e[u] / sw;
    if (lam[r] > 1e-8) {
      nr[r] = d / sqrt(lam[r] * sigma2);
      s += nr[r] * nr[r];
      ++dof;
    } else {
      nr[r] = 0.0;
    }
  }
  if (!dof) {
    for (r = 0; r < mnp; ++r) nr[r] = NAN;
    return 0;
  }
  *t = s;
  return dof;
}

/* the scratch of one point's pass: q cameras' Y and P (cnp x pnp), a Z
   block; with shared blocks R and FR (ns x pnp) */
struct pscr {
  double *Y, *P, *Z, *R, *FR;
  int *cam;
};

/* The leverage L = J_k C J_k^T / w (mnp x mnp, unweighted) of measurement
   k of camera j, point i and shared block h (-1: none), J_k = [A B C],
   from the projected blocks of C: Cjj, Cji (cnp x pnp), Cii; with h:
   Cjh (cnp x gnp), Chi (gnp x pnp), Chh */
static void leverage(const struct cov *c, int k, const double *Cjj,
                     const double *Cji, const double *Cii, int h,
                     const double *Cjh, const double *Chi, const double *Chh,
                     double *L)
{
  const struct sbai_problem *pb = &c->pb;
  const int cnp = pb->cnp, pnp = pb->pnp, mnp = pb->mnp;
  const int gnp = h < 0 ? 0 : pb->gnp, d = cnp + pnp + gnp;
  const double *A = JA(c, k), *B = JB(c, k), *Cb = JC(c, k);
  const double sw = c->lin.sw ? c->lin.sw[k] : 1.0;
  double Jr[16 * 48], Cm[48 * 48], JC_[16 * 48];
  int r, t, l, u;
  for (r = 0; r < mnp; ++r) { /* Jr = [A B C] */
    for (t = 0; t < cnp; ++t) Jr[r * d + t] = A[r * cnp + t];
    for (t = 0; t < pnp; ++t) Jr[r * d + cnp + t] = B[r * pnp + t];
    for (t = 0; t < gnp; ++t) Jr[r * d + cnp + pnp + t] = Cb[r * gnp + t];
  }
  for (t = 0; t < cnp; ++t) { /* Cm: the blocks, both triangles */
    for (u = 0; u < cnp; ++u) Cm[t * d + u] = Cjj[t * cnp + u];
    for (u = 0; u < pnp; ++u)
      Cm[t * d + cnp + u] = Cm[(cnp + u) * d + t] = Cji[t * pnp + u];
    for (u = 0; u < gnp; ++u)
      Cm[t * d + cnp + pnp + u] = Cm[(cnp + pnp + u) * d + t] =
          Cjh[t * gnp + u];
  }
  for (t = 0; t < pnp; ++t)
    for (u = 0; u < pnp; ++u) Cm[(cnp + t) * d + cnp + u] = Cii[t * pnp + u];
  for (t = 0; t < gnp; ++t) {
    for (u = 0; u < pnp; ++u)
      Cm[(cnp + pnp + t) * d + cnp + u] = Cm[(cnp + u) * d + cnp + pnp + t] =
          Chi[t * pnp + u];
    for (u = 0; u < gnp; ++u)
      Cm[(cnp + pnp + t) * d + cnp + pnp + u] = Chh[t * gnp + u];
  }
  for (r = 0; r < mnp; ++r)
    for (u = 0; u < d; ++u) {
      double v = 0.0;
      for (l = 0; l < d; ++l) v += Jr[r * d + l] * Cm[l * d + u];
      JC_[r * d + u] = v;
    }
  for (r = 0; r < mnp; ++r)
    for (t = 0; t < mnp; ++t) {
      double v = 0.0;
      for (l = 0; l < d; ++l) v += JC_[r * d + l] * Jr[t * d + l];
      L[r * mnp + t] = v / (sw * sw);
    }
}

/* step 6 for point i: its C block into pblk, and with qc the quality
   control of its measurements */
static void point_pass(struct cov *c, int i, struct pscr *s,
                       struct sba_covariance *cov, double sigma2)
{
  const struct sbai_problem *pb = &c->pb;
  const int cnp = pb->cnp, pnp = pb->pnp, mnp = pb->mnp, gnp = pb->gnp;
  const size_t cp = (size_t)cnp * pnp, ns = c->ns, mc = c->mc;
  const double *Vi = c->sc.Vinv + (size_t)i * pnp * pnp;
  const int k0 = pb->idx.rowptr[i], q = pb->idx.rowptr[i + 1] - k0;
  double *G = c->pblk + (size_t)i * pnp * pnp;
  int a, b, t, u, r, l;
  size_t x;

  for (a = 0; a < q; ++a) { /* Y_a = W_ij V_i^-1 = A^T B V_i^-1 */
    const double *A = JA(c, k0 + a), *B = JB(c, k0 + a);
    double *Y = s->Y + a * cp, W[16 * 16];
    s->cam[a] = pb->idx.colidx[k0 + a];
    for (t = 0; t < cnp; ++t)
      for (u = 0; u < pnp; ++u) {
        double d = 0.0;
        for (r = 0; r < mnp; ++r) d += A[r * cnp + t] * B[r * pnp + u];
        W[t * pnp + u] = d;
      }
    for (t = 0; t < cnp; ++t)
      for (u = 0; u < pnp; ++u) {
        double d = 0.0;
        for (l = 0; l < pnp; ++l) d += W[t * pnp + l] * Vi[l * pnp + u];
        Y[t * pnp + u] = d;
      }
  }
  for (a = 0; a < q; ++a) { /* P_a = sum_b Z_ab Y_b */
    double *P = s->P + a * cp;
    memset(P, 0, cp * sizeof(double));
    for (b = 0; b < q; ++b) {
      const double *Y = s->Y + b * cp;
      zblock(c, s->cam[a], s->cam[b], s->Z);
      for (t = 0; t < cnp; ++t)
        for (u = 0; u < pnp; ++u) {
          double d = 0.0;
          for (l = 0; l < cnp; ++l) d += s->Z[t * cnp + l] * Y[l * pnp + u];
          P[t * pnp + u] += d;
        }
    }
  }
  if (ns) { /* the border: R, FR = F^-1 R */
    sbai_cov_border_r(c, i, s->Y, s->cam, s->R);
    sbai_cov_border_fr(c, s->R, s->FR);
  }
  for (t = 0; t < pnp; ++t) /* G = V^-1 + sum_a Y_a^T P_a + R^T F^-1 R */
    for (u = 0; u < pnp; ++u) {
      double d = Vi[t * pnp + u];
      for (a = 0; a < q; ++a) {
        const double *Y = s->Y + a * cp, *P = s->P + a * cp;
        for (l = 0; l < cnp; ++l) d += Y[l * pnp + t] * P[l * pnp + u];
      }
      for (x = 0; x < ns; ++x) d += s->R[x * pnp + t] * s->FR[x * pnp + u];
      G[t * pnp + u] = d;
    }
  for (a = 0; a < q && ns; ++a) { /* P_a += Xs_a FR: -C(j, i) */
    double *P = s->P + a * cp;
    for (x = 0; x < ns; ++x) {
      const double *xs = c->Xs + x * mc + (size_t)s->cam[a] * cnp;
      for (t = 0; t < cnp; ++t)
        for (u = 0; u < pnp; ++u) P[t * pnp + u] += xs[t] * s->FR[x * pnp + u];
    }
  }
  sbai_cov_project(c, mc + (size_t)i * pnp, pnp, mc + (size_t)i * pnp, pnp, G);
  if (!cov->statistic) return;

  for (a = 0; a < q; ++a) { /* each measurement: its leverage and test */
    const int k = k0 + a, j = s->cam[a], h = sbai_cov_group(c, k);
    const double *Cjj = c->cblk + (size_t)j * cnp * cnp;
    double *Cab = s->P + a * cp; /* -P_a projected: C(j, i) */
    double H[16 * 16], Chi[16 * 16], tt = 0.0;
    int dof;
    const double sw = c->lin.sw ? c->lin.sw[k] : 1.0;
    double *nr = cov->normalized + (size_t)k * mnp;
    for (t = 0; t < (int)cp; ++t) Cab[t] = -Cab[t];
    sbai_cov_project(c, (size_t)j * cnp, cnp, mc + (size_t)i * pnp, pnp, Cab);
    if (h >= 0) { /* C(h, i) = (F^-1 R)_h */
      memcpy(Chi, s->FR + (size_t)h * gnp * pnp,
             (size_t)gnp * pnp * sizeof(double));
      sbai_cov_project(c, c->goff + (size_t)h * gnp, gnp,
                       mc + (size_t)i * pnp, pnp, Chi);
    }
    leverage(c, k, Cjj, Cab, G, h,
             h < 0 ? NULL : c->csblk + (size_t)j * cnp * gnp, Chi,
             h < 0 ? NULL : c->sblk + (size_t)h * gnp * gnp, H);
    cov->statistic[k] = NAN;
    cov->outlier[k] = 0;
    if ((dof = normalize(H, mnp, c->lin.e + (size_t)k * mnp, sw, sigma2, nr,
                         &tt))) {
      cov->statistic[k] = tt;
      cov->outlier[k] = tt > c->thr[dof];
    }
    cov->dof[k] = (unsigned char)dof;
  }
}

static int thread_num(int nt)
{
#ifdef _OPENMP
  return nt > 1 ? omp_get_thread_num() : 0;
#else
  (void)nt;
  return 0;
#endif
}

/* step 6 for every point (and step 7's quality control) */
static int point_blocks(struct cov *c, struct sba_covariance *cov)
{
  const struct sbai_problem *pb = &c->pb;
  const size_t cp = (size_t)pb->cnp * pb->pnp;
  const int maxq = sbai_schur_maxq(pb) + 1;
  const int nt = c->sc.nthreads > 1 ? c->sc.nthreads : 1;
  struct pscr *s = calloc((size_t)nt, sizeof *s);
  int i, t, fail = 0;
  if (!s) return SBA_ERROR;
  for (t = 0; t < nt; ++t) {
    s[t].Y = malloc((size_t)maxq * cp * sizeof(double));
    s[t].P = malloc((size_t)maxq * cp * sizeof(double));
    s[t].Z = malloc(((size_t)pb->cnp * pb->cnp + 1) * sizeof(double));
    s[t].cam = malloc((size_t)maxq * sizeof(int));
    s[t].R = malloc((c->ns * pb->pnp + 1) * sizeof(double));
    s[t].FR = malloc((c->ns * pb->pnp + 1) * sizeof(double));
    fail |= !s[t].Y || !s[t].P || !s[t].Z || !s[t].cam || !s[t].R ||
            !s[t].FR;
  }
  if (!fail) {
    SBAI_PARALLEL_FOR(nt, schedule(dynamic, 64), i, 0, pb->n,
                      { point_pass(c, i, &s[thread_num(nt)], cov,
                                   cov->sigma2); });
  }
  for (t = 0; t < nt; ++t) {
    free(s[t].Y);
    free(s[t].P);
    free(s[t].Z);
    free(s[t].cam);
    free(s[t].R);
    free(s[t].FR);
  }
  free(s);
  return fail ? SBA_ERROR : 0;
}

/* the requested cross blocks: for each point, S^-1 (sum_j E_j Y_ij)
   by pnp solves, then C(j, i) = -(that)_j, projected; with shared blocks
   -(that + Xs F^-1 R_i)_j (R_i = Xs^T Y_i - Z_i^T V_i^-1) */
static int cross_blocks(struct cov *c, struct sba_covariance *cov)
{
  const struct sbai_problem *pb = &c->pb;
  const int cnp = pb->cnp, pnp = pb->pnp, n = cov->ncross;
  const size_t mc = c->mc, ns = c->ns;
  const int maxq = sbai_schur_maxq(pb) + 1;
  double *T = malloc((mc * pnp + 1) * sizeof(double));
  double *R = malloc((ns * pnp + 1) * sizeof(double));
  double *FR = malloc((ns * pnp + 1) * sizeof(double));
  double *Y = malloc(((size_t)maxq * cnp * pnp + 1) * sizeof(double));
  int *cam = malloc((size_t)maxq * sizeof(int));
  int x, u, t, a, ret = SBA_ERROR;
  size_t s;
  if (!T || !R || !FR || !Y || !cam) goto done;
  for (x = 0; x < n; ++x) {
    const int j = cov->cross_cam[x], i = cov->cross_pt[x];
    const double *Vi = c->sc.Vinv + (size_t)i * pnp * pnp;
    double *blk = cov->cross_block + (size_t)x * cnp * pnp;
    if (x == 0 || cov->cross_pt[x - 1] != i) { /* columns of point i */
      memset(T, 0, mc * pnp * sizeof(double));
      for (u = 0; u < pnp; ++u) {
        double y[16];
        for (t = 0; t < pnp; ++t) y[t] = Vi[t * pnp + u];
        add_w(c, i, y, T + (size_t)u * mc, mc, 1.0);
      }
      if (ns) { /* Y_a = (W_i V_i^-1)'s rows of camera a, for R */
        const int k0 = pb->idx.rowptr[i], q = pb->idx.rowptr[i + 1] - k0;
        for (a = 0; a < q; ++a) {
          cam[a] = pb->idx.colidx[k0 + a];
          for (t = 0; t < cnp; ++t)
            for (u = 0; u < pnp; ++u)
              Y[((size_t)a * cnp + t) * pnp + u] =
                  T[(size_t)u * mc + (size_t)cam[a] * cnp + t];
        }
        sbai_cov_border_r(c, i, Y, cam, R);
        sbai_cov_border_fr(c, R, FR);
      }
      if (sbai_selinv_solve(&c->si, T, pnp) != SBAI_OK) goto done;
    }
    for (t = 0; t < cnp; ++t)
      for (u = 0; u < pnp; ++u) {
        double d = T[(size_t)u * mc + (size_t)j * cnp + t];
        for (s = 0; s < ns; ++s)
          d += c->Xs[s * mc + (size_t)j * cnp + t] * FR[s * pnp + u];
        blk[t * pnp + u] = -d;
      }
    sbai_cov_project(c, (size_t)j * cnp, cnp, mc + (size_t)i * pnp, pnp, blk);
    for (t = 0; t < cnp * pnp; ++t)
      blk[t] = c->held[i] ? NAN : blk[t] * cov->sigma2; /* not determined */
  }
  ret = 0;
done:
  free(T);
  free(R);
  free(FR);
  free(Y);
  free(cam);
  return ret;
}

/* The largest variance inflation over the free parameters.  A camera
   parameter beyond 1/rank_tol (or with a variance that is not positive)
   is a rank deficiency of the whole: SBA_ERROR with the message.  A point
   beyond it (one seen along nearly one ray: its depth undetermined) is
   ill-determined on its own: its block becomes NaN, its measurements'
   tests NaN, and it is listed in cov->deficient. */
static int inflation(struct cov *c, struct sba_covariance *cov)
{
  const struct sbai_problem *pb = &c->pb;
  const int cnp = pb->cnp, pnp = pb->pnp, mnp = pb->mnp;
  const double lim = 1.0 / c->co->rank_tol;
  double worst = 0.0, f;
  size_t q, at = 0;
  int i, a, k, nd = 0;
  char name[64];
  for (q = 0; q < c->mc; ++q) {
    const size_t j = q / cnp, r = q % cnp;
    if (!c->freep[q]) continue;
    f = c->cblk[j * cnp * cnp + r * cnp + r] * c->hdiag[q];
    if (!(f > 0.0) || !isfinite(f)) f = HUGE_VAL;
    if (f > worst) worst = f, at = q;
  }
  for (q = c->goff; q < c->np; ++q) { /* the shared parameters */
    const size_t h = (q - c->goff) / pb->gnp, r = (q - c->goff) % pb->gnp;
    if (!c->freep[q]) continue;
    f = c->sblk[(h * pb->gnp + r) * pb->gnp + r] * c->hdiag[q];
    if (!(f > 0.0) || !isfinite(f)) f = HUGE_VAL;
    if (f > worst) worst = f, at = q;
  }
  if (worst > lim) {
    param_name(c, at, name, sizeof name);
    sbai_error(&pb->log,
               "the normal matrix is rank deficient beyond the gauge: the "
               "variance of %s is %g times 1/(J^T J)_kk (rank_tol %g)%s",
               name, worst, c->co->rank_tol,
               c->co->gauge == SBA_GAUGE_FIXED
                   ? "; hold cameras or points fixed, or give the gauge's "
                     "null space"
                   : "");
    return SBA_ERROR;
  }
  for (i = 0; pnp && i < pb->n; ++i) {
    double pw = c->held[i] ? HUGE_VAL : 0.0;
    for (a = 0; c->pblk && a < pnp; ++a) {
      q = c->mc + (size_t)i * pnp + a;
      if (!c->freep[q]) continue;
      f = c->pblk[(size_t)i * pnp * pnp + a * pnp + a] * c->hdiag[q];
      if (!(f > 0.0) || !isfinite(f)) f = HUGE_VAL;
      if (f > pw) pw = f;
    }
    if (pw > lim) {
      double *G = c->pblk ? c->pblk + (size_t)i * pnp * pnp : NULL;
      for (a = 0; G && a < pnp * pnp; ++a) G[a] = NAN;
      c->held[i] = 1;
      for (k = pb->idx.rowptr[i]; cov->statistic && k < pb->idx.rowptr[i + 1];
           ++k) {
        cov->statistic[k] = NAN;
        cov->outlier[k] = 0;
        for (a = 0; a < mnp; ++a) cov->normalized[(size_t)k * mnp + a] = NAN;
      }
      ++nd;
    } else if (pw > worst) {
      worst = pw;
    }
  }
  cov->inflation = worst;
  if (nd) {
    cov->deficient = malloc((size_t)nd * sizeof(int));
    if (!cov->deficient) return SBA_ERROR;
    for (i = 0; i < pb->n; ++i)
      if (c->held[i]) cov->deficient[cov->ndeficient++] = i;
    sbai_say(&pb->log, SBA_MSG_INFO, "sba_covariance: %d point%s not "
             "determined (seen along nearly one ray, or a variance "
             "inflation above %g), e.g. point %d: their blocks are NaN", nd,
             nd == 1 ? " is" : "s are", lim, cov->deficient[0]);
  }
  return 0;
}

/* the blocks asked for, copied out with sigma^2 */
static int copy_out(struct cov *c, struct sba_covariance *cov)
{
  const struct sbai_problem *pb = &c->pb;
  const struct sba_cov_options *co = c->co;
  const size_t c2 = (size_t)pb->cnp * pb->cnp, p2 = (size_t)pb->pnp * pb->pnp;
  int nc = co->cameras == SBA_COV_ALL ? pb->m
           : co->cameras == SBA_COV_LIST ? co->ncamera_list : 0;
  int npt = co->points == SBA_COV_ALL ? pb->n
            : co->points == SBA_COV_LIST ? co->npoint_list : 0;
  int x;
  size_t t;
  if (pb->cnp == 0) nc = 0;
  if (pb->pnp == 0) npt = 0;
  cov->camera = malloc(((size_t)nc + 1) * sizeof(int));
  cov->camera_block = malloc(((size_t)nc * c2 + 1) * sizeof(double));
  cov->point = malloc(((size_t)npt + 1) * sizeof(int));
  cov->point_block = malloc(((size_t)npt * p2 + 1) * sizeof(double));
  if (!cov->camera || !cov->camera_block || !cov->point ||
      !cov->point_block)
    return SBA_ERROR;
  cov->ncameras = nc, cov->npoints = npt;
  for (x = 0; x < nc; ++x) {
    const int j = co->cameras == SBA_COV_ALL ? x : co->camera_list[x];
    cov->camera[x] = j;
    for (t = 0; t < c2; ++t)
      cov->camera_block[x * c2 + t] = cov->sigma2 * c->cblk[j * c2 + t];
  }
  for (x = 0; x < npt; ++x) {
    const int i = co->points == SBA_COV_ALL ? x : co->point_list[x];
    cov->point[x] = i;
    for (t = 0; t < p2; ++t)
      cov->point_block[x * p2 + t] = cov->sigma2 * c->pblk[i * p2 + t];
  }
  if (pb->ng) { /* the shared blocks, and each camera's with its own */
    const size_t g2 = (size_t)pb->gnp * pb->gnp;
    const size_t cg = (size_t)pb->cnp * pb->gnp;
    const int ns = co->shared == SBA_COV_ALL ? pb->ng
                   : co->shared == SBA_COV_LIST ? co->nshared_list : 0;
    cov->gnp = pb->gnp;
    cov->shared = malloc(((size_t)ns + 1) * sizeof(int));
    cov->shared_block = malloc(((size_t)ns * g2 + 1) * sizeof(double));
    cov->camera_shared = calloc((size_t)nc * cg + 1, sizeof(double));
    if (!cov->shared || !cov->shared_block || !cov->camera_shared)
      return SBA_ERROR;
    cov->nshared = ns;
    for (x = 0; x < ns; ++x) {
      const int h = co->shared == SBA_COV_ALL ? x : co->shared_list[x];
      cov->shared[x] = h;
      for (t = 0; t < g2; ++t)
        cov->shared_block[x * g2 + t] = cov->sigma2 * c->sblk[h * g2 + t];
    }
    for (x = 0; x < nc; ++x) {
      const int j = cov->camera[x];
      if (pb->cam_group[j] < 0) continue;
      for (t = 0; t < cg; ++t)
        cov->camera_shared[x * cg + t] = cov->sigma2 * c->csblk[j * cg + t];
    }
  }
  return 0;
}

/* motion only or structure only: J^T J is block diagonal, C's blocks
   the inverses of U_j (or V_i) */
static int blockdiag(struct cov *c)
{
  struct sbai_problem *pb = &c->pb;
  const int cam = pb->cnp > 0, nb = cam ? pb->cnp : pb->pnp;
  const int cnt = cam ? pb->m : pb->n;
  const size_t b2 = (size_t)nb * nb;
  double *C = malloc(((size_t)cnt * b2 + 1) * sizeof(double));
  int j;
  if (!C) return SBA_ERROR;
  if (cam) c->cblk = C;
  else c->pblk = C;
  memcpy(C, cam ? c->lin.ne.U : c->lin.ne.V, (size_t)cnt * b2 * sizeof(double));
  for (j = 0; j < cnt; ++j) {
    const size_t x0 = cam ? (size_t)j * nb : c->mc + (size_t)j * nb;
    if (sbai_spd_inverse(C + j * b2, nb)) {
      sbai_error(&pb->log, "%s %d: its block of J^T J is singular",
                 cam ? "camera" : "point", j);
      return SBAI_NOT_PD;
    }
    sbai_cov_project(c, x0, nb, x0, nb, C + j * b2);
  }
  return 0;
}

/* the quality control of a block-diagonal problem: each measurement's
   leverage from its one block */
static void qc_blockdiag(struct cov *c, struct sba_covariance *cov)
{
  const struct sbai_problem *pb = &c->pb;
  const int mnp = pb->mnp, cam = pb->cnp > 0, nb = cam ? pb->cnp : pb->pnp;
  int i, k, r, t, l, u;
  for (i = 0; i < pb->n; ++i)
    for (k = pb->idx.rowptr[i]; k < pb->idx.rowptr[i + 1]; ++k) {
      const double *A = c->lin.jac + (size_t)k * mnp * nb;
      const double *C = cam ? c->cblk + (size_t)pb->idx.colidx[k] * nb * nb
                            : c->pblk + (size_t)i * nb * nb;
      const double sw = c->lin.sw ? c->lin.sw[k] : 1.0;
      double H[16 * 16], *nr = cov->normalized + (size_t)k * mnp, tt = 0.0;
      int dof;
      const int h = cam && pb->ng ? pb->cam_group[pb->idx.colidx[k]] : -1;
      for (r = 0; r < mnp; ++r) nr[r] = NAN;
      cov->statistic[k] = NAN;
      cov->outlier[k] = 0;
      if (h >= 0) /* motion only with its shared block: [A C] */
        leverage(c, k, C, NULL, NULL, h,
                 c->csblk + (size_t)pb->idx.colidx[k] * nb * pb->gnp, NULL,
                 c->sblk + (size_t)h * pb->gnp * pb->gnp, H);
      for (r = 0; r < mnp && h < 0; ++r)
        for (t = 0; t < mnp; ++t) {
          double d = 0.0;
          for (l = 0; l < nb; ++l)
            for (u = 0; u < nb; ++u)
              d += A[r * nb + l] * C[l * nb + u] * A[t * nb + u];
          H[r * mnp + t] = d / (sw * sw); /* the unweighted leverage */
        }
      if ((dof = normalize(H, mnp, c->lin.e + (size_t)k * mnp, sw,
                           cov->sigma2, nr, &tt))) {
        cov->statistic[k] = tt;
        cov->outlier[k] = tt > c->thr[dof];
      }
      cov->dof[k] = (unsigned char)dof;
    }
}

/* The given null space is that of the problem with nothing held: keep
   the combinations of its vectors that vanish on the parameters held
   fixed (the gauge the held cameras and points leave free): with Q
   orthonormal, the eigenvectors of F^T F, F = Q's rows of the held
   parameters, with eigenvalue ~0.  0, SBA_ERROR (out of memory) or
   SBAI_NOT_PD (with a message). */
static int restrict_to_free(struct cov *c)
{
  const size_t np = c->np;
  const int k = c->k;
  double *F = malloc(((size_t)k * k + 1) * sizeof(double));
  double *w = malloc(((size_t)k + 1) * sizeof(double));
  double *Qn = NULL;
  int a, b, kk, ret = SBA_ERROR, held = 0;
  size_t q;
  if (!F || !w) goto done;
  for (q = 0; q < np && !held; ++q) held = !c->freep[q];
  if (!held) { /* nothing held: all of it */
    ret = 0;
    goto done;
  }
  if ((a = orth_columns(c->Q, np, k))) { /* over all the parameters */
    sbai_error(&c->pb.log, "null space vector %d is zero or a "
               "combination of the previous ones", a - 1);
    ret = SBAI_NOT_PD;
    goto done;
  }
  for (a = 0; a < k; ++a)
    for (b = 0; b < k; ++b) {
      double d = 0.0;
      for (q = 0; q < np; ++q)
        if (!c->freep[q]) d += c->Q[a * np + q] * c->Q[b * np + q];
      F[b * k + a] = d;
    }
  if (lapack_eigen(k, F, w)) goto done;
  for (kk = 0; kk < k && w[kk] <= 1e-12; ++kk) {}
  Qn = malloc((np * kk + 1) * sizeof(double));
  if (!Qn) goto done;
  for (b = 0; b < kk; ++b)
    for (q = 0; q < np; ++q) {
      double d = 0.0;
      for (a = 0; a < k; ++a) d += c->Q[a * np + q] * F[b * k + a];
      Qn[b * np + q] = d;
    }
  free(c->Q);
  c->Q = Qn;
  c->k = kk;
  ret = 0;
done:
  free(F);
  free(w);
  return ret;
}

static int o_pt_fixed(const struct cov *c, int i)
{
  return c->o->pt_fixed && c->o->pt_fixed[i];
}

/* The eigenvalues w (increasing) and eigenvectors (columns of v, k x k
   row-major) of the symmetric k x k a, by cyclic Jacobi rotations (a is
   destroyed) */
static void sym_eigen(double *a, int k, double *w, double *v)
{
  int sweep, p, q, r, i, j;
  for (p = 0; p < k * k; ++p) v[p] = p % (k + 1) == 0;
  for (sweep = 0; sweep < 50; ++sweep) {
    double off = 0.0, on = 0.0;
    for (p = 0; p < k; ++p) {
      on += a[p * k + p] * a[p * k + p];
      for (q = p + 1; q < k; ++q) off += a[p * k + q] * a[p * k + q];
    }
    if (!(off > 1e-32 * on)) break;
    for (p = 0; p < k; ++p)
      for (q = p + 1; q < k; ++q) {
        const double apq = a[p * k + q];
        double th, t, cs, sn;
        if (apq == 0.0) continue;
        th = (a[q * k + q] - a[p * k + p]) / (2.0 * apq);
        t = (th >= 0.0 ? 1.0 : -1.0) / (fabs(th) + sqrt(th * th + 1.0));
        cs = 1.0 / sqrt(t * t + 1.0);
        sn = t * cs;
        for (r = 0; r < k; ++r) { /* columns p, q */
          const double x = a[r * k + p], y = a[r * k + q];
          a[r * k + p] = cs * x - sn * y;
          a[r * k + q] = sn * x + cs * y;
        }
        for (r = 0; r < k; ++r) { /* rows p, q */
          const double x = a[p * k + r], y = a[q * k + r];
          a[p * k + r] = cs * x - sn * y;
          a[q * k + r] = sn * x + cs * y;
        }
        for (r = 0; r < k; ++r) {
          const double x = v[r * k + p], y = v[r * k + q];
          v[r * k + p] = cs * x - sn * y;
          v[r * k + q] = sn * x + cs * y;
        }
      }
  }
  for (p = 0; p < k; ++p) w[p] = a[p * k + p];
  for (i = 1; i < k; ++i) /* sort increasing, with the vectors */
    for (j = i; j > 0 && w[j] < w[j - 1]; --j) {
      const double t = w[j];
      w[j] = w[j - 1], w[j - 1] = t;
      for (r = 0; r < k; ++r) {
        const double x = v[r * k + j];
        v[r * k + j] = v[r * k + j - 1], v[r * k + j - 1] = x;
      }
    }
}

/* Point i's V_i has directions its measurements barely see (eigenvalues
   below point_tol times the largest: a point along nearly one ray, its
   depth free).  Eliminating it as it is would put V_i^-1's rounding,
   eps cond(V_i) relative, into S; so those directions are held (V_i gets
   its largest eigenvalue added along them), the point is listed as not
   determined and its block NaN.  Returns the directions held. */
static int hold_weak(struct cov *c, int i)
{
  const int pnp = c->pb.pnp;
  double *V = c->lin.ne.V + (size_t)i * pnp * pnp, A[256], w[16], E[256];
  int a, b, r, held = 0;
  memcpy(A, V, (size_t)pnp * pnp * sizeof(double));
  sym_eigen(A, pnp, w, E);
  for (r = 0; r < pnp; ++r) {
    if (w[pnp - 1] > 0.0 && w[r] > c->co->point_tol * w[pnp - 1]) continue;
    for (a = 0; a < pnp; ++a)
      for (b = 0; b < pnp; ++b)
        V[a * pnp + b] += (w[pnp - 1] > 0.0 ? w[pnp - 1] : 1.0) *
                          E[a * pnp + r] * E[b * pnp + r];
    ++held;
  }
  if (held) c->held[i] = 1;
  return held;
}

/* cnp, pnp > 0: steps 3 to 6 */
static int through_schur(struct cov *c, struct sba_covariance *cov)
{
  struct sbai_problem *pb = &c->pb;
  const struct sbai_log *lg = &pb->log;
  const int cnp = pb->cnp, nfc = pb->m;
  const size_t c2 = (size_t)cnp * cnp;
  const int dense = c->co->method == SBA_COV_DENSE ||
#ifdef SBA_HAVE_CHOLMOD
                    (c->co->method == SBA_COV_AUTO &&
                     (size_t)nfc * cnp <= DENSE_MAX);
#else
                    1;
#endif
  int maxq = sbai_schur_maxq(pb), i, j, st, bad = -1;
  char name[64];
  for (i = 0; i < pb->n; ++i) /* each point determined by its cameras? */
    if (!o_pt_fixed(c, i)) c->weak += hold_weak(c, i);
  if (sbai_schur_init(&c->sc, pb, NULL, maxq)) return SBA_ERROR;
  c->have_sc = 1;
  if (dense) {
    if (sbai_store_dense(&c->st, nfc, cnp)) return SBA_ERROR;
  } else if (sbai_schur_pattern(pb, NULL, &c->kptr, &c->rows, &maxq) ||
             sbai_store_bsparse(&c->st, nfc, c->kptr, c->rows, cnp)) {
    return SBA_ERROR;
  }
  c->have_st = 1;
  cov->method = dense ? SBA_COV_DENSE : SBA_COV_SPARSE;
  if (sbai_store_layout(&c->st, cnp) ||
      sbai_schur_active(&c->sc, pb, &c->lin.ne) != cnp)
    return SBA_ERROR;
  phase(c, "S's pattern and storage");
  if (sbai_schur_eliminate(&c->sc, pb, &c->lin.ne, 0.0, &c->st)) {
    sbai_error(lg, "a point's block V_i of J^T J is not positive definite "
               "(its measurements are not finite, or it is seen along one "
               "ray and point_tol is 0)");
    return SBAI_NOT_PD;
  }
  phase(c, "S formed");
  if (c->ns && (st = sbai_cov_form_border(c)) != 0) return st;
  /* no longer needed: g, V (V^-1 is in sc), and e without quality
     control (memory at city scale) */
  free(c->lin.ne.g);
  free(c->lin.ne.V);
  c->lin.ne.g = c->lin.ne.V = NULL;
  if (c->co->outlier_level == 0.0) {
    free(c->lin.e);
    c->lin.e = NULL;
  }

  /* step 4 */
  if (c->np > SIZE_MAX / sizeof(double) / 2048) {
    sbai_error(lg, "%llu parameters: too many for the gauge's vectors",
               (unsigned long long)c->np);
    return SBA_ERROR;
  }
  if (c->co->gauge == SBA_GAUGE_NULLSPACE) {
    size_t q;
    c->k = c->co->nullity;
    c->Q = malloc((c->np * c->k + 1) * sizeof(double));
    if (!c->Q) return SBA_ERROR;
    memcpy(c->Q, c->co->nullspace, c->np * c->k * sizeof(double));
    for (q = 0; q < (size_t)c->k * c->np; ++q)
      if (!isfinite(c->Q[q])) {
        sbai_error(lg, "nullspace[%llu] = %g (vector %llu) is not finite",
                   (unsigned long long)q, c->Q[q],
                   (unsigned long long)(q / c->np));
        return SBAI_NOT_PD;
      }
    if ((st = restrict_to_free(c))) return st;
  } else if (c->co->gauge == SBA_GAUGE_NUMERIC) {
    st = numeric_nullspace(c);
    if (st) return SBAI_NOT_PD; /* it said why */
  }
  cov->nullity = c->k;
  if (c->k && fix_gauge(c)) return SBAI_NOT_PD;
  phase(c, "the gauge");
  if (!c->k) { /* nothing left of the gauge */
    free(c->Q);
    c->Q = NULL;
  }

  /* step 5 */
  st = sbai_selinv_factor(&c->si, &c->st, dense, &bad);
  c->have_si = 1;
  if (st == SBAI_NOT_PD) {
    if (bad >= 0) param_name(c, (size_t)bad, name, sizeof name);
    sbai_error(lg, "the normal matrix is singular (%s%s): fix the gauge "
               "(hold cameras or points, or give or find the null space: "
               "gauge SBA_GAUGE_NULLSPACE or NUMERIC)",
               bad >= 0 ? "at " : "at an unknown parameter",
               bad >= 0 ? name : "");
    return SBAI_NOT_PD;
  }
  if (st != SBAI_OK) return SBA_ERROR;
  sbai_store_free(&c->st); /* factored: S itself is no longer needed */
  c->have_st = 0;
  phase(c, "S factored");
  if (c->ns && (st = sbai_cov_factor_border(c)) != 0) return st;
  if (c->ns) phase(c, "the border factored");
  if (sbai_selinv_invert(&c->si) != SBAI_OK) return SBA_ERROR;
  if (!dense && gather_z(c)) return SBA_ERROR;
  phase(c, "S inverted");
  cov->bytes = sbai_selinv_bytes(&c->si) + /* and the border's */
               (3 * c->mc * c->ns + 3 * c->ns * c->ns) * sizeof(double);
  if (c->k) {
    int a, b;
    c->X = malloc((c->np * c->k + 1) * sizeof(double));
    c->M = malloc(((size_t)c->k * c->k + 1) * sizeof(double));
    if (!c->X || !c->M) return SBA_ERROR;
    /* X = G M Q, M the metric's diagonal; c->M = (M Q)^T X */
    for (a = 0; a < c->k; ++a) {
      size_t q;
      for (q = 0; q < c->np; ++q)
        c->X[a * c->np + q] = in_metric(c, q) ? c->Q[a * c->np + q] : 0.0;
    }
    if (g_solve(c, c->X, c->k, c->need_points)) return SBA_ERROR;
    phase(c, "G Q solved");
    for (a = 0; a < c->k; ++a)
      for (b = 0; b < c->k; ++b) {
        double d = 0.0;
        size_t q;
        for (q = 0; q < c->np; ++q)
          if (in_metric(c, q)) d += c->Q[a * c->np + q] * c->X[b * c->np + q];
        c->M[a * c->k + b] = d;
      }
  }
  /* step 6: every camera's block, then every point's */
  c->cblk = malloc(((size_t)pb->m * c2 + 1) * sizeof(double));
  if (!c->cblk) return SBA_ERROR;
  for (j = 0; j < pb->m; ++j) {
    double *Cj = c->cblk + j * c2;
    zblock(c, j, j, Cj);
    sbai_cov_border_camera(c, j, Cj);
    sbai_cov_project(c, (size_t)j * cnp, cnp, (size_t)j * cnp, cnp, Cj);
  }
  return c->ns ? sbai_cov_shared_blocks(c) : 0;
}

SBA_PUBLIC int sba_covariance(const struct sba_problem *prob, const double *p,
                              const struct sba_options *opt,
                              const struct sba_cov_options *co,
                              struct sba_covariance *cov)
{
  static const struct sbai_front how = {"sba_covariance", SBAI_FRONT_EXT, 0,
                                        0};
  struct sba_options odef;
  struct sba_cov_options codef;
  struct sbai_log lg;
  struct cov c;
  double t0 = now(), *pc = NULL;
  int st, need_points;
  long nobs;

  if (!opt) {
    sba_options_default(&odef);
    opt = &odef;
  }
  if (!co) {
    sba_cov_options_default(&codef);
    co = &codef;
  }
  sbai_log_init(&lg, how.who, opt);
  if (!cov) {
    sbai_error(&lg, "cov is NULL");
    return SBA_ERROR;
  }
  memset(cov, 0, sizeof *cov);
  if (!prob || !p) {
    sbai_error(&lg, "%s is NULL", prob ? "p" : "prob");
    return SBA_ERROR;
  }
  if (check_cov_options(&lg, prob, co)) return SBA_ERROR;
  if (prob->cnp > 16 || prob->pnp > 16 || prob->mnp > 16 ||
      (prob->ng > 0 && prob->gnp > 16)) {
    sbai_error(&lg, "blocks of cnp %d, pnp %d, mnp %d%s: the covariance "
               "handles at most 16 parameters or numbers a block",
               prob->cnp, prob->pnp, prob->mnp,
               prob->ng > 0 && prob->gnp > 16 ? ", gnp > 16" : "");
    return SBA_ERROR;
  }
  memset(&c, 0, sizeof c);
  c.o = opt, c.co = co;
  if (sbai_front_open(&c.pb, prob, p, opt, &how)) return SBA_ERROR;
  if (sbai_front_numbers(&c.pb, prob, p)) {
    cov_free(&c);
    return SBA_ERROR;
  }
#ifdef _OPENMP
  {
    const int nmax = omp_get_max_threads();
    c.pb.nthreads = opt->nthreads > 0 && opt->nthreads < nmax ? opt->nthreads
                                                               : nmax;
  }
#else
  c.pb.nthreads = 1;
#endif
  if (c.pb.nthreads < 1) c.pb.nthreads = 1;
  c.pb.team = c.pb.nthreads;
  c.np = c.pb.nparams;
  c.need_points = co->points != SBA_COV_NONE || co->ncross > 0 ||
                  co->outlier_level > 0.0 ||
                  co->gauge_metric == SBA_GAUGE_METRIC_ALL;
  c.mc = (size_t)c.pb.m * c.pb.cnp;
  c.goff = c.pb.goff;
  c.ns = (size_t)c.pb.ng * c.pb.gnp;
  cov->cnp = c.pb.cnp, cov->pnp = c.pb.pnp, cov->mnp = c.pb.mnp;

  pc = malloc((c.np + 1) * sizeof(double));
  if (!pc) goto nomem;
  memcpy(pc, p, c.np * sizeof(double));
  c.tphase = t0;
  st = sbai_linearize(&c.pb, opt, pc, &c.lin);
  free(pc);
  if (st) goto fail; /* it said why */
  if ((st = decouple(&c)) == SBAI_NOT_PD) goto fail;
  if (st) goto nomem;
  phase(&c, "linearized");

  cov->cost = c.lin.cost, cov->sqerror = c.lin.sqerror;
  cov->measurements = c.pb.nvis;
  nobs = (long)c.pb.nvis * c.pb.mnp;

  if (c.pb.cnp == 0 || c.pb.pnp == 0) {
    cov->method = SBA_COV_DENSE; /* each block inverted in full */
    st = blockdiag(&c);
    if (!st && c.ns) st = sbai_cov_motion_border(&c);
  } else {
    st = through_schur(&c, cov);
  }
  if (st == SBAI_NOT_PD) goto fail;
  if (st) goto nomem;
  {
    size_t q;
    long nfree = 0;
    for (q = 0; q < c.np; ++q) nfree += c.freep[q];
    cov->parameters = nfree - c.weak;
  }
  cov->redundancy = nobs - (cov->parameters - cov->nullity);
  cov->sigma2_post =
      cov->redundancy > 0 ? cov->sqerror / (double)cov->redundancy : 0.0;
  cov->sigma2 = co->variance_factor ? cov->sigma2_post : 1.0;
  if (co->variance_factor && !(cov->sigma2 > 0.0)) {
    sbai_error(&c.pb.log, "no a posteriori variance factor: redundancy %ld, "
               "squared error %g", cov->redundancy, cov->sqerror);
    goto fail;
  }

  if (co->outlier_level > 0.0) {
    const size_t nv = (size_t)c.pb.nvis;
    int d;
    cov->threshold = sba_chi2_quantile(1.0 - co->outlier_level, c.pb.mnp);
    for (d = 1; d <= c.pb.mnp; ++d)
      c.thr[d] = sba_chi2_quantile(1.0 - co->outlier_level, d);
    cov->normalized = malloc((nv * c.pb.mnp + 1) * sizeof(double));
    cov->statistic = malloc((nv + 1) * sizeof(double));
    cov->outlier = calloc(nv + 1, 1);
    cov->dof = calloc(nv + 1, 1);
    if (!cov->normalized || !cov->statistic || !cov->outlier || !cov->dof)
      goto nomem;
    cov->chi2 = cov->sqerror;
    if (cov->redundancy > 0) {
      cov->chi2_low =
          sba_chi2_quantile(0.5 * co->outlier_level, (double)cov->redundancy);
      cov->chi2_high = sba_chi2_quantile(1.0 - 0.5 * co->outlier_level,
                                         (double)cov->redundancy);
      cov->chi2_pass =
          cov->chi2 >= cov->chi2_low && cov->chi2 <= cov->chi2_high;
    }
  }
  need_points = c.pb.pnp > 0 && c.pb.cnp > 0 &&
                (co->points != SBA_COV_NONE || cov->statistic);
  if (need_points) {
    c.pblk = malloc(((size_t)c.pb.n * c.pb.pnp * c.pb.pnp + 1) *
                    sizeof(double));
    if (!c.pblk || point_blocks(&c, cov)) goto nomem;
  } else if (cov->statistic) {
    qc_blockdiag(&c, cov);
  }
  phase(&c, "points' blocks and tests");
  if (inflation(&c, cov)) goto fail;
  if (cov->outlier) {
    size_t k;
    for (k = 0; k < (size_t)c.pb.nvis; ++k) {
      cov->noutliers += cov->outlier[k];
      cov->nuntested += isnan(cov->statistic[k]);
    }
  }
  if (copy_out(&c, cov)) goto nomem;
  if (co->ncross) {
    cov->cross_cam = malloc((size_t)co->ncross * sizeof(int));
    cov->cross_pt = malloc((size_t)co->ncross * sizeof(int));
    cov->cross_block = malloc((size_t)co->ncross * c.pb.cnp * c.pb.pnp *
                              sizeof(double));
    if (!cov->cross_cam || !cov->cross_pt || !cov->cross_block) goto nomem;
    cov->ncross = co->ncross;
    memcpy(cov->cross_cam, co->cross_cam, (size_t)co->ncross * sizeof(int));
    memcpy(cov->cross_pt, co->cross_pt, (size_t)co->ncross * sizeof(int));
    if (cross_blocks(&c, cov)) goto nomem;
  }
  cov->time = now() - t0;
  cov_free(&c);
  return 0;
nomem:
  sbai_error(&c.pb.log, "out of memory");
fail:
  cov_free(&c);
  sba_covariance_free(cov);
  return SBA_ERROR;
}

SBA_PUBLIC size_t sba_covariance_report(const struct sba_covariance *cov,
                                        char *buf, size_t size)
{
  char first[24] = "";
  int len;
  if (!cov) {
    if (buf && size) buf[0] = '\0';
    return 0;
  }
  if (cov->ndeficient && cov->deficient)
    snprintf(first, sizeof first, "%d", cov->deficient[0]);
  len = snprintf(
      buf, size,
      "covariance: %ld free parameters, gauge nullity %d, %s inverse, "
      "%.3f s\n"
      "ill-determined points (blocks NaN): %d%s%s\n"
      "sigma^2 a posteriori %.6g (%s), redundancy %ld, largest variance "
      "inflation %.3g\n"
      "chi^2 test: %.6g against [%.6g, %.6g]: %s\n"
      "outliers: %ld of %ld measurements (statistic above its chi^2(dof) "
      "quantile, %.4g for dof %d; %ld untested, without redundancy)\n",
      cov->parameters, cov->nullity,
      cov->method == SBA_COV_SPARSE ? "selected" : "dense", cov->time,
      cov->ndeficient, cov->ndeficient ? ", the first point " : "", first,
      cov->sigma2_post, cov->sigma2 == 1.0 ? "blocks with sigma^2 = 1"
                                           : "blocks scaled by it",
      cov->redundancy, cov->inflation, cov->chi2, cov->chi2_low,
      cov->chi2_high, cov->statistic ? (cov->chi2_pass ? "passed" : "failed")
                                     : "not made",
      cov->noutliers, cov->measurements, cov->threshold, cov->mnp,
      cov->nuntested);
  return len < 0 ? 0 : (size_t)len;
}
