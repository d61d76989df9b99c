/*
 * test_linsolve.c: the dense helpers of linsolve.c against independent
 * computations: solutions x of A x = B are compared with the x_true that
 * built B = A x_true, residuals with ||A|| ||x||, inverses through A A^-1 = I,
 * the pseudo-inverse with one built from known singular vectors, and the
 * failure cases (not positive definite, singular, bad arguments).
 */
#include <limits.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "sba.h"

static int nchecks, nfail;

static void check(int ok, const char *what, int m, int colmaj)
{
  nchecks++;
  if (ok) return;
  nfail++;
  printf("test_linsolve: FAILED: %s (m = %d, %s)\n", what, m,
         colmaj ? "column-major" : "row-major");
}

/* ---- deterministic random numbers ---- */
static unsigned long long rng_state = 88172645463325252ULL;

static double urand(void) /* uniform in [-1, 1) */
{
  rng_state ^= rng_state << 13;
  rng_state ^= rng_state >> 7;
  rng_state ^= rng_state << 17;
  return (double)(rng_state >> 11) / 4503599627370496.0 - 1.0;
}

/* ---- reference dense algebra on logical matrices a[i][j] = a[i*m+j] ---- */

/* y = a x (long double accumulation) */
static void matvec(const double *a, const double *x, double *y, int m)
{
  int i, j;
  for (i = 0; i < m; i++) {
    long double s = 0.0L;
    for (j = 0; j < m; j++) s += (long double)a[i * m + j] * x[j];
    y[i] = (double)s;
  }
}

/* c = a b */
static void matmul(const double *a, const double *b, double *c, int m)
{
  int i, j, k;
  for (i = 0; i < m; i++)
    for (j = 0; j < m; j++) {
      long double s = 0.0L;
      for (k = 0; k < m; k++) s += (long double)a[i * m + k] * b[k * m + j];
      c[i * m + j] = (double)s;
    }
}

static double vnorm(const double *v, int m)
{
  double s = 0.0;
  int i;
  for (i = 0; i < m; i++) s += v[i] * v[i];
  return sqrt(s);
}

static double fnorm(const double *a, int m) { return vnorm(a, m * m); }

/* relative distance ||u - v|| / ||v|| (absolute if v = 0) */
static double reldiff(const double *u, const double *v, int m)
{
  double s = 0.0, n = vnorm(v, m);
  int i;
  for (i = 0; i < m; i++) s += (u[i] - v[i]) * (u[i] - v[i]);
  return n > 0.0 ? sqrt(s) / n : sqrt(s);
}

/* max |a b - I| */
static double inv_err(const double *a, const double *b, int m)
{
  double *c = malloc(sizeof(double) * m * m), e = 0.0;
  int i, j;
  matmul(a, b, c, m);
  for (i = 0; i < m; i++)
    for (j = 0; j < m; j++) {
      double d = fabs(c[i * m + j] - (i == j ? 1.0 : 0.0));
      if (d > e) e = d;
    }
  free(c);
  return e;
}

/* store logical a in the layout asked for */
static void store(const double *a, double *s, int m, int colmaj)
{
  int i, j;
  for (i = 0; i < m; i++)
    for (j = 0; j < m; j++) s[colmaj ? j * m + i : i * m + j] = a[i * m + j];
}

/* ---- test matrices (logical, row-major) ---- */

/* nonsymmetric, well conditioned, needing row pivoting: a row permutation
   of a diagonally dominant matrix */
static void gen_general(double *a, int m)
{
  int i, j;
  for (i = 0; i < m; i++) {
    int r = (i * 7 + 3) % m; /* row i of the dominant matrix goes to ... */
    if (m % 7 == 0) r = m - 1 - i; /* ... a permutation in either case */
    for (j = 0; j < m; j++) a[r * m + j] = urand() + (i == j ? 2.0 * m : 0.0);
  }
}

/* symmetric positive definite: G^T G / m + I */
static void gen_spd(double *a, int m)
{
  double *g = malloc(sizeof(double) * m * m);
  int i, j, k;
  for (i = 0; i < m * m; i++) g[i] = urand();
  for (i = 0; i < m; i++)
    for (j = 0; j < m; j++) {
      double s = 0.0;
      for (k = 0; k < m; k++) s += g[k * m + i] * g[k * m + j];
      a[i * m + j] = s / m + (i == j ? 1.0 : 0.0);
    }
  for (i = 0; i < m; i++) /* exactly symmetric */
    for (j = 0; j < i; j++) a[i * m + j] = a[j * m + i];
  free(g);
}

/* symmetric indefinite, well conditioned: random symmetric plus a diagonal
   of alternating sign, with 2x2 zero-diagonal blocks when m is even */
static void gen_symindef(double *a, int m)
{
  int i, j;
  for (i = 0; i < m; i++)
    for (j = 0; j <= i; j++) a[i * m + j] = a[j * m + i] = 0.5 * urand();
  for (i = 0; i < m; i++) a[i * m + i] += (i % 2 ? -1.0 : 1.0) * m;
  if (m % 2 == 0 && m >= 2) /* force 2x2 pivots in the first block */
    for (i = 0; i < 2; i++)
      for (j = 0; j < m; j++) {
        if (i != j)
          a[i * m + j] = a[j * m + i] = (j < 2 ? m : 0.1 * urand());
        else
          a[i * m + i] = 0.0;
      }
  for (i = 0; i < m; i++)
    for (j = 0; j < i; j++) a[i * m + j] = a[j * m + i];
}

/* ---- the solvers ---- */

typedef int (*solver_t)(double *, double *, double *, int, int);

/* solve with f on logical a and check x against x_true, the residual, and
   that A and B are unchanged */
static void check_solver(solver_t f, const char *name, const double *a,
                         int m, int colmaj, double tol)
{
  double *s = malloc(sizeof(double) * m * m), *s0 = malloc(sizeof(double) * m * m);
  double *xt = malloc(sizeof(double) * m), *b = malloc(sizeof(double) * m);
  double *b0 = malloc(sizeof(double) * m), *x = malloc(sizeof(double) * m);
  double *r = malloc(sizeof(double) * m);
  char what[128];
  int i, ret;
  for (i = 0; i < m; i++) xt[i] = urand() + 0.5;
  matvec(a, xt, b, m);
  memcpy(b0, b, sizeof(double) * m);
  store(a, s, m, colmaj);
  memcpy(s0, s, sizeof(double) * m * m);
  for (i = 0; i < m; i++) x[i] = 1e300; /* garbage: x is output only */
  ret = f(s, b, x, m, colmaj);
  snprintf(what, sizeof what, "%s returns 1", name);
  check(ret == 1, what, m, colmaj);
  if (ret != 1) goto done;
  snprintf(what, sizeof what, "%s: x == x_true (rel. err %.3g)", name,
           reldiff(x, xt, m));
  check(reldiff(x, xt, m) <= tol, what, m, colmaj);
  matvec(a, x, r, m);
  for (i = 0; i < m; i++) r[i] -= b0[i];
  snprintf(what, sizeof what, "%s: small residual", name);
  check(vnorm(r, m) <= tol * fnorm(a, m) * vnorm(x, m), what, m, colmaj);
  snprintf(what, sizeof what, "%s leaves A and B intact", name);
  check(!memcmp(s, s0, sizeof(double) * m * m) &&
            !memcmp(b, b0, sizeof(double) * m),
        what, m, colmaj);
  /* x may alias B */
  memcpy(x, b0, sizeof(double) * m);
  ret = f(s, x, x, m, colmaj);
  snprintf(what, sizeof what, "%s with x == B", name);
  check(ret == 1 && reldiff(x, xt, m) <= tol, what, m, colmaj);
done:
  free(s); free(s0); free(xt); free(b); free(b0); free(x); free(r);
}

/* f must refuse the logical matrix a (returns 0) */
static void check_refuses(solver_t f, const char *name, const double *a,
                          int m, int colmaj)
{
  double *s = malloc(sizeof(double) * m * m), *b = malloc(sizeof(double) * m);
  double *x = malloc(sizeof(double) * m);
  int i;
  for (i = 0; i < m; i++) b[i] = 1.0 + i;
  store(a, s, m, colmaj);
  check(f(s, b, x, m, colmaj) == 0, name, m, colmaj);
  free(s); free(b); free(x);
}

static const struct {
  solver_t f;
  const char *name;
  int sym; /* 0 general, 1 symmetric indefinite, 2 SPD only */
} solvers[] = {
  {sba_Axb_QR, "sba_Axb_QR", 0},       {sba_Axb_QRnoQ, "sba_Axb_QRnoQ", 0},
  {sba_Axb_LU, "sba_Axb_LU", 0},       {sba_Axb_SVD, "sba_Axb_SVD", 0},
  {sba_Axb_LDLt, "sba_Axb_LDLt", 1},   {sba_Axb_BK, "sba_Axb_BK", 1},
  {sba_Axb_Chol, "sba_Axb_Chol", 2},
};
#define NSOLVERS ((int)(sizeof solvers / sizeof solvers[0]))

static void test_solvers(void)
{
  static const int sizes[] = {1, 2, 3, 4, 5, 7, 8, 13, 16, 21, 24, 33, 47, 60};
  double *a = malloc(sizeof(double) * 60 * 60);
  int si, k, colmaj, m;
  for (si = 0; si < (int)(sizeof sizes / sizeof sizes[0]); si++) {
    m = sizes[si];
    for (colmaj = 0; colmaj <= 1; colmaj++)
      for (k = 0; k < NSOLVERS; k++) {
        gen_spd(a, m);
        check_solver(solvers[k].f, solvers[k].name, a, m, colmaj, 1e-9);
        if (solvers[k].sym <= 1) {
          gen_symindef(a, m);
          check_solver(solvers[k].f, solvers[k].name, a, m, colmaj, 1e-9);
        }
        if (solvers[k].sym == 0) {
          gen_general(a, m);
          check_solver(solvers[k].f, solvers[k].name, a, m, colmaj, 1e-9);
        }
      }
  }
  free(a);
}

/* the symmetric solvers read one triangle only (Chol and BK the upper, LDLt
   the lower, in A's own layout): the other holds NaNs here */
static void test_triangles(void)
{
  static const int sizes[] = {1, 2, 5, 12, 33};
  double a[33 * 33], s[33 * 33], xt[33], b[33], x[33];
  double nan = strtod("NAN", NULL);
  int si, i, j, m, colmaj, k;
  static const struct { solver_t f; const char *name; int upper; } sym[] = {
    {sba_Axb_Chol, "sba_Axb_Chol reads only the upper triangle", 1},
    {sba_Axb_BK, "sba_Axb_BK reads only the upper triangle", 1},
    {sba_Axb_LDLt, "sba_Axb_LDLt reads only the lower triangle", 0},
  };
  for (si = 0; si < (int)(sizeof sizes / sizeof sizes[0]); si++)
    for (colmaj = 0; colmaj <= 1; colmaj++)
      for (k = 0; k < 3; k++) {
        m = sizes[si];
        gen_spd(a, m);
        for (i = 0; i < m; i++) xt[i] = urand();
        matvec(a, xt, b, m);
        for (i = 0; i < m; i++)
          for (j = 0; j < m; j++)
            if (sym[k].upper ? j < i : j > i) a[i * m + j] = nan;
        store(a, s, m, colmaj);
        check(sym[k].f(s, b, x, m, colmaj) == 1 && reldiff(x, xt, m) < 1e-9,
              sym[k].name, m, colmaj);
      }
}

/* failures: not positive definite, exactly singular, bad arguments */
static void test_failures(void)
{
  double a[36], s[36], b[6] = {1, 2, 3, 4, 5, 6}, x[6];
  int k, i, m = 6, colmaj;
  for (colmaj = 0; colmaj <= 1; colmaj++) {
    /* symmetric indefinite: Chol must refuse */
    gen_symindef(a, m);
    check_refuses(sba_Axb_Chol, "sba_Axb_Chol refuses an indefinite A", a, m,
                  colmaj);
    /* zero row and column: every factorization must refuse */
    gen_spd(a, m);
    for (i = 0; i < m; i++) a[2 * m + i] = a[i * m + 2] = 0.0;
    for (k = 0; k < NSOLVERS; k++)
      if (solvers[k].f != sba_Axb_SVD)
        check_refuses(solvers[k].f, solvers[k].name, a, m, colmaj);
    /* two equal rows: LU must refuse */
    gen_general(a, m);
    memcpy(a + 4 * m, a + 1 * m, sizeof(double) * m);
    check_refuses(sba_Axb_LU, "sba_Axb_LU refuses equal rows", a, m, colmaj);
  }
  /* A == NULL: nothing to release, returns 1; bad arguments return 0 */
  for (k = 0; k < NSOLVERS; k++) {
    check(solvers[k].f(NULL, b, x, m, 0) == 1, "A == NULL returns 1", m, 0);
    gen_spd(a, m);
    memcpy(s, a, sizeof s);
    check(solvers[k].f(s, NULL, x, m, 0) == 0, "B == NULL returns 0", m, 0);
    check(solvers[k].f(s, b, NULL, m, 0) == 0, "x == NULL returns 0", m, 0);
    check(solvers[k].f(s, b, x, 0, 0) == 0, "m == 0 returns 0", 0, 0);
    check(solvers[k].f(s, b, x, -3, 0) == 0, "m < 0 returns 0", -3, 0);
  }
  check(sba_Axb_CG(NULL, b, x, m, 10, 1e-10, 0, 0) == 1, "CG: A == NULL", m, 0);
  check(sba_symat_invert_LU(NULL, m) == 1, "invert_LU: A == NULL", m, 0);
  check(sba_symat_invert_Chol(NULL, m) == 1, "invert_Chol: A == NULL", m, 0);
  check(sba_symat_invert_BK(NULL, m) == 1, "invert_BK: A == NULL", m, 0);
  check(sba_mat_cholinv(NULL, s, m) == 1, "cholinv: A == NULL", m, 0);
  gen_spd(a, m);
  check(sba_symat_invert_LU(a, 0) == 0, "invert_LU: m == 0", 0, 0);
  check(sba_symat_invert_Chol(a, 0) == 0, "invert_Chol: m == 0", 0, 0);
  check(sba_symat_invert_BK(a, 0) == 0, "invert_BK: m == 0", 0, 0);
  check(sba_mat_cholinv(a, NULL, m) == 0, "cholinv: B == NULL", m, 0);
  check(sba_mat_cholinv(a, s, 0) == 0, "cholinv: m == 0", 0, 0);
}

/* a NaN or an Inf in A or B: every helper fails promptly (issue 11:
   dgesvd looped for ever on a NaN, others returned NaNs as a success);
   and a huge m is refused before A is read (its m*m does not fit) */
static void test_nonfinite(void)
{
  double a[36], s[36], b[6] = {1, 2, 3, 4, 5, 6}, bb[6], x[6];
  const double bad[2] = {NAN, -INFINITY};
  int k, m = 6, colmaj, v;
  for (v = 0; v < 2; v++)
    for (colmaj = 0; colmaj <= 1; colmaj++) {
      for (k = 0; k < NSOLVERS; k++) {
        gen_spd(a, m);
        memcpy(s, a, sizeof s);
        s[7] = bad[v];
        check(solvers[k].f(s, b, x, m, colmaj) == 0, "a non-finite A fails",
              m, colmaj);
        memcpy(s, a, sizeof s);
        memcpy(bb, b, sizeof bb);
        bb[5] = bad[v];
        check(solvers[k].f(s, bb, x, m, colmaj) == 0, "a non-finite B fails",
              m, colmaj);
      }
      gen_spd(a, m);
      a[35] = bad[v];
      memcpy(s, a, sizeof s);
      check(sba_Axb_CG(s, b, x, m, 10, 1e-10, 0, colmaj) == 0,
            "CG: a non-finite A fails", m, colmaj);
      memcpy(s, a, sizeof s);
      check(sba_symat_invert_LU(s, m) == 0, "invert_LU: non-finite A", m, 0);
      memcpy(s, a, sizeof s);
      check(sba_symat_invert_Chol(s, m) == 0, "invert_Chol: non-finite A", m,
            0);
      memcpy(s, a, sizeof s);
      check(sba_symat_invert_BK(s, m) == 0, "invert_BK: non-finite A", m, 0);
      check(sba_mat_cholinv(a, s, m) == 0, "cholinv: non-finite A", m, 0);
    }
  gen_spd(a, m);
  for (k = 0; k < NSOLVERS; k++) /* A is far smaller: must not be read */
    check(solvers[k].f(a, b, x, INT_MAX, 0) == 0, "m = INT_MAX fails",
          INT_MAX, 0);
  check(sba_symat_invert_LU(a, INT_MAX) == 0, "invert_LU: m = INT_MAX",
        INT_MAX, 0);
}

/* the pseudo-inverse of a rank-deficient A = H1 S H2, H Householder
   reflections, S diagonal with zeros: x = H2 S^+ H1 B */
static void test_svd_pinv(void)
{
  enum { M = 9 };
  double v1[M], v2[M], h1[M * M], h2[M * M], t[M * M], a[M * M], s[M * M];
  double sv[M], b[M], y[M], xref[M], x[M];
  double n1 = 0, n2 = 0;
  int i, j, colmaj;
  for (i = 0; i < M; i++) {
    v1[i] = urand();
    v2[i] = urand();
    n1 += v1[i] * v1[i];
    n2 += v2[i] * v2[i];
  }
  for (i = 0; i < M; i++)
    for (j = 0; j < M; j++) {
      h1[i * M + j] = (i == j) - 2.0 * v1[i] * v1[j] / n1;
      h2[i * M + j] = (i == j) - 2.0 * v2[i] * v2[j] / n2;
    }
  for (i = 0; i < M; i++) sv[i] = (i % 3 == 1) ? 0.0 : 1.0 + i;
  memset(t, 0, sizeof t);
  for (i = 0; i < M; i++) /* t = S H2 */
    for (j = 0; j < M; j++) t[i * M + j] = sv[i] * h2[i * M + j];
  matmul(h1, t, a, M);
  for (i = 0; i < M; i++) b[i] = urand(); /* not in the range of A */
  matvec(h1, b, y, M); /* H1^T = H1 */
  for (i = 0; i < M; i++) y[i] = sv[i] > 0.0 ? y[i] / sv[i] : 0.0;
  matvec(h2, y, xref, M);
  for (colmaj = 0; colmaj <= 1; colmaj++) {
    store(a, s, M, colmaj);
    check(sba_Axb_SVD(s, b, x, M, colmaj) == 1 && reldiff(x, xref, M) < 1e-10,
          "sba_Axb_SVD gives the minimum-norm least-squares x", M, colmaj);
  }
  memset(s, 0, sizeof s); /* A = 0: x = 0 */
  check(sba_Axb_SVD(s, b, x, M, 0) == 1 && vnorm(x, M) == 0.0,
        "sba_Axb_SVD of A = 0 gives x = 0", M, 0);
}

/* ---- conjugate gradients ---- */
static void test_cg(void)
{
  static const int sizes[] = {1, 2, 5, 10, 31, 60};
  static const char *pname[] = {"CG no preconditioner", "CG Jacobi",
                                "CG SSOR"};
  double *a = malloc(sizeof(double) * 60 * 60), *s = malloc(sizeof(double) * 60 * 60);
  double xt[60], b[60], x[60], r[60];
  int si, i, j, m, prec, colmaj, it;
  char what[128];
  for (si = 0; si < (int)(sizeof sizes / sizeof sizes[0]); si++) {
    m = sizes[si];
    for (colmaj = 0; colmaj <= 1; colmaj++)
      for (prec = 0; prec <= 2; prec++) {
        gen_spd(a, m);
        for (i = 0; i < m; i++) xt[i] = urand();
        matvec(a, xt, b, m);
        store(a, s, m, colmaj);
        for (i = 0; i < m; i++) x[i] = 1e300; /* ignored: starts at 0 */
        it = sba_Axb_CG(s, b, x, m, 10 * m, 1e-13, prec, colmaj);
        snprintf(what, sizeof what, "%s converges (%d iterations, err %.3g)",
                 pname[prec], it, reldiff(x, xt, m));
        check(it >= 1 && it <= 10 * m && reldiff(x, xt, m) < 1e-10, what, m,
              colmaj);
        matvec(a, x, r, m);
        for (i = 0; i < m; i++) r[i] -= b[i];
        check(vnorm(r, m) <= 1e-13 * vnorm(b, m) * 10,
              "CG residual within eps", m, colmaj);
      }
  }
  /* diagonal A with spread diagonal: Jacobi and SSOR are exact (1 step),
     no preconditioning needs about m steps */
  m = 40;
  memset(a, 0, sizeof(double) * m * m);
  for (i = 0; i < m; i++) a[i * m + i] = pow(10.0, 4.0 * i / (m - 1));
  for (i = 0; i < m; i++) b[i] = urand();
  check(sba_Axb_CG(a, b, x, m, 10 * m, 1e-12, SBA_CG_JACOBI, 0) == 1,
        "CG Jacobi solves a diagonal A in 1 iteration", m, 0);
  check(sba_Axb_CG(a, b, x, m, 10 * m, 1e-12, SBA_CG_SSOR, 1) == 1,
        "CG SSOR solves a diagonal A in 1 iteration", m, 1);
  it = sba_Axb_CG(a, b, x, m, 10 * m, 1e-12, SBA_CG_NOPREC, 0);
  check(it > 10, "CG without preconditioner needs many iterations", m, 0);
  /* SPD arrow matrix coupling only through the last row and column:
     SSOR's M = A + c e e^T, so M^-1 A has two eigenvalues: <= 2 steps
     (3 allowed for rounding); Jacobi and none take more */
  for (colmaj = 0; colmaj <= 1; colmaj++) {
    memset(a, 0, sizeof(double) * m * m);
    for (i = 0; i < m; i++) a[i * m + i] = pow(10.0, 3.0 * i / (m - 1));
    for (j = 0; j < m - 1; j++)
      a[(m - 1) * m + j] = a[j * m + m - 1] = 0.1 * urand() * sqrt(a[j * m + j]);
    a[(m - 1) * m + m - 1] += 2.0;
    for (i = 0; i < m; i++) xt[i] = urand();
    matvec(a, xt, b, m);
    store(a, s, m, colmaj);
    it = sba_Axb_CG(s, b, x, m, 10 * m, 1e-12, SBA_CG_SSOR, colmaj);
    snprintf(what, sizeof what, "CG SSOR on an arrow matrix: %d <= 3 iterations", it);
    check(it >= 1 && it <= 3 && reldiff(x, xt, m) < 1e-9, what, m, colmaj);
    it = sba_Axb_CG(s, b, x, m, 10 * m, 1e-12, SBA_CG_NOPREC, colmaj);
    check(it > 3, "CG without preconditioner on the arrow matrix takes > 3",
          m, colmaj);
  }
  /* failures */
  m = 30;
  gen_spd(a, m);
  for (i = 0; i < m; i++) b[i] = urand();
  check(sba_Axb_CG(a, b, x, m, 1, 1e-14, SBA_CG_NOPREC, 0) == 0,
        "CG returns 0 when niter is too small", m, 0);
  check(sba_Axb_CG(a, b, x, m, 0, 1e-10, SBA_CG_NOPREC, 0) == 0,
        "CG returns 0 for niter == 0", m, 0);
  check(sba_Axb_CG(a, b, x, m, 100, 1e-10, 7, 0) == 0,
        "CG returns 0 for an unknown preconditioner", m, 0);
  for (i = 0; i < m * m; i++) a[i] = -a[i];
  for (prec = 0; prec <= 2; prec++)
    check(sba_Axb_CG(a, b, x, m, 100, 1e-10, prec, 0) == 0,
          "CG returns 0 for a negative definite A", m, 0);
  memset(b, 0, sizeof b); /* B = 0: x = 0 at once */
  gen_spd(a, m);
  x[0] = 5.0;
  check(sba_Axb_CG(a, b, x, m, 100, 1e-10, SBA_CG_SSOR, 0) >= 1 &&
            vnorm(x, m) == 0.0,
        "CG with B = 0 succeeds with x = 0", m, 0);
  free(a);
  free(s);
}

/* ---- inverses ---- */
static void test_inverses(void)
{
  static const int sizes[] = {1, 2, 3, 6, 11, 25, 40, 60};
  double *a = malloc(sizeof(double) * 60 * 60), *s = malloc(sizeof(double) * 60 * 60);
  double *bt = malloc(sizeof(double) * 60 * 60), *c = malloc(sizeof(double) * 60 * 60);
  int si, i, j, m, ok, kind;
  char what[128];
  for (si = 0; si < (int)(sizeof sizes / sizeof sizes[0]); si++) {
    m = sizes[si];
    for (kind = 0; kind < 2; kind++) { /* SPD, then indefinite */
      if (kind == 0) gen_spd(a, m); else gen_symindef(a, m);
      memcpy(s, a, sizeof(double) * m * m);
      ok = sba_symat_invert_LU(s, m) == 1 && inv_err(a, s, m) < 1e-10;
      for (i = 0; i < m; i++)
        for (j = 0; j < i; j++) ok = ok && s[i * m + j] == s[j * m + i];
      snprintf(what, sizeof what, "sba_symat_invert_LU (%s)", kind ? "indefinite" : "SPD");
      check(ok, what, m, 0);
      memcpy(s, a, sizeof(double) * m * m);
      ok = sba_symat_invert_BK(s, m) == 1 && inv_err(a, s, m) < 1e-10;
      for (i = 0; i < m; i++)
        for (j = 0; j < i; j++) ok = ok && s[i * m + j] == s[j * m + i];
      snprintf(what, sizeof what, "sba_symat_invert_BK (%s)", kind ? "indefinite" : "SPD");
      check(ok, what, m, 0);
    }
    gen_spd(a, m);
    memcpy(s, a, sizeof(double) * m * m);
    ok = sba_symat_invert_Chol(s, m) == 1 && inv_err(a, s, m) < 1e-10;
    for (i = 0; i < m; i++)
      for (j = 0; j < i; j++) ok = ok && s[i * m + j] == s[j * m + i];
    check(ok, "sba_symat_invert_Chol (SPD)", m, 0);
    /* cholinv: B upper, (B^T B) A = I, A intact; then in place (B == A) */
    memcpy(s, a, sizeof(double) * m * m);
    for (i = 0; i < m * m; i++) c[i] = 7.0; /* garbage below the diagonal */
    ok = sba_mat_cholinv(s, c, m) == 1 &&
         !memcmp(s, a, sizeof(double) * m * m);
    for (i = 0; i < m; i++)
      for (j = 0; j < i; j++) ok = ok && c[i * m + j] == 0.0;
    for (i = 0; i < m; i++)
      for (j = 0; j < m; j++) bt[i * m + j] = c[j * m + i];
    matmul(bt, c, s, m); /* s = B^T B */
    check(ok && inv_err(s, a, m) < 1e-10, "sba_mat_cholinv", m, 0);
    memcpy(s, a, sizeof(double) * m * m);
    check(sba_mat_cholinv(s, s, m) == 1 && !memcmp(s, c, sizeof(double) * m * m),
          "sba_mat_cholinv in place equals out of place", m, 0);
  }
  /* failures */
  m = 6;
  gen_symindef(a, m);
  memcpy(s, a, sizeof(double) * m * m);
  check(sba_symat_invert_Chol(s, m) == 0, "invert_Chol refuses indefinite", m, 0);
  memcpy(s, a, sizeof(double) * m * m);
  check(sba_mat_cholinv(a, s, m) == 0, "cholinv refuses indefinite", m, 0);
  for (i = 0; i < m; i++) a[3 * m + i] = a[i * m + 3] = 0.0;
  memcpy(s, a, sizeof(double) * m * m);
  check(sba_symat_invert_LU(s, m) == 0, "invert_LU refuses singular", m, 0);
  memcpy(s, a, sizeof(double) * m * m);
  check(sba_symat_invert_BK(s, m) == 0, "invert_BK refuses singular", m, 0);
  free(a); free(s); free(bt); free(c);
}

int main(void)
{
  test_solvers();
  test_triangles();
  test_failures();
  test_nonfinite();
  test_svd_pinv();
  test_cg();
  test_inverses();
  if (nfail) {
    printf("test_linsolve: %d of %d checks FAILED\n", nfail, nchecks);
    return 1;
  }
  printf("test_linsolve: all %d checks passed\n", nchecks);
  return 0;
}
