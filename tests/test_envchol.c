/*
 * test_envchol.c: the block envelope (profile) Cholesky of envchol.c and
 * the reduced camera system of schur.c built on it.
 *
 * 1. sbai_env_factor/sbai_env_solve on random SPD matrices with random
 *    block envelopes and block sizes (1 .. 19: the vector kernels of every
 *    width and the generic ones) against LAPACK dpotrf/dpotrs on the same
 *    matrix stored densely: same factor, same solution, small residual;
 *    the same factor bit for bit with 1, 2 and 3 threads.
 * 2. Matrices made indefinite at a chosen pivot (and one with a NaN):
 *    the factorization reports failure, at that pivot, with any number of
 *    threads.
 * 3. The product kernels that form S against a plain triple loop.
 * 4. sbai_schur_solve on random problems (inactive camera parameters,
 *    a weak one, fixed cameras and points, mot and str only): the dense
 *    (LAPACK) and the envelope solvers give the solution of the full
 *    augmented normal equations (J^T J + mu I) dp = J^T e built and solved
 *    densely here, each the same dp bit for bit with 1, 2 and 3 threads;
 *    an indefinite system is reported.
 *
 * Copyright (c) 2026 The sba developers.  BSD-2-Clause, see LICENSE.
 */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "envchol.h"
#include "lapack.h"
#include "sba_internal.h"
#include "schur.h"
#include "solver.h"

static int failures = 0, checks = 0;

#define CHECK(cond, ...)                                                   \
  do {                                                                     \
    ++checks;                                                              \
    if (!(cond)) {                                                         \
      ++failures;                                                          \
      fprintf(stderr, "%s:%d: check failed: ", __FILE__, __LINE__);        \
      fprintf(stderr, __VA_ARGS__);                                        \
      fputc('\n', stderr);                                                 \
    }                                                                      \
  } while (0)

/* xorshift64*, state passed around (no static state) */
static double urand(unsigned long long *s)
{
  *s ^= *s >> 12;
  *s ^= *s << 25;
  *s ^= *s >> 27;
  return (double)((*s * 2685821657736338717ULL) >> 11) *
         (1.0 / 9007199254740992.0);
}
static int irand(unsigned long long *s, int lo, int hi) /* lo .. hi */
{
  int v = lo + (int)(urand(s) * (hi - lo + 1));
  return v > hi ? hi : v;
}

/* ---- 1, 2: the factorization ---- */

struct envmat {
  struct sbai_env e;
  int nb, bs, w, nc;
  size_t len;
  double *a;     /* envelope storage */
  double *dense; /* nc x nc column-major, full */
};

static void envmat_free(struct envmat *M)
{
  sbai_env_free(&M->e);
  free(M->a);
  free(M->dense);
  memset(M, 0, sizeof *M);
}

/* A = R0^T R0 for a random upper R0 inside a random envelope (so A's
   envelope is inside it too), positive diagonal: SPD, moderately
   conditioned.  0 or -1 (out of memory) */
static int envmat_make(struct envmat *M, int nb, int bs,
                       unsigned long long *rs)
{
  int *first = malloc((size_t)nb * sizeof(int)), K, J, a, b, r, c, t;
  double *R0;
  memset(M, 0, sizeof *M);
  if (!first) return -1;
  for (K = 0; K < nb; ++K) {
    const int kind = irand(rs, 0, 3);
    first[K] = kind == 0 ? 0 : kind == 1 ? K : irand(rs, 0, K);
  }
  if (sbai_env_alloc(&M->e, nb, first)) {
    free(first);
    return -1;
  }
  free(first);
  M->nb = nb;
  M->bs = bs;
  M->w = sbai_env_width(bs);
  M->nc = nb * bs;
  M->len = sbai_env_blocks(&M->e) * (size_t)bs * M->w;
  M->a = calloc(M->len + 1, sizeof(double));
  M->dense = calloc((size_t)M->nc * M->nc + 1, sizeof(double));
  R0 = calloc((size_t)M->nc * M->nc + 1, sizeof(double)); /* row-major */
  if (!M->a || !M->dense || !R0) {
    free(R0);
    envmat_free(M);
    return -1;
  }
  /* R0 (r, c), r <= c, inside the envelope: row r >= first[c / bs] * bs */
  for (c = 0; c < M->nc; ++c)
    for (r = M->e.first[c / bs] * bs; r <= c; ++r)
      R0[(size_t)r * M->nc + c] =
          r == c ? 1.0 + urand(rs) : 0.6 * (urand(rs) - 0.5);
  /* dense A = R0^T R0 */
  for (c = 0; c < M->nc; ++c)
    for (r = 0; r <= c; ++r) {
      double s = 0.0;
      for (t = 0; t <= r; ++t)
        s += R0[(size_t)t * M->nc + r] * R0[(size_t)t * M->nc + c];
      M->dense[r + (size_t)c * M->nc] = M->dense[c + (size_t)r * M->nc] = s;
    }
  free(R0);
  /* the envelope storage of the upper triangle (padding stays zero) */
  for (K = 0; K < nb; ++K)
    for (J = M->e.first[K]; J <= K; ++J) {
      double *blk = sbai_env_block(&M->e, M->a, bs, J, K);
      for (a = 0; a < bs; ++a)
        for (b = 0; b < bs; ++b)
          blk[(size_t)a * M->w + b] =
              M->dense[(J * bs + a) + (size_t)(K * bs + b) * M->nc];
    }
  return 0;
}

/* the entries of dense A outside the envelope are zero (the test's own
   construction, checked so that a broken generator cannot hide bugs) */
static int outside_zero(const struct envmat *M)
{
  int r, c;
  for (c = 0; c < M->nc; ++c)
    for (r = 0; r < M->e.first[c / M->bs] * M->bs; ++r)
      if (M->dense[r + (size_t)c * M->nc] != 0.0) return 0;
  return 1;
}

static void test_factor(unsigned long long *rs)
{
  int trial;
  for (trial = 0; trial < 120; ++trial) {
    const int nb = irand(rs, 1, trial < 60 ? 8 : 24);
    const int bs = trial < 19 ? trial + 1 : irand(rs, 1, 19);
    struct envmat M;
    double *f1, *fd, *x, *xd, *b, err, nrm, res, an;
    int rc, info = 0, one = 1, i, j, nt;
    if (envmat_make(&M, nb, bs, rs)) {
      CHECK(0, "out of memory in the test");
      return;
    }
    f1 = malloc((M.len + 1) * sizeof(double));
    fd = malloc(((size_t)M.nc * M.nc + M.len + 1) * sizeof(double));
    x = malloc(((size_t)M.nc + 1) * sizeof(double));
    xd = malloc(((size_t)M.nc + 1) * sizeof(double));
    b = malloc(((size_t)M.nc + 1) * sizeof(double));
    if (!f1 || !fd || !x || !xd || !b) {
      CHECK(0, "out of memory in the test");
      goto next;
    }
    CHECK(outside_zero(&M), "test generator: A not inside its envelope");
    memcpy(f1, M.a, M.len * sizeof(double));
    rc = sbai_env_factor(&M.e, bs, f1, 1);
    CHECK(rc == 0, "nb %d bs %d: SPD matrix reported not PD (%d)", nb, bs, rc);
    memcpy(fd, M.dense, (size_t)M.nc * M.nc * sizeof(double));
    dpotrf_("U", &M.nc, fd, &M.nc, &info, 1);
    CHECK(info == 0, "LAPACK: test matrix not PD");
    if (rc || info) goto next;
    /* the same factor R (upper), inside the envelope; zero padding */
    err = nrm = 0.0;
    for (j = 0; j < M.nc; ++j)
      for (i = M.e.first[j / bs] * bs; i <= j; ++i) {
        const int J = i / bs, K = j / bs;
        const double v = sbai_env_block(&M.e, f1, bs, J, K)
                             [(size_t)(i % bs) * M.w + j % bs];
        const double d = v - fd[i + (size_t)j * M.nc];
        err += d * d;
        nrm += fd[i + (size_t)j * M.nc] * fd[i + (size_t)j * M.nc];
      }
    CHECK(sqrt(err) <= 1e-13 * sqrt(nrm), "nb %d bs %d: factor differs from "
          "dpotrf's by %.3g (relative)", nb, bs, sqrt(err / nrm));
    /* the same solution, small residual */
    for (i = 0; i < M.nc; ++i) b[i] = xd[i] = x[i] = urand(rs) - 0.5;
    sbai_env_solve(&M.e, bs, f1, x);
    dpotrs_("U", &M.nc, &one, fd, &M.nc, xd, &M.nc, &info, 1);
    err = nrm = res = an = 0.0;
    for (i = 0; i < M.nc; ++i) {
      double ax = 0.0;
      for (j = 0; j < M.nc; ++j) {
        ax += M.dense[i + (size_t)j * M.nc] * x[j];
        an += M.dense[i + (size_t)j * M.nc] * M.dense[i + (size_t)j * M.nc];
      }
      res += (ax - b[i]) * (ax - b[i]);
      err += (x[i] - xd[i]) * (x[i] - xd[i]);
      nrm += xd[i] * xd[i];
    }
    CHECK(sqrt(err) <= 1e-11 * sqrt(nrm), "nb %d bs %d: solution differs "
          "from dpotrs' by %.3g (relative)", nb, bs, sqrt(err / nrm));
    CHECK(sqrt(res) <= 1e-13 * sqrt(an) * sqrt(nrm) + 1e-300,
          "nb %d bs %d: residual %.3g", nb, bs, sqrt(res));
    /* threads: bit for bit */
    for (nt = 2; nt <= 3; ++nt) {
      memcpy(fd, M.a, M.len * sizeof(double));
      rc = sbai_env_factor(&M.e, bs, fd, nt);
      CHECK(rc == 0 && memcmp(fd, f1, M.len * sizeof(double)) == 0,
            "nb %d bs %d: %d threads give another factor", nb, bs, nt);
    }
  next:
    free(f1);
    free(fd);
    free(x);
    free(xd);
    free(b);
    envmat_free(&M);
  }
}

static void test_not_pd(unsigned long long *rs)
{
  int trial;
  for (trial = 0; trial < 60; ++trial) {
    const int nb = irand(rs, 1, 16), bs = irand(rs, 1, 17);
    struct envmat M;
    double *f = NULL, *fd = NULL, *d;
    int p, rc, info = 0, nt;
    if (envmat_make(&M, nb, bs, rs)) {
      CHECK(0, "out of memory in the test");
      return;
    }
    f = malloc((M.len + 1) * sizeof(double));
    fd = malloc(((size_t)M.nc * M.nc + 1) * sizeof(double));
    if (!f || !fd) {
      CHECK(0, "out of memory in the test");
      goto next;
    }
    /* pivot p made negative: the pivots before p do not depend on A(p,p)
       and stay positive, so p is where both factorizations must stop */
    p = irand(rs, 0, M.nc - 1);
    d = &sbai_env_block(&M.e, M.a, bs, p / bs, p / bs)
             [(size_t)(p % bs) * M.w + p % bs];
    if (trial % 10 == 9)
      *d = NAN;
    else
      *d -= 10.0 * (*d + 1.0);
    M.dense[p + (size_t)p * M.nc] = *d;
    memcpy(fd, M.dense, (size_t)M.nc * M.nc * sizeof(double));
    dpotrf_("U", &M.nc, fd, &M.nc, &info, 1);
    for (nt = 1; nt <= 3; ++nt) {
      memcpy(f, M.a, M.len * sizeof(double));
      rc = sbai_env_factor(&M.e, bs, f, nt);
      CHECK(rc == p + 1, "nb %d bs %d, %d threads: pivot %d made %s, "
            "factorization returned %d", nb, bs, nt, p, isnan(*d) ? "NaN" :
            "negative", rc);
    }
    if (!isnan(*d))
      CHECK(info == p + 1, "test setup: LAPACK fails at %d, not %d", info,
            p + 1);
  next:
    free(f);
    free(fd);
    envmat_free(&M);
  }
}

/* ---- 3: the kernel that forms S ---- */

static void test_rank(unsigned long long *rs)
{
  const sbai_env_rank_fn rank = sbai_env_rank_kernel();
  int trial;
  for (trial = 0; trial < 400; ++trial) {
    const int bs = irand(rs, 1, 20), w = sbai_env_width(bs);
    const int l = irand(rs, 1, 5), upper = irand(rs, 0, 1);
    const int ncol = irand(rs, 0, 1) ? w : bs;
    const int ldc = ncol + irand(rs, 0, 3);
    double a[5 * 20], b[5 * 20], c[20 * 24], c0[20 * 24], worst = 0.0;
    int i, j, t;
    for (i = 0; i < l * w; ++i) {
      a[i] = (i % w) < bs ? urand(rs) - 0.5 : 0.0;
      b[i] = (i % w) < bs ? urand(rs) - 0.5 : 0.0;
    }
    for (i = 0; i < bs * ldc; ++i) c[i] = c0[i] = urand(rs) - 0.5;
    rank(c, ldc, a, b, l, bs, ncol, w, upper);
    for (i = 0; i < bs; ++i)
      for (j = 0; j < ldc; ++j) {
        double s = c0[i * ldc + j], d;
        if (j >= ncol) { /* beyond the columns: untouched */
          if (c[i * ldc + j] != c0[i * ldc + j]) worst = 1.0;
          continue;
        }
        if (upper && j < i) continue;
        for (t = 0; t < l; ++t) s -= a[t * w + i] * b[t * w + j];
        d = fabs(c[i * ldc + j] - s);
        if (d > worst) worst = d;
      }
    CHECK(worst <= 1e-14, "rank kernel bs %d l %d ncol %d ldc %d upper %d: "
          "error %.3g", bs, l, ncol, ldc, upper, worst);
  }
}

static void test_rankcol(unsigned long long *rs)
{
  const sbai_env_rankcol_fn rankcol = sbai_env_rankcol_kernel();
  int trial;
  for (trial = 0; trial < 300; ++trial) {
    const int bs = irand(rs, 1, 20), w = sbai_env_width(bs);
    const int l = irand(rs, 1, 4), nq = irand(rs, 1, 6);
    const int ncol = irand(rs, 0, 1) ? w : bs;
    const int ldc = ncol + irand(rs, 0, 2);
    const ptrdiff_t jstride = (ptrdiff_t)bs * ldc + irand(rs, 0, 5);
    const int joff = irand(rs, 0, 3); /* J[q] - joff >= 0 */
    double a[6 * 4 * 20], b[4 * 20], s[8 * (20 * 22 + 5) + 30], s0[sizeof s
                                                                 / sizeof *s];
    int J[6], q, i, j, t, used[8] = {0}, ok = 1, ldcs[6];
    double *cp[6];
    const size_t astride = (size_t)l * w;
    for (q = 0; q < nq; ++q) { /* distinct blocks */
      do J[q] = irand(rs, 0, 7); while (used[J[q]]);
      used[J[q]] = 1;
      J[q] += joff;
    }
    for (i = 0; i < (int)(nq * astride); ++i)
      a[i] = (i % w) < bs ? urand(rs) - 0.5 : 0.0;
    for (i = 0; i < l * w; ++i) b[i] = (i % w) < bs ? urand(rs) - 0.5 : 0.0;
    for (i = 0; i < (int)(sizeof s / sizeof *s); ++i) s[i] = s0[i] = urand(rs);
    for (q = 0; q < nq; ++q) {
      cp[q] = s + (J[q] - joff) * jstride;
      ldcs[q] = ldc;
    }
    rankcol(cp, ldcs, nq, a, astride, b, l, bs, ncol, w);
    for (q = 0; q < nq; ++q) {
      const ptrdiff_t o = (J[q] - joff) * jstride;
      for (i = 0; i < bs; ++i)
        for (j = 0; j < ncol; ++j) {
          double x = s0[o + i * ldc + j];
          if (q == nq - 1 && j < i) continue; /* diagonal: upper only */
          for (t = 0; t < l; ++t)
            x -= a[q * astride + (size_t)t * w + i] * b[t * w + j];
          if (fabs(s[o + i * ldc + j] - x) > 1e-14) ok = 0;
          s0[o + i * ldc + j] = s[o + i * ldc + j]; /* checked */
        }
    }
    { /* the lower part of the diagonal block may be anything */
      const ptrdiff_t o = (J[nq - 1] - joff) * jstride;
      for (i = 0; i < bs; ++i)
        for (j = 0; j < i && j < ncol; ++j)
          s0[o + i * ldc + j] = s[o + i * ldc + j];
    }
    for (i = 0; i < (int)(sizeof s / sizeof *s); ++i)
      if (s[i] != s0[i]) ok = 0; /* nothing else touched */
    CHECK(ok, "rankcol kernel bs %d l %d nq %d ncol %d ldc %d: wrong", bs, l,
          nq, ncol, ldc);
  }
}

/* ---- 4: the reduced camera system ---- */

/* a random problem: jac blocks, e; inactive parameters (zero Jacobian
   columns for every camera), one parameter zero for some cameras only */
struct rproblem {
  struct sbai_problem pb;
  char *vmask;
  double *jac, *e, *x;
};

static void rproblem_free(struct rproblem *P)
{
  sbai_index_free(&P->pb);
  free(P->vmask);
  free(P->jac);
  free(P->e);
  free(P->x);
}

static int rproblem_make(struct rproblem *P, int n, int m, int cnp, int pnp,
                         int ncon, int mcon, double density,
                         unsigned long long *rs)
{
  const int mnp = 2;
  int i, j, k, a, r, nvis, weak;
  char *inact = calloc((size_t)cnp + 1, 1);
  memset(P, 0, sizeof *P);
  P->vmask = calloc((size_t)n * m + 1, 1);
  if (!inact || !P->vmask) {
    free(inact);
    return -1;
  }
  for (i = 0; i < n; ++i) {
    int cnt = 0;
    for (j = 0; j < m; ++j)
      if (urand(rs) < density || (j == i % m) || (j == (i + 1) % m))
        P->vmask[(size_t)i * m + j] = 1, ++cnt;
  }
  for (a = 0; a < cnp; ++a) inact[a] = cnp > 2 && urand(rs) < 0.3;
  weak = cnp > 0 ? irand(rs, 0, cnp - 1) : 0; /* a small Jacobian column */
  P->pb.n = n, P->pb.m = m, P->pb.ncon = ncon, P->pb.mcon = mcon;
  P->pb.cnp = cnp, P->pb.pnp = pnp, P->pb.mnp = mnp;
  P->pb.nparams = (size_t)m * cnp + (size_t)n * pnp;
  if (sbai_index_from_mask(&P->pb, P->vmask)) {
    free(inact);
    return -1;
  }
  nvis = P->pb.nvis;
  P->jac = malloc(((size_t)nvis * mnp * (cnp + pnp) + 1) * sizeof(double));
  P->e = malloc(((size_t)nvis * mnp + 1) * sizeof(double));
  if (!P->jac || !P->e) {
    free(inact);
    return -1;
  }
  for (k = 0; k < nvis; ++k) {
    double *A = P->jac + (size_t)k * mnp * (cnp + pnp), *B = A + mnp * cnp;
    j = P->pb.idx.colidx[k]; /* measurement k is entry k of idx */
    for (r = 0; r < mnp; ++r) {
      for (a = 0; a < cnp; ++a)
        A[r * cnp + a] = (inact[a] || (a == 0 && j % 3 == 1))
                             ? 0.0
                             : (urand(rs) - 0.5) * (a == weak ? 1e-3 : 1.0);
      for (a = 0; a < pnp; ++a) B[r * pnp + a] = urand(rs) - 0.5;
      P->e[(size_t)k * mnp + r] = urand(rs) - 0.5;
    }
  }
  free(inact);
  return 0;
}

/* (J^T J + mu I) dp = J^T e over the free parameters, densely; dp zero at
   the fixed ones.  0, or -1 */
static int dense_step(const struct rproblem *P, double mu, double *dp)
{
  const struct sbai_problem *pb = &P->pb;
  const int cnp = pb->cnp, pnp = pb->pnp, mnp = pb->mnp;
  const size_t np = pb->nparams;
  int *col = malloc((np + 1) * sizeof(int)), nf = 0, k, r, a, b, info = 0;
  int one = 1;
  size_t q;
  double *N, *g;
  if (!col) return -1;
  for (q = 0; q < np; ++q) {
    const int cam = q < (size_t)pb->m * cnp;
    const int free_ = cam ? (int)(q / (cnp ? cnp : 1)) >= pb->mcon
                          : (int)((q - (size_t)pb->m * cnp) / pnp) >= pb->ncon;
    col[q] = free_ ? nf++ : -1;
  }
  N = calloc((size_t)nf * nf + 1, sizeof(double));
  g = calloc((size_t)nf + 1, sizeof(double));
  if (!N || !g) {
    free(col);
    free(N);
    free(g);
    return -1;
  }
  for (k = 0; k < pb->nvis; ++k) {
    const int j = pb->idx.colidx[k]; /* measurement k: entry k of idx */
    int i = 0;
    const double *A = P->jac + (size_t)k * mnp * (cnp + pnp);
    const double *B = A + mnp * cnp, *e = P->e + (size_t)k * mnp;
    int idx[64], nz = 0;
    double row[64];
    while (pb->idx.rowptr[i + 1] <= k) ++i; /* the row holding k */
    for (r = 0; r < mnp; ++r) {
      nz = 0;
      for (a = 0; a < cnp; ++a)
        if (col[(size_t)j * cnp + a] >= 0)
          idx[nz] = col[(size_t)j * cnp + a], row[nz++] = A[r * cnp + a];
      for (a = 0; a < pnp; ++a)
        if (col[(size_t)pb->m * cnp + (size_t)i * pnp + a] >= 0)
          idx[nz] = col[(size_t)pb->m * cnp + (size_t)i * pnp + a],
          row[nz++] = B[r * pnp + a];
      for (a = 0; a < nz; ++a) {
        g[idx[a]] += row[a] * e[r];
        for (b = 0; b < nz; ++b)
          N[idx[a] + (size_t)idx[b] * nf] += row[a] * row[b];
      }
    }
  }
  for (a = 0; a < nf; ++a) N[a + (size_t)a * nf] += mu;
  dpotrf_("L", &nf, N, &nf, &info, 1);
  if (info == 0) dpotrs_("L", &nf, &one, N, &nf, g, &nf, &info, 1);
  for (q = 0; q < np; ++q) dp[q] = col[q] >= 0 ? g[col[q]] : 0.0;
  free(col);
  free(N);
  free(g);
  return info == 0 ? 0 : -1;
}

static double reldiff(const double *x, const double *y, size_t len)
{
  double num = 0.0, den = 0.0;
  size_t q;
  for (q = 0; q < len; ++q) {
    num += (x[q] - y[q]) * (x[q] - y[q]);
    den += y[q] * y[q];
  }
  return den > 0.0 ? sqrt(num / den) : sqrt(num);
}

/* a Cholesky solver of the test's own: the envelope storage of S in a
   given camera order (perm), factored by envchol.c, or dense storage
   factored by LAPACK */
struct tsolver {
  struct sbai_schur sc;
  struct sbai_store st;
};

static int t_layout(void *fs, int bs)
{
  return sbai_store_layout(&((struct tsolver *)fs)->st, bs);
}

static const struct sbai_store *t_store(void *fs)
{
  return &((struct tsolver *)fs)->st;
}

static int t_factor_solve(void *fs, double *rhs, int nrhs, int nt)
{
  struct tsolver *t = fs;
  (void)nrhs; /* the engine's steps without shared blocks pass 1 */
  if (t->st.kind == SBAI_STORE_ENVELOPE) {
    if (sbai_env_factor(&t->st.env, t->st.bs, t->st.val, nt))
      return SBAI_NOT_PD;
    sbai_env_solve(&t->st.env, t->st.bs, t->st.val, rhs);
  } else {
    const int n = t->st.nb * t->st.bs, one = 1;
    int info = 0;
    dpotrf_("L", &n, t->st.val, &n, &info, 1);
    if (info) return SBAI_NOT_PD;
    dpotrs_("L", &n, &one, t->st.val, &n, rhs, &n, &info, 1);
  }
  return SBAI_OK;
}

static const struct sbai_direct_ops t_ops = {t_layout, t_store,
                                             t_factor_solve};

/* a random permutation of 0..k-1 */
static void random_perm(int *perm, int k, unsigned long long *rs)
{
  int a, b, t;
  for (a = 0; a < k; ++a) perm[a] = a;
  for (a = k - 1; a > 0; --a) {
    b = irand(rs, 0, a);
    t = perm[a], perm[a] = perm[b], perm[b] = t;
  }
}

/* one step through the test's solver with storage kind and camera order
   perm (NULL: camera order); the status */
static int own_step(struct rproblem *P, const struct sbai_normal *ne,
                    double mu, int kind, const int *perm, double *dp)
{
  struct tsolver t;
  struct sbai_solve_in in;
  struct sbai_solve_out out;
  int *first = NULL, maxq = 0, rc = SBAI_FATAL;
  memset(&t, 0, sizeof t);
  in.mu = mu, in.gnorm = in.gnorm0 = 1.0;
  if (sbai_schur_envelope(&P->pb, perm, &first, &maxq)) return SBAI_FATAL;
  if (!(kind == SBAI_STORE_ENVELOPE
            ? sbai_store_envelope(&t.st, P->pb.m - P->pb.mcon, first,
                                  P->pb.cnp)
            : sbai_store_dense(&t.st, P->pb.m - P->pb.mcon, P->pb.cnp)) &&
      !sbai_schur_init(&t.sc, &P->pb, perm, maxq))
    rc = sbai_direct_solve(&t.sc, &t_ops, &t, &P->pb, ne, &in, dp, &out);
  free(first);
  sbai_schur_free(&t.sc);
  sbai_store_free(&t.st);
  return rc;
}

static void test_schur(unsigned long long *rs)
{
  static const struct sbai_solver_type *const types[] = {
      &sbai_solver_dense, &sbai_solver_envelope,
#ifdef SBA_HAVE_CHOLMOD
      &sbai_solver_cholmod,
#endif
      &sbai_solver_pcg, &sbai_solver_blockdiag};
  const int ntypes = (int)(sizeof types / sizeof *types);
  int trial;
  for (trial = 0; trial < 40; ++trial) {
    const int mode = trial % 8 == 6 ? 1 : trial % 8 == 7 ? 2 : 0; /* 0
                     motstr, 1 mot (pnp 0), 2 str (cnp 0) */
    const int m = irand(rs, 2, 14), n = irand(rs, 8, 60);
    const int cnp = mode == 2 ? 0 : irand(rs, 1, 17);
    const int pnp = mode == 1 ? 0 : irand(rs, 1, 4);
    const int mcon = mode == 2 ? 0 : irand(rs, 0, 1) * irand(rs, 0, m - 1);
    const int ncon = mode == 1 ? 0 : irand(rs, 0, 1) * irand(rs, 0, n / 2);
    const double density = urand(rs) * 0.5;
    struct rproblem P;
    struct sbai_normal ne;
    struct sba_options o;
    double *dref = NULL, *dp = NULL, *dp1 = NULL, mu;
    int ty, nt, rc, perm[16];
    size_t np;
    if (rproblem_make(&P, n, m, cnp, pnp, ncon, mcon, density, rs)) {
      CHECK(0, "out of memory in the test");
      rproblem_free(&P);
      return;
    }
    np = P.pb.nparams;
    dref = malloc((np + 1) * sizeof(double));
    dp = malloc((np + 1) * sizeof(double));
    dp1 = malloc((np + 1) * sizeof(double));
    if (!dref || !dp || !dp1 || sbai_normal_alloc(&P.pb, &ne)) {
      CHECK(0, "out of memory in the test");
      goto next;
    }
    P.pb.nthreads = 1;
    sbai_normal_build(&P.pb, P.jac, P.e, &ne);
    mu = (0.01 + urand(rs)) * (ne.diagmax > 0.0 ? ne.diagmax : 1.0);
    if (dense_step(&P, mu, dref)) {
      CHECK(0, "test setup: the dense system is not PD");
      sbai_normal_free(&ne);
      goto next;
    }
    sba_options_default(&o);
    o.pcg_eta = 1e-13; /* PCG to round-off */
    o.pcg_maxit = 1000;
    for (ty = 0; ty < ntypes; ++ty)
      for (nt = 1; nt <= 3; ++nt) {
        const struct sbai_solver_type *T = types[ty];
        const int blockdiag = T == &sbai_solver_blockdiag;
        const double tol = T == &sbai_solver_pcg ? 1e-8 : 1e-10;
        struct sbai_solve_in in;
        struct sbai_solve_out out;
        void *state = NULL;
        if (blockdiag != (mode != 0)) continue; /* the solvers that apply */
        if (T == &sbai_solver_pcg && (cnp > 32 || pnp > 32)) continue;
        P.pb.nthreads = nt;
        if (T->alloc(&state, &P.pb, &o)) {
          CHECK(0, "out of memory in the test");
          continue;
        }
        in.mu = mu, in.gnorm = in.gnorm0 = 1.0;
        rc = T->solve(state, &P.pb, &ne, &in, dp, &out);
        CHECK(rc == SBAI_OK, "trial %d: %s solve failed (%d)", trial, T->name,
              rc);
        CHECK(rc || reldiff(dp, dref, np) <= tol,
              "trial %d (mode %d, m %d n %d cnp %d pnp %d mcon %d ncon %d, "
              "%s, %d threads): dp differs from the dense normal "
              "equations' by %.3g", trial, mode, m, n, cnp, pnp, mcon, ncon,
              T->name, nt, reldiff(dp, dref, np));
        if (nt == 1) memcpy(dp1, dp, np * sizeof(double));
        if (nt > 1)
          CHECK(memcmp(dp, dp1, np * sizeof(double)) == 0,
                "trial %d: %d threads give another dp (%s)", trial, nt,
                T->name);
        /* not PD: mu so negative that V* or S cannot be PD */
        if (nt == 1 && (trial & 1)) {
          in.mu = -2.0 * ne.diagmax - 1.0;
          rc = T->solve(state, &P.pb, &ne, &in, dp, &out);
          CHECK(rc == SBAI_NOT_PD, "trial %d: indefinite system not reported "
                "by %s (%d)", trial, T->name, rc);
        }
        T->free(state);
      }
    /* S in a random camera order, envelope and dense storage */
    if (mode == 0) {
      int kind;
      P.pb.nthreads = 1 + trial % 3;
      random_perm(perm, m - mcon, rs);
      for (kind = SBAI_STORE_DENSE; kind <= SBAI_STORE_ENVELOPE; ++kind) {
        rc = own_step(&P, &ne, mu, kind, perm, dp);
        CHECK(rc == SBAI_OK && reldiff(dp, dref, np) <= 1e-10,
              "trial %d: S in a random camera order (storage %d): rc %d, "
              "dp differs by %.3g", trial, kind, rc, reldiff(dp, dref, np));
      }
    }
    sbai_normal_free(&ne);
  next:
    free(dref);
    free(dp);
    free(dp1);
    rproblem_free(&P);
  }
}

int main(void)
{
  unsigned long long rs = 0x9E3779B97F4A7C15ULL;
  test_factor(&rs);
  test_not_pd(&rs);
  test_rank(&rs);
  test_rankcol(&rs);
  test_schur(&rs);
  if (failures) {
    fprintf(stderr, "test_envchol: %d of %d checks failed\n", failures,
            checks);
    return 1;
  }
  printf("test_envchol: %d checks passed\n", checks);
  return 0;
}
