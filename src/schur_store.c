/*
 * schur_store.c: the three block layouts of the reduced camera system S
 * (schur_store.h).
 *
 * Copyright (c) 2026 The sba developers.  BSD-2-Clause, see LICENSE.
 */
#include <limits.h>
#include <stdint.h>
#include <stdlib.h>
#include <string.h>

#include "schur_store.h"

static void init(struct sbai_store *s, int kind, int nb, int bsmax)
{
  memset(s, 0, sizeof *s);
  s->kind = kind;
  s->nb = nb;
  s->bs = s->bsmax = bsmax;
}

/* n doubles, or NULL when n overflows or memory is short */
static double *alloc_doubles(size_t n)
{
  if (n > SIZE_MAX / sizeof(double) - 1) return NULL;
  return malloc((n + 1) * sizeof(double));
}

int sbai_store_dense(struct sbai_store *s, int nb, int bsmax)
{
  const size_t nc = (size_t)nb * (size_t)bsmax;
  init(s, SBAI_STORE_DENSE, nb, bsmax);
  s->ncol = bsmax;
  if (nc && nc > SIZE_MAX / nc) return SBA_ERROR;
  s->len = nc * nc;
  s->val = alloc_doubles(s->len);
  return s->val ? 0 : SBA_ERROR;
}

int sbai_store_envelope(struct sbai_store *s, int nb, const int *first,
                        int bsmax)
{
  const size_t wmax = (size_t)sbai_env_width(bsmax);
  size_t nblk;
  init(s, SBAI_STORE_ENVELOPE, nb, bsmax);
  s->ncol = (int)wmax;
  if (sbai_env_alloc(&s->env, nb, first)) return SBA_ERROR;
  nblk = sbai_env_blocks(&s->env);
  if (bsmax && nblk > SIZE_MAX / ((size_t)bsmax * wmax)) goto fail;
  s->len = nblk * (size_t)bsmax * wmax;
  s->val = alloc_doubles(s->len);
  if (s->val) return 0;
fail:
  sbai_store_free(s);
  return SBA_ERROR;
}

int sbai_store_bsparse(struct sbai_store *s, int nb, const int *kptr,
                       const int *rows, int bsmax)
{
  const size_t nnz = (size_t)kptr[nb];
  const size_t bsz = (size_t)bsmax * (size_t)sbai_env_width(bsmax);
  init(s, SBAI_STORE_BSPARSE, nb, bsmax);
  s->ncol = sbai_env_width(bsmax);
  s->kptr = malloc(((size_t)nb + 1) * sizeof(int));
  s->rows = malloc((nnz + 1) * sizeof(int));
  if (bsz && nnz > SIZE_MAX / sizeof(double) / bsz) goto fail;
  s->len = nnz * bsz;
  s->val = alloc_doubles(s->len);
  if (!s->kptr || !s->rows || !s->val) goto fail;
  memcpy(s->kptr, kptr, ((size_t)nb + 1) * sizeof(int));
  memcpy(s->rows, rows, nnz * sizeof(int));
  return 0;
fail:
  sbai_store_free(s);
  return SBA_ERROR;
}

int sbai_store_layout(struct sbai_store *s, int bs)
{
  if (bs < 1 || bs > s->bsmax) return SBA_ERROR;
  s->bs = bs;
  s->ncol = s->kind == SBAI_STORE_DENSE ? bs : sbai_env_width(bs);
  return 0;
}

void sbai_store_free(struct sbai_store *s)
{
  free(s->val);
  if (s->kind == SBAI_STORE_ENVELOPE) sbai_env_free(&s->env);
  free(s->kptr);
  free(s->rows);
  memset(s, 0, sizeof *s);
}

void sbai_store_zero_col(const struct sbai_store *s, int K)
{
  const size_t bs = (size_t)s->bs;
  int ld, t;
  size_t a;
  if (s->kind == SBAI_STORE_ENVELOPE) { /* one stretch from the top */
    double *c = sbai_store_block(s, s->env.first[K], K, &ld);
    memset(c, 0, (size_t)(K - s->env.first[K] + 1) * bs * ld * sizeof(double));
  } else if (s->kind == SBAI_STORE_DENSE) { /* rows 0 .. (K+1) bs - 1 */
    double *c = sbai_store_block(s, 0, K, &ld);
    for (a = 0; a < (size_t)(K + 1) * bs; ++a)
      memset(c + a * ld, 0, bs * sizeof(double));
  } else { /* the column's blocks, one after the other */
    t = s->kptr[K];
    memset(s->val + (size_t)t * bs * s->ncol, 0,
           (size_t)(s->kptr[K + 1] - t) * bs * s->ncol * sizeof(double));
  }
}
