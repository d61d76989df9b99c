/*
 * solver_cholmod.c: the reduced camera system by CHOLMOD's sparse
 * Cholesky (SuiteSparse), on the block pattern of S: block (j, k) is
 * structurally nonzero only when cameras j and k see a common free point
 * (Triggs et al., section 6.3: the network structure of the reduced
 * system).  CHOLMOD orders the unknowns to reduce fill (AMD, or METIS
 * where CHOLMOD has it), whatever the user's camera numbering; the pattern
 * is analysed once per block size and S factored at each step.  The
 * blocks are formed in the envelope solver's camera order
 * (camera_order.c), so that a point's blocks lie together in memory
 * whatever the numbering.
 *
 * S is formed (schur.c) on that pattern only (schur_store.h, block-sparse,
 * blocks contiguous for the vector kernels) and copied into CHOLMOD's
 * compressed columns of its lower triangle before each factorization:
 * nothing of the size of the envelope or of a dense S exists, so the
 * memory is that of S's blocks (twice) and of CHOLMOD's factor.  Built only with SBA_HAVE_CHOLMOD (CMake option
 * SBA_CHOLMOD, when libcholmod is found).
 *
 * Copyright (c) 2026 The sba developers.  BSD-2-Clause, see LICENSE.
 */
#include "solver.h"

#ifdef SBA_HAVE_CHOLMOD

#include <limits.h>
#include <stdlib.h>
#include <string.h>

#include <cholmod.h>

#include "ordering.h"
#include "schur.h"

struct chm {
  struct sbai_schur sc;
  struct sbai_store st; /* block-sparse */
  cholmod_common cm;
  int started;       /* cm was started */
  int bs;            /* the block size A is built for (0: none) */
  cholmod_sparse *A; /* S, lower triangle (stype -1) */
  cholmod_factor *L;
  size_t *aoff;      /* block t of st: its element (0, 0) in A->x */
  int *ald;          /* block row J: the stride of its elements (a, b) to
                        (a + 1, b) in A->x */
};

static int cmp_int(const void *a, const void *b)
{
  const int x = *(const int *)a, y = *(const int *)b;
  return (x > y) - (x < y);
}

static void chm_free(void *state)
{
  struct chm *c = state;
  if (!c) return;
  if (c->started) {
    if (c->A) cholmod_free_sparse(&c->A, &c->cm);
    if (c->L) cholmod_free_factor(&c->L, &c->cm);
    cholmod_finish(&c->cm);
  }
  sbai_schur_free(&c->sc);
  sbai_store_free(&c->st);
  free(c->aoff);
  free(c->ald);
  free(c);
}

/* the block pattern of S by block column K: the free cameras J <= K that
   share a free point with K (K itself always), increasing; and the most
   free cameras of a point.  Each column is gathered once with a marker
   per camera (camera K's points, their cameras), so the memory is that of
   the distinct blocks, not of every camera pair of every point.  0 or
   SBA_ERROR. */
static int pattern(const struct sbai_problem *pb, int nfc, const int *perm,
                   int **kptr_out, int **rows_out, int *maxq)
{
  const int mcon = pb->mcon;
  int *iperm = perm ? malloc(((size_t)nfc + 1) * sizeof(int)) : NULL;
  int *kptr = calloc((size_t)nfc + 1, sizeof(int)), *rows = NULL;
  int *mark = malloc(((size_t)nfc + 1) * sizeof(int));
  int *ptof = malloc(((size_t)pb->nvis + 1) * sizeof(int)); /* k: point */
  int i, k, l, K, pass;
  size_t tot = 0;
  *maxq = 0;
  if (!kptr || !mark || !ptof || (perm && !iperm)) goto fail;
  for (K = 0; perm && K < nfc; ++K) iperm[perm[K]] = K;
  *maxq = sbai_schur_maxq(pb);
  for (i = 0; i < pb->n; ++i)
    for (k = pb->idx.rowptr[i]; k < pb->idx.rowptr[i + 1]; ++k) ptof[k] = i;
  for (pass = 0; pass < 2; ++pass) { /* count, then fill */
    for (K = 0; K < nfc; ++K) mark[K] = -1;
    for (K = 0; K < nfc; ++K) {
      const int j = (iperm ? iperm[K] : K) + mcon;
      int n = 0, *col = pass ? rows + kptr[K] : NULL;
      mark[K] = K;
      if (col) col[n] = K;
      ++n;
      for (l = pb->cam_ptr[j]; l < pb->cam_ptr[j + 1]; ++l) {
        const int pt = ptof[pb->cam_meas[l]];
        if (pt < pb->ncon) continue;
        for (k = pb->idx.rowptr[pt]; k < pb->idx.rowptr[pt + 1]; ++k) {
          int J = pb->idx.colidx[k] - mcon;
          if (J < 0) continue;
          if (perm) {
            J = perm[J];
          } else if (J >= K) {
            break; /* cameras increase within a point */
          }
          if (J > K || mark[J] == K) continue;
          mark[J] = K;
          if (col) col[n] = J;
          ++n;
        }
      }
      if (col) {
        qsort(col, (size_t)n, sizeof(int), cmp_int);
      } else {
        tot += (size_t)n;
        if (tot > INT_MAX) goto fail;
        kptr[K + 1] = (int)tot;
      }
    }
    if (!pass && !(rows = malloc((tot + 1) * sizeof(int)))) goto fail;
  }
  free(mark);
  free(ptof);
  free(iperm);
  *kptr_out = kptr;
  *rows_out = rows;
  return 0;
fail:
  free(kptr);
  free(rows);
  free(mark);
  free(ptof);
  free(iperm);
  return SBA_ERROR;
}

static int chm_alloc(void **state, const struct sbai_problem *pb,
                     const struct sba_options *o)
{
  const int nfc = pb->m - pb->mcon;
  struct chm *c = calloc(1, sizeof *c);
  int *kptr = NULL, *rows = NULL, *perm = NULL, maxq = 0;
  (void)o;
  *state = c;
  if (!c) return SBA_ERROR;
  if (sbai_camera_order(pb, &perm, NULL) ||
      pattern(pb, nfc, perm, &kptr, &rows, &maxq) ||
      sbai_store_bsparse(&c->st, nfc, kptr, rows, pb->cnp) ||
      sbai_schur_init(&c->sc, pb, perm, maxq))
    goto fail;
  free(perm);
  perm = NULL;
  c->aoff = malloc(((size_t)kptr[nfc] + 1) * sizeof(size_t));
  c->ald = malloc(((size_t)nfc + 1) * sizeof(int));
  if (!c->aoff || !c->ald) goto fail;
  free(kptr);
  free(rows);
  cholmod_start(&c->cm);
  c->started = 1;
  c->cm.print = 0; /* never print */
  c->cm.error_handler = NULL;
  return 0;
fail:
  free(kptr);
  free(rows);
  free(perm);
  chm_free(c);
  *state = NULL;
  return SBA_ERROR;
}

/* A's pattern for block size bs, where each block of st goes in it, and
   its analysis.  Scalar column (J, a) of A holds, one after the other,
   column a of the blocks S_KJ = S_JK^T for the K >= J of block row J
   (increasing K), bs numbers each: element (a, b) of S_JK is at
   aoff[t] + a ald[J] + b, ald[J] = bs times the blocks of row J. */
static int chm_layout(void *fs, int bs)
{
  struct chm *c = fs;
  const struct sbai_store *st = &c->st;
  const int nb = st->nb, nnz = st->kptr[nb];
  const size_t n = (size_t)nb * bs, b2 = (size_t)bs * bs;
  size_t len = 0, *base = NULL;
  int *cnt = NULL, *Ap, *Ai, K, t, a, b;
  if (sbai_store_layout(&c->st, bs)) return SBA_ERROR;
  if (c->bs == bs) return 0;
  if (c->A) cholmod_free_sparse(&c->A, &c->cm);
  if (c->L) cholmod_free_factor(&c->L, &c->cm);
  c->bs = 0;
  if ((size_t)nnz > INT_MAX / b2 || n > INT_MAX) return SBA_ERROR;
  cnt = calloc((size_t)nb + 1, sizeof(int));
  base = malloc(((size_t)nb + 1) * sizeof(size_t));
  c->A = cholmod_allocate_sparse(n, n, (size_t)nnz * b2, 1, 1, -1,
                                 CHOLMOD_REAL, &c->cm);
  if (!cnt || !base || !c->A) {
    free(cnt);
    free(base);
    return SBA_ERROR;
  }
  for (t = 0; t < nnz; ++t) ++cnt[st->rows[t]];
  for (K = 0; K < nb; ++K) { /* block row K: its scalar columns' start */
    base[K] = len;
    c->ald[K] = cnt[K] * bs;
    len += (size_t)cnt[K] * b2;
    cnt[K] = 0; /* from now on: the blocks of row K placed so far */
  }
  Ap = c->A->p;
  Ai = c->A->i;
  for (K = 0; K < nb; ++K)
    for (t = st->kptr[K]; t < st->kptr[K + 1]; ++t) {
      const int J = st->rows[t], ld = c->ald[J];
      const size_t o = c->aoff[t] = base[J] + (size_t)cnt[J]++ * bs;
      if (J == K) /* the first block of scalar columns (J, a) */
        for (a = 0; a < bs; ++a)
          Ap[(size_t)J * bs + a] = (int)(o + (size_t)a * ld);
      for (a = 0; a < bs; ++a)
        for (b = 0; b < bs; ++b) Ai[o + (size_t)a * ld + b] = K * bs + b;
    }
  Ap[n] = (int)len;
  free(cnt);
  free(base);
  c->L = cholmod_analyze(c->A, &c->cm);
  if (!c->L) return SBA_ERROR;
  c->bs = bs;
  return 0;
}

static const struct sbai_store *chm_store(void *fs)
{
  return &((struct chm *)fs)->st;
}

static int chm_factor_solve(void *fs, double *rhs, int nthreads)
{
  struct chm *c = fs;
  const struct sbai_store *st = &c->st;
  const int bs = st->bs, w = st->ncol;
  const size_t n = (size_t)st->nb * bs;
  double *Ax = c->A->x;
  cholmod_dense *x, bd;
  int K, t, a, b;
  (void)nthreads; /* CHOLMOD's own */
  for (K = 0; K < st->nb; ++K) /* S's blocks into A */
    for (t = st->kptr[K]; t < st->kptr[K + 1]; ++t) {
      const double *blk = st->val + (size_t)t * bs * w;
      double *ax = Ax + c->aoff[t];
      const int ld = c->ald[st->rows[t]];
      for (a = 0; a < bs; ++a)
        for (b = 0; b < bs; ++b) ax[(size_t)a * ld + b] = blk[a * w + b];
    }
  if (!cholmod_factorize(c->A, c->L, &c->cm) || c->cm.status < 0)
    return c->cm.status == CHOLMOD_NOT_POSDEF ? SBAI_NOT_PD : SBAI_FATAL;
  if (c->cm.status == CHOLMOD_NOT_POSDEF) return SBAI_NOT_PD;
  memset(&bd, 0, sizeof bd);
  bd.nrow = bd.d = n;
  bd.ncol = 1;
  bd.nzmax = n;
  bd.x = rhs;
  bd.xtype = CHOLMOD_REAL;
  bd.dtype = CHOLMOD_DOUBLE;
  x = cholmod_solve(CHOLMOD_A, c->L, &bd, &c->cm);
  if (!x) return SBAI_FATAL;
  memcpy(rhs, x->x, n * sizeof(double));
  cholmod_free_dense(&x, &c->cm);
  return SBAI_OK;
}

static const struct sbai_direct_ops chm_ops = {chm_layout, chm_store,
                                               chm_factor_solve};

static int chm_solve(void *state, const struct sbai_problem *pb,
                     const struct sbai_normal *ne,
                     const struct sbai_solve_in *in, double *dp,
                     struct sbai_solve_out *out)
{
  struct chm *c = state;
  return sbai_direct_solve(&c->sc, &chm_ops, c, pb, ne, in, dp, out);
}

const struct sbai_solver_type sbai_solver_cholmod = {
    "cholmod", SBA_SOLVER_CHOLMOD, 0, chm_alloc, chm_solve, chm_free};

#else
typedef int sbai_no_cholmod; /* ISO C wants something in a translation unit */
#endif /* SBA_HAVE_CHOLMOD */
