/*
 * schur_store.h: the block storage of the reduced camera system S (sba
 * paper eq. 21), so that forming S (schur.c) writes blocks without knowing
 * the layout, and each Cholesky solver gets S in the layout it factors.
 *
 * S has nb x nb blocks of bs x bs numbers, nb the free cameras (in the
 * order of the solver: a permutation of the cameras where the solver
 * reorders them), bs their active parameters.  Only the blocks (J, K) with
 * J <= K are formed (S is symmetric), and of the diagonal blocks only the
 * upper triangle (row <= column) needs to be right.  Three layouts:
 *
 * - dense: (nb bs)^2 numbers, row-major, block (J, K) at row J bs, column
 *   K bs; to LAPACK's column-major dpotrf("L") that is the lower triangle.
 * - envelope: block column K from envelope row first[K] down to K, each
 *   block row-major with rows padded to w = sbai_env_width(bs) numbers
 *   (envchol.h; the padding is kept zero).
 * - block-sparse: only the blocks of camera pairs that share a free point
 *   (Triggs et al., section 6.3: the network structure of the reduced
 *   system), block column K's blocks (J, K) one after the other in
 *   increasing J, each stored as in the envelope (rows padded to w), so
 *   that the same vector kernels form them; solver_cholmod.c copies them
 *   into CHOLMOD's compressed columns.
 *
 * Copyright (c) 2026 The sba developers.  BSD-2-Clause, see LICENSE.
 */
#ifndef SBA_SCHUR_STORE_H
#define SBA_SCHUR_STORE_H

#include <stddef.h>

#include "envchol.h"

enum sbai_store_kind {
  SBAI_STORE_DENSE = 0,
  SBAI_STORE_ENVELOPE = 1,
  SBAI_STORE_BSPARSE = 2
};

struct sbai_store {
  int kind;     /* enum sbai_store_kind */
  int nb;       /* block rows and columns */
  int bs;       /* numbers per block row and column, as laid out now */
  int bsmax;    /* the largest bs the storage has room for */
  int ncol;     /* columns a block update may write: bs (dense), or the
                   padded row w = sbai_env_width(bs) (whose padding stays
                   zero) */
  double *val;  /* the numbers */
  size_t len;   /* doubles in val */
  struct sbai_env env; /* envelope */
  /* block-sparse: block column K's rows rows[kptr[K] .. kptr[K+1]-1],
     increasing and ending with K; block t at val + t bs w */
  int *kptr, *rows;
};

/* Dense storage of nb x nb blocks of up to bsmax; 0 or SBA_ERROR (out of
   memory or too large). */
int sbai_store_dense(struct sbai_store *s, int nb, int bsmax);
/* Envelope storage, first[K] as in envchol.h; 0 or SBA_ERROR. */
int sbai_store_envelope(struct sbai_store *s, int nb, const int *first,
                        int bsmax);
/* Block-sparse storage of the pattern kptr/rows (nb + 1 and kptr[nb]
   entries; copied) for blocks of up to bsmax.  0 or SBA_ERROR. */
int sbai_store_bsparse(struct sbai_store *s, int nb, const int *kptr,
                       const int *rows, int bsmax);
/* Lays the storage out for block size bs (0 < bs <= bsmax).  0 or
   SBA_ERROR. */
int sbai_store_layout(struct sbai_store *s, int bs);
void sbai_store_free(struct sbai_store *s);

/* Zeroes the blocks (J, K), J <= K, of block column K. */
void sbai_store_zero_col(const struct sbai_store *s, int K);

/* Block (J, K), J <= K, of the pattern: element (a, b) at [a * *ld + b].
   Block-sparse: finds J among column K's rows (binary search). */
static inline double *sbai_store_block(const struct sbai_store *s, int J,
                                       int K, int *ld)
{
  if (s->kind == SBAI_STORE_ENVELOPE) {
    *ld = s->ncol;
    return sbai_env_block(&s->env, s->val, s->bs, J, K);
  }
  if (s->kind == SBAI_STORE_DENSE) {
    *ld = s->nb * s->bs;
    return s->val + (size_t)J * s->bs * (size_t)*ld + (size_t)K * s->bs;
  }
  {
    int lo = s->kptr[K], hi = s->kptr[K + 1] - 1; /* rows[hi] == K */
    while (lo < hi) { /* the first row >= J */
      const int mid = lo + (hi - lo) / 2;
      if (s->rows[mid] < J) lo = mid + 1;
      else hi = mid;
    }
    *ld = s->ncol;
    return s->val + (size_t)lo * s->bs * s->ncol;
  }
}

/* The blocks (J[q], K), q = 0 .. nq-1, J increasing and <= K, into c[q]
   with row strides ld[q]: sbai_store_block for a point's cameras, with
   one search (galloping from the last block found) where block-sparse. */
static inline void sbai_store_blocks(const struct sbai_store *s, int K,
                                     const int *J, int nq, double **c,
                                     int *ld)
{
  int q;
  if (s->kind != SBAI_STORE_BSPARSE) { /* affine in J within a column */
    const int J0 = s->kind == SBAI_STORE_ENVELOPE ? s->env.first[K] : 0;
    int l;
    double *const c0 = sbai_store_block(s, J0, K, &l);
    const ptrdiff_t jstride = (ptrdiff_t)s->bs * l;
    for (q = 0; q < nq; ++q) {
      c[q] = c0 + (ptrdiff_t)(J[q] - J0) * jstride;
      ld[q] = l;
    }
    return;
  }
  {
    const int end = s->kptr[K + 1] - 1; /* rows[end] == K */
    const size_t bsz = (size_t)s->bs * s->ncol;
    int lo = s->kptr[K];
    for (q = 0; q < nq; ++q) {
      int step = 1, hi;
      while (lo + step < end && s->rows[lo + step] < J[q]) step *= 2;
      hi = lo + step < end ? lo + step : end; /* rows[hi] >= J[q] */
      while (lo < hi) { /* the first row >= J[q] in lo .. hi */
        const int mid = lo + (hi - lo) / 2;
        if (s->rows[mid] < J[q]) lo = mid + 1;
        else hi = mid;
      }
      c[q] = s->val + (size_t)lo * bsz;
      ld[q] = s->ncol;
    }
  }
}

#endif /* SBA_SCHUR_STORE_H */
