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
  s->own_val = 1;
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
  s->own_val = 1;
  if (s->val) return 0;
fail:
  sbai_store_free(s);
  return SBA_ERROR;
}

int sbai_store_bsparse(struct sbai_store *s, int nb, const int *kptr,
                       const int *rows)
{
  const size_t nnz = (size_t)kptr[nb];
  init(s, SBAI_STORE_BSPARSE, nb, 0);
  s->bs = 0;
  s->kptr = malloc(((size_t)nb + 1) * sizeof(int));
  s->rows = malloc((nnz + 1) * sizeof(int));
  s->off = malloc((nnz + 1) * sizeof(size_t));
  s->ldrow = malloc(((size_t)nb + 1) * sizeof(int));
  if (!s->kptr || !s->rows || !s->off || !s->ldrow) {
    sbai_store_free(s);
    return SBA_ERROR;
  }
  memcpy(s->kptr, kptr, ((size_t)nb + 1) * sizeof(int));
  memcpy(s->rows, rows, nnz * sizeof(int));
  return 0;
}

size_t sbai_store_bsparse_len(const struct sbai_store *s, int bs)
{
  const size_t nnz = (size_t)s->kptr[s->nb], b2 = (size_t)bs * bs;
  if (bs < 1 || nnz > SIZE_MAX / sizeof(double) / b2) return 0;
  return nnz * b2;
}

/* block-sparse offsets for bs: ldrow[J] = bs * (blocks of row J), and
   block (J, K) at column J's start + bs * (the K before it in row J) */
static int bsparse_offsets(struct sbai_store *s, int bs)
{
  const int nb = s->nb;
  int *cnt = calloc((size_t)nb + 1, sizeof(int)), K, t;
  size_t *base = malloc(((size_t)nb + 1) * sizeof(size_t)), acc = 0;
  if (!cnt || !base) {
    free(cnt);
    free(base);
    return SBA_ERROR;
  }
  for (t = 0; t < s->kptr[nb]; ++t) ++cnt[s->rows[t]];
  for (K = 0; K < nb; ++K) {
    base[K] = acc;
    if ((size_t)cnt[K] > (size_t)INT_MAX / (size_t)bs) {
      free(cnt);
      free(base);
      return SBA_ERROR;
    }
    s->ldrow[K] = cnt[K] * bs;
    acc += (size_t)cnt[K] * bs * bs;
    cnt[K] = 0; /* from now on: the blocks of row K placed so far */
  }
  for (K = 0; K < nb; ++K)
    for (t = s->kptr[K]; t < s->kptr[K + 1]; ++t) {
      const int J = s->rows[t];
      s->off[t] = base[J] + (size_t)cnt[J]++ * bs;
    }
  free(cnt);
  free(base);
  return 0;
}

int sbai_store_layout(struct sbai_store *s, int bs, double *val)
{
  if (s->kind != SBAI_STORE_BSPARSE) {
    if (bs < 1 || bs > s->bsmax) return SBA_ERROR;
    s->bs = bs;
    s->ncol = s->kind == SBAI_STORE_ENVELOPE ? sbai_env_width(bs) : bs;
    return 0;
  }
  if (bs < 1 || !val || bsparse_offsets(s, bs)) return SBA_ERROR;
  if (s->own_val) free(s->val);
  s->val = val;
  s->own_val = 0;
  s->len = sbai_store_bsparse_len(s, bs);
  s->bs = s->bsmax = s->ncol = bs;
  return 0;
}

void sbai_store_free(struct sbai_store *s)
{
  if (s->own_val) free(s->val);
  if (s->kind == SBAI_STORE_ENVELOPE) sbai_env_free(&s->env);
  free(s->kptr);
  free(s->rows);
  free(s->off);
  free(s->ldrow);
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
  } else {
    for (t = s->kptr[K]; t < s->kptr[K + 1]; ++t) {
      double *c = s->val + s->off[t];
      ld = s->ldrow[s->rows[t]];
      for (a = 0; a < bs; ++a) memset(c + a * ld, 0, bs * sizeof(double));
    }
  }
}
