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
 *   system), laid out as CHOLMOD's compressed columns of the lower
 *   triangle, so that CHOLMOD factors S where it is formed: scalar column
 *   (J, b) holds, one after the other, column b of the blocks S_KJ for the
 *   K >= J sharing a point with J (increasing K), bs numbers each.  Read as
 *   rows, that is block S_JK row-major with row stride ld_J = bs times the
 *   count of those K.  The diagonal blocks are stored whole; CHOLMOD reads
 *   their lower triangle (in these rows: the upper one) only.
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
  int ncol;     /* columns a block update may write: bs, or the envelope's
                   padded row w (whose padding stays zero) */
  double *val;  /* the numbers */
  size_t len;   /* doubles in val */
  int own_val;  /* val is freed with the storage */
  struct sbai_env env; /* envelope */
  /* block-sparse: block column K's rows rows[kptr[K] .. kptr[K+1]-1],
     increasing and ending with K; block t at val + off[t], row stride
     ldrow[rows[t]] */
  int *kptr, *rows;
  size_t *off;
  int *ldrow;
};

/* Dense storage of nb x nb blocks of up to bsmax; 0 or SBA_ERROR (out of
   memory or too large). */
int sbai_store_dense(struct sbai_store *s, int nb, int bsmax);
/* Envelope storage, first[K] as in envchol.h; 0 or SBA_ERROR. */
int sbai_store_envelope(struct sbai_store *s, int nb, const int *first,
                        int bsmax);
/* Block-sparse storage of the pattern kptr/rows (nb + 1 and kptr[nb]
   entries; copied).  Holds no numbers until sbai_store_layout gives it
   val.  0 or SBA_ERROR. */
int sbai_store_bsparse(struct sbai_store *s, int nb, const int *kptr,
                       const int *rows);
/* The doubles block-sparse storage needs for block size bs, or 0 when that
   overflows. */
size_t sbai_store_bsparse_len(const struct sbai_store *s, int bs);
/* Lays the storage out for block size bs (<= bsmax; block-sparse: any bs,
   val of sbai_store_bsparse_len(s, bs) doubles, owned by the caller).
   0 or SBA_ERROR. */
int sbai_store_layout(struct sbai_store *s, int bs, double *val);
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
    *ld = s->ldrow[J];
    return s->val + s->off[lo];
  }
}

#endif /* SBA_SCHUR_STORE_H */
