/*
 * envchol.c: block envelope (profile) Cholesky factorization, A = R^T R,
 * of the symmetric positive definite reduced camera system (envchol.h for
 * the storage).
 *
 * Column-oriented ("up-looking", Jennings' envelope method), by block
 * columns: for K = 0 .. nb-1 and J = first[K] .. K, with
 * s = max(first[J], first[K]) (rows above s are zero in column J or K),
 *
 *   C     = A_JK - sum_{I = s}^{J-1} R_IJ^T R_IK
 *   R_JK  = R_JJ^-T C              (J < K)
 *   R_KK  = chol(C)                (J = K, upper: C = R_KK^T R_KK)
 *
 * The sum over I is one product of two contiguous stretches of scalar rows
 * (of columns J and K), c -= a^T b with a long inner dimension: the
 * kernel gemm_tn (envkern.h) keeps a few rows of c in registers and runs
 * over the rows of a and b, each a contiguous vector of w numbers, so it
 * vectorizes over the columns of c with the summation order fixed (no
 * reassociation).  The kernels are compiled three ways from envkern.h:
 * plain C, GCC/clang vector extensions of two doubles (SSE2, NEON), and,
 * on x86, AVX2 + FMA intrinsics in functions of target("avx2,fma"), used
 * when the CPU has them (checked at each call of the entry points; not
 * compiled with -DSBA_NO_AVX2, which tests the others): the results then
 * differ between machines by rounding only.  The diagonal
 * blocks (chol_up) and the triangular solves (trsm_ut) are plain loops.
 *
 * Threads: columns are handed out in increasing order; the thread of
 * column K waits, before block J, for column J to be complete: it polls
 * the column's flag a while, then sleeps on the column's OpenMP lock,
 * which the column's thread holds from the moment it takes the column.
 * Every block is computed by the same operations in the same order
 * whatever the number of threads, so the factor does not depend on it.
 *
 * Copyright (c) 2026 The sba developers.  BSD-2-Clause, see LICENSE.
 */
#include <math.h>
#include <stdlib.h>
#include <string.h>

#ifdef _OPENMP
#include <omp.h>
#endif

#include "envchol.h"
#include "sba_internal.h"

#if defined(__GNUC__)
#define ENV_HAVE_VEC 1 /* GCC/clang vector extensions */
#if (defined(__x86_64__) || defined(__i386__)) && !defined(SBA_NO_AVX2)
#define ENV_HAVE_AVX2 1 /* and an AVX2 + FMA set, chosen at run time */
#include <immintrin.h>
#endif
#endif

int sbai_env_alloc(struct sbai_env *e, int nb, const int *first)
{
  int K;
  memset(e, 0, sizeof *e);
  e->first = malloc(((size_t)nb + 1) * sizeof(int));
  e->bstart = malloc(((size_t)nb + 1) * sizeof(size_t));
  if (!e->first || !e->bstart) {
    sbai_env_free(e);
    return SBA_ERROR;
  }
  e->nb = nb;
  e->bstart[0] = 0;
  for (K = 0; K < nb; ++K) {
    int f = first[K];
    if (f < 0) f = 0;
    if (f > K) f = K;
    e->first[K] = f;
    e->bstart[K + 1] = e->bstart[K] + (size_t)(K - f + 1);
  }
  return 0;
}

void sbai_env_free(struct sbai_env *e)
{
  free(e->first);
  free(e->bstart);
  memset(e, 0, sizeof *e);
}

size_t sbai_env_blocks(const struct sbai_env *e) { return e->bstart[e->nb]; }

double sbai_env_work(const struct sbai_env *e)
{
  double w = 0.0;
  int J, K;
  for (K = 0; K < e->nb; ++K)
    for (J = e->first[K]; J <= K; ++J) {
      const int s = e->first[J] > e->first[K] ? e->first[J] : e->first[K];
      w += (double)(J - s) + 0.5; /* the product, then trsm or chol */
    }
  return w;
}

/* ---- the kernels (envkern.h), once per instruction set ---- */
#define KINLINE SBAI_INLINE

#ifndef ENV_HAVE_VEC
/* plain C, one double at a time */
#define KN(name) name##_c
#define KATTR
typedef double envc_vt;
#define VT envc_vt
#define VW 1
#define VLOAD(p) (*(p))
#define VSTORE(p, v) (*(p) = (v))
#define VSET1(x) (x)
#define VZERO() 0.0
#define VFMA(acc, s, b) ((acc) + (s) * (b))
#define VFNMA(acc, s, b) ((acc) - (s) * (b))
#define VSUB(a, b) ((a) - (b))
#define VMUL(a, b) ((a) * (b))
#define VADD(a, b) ((a) + (b))
#define KRB(cw) ((cw) <= 4 ? 4 : (cw) <= 8 ? 2 : 1)
#include "envkern.h"
#undef KN
#undef KATTR
#undef VT
#undef VW
#undef VLOAD
#undef VSTORE
#undef VSET1
#undef VZERO
#undef VFMA
#undef VFNMA
#undef VSUB
#undef VMUL
#undef VADD
#undef KRB
#endif

#ifdef ENV_HAVE_VEC
/* two doubles: SSE2 on x86-64, NEON on AArch64, ... */
typedef double envv_vt __attribute__((vector_size(16)));
static inline envv_vt envv_load(const double *p)
{
  envv_vt v;
  memcpy(&v, p, sizeof v);
  return v;
}
static inline void envv_store(double *p, envv_vt v) { memcpy(p, &v, sizeof v); }
static inline envv_vt envv_set1(double x)
{
  envv_vt v = {x, x};
  return v;
}
#define KN(name) name##_v
#define KATTR
#define VT envv_vt
#define VW 2
#define VLOAD(p) envv_load(p)
#define VSTORE(p, v) envv_store(p, v)
#define VSET1(x) envv_set1(x)
#define VZERO() envv_set1(0.0)
#define VFMA(acc, s, b) ((acc) + (s) * (b))
#define VFNMA(acc, s, b) ((acc) - (s) * (b))
#define VSUB(a, b) ((a) - (b))
#define VMUL(a, b) ((a) * (b))
#define VADD(a, b) ((a) + (b))
#define KRB(cw) ((cw) <= 4 ? 4 : (cw) <= 8 ? 3 : 2)
#include "envkern.h"
#undef KN
#undef KATTR
#undef VT
#undef VW
#undef VLOAD
#undef VSTORE
#undef VSET1
#undef VZERO
#undef VFMA
#undef VFNMA
#undef VSUB
#undef VMUL
#undef VADD
#undef KRB
#endif

#ifdef ENV_HAVE_AVX2
#define KN(name) name##_avx2
#define KATTR __attribute__((target("avx2,fma")))
#define VT __m256d
#define VW 4
#define VLOAD(p) _mm256_loadu_pd(p)
#define VSTORE(p, v) _mm256_storeu_pd(p, v)
#define VSET1(x) _mm256_set1_pd(x)
#define VZERO() _mm256_setzero_pd()
#define VFMA(acc, s, b) _mm256_fmadd_pd(s, b, acc)
#define VFNMA(acc, s, b) _mm256_fnmadd_pd(s, b, acc)
#define VSUB(a, b) _mm256_sub_pd(a, b)
#define VMUL(a, b) _mm256_mul_pd(a, b)
#define VADD(a, b) _mm256_add_pd(a, b)
#define KRB(cw) ((cw) <= 12 ? 4 : 3)
#include "envkern.h"
#undef KN
#undef KATTR
#undef VT
#undef VW
#undef VLOAD
#undef VSTORE
#undef VSET1
#undef VZERO
#undef VFMA
#undef VFNMA
#undef VSUB
#undef VMUL
#undef VADD
#undef KRB
#endif

/* a thread waiting for a column polls it this many times before it
   sleeps on the column's lock (waits are mostly short: the rest of one
   column) */
#define ENV_SPIN 20000L

typedef void (*env_gemm_fn)(double *c, int ldc, const double *a,
                            const double *b, int l, int nr, int w);

#ifdef ENV_HAVE_AVX2
static int have_avx2(void)
{
  __builtin_cpu_init();
  return __builtin_cpu_supports("avx2") && __builtin_cpu_supports("fma");
}
#endif

static env_gemm_fn gemm_kernel(void)
{
#ifdef ENV_HAVE_AVX2
  if (have_avx2()) return gemm_tn_avx2;
#endif
#ifdef ENV_HAVE_VEC
  return gemm_tn_v;
#else
  return gemm_tn_c;
#endif
}

sbai_env_rank_fn sbai_env_rank_kernel(void)
{
#ifdef ENV_HAVE_AVX2
  if (have_avx2()) return rank_avx2;
#endif
#ifdef ENV_HAVE_VEC
  return rank_v;
#else
  return rank_c;
#endif
}

sbai_env_rankcol_fn sbai_env_rankcol_kernel(void)
{
#ifdef ENV_HAVE_AVX2
  if (have_avx2()) return rankcol_avx2;
#endif
#ifdef ENV_HAVE_VEC
  return rankcol_v;
#else
  return rankcol_c;
#endif
}

sbai_env_yw_fn sbai_env_yw_kernel(void)
{
#ifdef ENV_HAVE_AVX2
  if (have_avx2()) return yw32_avx2;
#endif
#ifdef ENV_HAVE_VEC
  return yw32_v;
#else
  return yw32_c;
#endif
}

/* c (bs x w) := r^-T c for the upper triangular bs x bs r (row stride w) */
static void trsm_ut(double *c, const double *r, int bs, int w)
{
  int i, t, j;
  for (i = 0; i < bs; ++i) {
    double *ci = c + (size_t)i * w;
    const double d = r[(size_t)i * w + i];
    for (t = 0; t < i; ++t) {
      const double s = r[(size_t)t * w + i];
      const double *ct = c + (size_t)t * w;
      for (j = 0; j < w; ++j) ci[j] -= s * ct[j];
    }
    for (j = 0; j < w; ++j) ci[j] /= d;
  }
}

/* upper Cholesky factor of the bs x bs block c (row stride w; upper
   triangle read and written).  0, or 1 + the failing pivot */
static int chol_up(double *c, int bs, int w)
{
  int i, t, j;
  for (i = 0; i < bs; ++i) {
    double *ci = c + (size_t)i * w, d;
    for (t = 0; t < i; ++t) {
      const double s = c[(size_t)t * w + i];
      const double *ct = c + (size_t)t * w;
      for (j = i; j < w; ++j) ci[j] -= s * ct[j];
    }
    d = ci[i];
    if (!(d > 0.0) || !(d < HUGE_VAL)) return i + 1; /* also NaN, +inf */
    d = sqrt(d);
    ci[i] = d;
    for (j = i + 1; j < w; ++j) ci[j] /= d;
  }
  return 0;
}

/* block J of column K (J <= K), columns first[J] .. J-1 final */
static int env_block(const struct sbai_env *e, env_gemm_fn gemm, int bs,
                     double *a, int J, int K)
{
  const int w = sbai_env_width(bs);
  const size_t bb = (size_t)bs * w;
  const int fJ = e->first[J], fK = e->first[K];
  const int s = fJ > fK ? fJ : fK;
  double *segJ = a + e->bstart[J] * bb, *segK = a + e->bstart[K] * bb;
  double *c = segK + (size_t)(J - fK) * bb;
  if (J > s)
    gemm(c, w, segJ + (size_t)(s - fJ) * bb, segK + (size_t)(s - fK) * bb,
         (J - s) * bs, bs, w);
  if (J < K) {
    trsm_ut(c, segJ + (size_t)(J - fJ) * bb, bs, w);
    return 0;
  }
  return chol_up(c, bs, w);
}

int sbai_env_factor(const struct sbai_env *e, int bs, double *a,
                    int nthreads)
{
  const int nb = e->nb;
  const env_gemm_fn gemm = gemm_kernel();
  int K, J, rc;

#ifdef _OPENMP
  if (nthreads > 1 && nb > 2) {
    omp_lock_t *lk = malloc((size_t)nb * sizeof *lk);
    int *done = malloc((size_t)nb * sizeof(int));
    int next = 0, fail = 0; /* fail: 1 + first failing column */
    int failpiv = 0;
    if (!lk || !done) {
      free(lk);
      free(done);
      goto serial; /* no memory for the threads: do without them */
    }
    for (K = 0; K < nb; ++K) {
      omp_init_lock(&lk[K]);
      done[K] = 0;
    }
#pragma omp parallel num_threads(nthreads) private(K, J, rc)
    {
      for (;;) {
        int f, stop = 0;
        /* take the next column, and its lock with it: a column taken
           later can only wait for columns whose lock is already held */
#pragma omp critical(sbai_env_take)
        {
          K = next++;
          if (K < nb) omp_set_lock(&lk[K]);
        }
        if (K >= nb) break;
#pragma omp atomic read
        f = fail;
        rc = 0;
        if (!f) {
          for (J = e->first[K]; J <= K && !stop; ++J) {
            if (J < K) {
              int d;
#pragma omp atomic read
              d = done[J];
              if (!d) { /* wait for column J: spin a while, then sleep */
                long spin;
                for (spin = 0; !d && spin < ENV_SPIN; ++spin) {
#pragma omp atomic read
                  d = done[J];
                }
                if (!d) {
                  omp_set_lock(&lk[J]);
                  omp_unset_lock(&lk[J]);
#pragma omp atomic read
                  d = done[J];
                }
              }
#pragma omp flush
              if (d < 0) stop = 1; /* column J failed: K is meaningless */
            }
            if (!stop) rc = env_block(e, gemm, bs, a, J, K);
            if (rc) break;
          }
        }
        if (rc) {
#pragma omp critical(sbai_env_fail)
          if (!fail || K + 1 < fail) {
            fail = K + 1;
            failpiv = K * bs + rc;
          }
        }
#pragma omp flush
#pragma omp atomic write
        done[K] = (rc || stop || f) ? -1 : 1;
        omp_unset_lock(&lk[K]);
      }
    }
    for (K = 0; K < nb; ++K) omp_destroy_lock(&lk[K]);
    free(lk);
    free(done);
    return fail ? failpiv : 0;
  }
serial:
#else
  (void)nthreads;
#endif
  for (K = 0; K < nb; ++K)
    for (J = e->first[K]; J <= K; ++J)
      if ((rc = env_block(e, gemm, bs, a, J, K)) != 0) return K * bs + rc;
  return 0;
}

void sbai_env_solve(const struct sbai_env *e, int bs, const double *r,
                    double *x)
{
  const int w = sbai_env_width(bs);
  const size_t bb = (size_t)bs * w;
  int K, i, j;
  size_t q;

  /* R^T y = x: y_K = R_KK^-T (x_K - sum_{J < K} R_JK^T y_J) */
  for (K = 0; K < e->nb; ++K) {
    const int fK = e->first[K];
    const double *seg = r + e->bstart[K] * bb;
    const double *rkk = seg + (size_t)(K - fK) * bb;
    double *xK = x + (size_t)K * bs;
    const double *y = x + (size_t)fK * bs;
    const size_t rows = (size_t)(K - fK) * bs;
    for (q = 0; q < rows; ++q) {
      const double s = y[q];
      const double *rq = seg + q * w;
      for (j = 0; j < bs; ++j) xK[j] -= s * rq[j];
    }
    for (i = 0; i < bs; ++i) {
      const double s = (xK[i] /= rkk[(size_t)i * w + i]);
      for (j = i + 1; j < bs; ++j) xK[j] -= s * rkk[(size_t)i * w + j];
    }
  }
  /* R x = y: x_K = R_KK^-1 y_K, then y_J -= R_JK x_K for J < K */
  for (K = e->nb - 1; K >= 0; --K) {
    const int fK = e->first[K];
    const double *seg = r + e->bstart[K] * bb;
    const double *rkk = seg + (size_t)(K - fK) * bb;
    double *xK = x + (size_t)K * bs, *y = x + (size_t)fK * bs;
    const size_t rows = (size_t)(K - fK) * bs;
    for (i = bs - 1; i >= 0; --i) {
      double s = xK[i];
      for (j = i + 1; j < bs; ++j) s -= rkk[(size_t)i * w + j] * xK[j];
      xK[i] = s / rkk[(size_t)i * w + i];
    }
    for (q = 0; q < rows; ++q) {
      const double *rq = seg + q * w;
      double s = 0.0;
      for (j = 0; j < bs; ++j) s += rq[j] * xK[j];
      y[q] -= s;
    }
  }
}
