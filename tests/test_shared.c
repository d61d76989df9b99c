/*
 * test_shared.c: parameters shared by several cameras (sba_ext.h, ng, gnp,
 * cam_group): intrinsics K = (f, cx, cy) common to groups of cameras of a
 * synthetic scene (synth_scene.c's poses and points, its measurements
 * made again with each group's K).
 *
 * - The callback's Jacobian (A_ij, B_ij, C_ij) equals central differences
 *   of the projections (the test's own, not the library's).
 * - One LM step (itmax 1) of every solver (dense, envelope, CHOLMOD, PCG
 *   with a tight tolerance, the block-diagonal one of motion only), with
 *   analytic and finite-difference Jacobians, fixed cameras and a fixed
 *   shared block, Marquardt damping, two groups and a camera of none:
 *   equal to the solution of the whole augmented normal equations
 *   (J^T J + mu I) dp = J^T e over the free parameters, built densely
 *   here and solved by a long double Cholesky.
 * - From a wrong K (f 8% off, the principal point 15 pixels off) the
 *   adjustment of noiseless measurements recovers the true K of each
 *   group, for each solver.
 * - One thread and two give the same iterates, bit for bit.
 * - Bad shared-block arguments are refused with a message naming them.
 *
 * Copyright (c) 2026 The sba developers.  BSD-2-Clause, see LICENSE.
 */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "sba_ext.h"
#include "shared_scene.h"
#include "synth_scene.h"

/* the crsm of the lists: row i the cameras of point i, val the
   measurement */
static void make_idx(struct shared_setup *s, struct sba_crsm *idx)
{
  int k;
  idx->nr = s->sc.n, idx->nc = s->sc.m, idx->nnz = s->sc.nvis;
  idx->rowptr = s->obs_ptr;
  idx->colidx = s->obs_cam;
  idx->val = malloc((size_t)s->sc.nvis * sizeof(int));
  for (k = 0; idx->val && k < s->sc.nvis; ++k) idx->val[k] = k;
}

/* the analytic Jacobian against the test's central differences */
static void check_jacobian(struct shared_setup *s)
{
  struct sba_crsm idx;
  const size_t nx = (size_t)s->sc.nvis * 2;
  const size_t stride = s->mot ? 12 : 18, nj = (size_t)s->sc.nvis * (stride + 6);
  double *jac = malloc(nj * sizeof(double)), *J = malloc(nx * s->plen * sizeof(double));
  double *hp = malloc(nx * sizeof(double)), *hm = malloc(nx * sizeof(double));
  double *p = malloc(s->plen * sizeof(double)), worst = 0.0;
  size_t q, r;
  int i, k;
  make_idx(s, &idx);
  if (!jac || !J || !hp || !hm || !p || !idx.val) {
    CHECK(0, "out of memory in the test");
    goto done;
  }
  memcpy(p, s->pstart, s->plen * sizeof(double));
  shared_fjac(p, &idx, NULL, NULL, jac, &s->md);
  for (q = 0; q < s->plen; ++q) { /* column q of the dense Jacobian */
    const double v = p[q], d = 1e-6 * (fabs(v) > 1.0 ? fabs(v) : 1.0);
    p[q] = v + d;
    shared_func(p, &idx, NULL, NULL, hp, &s->md);
    p[q] = v - d;
    shared_func(p, &idx, NULL, NULL, hm, &s->md);
    p[q] = v;
    for (r = 0; r < nx; ++r) J[r * s->plen + q] = (hp[r] - hm[r]) / (2 * d);
  }
  for (i = 0; i < s->sc.n; ++i)
    for (k = s->obs_ptr[i]; k < s->obs_ptr[i + 1]; ++k) {
      const int j = s->obs_cam[k], h = s->group[j];
      const size_t goff = (size_t)s->sc.m * 6 + (s->mot ? 0 : (size_t)s->sc.n * 3);
      int rr, c;
      for (rr = 0; rr < 2; ++rr) {
        const double *row = J + ((size_t)k * 2 + rr) * s->plen;
        const double *A = jac + (size_t)k * stride;
        const double *C = jac + (size_t)s->sc.nvis * stride + (size_t)k * 6;
        double e;
        for (c = 0; c < 6; ++c) {
          e = fabs(A[rr * 6 + c] - row[6 * j + c]) / (1.0 + fabs(row[6 * j + c]));
          if (e > worst) worst = e;
        }
        for (c = 0; !s->mot && c < 3; ++c) {
          const double f = row[6 * s->sc.m + 3 * i + c];
          e = fabs(A[12 + rr * 3 + c] - f) / (1.0 + fabs(f));
          if (e > worst) worst = e;
        }
        for (c = 0; h >= 0 && c < 3; ++c) {
          const double f = row[goff + 3 * (size_t)h + c];
          e = fabs(C[rr * 3 + c] - f) / (1.0 + fabs(f));
          if (e > worst) worst = e;
        }
      }
    }
  CHECK(worst < 1e-6, "%s: analytic (A, B, C) against central differences: "
        "worst relative difference %g", s->mot ? "mot" : "motstr", worst);
done:
  free(idx.val);
  free(jac);
  free(J);
  free(hp);
  free(hm);
  free(p);
}

/* Solves a x = b (k x k SPD, row-major, destroyed) in long double.
   0 or -1. */
static int ld_solve(long double *a, long double *b, int k)
{
  int i, j, t;
  for (j = 0; j < k; ++j) {
    long double d = a[(size_t)j * k + j];
    for (t = 0; t < j; ++t) d -= a[(size_t)j * k + t] * a[(size_t)j * k + t];
    if (!(d > 0)) return -1;
    a[(size_t)j * k + j] = sqrtl(d);
    for (i = j + 1; i < k; ++i) {
      long double s2 = a[(size_t)i * k + j];
      for (t = 0; t < j; ++t) s2 -= a[(size_t)i * k + t] * a[(size_t)j * k + t];
      a[(size_t)i * k + j] = s2 / a[(size_t)j * k + j];
    }
  }
  for (i = 0; i < k; ++i) {
    for (t = 0; t < i; ++t) b[i] -= a[(size_t)i * k + t] * b[t];
    b[i] /= a[(size_t)i * k + i];
  }
  for (i = k - 1; i >= 0; --i) {
    for (t = i + 1; t < k; ++t) b[i] -= a[(size_t)t * k + i] * b[t];
    b[i] /= a[(size_t)i * k + i];
  }
  return 0;
}

/* The dense step over the free parameters (free[q] nonzero): J from the
   analytic blocks, H = J^T J, g = J^T e, mu = tau max diag H (additive),
   or tau with unit-norm columns (Marquardt: H + mu diag H).  0 or -1. */
static int dense_step(struct shared_setup *s, const char *freep, double tau,
                      int marquardt, double *dp)
{
  struct sba_crsm idx;
  const size_t nx = (size_t)s->sc.nvis * 2, np = s->plen;
  const size_t stride = s->mot ? 12 : 18;
  const size_t goff = (size_t)s->sc.m * 6 + (s->mot ? 0 : (size_t)s->sc.n * 3);
  double *jac = malloc((size_t)s->sc.nvis * (stride + 6) * sizeof(double));
  double *hx = malloc(nx * sizeof(double)), *Jr = calloc(np, sizeof(double));
  long double *H = calloc(np * np, sizeof(long double));
  long double *g = calloc(np, sizeof(long double)), dmax = 0;
  int *col = malloc(np * sizeof(int)), nf = 0, i, k, rc = -1;
  size_t q, t;
  make_idx(s, &idx);
  if (!jac || !hx || !Jr || !H || !g || !col || !idx.val) goto done;
  shared_fjac(s->pstart, &idx, NULL, NULL, jac, &s->md);
  shared_func(s->pstart, &idx, NULL, NULL, hx, &s->md);
  for (q = 0; q < np; ++q) col[q] = freep[q] ? nf++ : -1;
  for (i = 0; i < s->sc.n; ++i)
    for (k = s->obs_ptr[i]; k < s->obs_ptr[i + 1]; ++k) {
      const int j = s->obs_cam[k], h = s->group[j];
      int rr, c;
      for (rr = 0; rr < 2; ++rr) {
        const double *A = jac + (size_t)k * stride;
        const double *C = jac + (size_t)s->sc.nvis * stride + (size_t)k * 6;
        const double e = s->x[2 * k + rr] - hx[2 * k + rr];
        memset(Jr, 0, np * sizeof(double));
        for (c = 0; c < 6; ++c) Jr[6 * j + c] = A[rr * 6 + c];
        for (c = 0; !s->mot && c < 3; ++c)
          Jr[6 * (size_t)s->sc.m + 3 * i + c] = A[12 + rr * 3 + c];
        for (c = 0; h >= 0 && c < 3; ++c) Jr[goff + 3 * (size_t)h + c] = C[rr * 3 + c];
        for (q = 0; q < np; ++q) {
          if (col[q] < 0 || Jr[q] == 0.0) continue;
          g[col[q]] += (long double)Jr[q] * e;
          for (t = 0; t < np; ++t)
            if (col[t] >= 0)
              H[(size_t)col[q] * nf + col[t]] += (long double)Jr[q] * Jr[t];
        }
      }
    }
  for (q = 0; q < (size_t)nf; ++q)
    if (H[q * nf + q] > dmax) dmax = H[q * nf + q];
  for (q = 0; q < (size_t)nf; ++q)
    H[q * nf + q] += marquardt ? tau * (H[q * nf + q] > 0 ? H[q * nf + q] : 1)
                               : tau * dmax;
  if (ld_solve(H, g, nf)) goto done;
  for (q = 0; q < np; ++q) dp[q] = col[q] < 0 ? 0.0 : (double)g[col[q]];
  rc = 0;
done:
  free(idx.val);
  free(jac);
  free(hx);
  free(Jr);
  free(H);
  free(g);
  free(col);
  return rc;
}

static const int solvers[] = {SBA_SOLVER_DENSE, SBA_SOLVER_SPARSE,
                              SBA_SOLVER_CHOLMOD, SBA_SOLVER_PCG};
static const char *solver_names[] = {"dense", "sparse", "cholmod", "pcg"};

/* one step of each solver against the dense step */
static void step_case(struct shared_setup *s, const char *tag, int analytic,
                      int nfixcam, int fixgroup, int marquardt)
{
  const size_t np = s->plen;
  const size_t goff = (size_t)s->sc.m * 6 + (s->mot ? 0 : (size_t)s->sc.n * 3);
  double *dpd = malloc(np * sizeof(double)), *p = malloc(np * sizeof(double));
  char *freep = malloc(np), *camfix = calloc((size_t)s->sc.m, 1);
  char *gfix = calloc((size_t)s->ng + 1, 1);
  struct sba_problem pr;
  struct sba_options o;
  struct sba_result res;
  const double tau = 1e-3;
  size_t q;
  int j, v, ret, nsolv = s->mot ? 1 : 4;

  if (!dpd || !p || !freep || !camfix || !gfix) {
    CHECK(0, "out of memory in the test");
    goto done;
  }
  for (j = 0; j < nfixcam; ++j) camfix[j] = 1;
  if (fixgroup) gfix[0] = 1;
  for (q = 0; q < np; ++q) freep[q] = 1;
  for (j = 0; j < nfixcam; ++j) memset(freep + 6 * j, 0, 6);
  if (fixgroup) memset(freep + goff, 0, GNP);
  if (dense_step(s, freep, tau, marquardt, dpd)) {
    CHECK(0, "%s: the test's dense system is not positive definite", tag);
    goto done;
  }
  shared_problem(s, &pr, analytic);
  for (v = 0; v < nsolv; ++v) {
    double d2 = 0.0, n2 = 0.0, gd2 = 0.0, gn2 = 0.0;
    sba_options_default(&o);
    o.tau = tau;
    o.itmax = 1;
    o.eps1 = o.eps2 = o.eps3 = 0.0;
    o.cam_fixed = camfix;
    o.shared_fixed = gfix;
    o.damping = marquardt ? SBA_DAMP_MARQUARDT : SBA_DAMP_ADDITIVE;
    o.linear_solver = solvers[v];
    o.pcg_eta = 1e-13;
    o.pcg_maxit = 5000;
    memcpy(p, s->pstart, np * sizeof(double));
    ret = sba_ext_levmar(&pr, p, &o, &res);
    CHECK(ret == 1 && res.accepted == 1 && res.rejected == 0,
          "%s %s: one accepted step expected, got %d iterations, %d "
          "accepted, %d rejected", tag, s->mot ? "blockdiag" : solver_names[v],
          ret, res.accepted, res.rejected);
    for (q = 0; q < np; ++q) {
      const double e = p[q] - s->pstart[q] - dpd[q];
      d2 += e * e, n2 += dpd[q] * dpd[q];
      if (q >= goff) gd2 += e * e, gn2 += dpd[q] * dpd[q];
      if (!freep[q] && p[q] != s->pstart[q]) {
        CHECK(0, "%s %s: fixed parameter %lu moved", tag, solver_names[v],
              (unsigned long)q);
        break;
      }
    }
    CHECK(sqrt(d2) <= (analytic ? 1e-7 : 1e-5) * sqrt(n2),
          "%s %s: ||dp - dp_dense|| = %g of ||dp_dense|| = %g", tag,
          s->mot ? "blockdiag" : solver_names[v], sqrt(d2), sqrt(n2));
    CHECK(fixgroup && s->ng == 1 ? gn2 == 0.0 : sqrt(gd2) <= (analytic ? 1e-7 : 1e-5) * sqrt(gn2),
          "%s %s: the shared step differs by %g of %g", tag,
          s->mot ? "blockdiag" : solver_names[v], sqrt(gd2), sqrt(gn2));
  }
done:
  free(dpd);
  free(p);
  free(freep);
  free(camfix);
  free(gfix);
}

/* from the wrong K, noiseless: the true K of each group */
static void recover_case(struct shared_setup *s, const char *tag, int analytic)
{
  const size_t np = s->plen;
  const size_t goff = (size_t)s->sc.m * 6 + (s->mot ? 0 : (size_t)s->sc.n * 3);
  double *p = malloc(np * sizeof(double));
  char camfix[64] = {0};
  struct sba_problem pr;
  struct sba_options o;
  struct sba_result res;
  int v, h, c, nsolv = s->mot ? 1 : 4;
  if (!p) {
    CHECK(0, "out of memory in the test");
    return;
  }
  camfix[0] = camfix[1] = 1; /* the gauge: two cameras held */
  shared_problem(s, &pr, analytic);
  for (v = 0; v < nsolv; ++v) {
    double worst = 0.0;
    sba_options_default(&o);
    o.itmax = 200;
    o.cam_fixed = camfix;
    o.linear_solver = solvers[v];
    o.eps1 = o.eps2 = o.eps3 = 1e-20;
    memcpy(p, s->pstart, np * sizeof(double));
    memcpy(p, s->ptrue, 12 * sizeof(double)); /* the held cameras */
    CHECK(sba_ext_levmar(&pr, p, &o, &res) > 0, "%s: adjustment failed", tag);
    for (h = 0; h < s->ng; ++h)
      for (c = 0; c < GNP; ++c) {
        const double t = s->ptrue[goff + (size_t)h * GNP + c];
        const double e = fabs(p[goff + (size_t)h * GNP + c] - t) / fabs(t);
        if (e > worst) worst = e;
      }
    CHECK(worst < 1e-7 && res.final_error < 1e-12 * res.initial_error,
          "%s %s: shared K recovered to %g (relative), cost %g from %g", tag,
          s->mot ? "blockdiag" : solver_names[v], worst, res.final_error,
          res.initial_error);
  }
  free(p);
}

/* one thread and two: the same iterates, bit for bit (the border's point
   chunks are fixed and summed in order) */
static void threads_case(struct shared_setup *s)
{
  const size_t np = s->plen;
  double *p1 = malloc(np * sizeof(double)), *p2 = malloc(np * sizeof(double));
  struct sba_problem pr;
  struct sba_options o;
  int v, t;
  if (!p1 || !p2) {
    CHECK(0, "out of memory in the test");
    free(p1);
    free(p2);
    return;
  }
  shared_problem(s, &pr, 1);
  for (v = 0; v < 4; ++v) {
    for (t = 1; t <= 2; ++t) {
      double *p = t == 1 ? p1 : p2;
      sba_options_default(&o);
      o.itmax = 5;
      o.nthreads = t;
      o.linear_solver = solvers[v];
      memcpy(p, s->pstart, np * sizeof(double));
      sba_ext_levmar(&pr, p, &o, NULL);
    }
    CHECK(memcmp(p1, p2, np * sizeof(double)) == 0,
          "%s: 1 and 2 threads give different iterates", solver_names[v]);
  }
  free(p1);
  free(p2);
}

/* a NaN in a C block (of the last group): stopped with reason 7 */
static void nan_case(struct shared_setup *s)
{
  struct sba_problem pr;
  struct sba_result res;
  double *p = malloc(s->plen * sizeof(double));
  if (!p) return;
  memset(&res, 0, sizeof res);
  memcpy(p, s->pstart, s->plen * sizeof(double));
  shared_problem(s, &pr, 1);
  s->md.nan_c = 1;
  CHECK(sba_ext_levmar(&pr, p, NULL, &res) == 0 &&
            res.stop_reason == SBA_STOP_NONFINITE,
        "%d groups, a NaN in C_ij: stop reason %d, expected 7", s->ng,
        res.stop_reason);
  s->md.nan_c = 0;
  free(p);
}

/* bad arguments: a message naming the problem, SBA_ERROR */
static char last_msg[512];
static void grab(int level, const char *text, void *data)
{
  (void)data;
  if (level == SBA_MSG_ERROR) snprintf(last_msg, sizeof last_msg, "%s", text);
}

static void bad_case(struct shared_setup *s)
{
  struct sba_problem pr;
  struct sba_options o;
  double *p = malloc(s->plen * sizeof(double));
  int bad[64], j;
  if (!p) return;
  sba_options_default(&o);
  o.message = grab;
  memcpy(p, s->pstart, s->plen * sizeof(double));
  shared_problem(s, &pr, 1);
  for (j = 0; j < s->sc.m; ++j) bad[j] = s->group[j];
  bad[3] = s->ng;
  pr.cam_group = bad;
  last_msg[0] = 0;
  CHECK(sba_ext_levmar(&pr, p, &o, NULL) == SBA_ERROR &&
            strstr(last_msg, "cam_group[3]"),
        "cam_group out of range: message '%s'", last_msg);
  shared_problem(s, &pr, 1);
  pr.gnp = 0;
  CHECK(sba_ext_levmar(&pr, p, &o, NULL) == SBA_ERROR &&
            strstr(last_msg, "gnp = 0"),
        "gnp 0: message '%s'", last_msg);
  shared_problem(s, &pr, 1);
  pr.cam_group = NULL;
  CHECK(sba_ext_levmar(&pr, p, &o, NULL) == SBA_ERROR &&
            strstr(last_msg, "cam_group is NULL"),
        "cam_group NULL: message '%s'", last_msg);
  shared_problem(s, &pr, 1);
  pr.ng = -2;
  CHECK(sba_ext_levmar(&pr, p, &o, NULL) == SBA_ERROR &&
            strstr(last_msg, "ng = -2"),
        "ng < 0: message '%s'", last_msg);
  shared_problem(s, &pr, 1);
  p[s->plen - 1] = NAN;
  CHECK(sba_ext_levmar(&pr, p, &o, NULL) == SBA_ERROR &&
            strstr(last_msg, "shared block"),
        "a NaN shared parameter: message '%s'", last_msg);
  free(p);
}

int main(void)
{
  struct shared_setup s;
  synth_begin("test_shared");

  /* one shared K, motion and structure */
  if (shared_setup_make(&s, 60, 10, 1, 0, 0, 0.5, 7)) return 1;
  check_jacobian(&s);
  step_case(&s, "one K", 1, 0, 0, 0);
  step_case(&s, "one K, fd", 0, 0, 0, 0);
  step_case(&s, "one K, 2 cameras fixed", 1, 2, 0, 0);
  step_case(&s, "one K fixed", 1, 1, 1, 0);
  step_case(&s, "one K, Marquardt", 1, 0, 0, 1);
  bad_case(&s);
  nan_case(&s);
  shared_setup_free(&s);
  if (shared_setup_make(&s, 60, 10, 1, 0, 0, 0.0, 7)) return 1;
  recover_case(&s, "one K recovered", 1);
  recover_case(&s, "one K recovered, fd", 0);
  shared_setup_free(&s);

  /* three groups and a camera of none */
  if (shared_setup_make(&s, 70, 12, 3, 1, 0, 0.5, 11)) return 1;
  check_jacobian(&s);
  step_case(&s, "3 groups", 1, 1, 0, 0);
  step_case(&s, "3 groups, first fixed", 1, 0, 1, 0);
  threads_case(&s);
  nan_case(&s);
  shared_setup_free(&s);
  if (shared_setup_make(&s, 70, 12, 3, 1, 0, 0.0, 11)) return 1;
  recover_case(&s, "3 groups recovered", 1);
  shared_setup_free(&s);

  /* motion only */
  if (shared_setup_make(&s, 60, 10, 2, 0, 1, 0.5, 5)) return 1;
  check_jacobian(&s);
  step_case(&s, "motion only", 1, 1, 0, 0);
  step_case(&s, "motion only, fd", 0, 0, 0, 0);
  shared_setup_free(&s);
  if (shared_setup_make(&s, 60, 10, 2, 0, 1, 0.0, 5)) return 1;
  recover_case(&s, "motion only recovered", 1);
  shared_setup_free(&s);
  return synth_finish("test_shared");
}
