/*
 * envchol.h: Cholesky factorization of a symmetric positive definite
 * matrix stored by its block envelope (profile), for the reduced camera
 * system of schur.c.
 *
 * The matrix A is nb x nb blocks of bs x bs scalars.  Block column K holds
 * the blocks of rows first[K] .. K (first[K] <= K; nothing above first[K]
 * is stored: it is zero, and so is the factor there, since the fill of a
 * Cholesky factorization stays inside the envelope).  Column K's blocks
 * are stored one after the other from the top, each block row-major with
 * rows of w = sbai_env_width(bs) >= bs numbers (bs rounded up to a
 * multiple of 4; the w - bs padding numbers of every row must be zero):
 * element (a, b) of block (J, K) at sbai_env_block(J, K)[a * w + b].  So
 * the scalar rows of a block column are contiguous vectors of w numbers,
 * which is what the kernels vectorize over.  Only the upper triangle of the
 * diagonal blocks is read.  Block column K starts at bstart[K] * bs * w.
 *
 * The factor is the upper triangular R with A = R^T R, in place of A.
 *
 * Copyright (c) 2026 The sba developers.  BSD-2-Clause, see LICENSE.
 */
#ifndef SBA_ENVCHOL_H
#define SBA_ENVCHOL_H

#include <stddef.h>

#include "sba_internal.h" /* SBAI_OMP, SBAI_INLINE */

struct sbai_env {
  int nb;         /* block columns */
  int *first;     /* nb: first block row of column K (<= K) */
  size_t *bstart; /* nb + 1: blocks stored before column K */
};

/* Copies the envelope first[0..nb-1] (first[K] is clamped into [0, K]).
   Returns 0, or SBA_ERROR when out of memory (nothing left allocated). */
int sbai_env_alloc(struct sbai_env *e, int nb, const int *first);
void sbai_env_free(struct sbai_env *e);

/* Blocks stored (bstart[nb]: the storage is that times bs * w), and the
   multiply-adds of the factorization in units of bs^3 (dense: about
   nb^3 / 6). */
size_t sbai_env_blocks(const struct sbai_env *e);
double sbai_env_work(const struct sbai_env *e);

/* The row length w of the storage for block size bs. */
static inline int sbai_env_width(int bs) { return (bs + 3) / 4 * 4; }

/* Block (J, K), first[K] <= J <= K, of the matrix a stored with bs. */
static inline double *sbai_env_block(const struct sbai_env *e, double *a,
                                     int bs, int J, int K)
{
  return a + (e->bstart[K] + (size_t)(J - e->first[K])) * (size_t)bs *
                 (size_t)sbai_env_width(bs);
}

/* In-place factorization A = R^T R.  Returns 0, or 1 + the index of the
   first scalar pivot that is not positive (or not finite): A is not
   numerically positive definite, and a is left partly factored.
   nthreads > 1 spreads the work over that many OpenMP threads (when
   built with OpenMP); the result does not depend on it. */
int sbai_env_factor(const struct sbai_env *e, int bs, double *a,
                    int nthreads);

/* x := A^-1 x with the factor of sbai_env_factor (x: nb * bs numbers). */
void sbai_env_solve(const struct sbai_env *e, int bs, const double *r,
                    double *x);

/* The product kernels that form S (schur.c), for the instruction set of
   this machine.  rank: c (nr x ncol, row stride ldc) -= a^T b for a and b
   of l rows of stride w (l small: pnp); upper != 0: c is a diagonal block,
   only its upper triangle (j >= i) is needed (some elements below it may
   be updated too).  rankcol: the same for the blocks c[q] (row stride
   ldc[q]), q = 0 .. nq-1, with a_q = a + q * astride and one b, the last
   block diagonal (upper).  Every element is summed in the same order,
   t = 0 .. l-1, by both. */
typedef void (*sbai_env_rank_fn)(double *c, int ldc, const double *a,
                                 const double *b, int l, int nr, int ncol,
                                 int w, int upper);
typedef void (*sbai_env_rankcol_fn)(double *const *c, const int *ldc, int nq,
                                    const double *a, size_t astride,
                                    const double *b, int l, int nr, int ncol,
                                    int w);
sbai_env_rank_fn sbai_env_rank_kernel(void);
sbai_env_rankcol_fn sbai_env_rankcol_kernel(void);

/* The kernel of schur.c that forms one measurement's W_ij^T and Y_ij^T
   (pnp = 3, mnp = 2, active parameters 0 .. bs-1; envkern.h, yw32), the
   same numbers in every instruction set (no FMA). */
typedef void (*sbai_env_yw_fn)(const double *A, int cnp, int bs,
                               const double *vi, const double *g,
                               double *rhs, double *wt, double *y, int w);
sbai_env_yw_fn sbai_env_yw_kernel(void);

#endif /* SBA_ENVCHOL_H */
