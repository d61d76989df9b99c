/*
 * chm.c: the reduced camera system S da = rhs (paper eq. 21) by CHOLMOD's
 * sparse Cholesky (SuiteSparse), on the block pattern of S: block (j, k)
 * is structurally nonzero only when cameras j and k see a common free
 * point (Triggs et al. section 6.3: the network structure of the reduced
 * system).  CHOLMOD orders the unknowns to reduce fill (AMD, or METIS
 * where CHOLMOD has it), analyses the pattern once per block size, and
 * factors S numerically at each solve.
 *
 * S itself is formed by schur.c into its envelope storage (envchol.h);
 * the blocks of the pattern are copied from it into a compressed-column
 * upper triangle.  Built only with SBA_HAVE_CHOLMOD (CMake option
 * SBA_CHOLMOD, when libcholmod is found).
 */
#include "sba_internal.h"

#ifdef SBA_HAVE_CHOLMOD

#include <stdlib.h>
#include <string.h>

#include <cholmod.h>

#include "envchol.h"

struct sbai_chm {
  cholmod_common cm;
  int nfc;        /* free cameras: block columns */
  int *kptr;      /* nfc + 1: column K's block rows rows[kptr[K]..] */
  int *rows;      /* increasing, each column ending with K itself */
  int bs;         /* block size the scalar matrix below is built for */
  cholmod_sparse *A; /* upper triangle of S, scalar, stype 1 */
  cholmod_factor *L;
};

static int cmp_int(const void *a, const void *b)
{
  const int x = *(const int *)a, y = *(const int *)b;
  return (x > y) - (x < y);
}

void sbai_chm_free(struct sbai_chm *c)
{
  if (!c) return;
  if (c->A) cholmod_free_sparse(&c->A, &c->cm);
  if (c->L) cholmod_free_factor(&c->L, &c->cm);
  cholmod_finish(&c->cm);
  free(c->kptr);
  free(c->rows);
  free(c);
}

struct sbai_chm *sbai_chm_alloc(const struct sbai_problem *pb, int nfc)
{
  struct sbai_chm *c = calloc(1, sizeof *c);
  int *cnt = NULL, *cur = NULL, i, k, k2, K, q, n;
  if (!c) return NULL;
  cholmod_start(&c->cm);
  c->cm.print = 0;          /* never print */
  c->cm.error_handler = NULL;
  c->nfc = nfc;
  c->kptr = calloc((size_t)nfc + 1, sizeof(int));
  cnt = calloc((size_t)nfc + 1, sizeof(int));
  if (!c->kptr || !cnt) goto fail;
  /* the pairs j <= k of each free point's free cameras, by column k
     (duplicates included, removed below) */
  for (i = pb->ncon; i < pb->n; ++i)
    for (k = pb->idx.rowptr[i], q = 0; k < pb->idx.rowptr[i + 1]; ++k)
      if (pb->idx.colidx[k] >= pb->mcon) cnt[pb->idx.colidx[k] - pb->mcon] += ++q;
  for (K = 0; K < nfc; ++K) cnt[K] += 1; /* the diagonal block, always */
  for (K = 0; K < nfc; ++K) c->kptr[K + 1] = c->kptr[K] + cnt[K];
  c->rows = malloc(((size_t)c->kptr[nfc] + 1) * sizeof(int));
  cur = malloc(((size_t)nfc + 1) * sizeof(int));
  if (!c->rows || !cur) goto fail;
  for (K = 0; K < nfc; ++K) {
    cur[K] = c->kptr[K];
    c->rows[cur[K]++] = K;
  }
  for (i = pb->ncon; i < pb->n; ++i)
    for (k = pb->idx.rowptr[i]; k < pb->idx.rowptr[i + 1]; ++k) {
      const int J = pb->idx.colidx[k] - pb->mcon;
      if (J < 0) continue;
      for (k2 = k; k2 < pb->idx.rowptr[i + 1]; ++k2) /* J <= K2 */
        c->rows[cur[pb->idx.colidx[k2] - pb->mcon]++] = J;
    }
  /* sort and compact each column */
  for (K = 0, n = 0; K < nfc; ++K) {
    const int a = c->kptr[K], b = c->kptr[K + 1];
    int t, last = -1, start = n;
    qsort(c->rows + a, (size_t)(b - a), sizeof(int), cmp_int);
    for (t = a; t < b; ++t)
      if (c->rows[t] != last) c->rows[n++] = last = c->rows[t];
    c->kptr[K] = start;
  }
  c->kptr[nfc] = n;
  free(cnt);
  free(cur);
  return c;
fail:
  free(cnt);
  free(cur);
  sbai_chm_free(c);
  return NULL;
}

/* the scalar upper-triangle pattern for block size bs, and its analysis */
static int build(struct sbai_chm *c, int bs)
{
  const int nfc = c->nfc;
  size_t nnz = 0;
  int K, b, t, a, col;
  int *Ap, *Ai;
  if (c->A) cholmod_free_sparse(&c->A, &c->cm);
  if (c->L) cholmod_free_factor(&c->L, &c->cm);
  for (K = 0; K < nfc; ++K) /* the blocks above the diagonal, then its
                               upper triangle */
    nnz += (size_t)(c->kptr[K + 1] - c->kptr[K] - 1) * bs * bs +
           (size_t)bs * (bs + 1) / 2;
  c->A = cholmod_allocate_sparse((size_t)nfc * bs, (size_t)nfc * bs, nnz, 1,
                                 1, 1, CHOLMOD_REAL, &c->cm);
  if (!c->A) return SBA_ERROR;
  Ap = c->A->p;
  Ai = c->A->i;
  for (K = 0, col = 0, nnz = 0; K < nfc; ++K)
    for (b = 0; b < bs; ++b, ++col) {
      Ap[col] = (int)nnz;
      for (t = c->kptr[K]; t < c->kptr[K + 1]; ++t) {
        const int J = c->rows[t];
        const int amax = J < K ? bs - 1 : b;
        for (a = 0; a <= amax; ++a) Ai[nnz++] = J * bs + a;
      }
    }
  Ap[col] = (int)nnz;
  c->L = cholmod_analyze(c->A, &c->cm);
  if (!c->L) return SBA_ERROR;
  c->bs = bs;
  return 0;
}

int sbai_chm_solve(struct sbai_chm *c, const struct sbai_env *env, double *S,
                   int bs, double *rhs)
{
  const int nfc = c->nfc, w = sbai_env_width(bs);
  cholmod_dense *x, bd;
  double *Ax;
  size_t nnz = 0;
  int K, b, t, a;

  if (c->bs != bs && build(c, bs)) return SBA_ERROR;
  Ax = c->A->x;
  for (K = 0; K < nfc; ++K)
    for (b = 0; b < bs; ++b)
      for (t = c->kptr[K]; t < c->kptr[K + 1]; ++t) {
        const int J = c->rows[t];
        const double *blk = sbai_env_block(env, S, bs, J, K);
        const int amax = J < K ? bs - 1 : b;
        for (a = 0; a <= amax; ++a) Ax[nnz++] = blk[(size_t)a * w + b];
      }
  if (!cholmod_factorize(c->A, c->L, &c->cm) ||
      c->cm.status == CHOLMOD_NOT_POSDEF)
    return 1;
  memset(&bd, 0, sizeof bd);
  bd.nrow = bd.d = (size_t)nfc * bs;
  bd.ncol = 1;
  bd.nzmax = bd.nrow;
  bd.x = rhs;
  bd.xtype = CHOLMOD_REAL;
  bd.dtype = CHOLMOD_DOUBLE;
  x = cholmod_solve(CHOLMOD_A, c->L, &bd, &c->cm);
  if (!x) return 1;
  memcpy(rhs, x->x, (size_t)nfc * bs * sizeof(double));
  cholmod_free_dense(&x, &c->cm);
  return 0;
}

#else
typedef int sbai_no_cholmod; /* ISO C wants something in a translation unit */
#endif /* SBA_HAVE_CHOLMOD */
