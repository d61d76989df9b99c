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

/* CHOLMOD's settings of the solver */
static void chm_start(cholmod_common *cm)
{
  cholmod_start(cm);
  cm->print = 0; /* never print */
  cm->error_handler = NULL;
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
      sbai_schur_pattern(pb, perm, &kptr, &rows, &maxq) ||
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
  chm_start(&c->cm);
  c->started = 1;
  return 0;
fail:
  free(kptr);
  free(rows);
  free(perm);
  chm_free(c);
  *state = NULL;
  return SBA_ERROR;
}

/* A, the lower triangle (stype -1) of S on the block pattern nb, kptr,
   rows (as sbai_schur_pattern's) for block size bs, of xtype CHOLMOD_REAL
   or CHOLMOD_PATTERN, and where each block t goes in it.  Scalar column
   (J, a) of A holds, one after the other, column a of the blocks S_KJ =
   S_JK^T for the K >= J of block row J (increasing K), bs numbers each:
   element (a, b) of S_JK is at aoff[t] + a ald[J] + b, ald[J] = bs times
   the blocks of row J.  NULL when out of memory or too large. */
static cholmod_sparse *block_matrix(int nb, const int *kptr, const int *rows,
                                    int bs, int xtype, size_t *aoff,
                                    int *ald, cholmod_common *cm)
{
  const int nnz = kptr[nb];
  const size_t n = (size_t)nb * bs, b2 = (size_t)bs * bs;
  size_t len = 0, *base = NULL;
  int *cnt = NULL, *Ap, *Ai, K, t, a, b;
  cholmod_sparse *A;
  if ((size_t)nnz > INT_MAX / b2 || n > INT_MAX) return NULL;
  cnt = calloc((size_t)nb + 1, sizeof(int));
  base = malloc(((size_t)nb + 1) * sizeof(size_t));
  A = cholmod_allocate_sparse(n, n, (size_t)nnz * b2, 1, 1, -1, xtype, cm);
  if (!cnt || !base || !A) {
    free(cnt);
    free(base);
    if (A) cholmod_free_sparse(&A, cm);
    return NULL;
  }
  for (t = 0; t < nnz; ++t) ++cnt[rows[t]];
  for (K = 0; K < nb; ++K) { /* block row K: its scalar columns' start */
    base[K] = len;
    ald[K] = cnt[K] * bs;
    len += (size_t)cnt[K] * b2;
    cnt[K] = 0; /* from now on: the blocks of row K placed so far */
  }
  Ap = A->p;
  Ai = A->i;
  for (K = 0; K < nb; ++K)
    for (t = kptr[K]; t < kptr[K + 1]; ++t) {
      const int J = rows[t], ld = ald[J];
      const size_t o = aoff[t] = base[J] + (size_t)cnt[J]++ * bs;
      if (J == K) /* the first block of scalar columns (J, a) */
        for (a = 0; a < bs; ++a)
          Ap[(size_t)J * bs + a] = (int)(o + (size_t)a * ld);
      for (a = 0; a < bs; ++a)
        for (b = 0; b < bs; ++b) Ai[o + (size_t)a * ld + b] = K * bs + b;
    }
  Ap[n] = (int)len;
  free(cnt);
  free(base);
  return A;
}

/* A's pattern for block size bs, where each block of st goes in it, and
   its analysis. */
static int chm_layout(void *fs, int bs)
{
  struct chm *c = fs;
  const struct sbai_store *st = &c->st;
  if (sbai_store_layout(&c->st, bs)) return SBA_ERROR;
  if (c->bs == bs) return 0;
  if (c->A) cholmod_free_sparse(&c->A, &c->cm);
  if (c->L) cholmod_free_factor(&c->L, &c->cm);
  c->bs = 0;
  c->A = block_matrix(st->nb, st->kptr, st->rows, bs, CHOLMOD_REAL, c->aoff,
                      c->ald, &c->cm);
  if (!c->A) return SBA_ERROR;
  c->L = cholmod_analyze(c->A, &c->cm);
  if (!c->L) return SBA_ERROR;
  c->bs = bs;
  return 0;
}

static const struct sbai_store *chm_store(void *fs)
{
  return &((struct chm *)fs)->st;
}

static int chm_factor_solve(void *fs, double *rhs, int nrhs, int nthreads)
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
  bd.ncol = (size_t)nrhs;
  bd.nzmax = n * (size_t)nrhs;
  bd.x = rhs;
  bd.xtype = CHOLMOD_REAL;
  bd.dtype = CHOLMOD_DOUBLE;
  x = cholmod_solve(CHOLMOD_A, c->L, &bd, &c->cm);
  if (!x) return SBAI_FATAL;
  memcpy(rhs, x->x, n * (size_t)nrhs * sizeof(double));
  cholmod_free_dense(&x, &c->cm);
  return SBAI_OK;
}

int sbai_cholmod_order(const struct sbai_problem *pb, int bs, int *order)
{
  const int nfc = pb->m - pb->mcon;
  cholmod_common cm;
  cholmod_sparse *A = NULL;
  cholmod_factor *L = NULL;
  int *perm = NULL, *kptr = NULL, *rows = NULL, *ald = NULL, *cam = NULL;
  int J, P, maxq, ret = SBA_ERROR;
  size_t q, *aoff = NULL;
  if (nfc < 1) return 0;
  if (bs < 1 || sbai_camera_order(pb, &perm, NULL) ||
      sbai_schur_pattern(pb, perm, &kptr, &rows, &maxq))
    goto done;
  aoff = malloc(((size_t)kptr[nfc] + 1) * sizeof(size_t));
  ald = malloc(((size_t)nfc + 1) * sizeof(int));
  cam = malloc(((size_t)nfc + 1) * sizeof(int));
  if (!aoff || !ald || !cam) goto done;
  for (J = 0; J < nfc; ++J) cam[perm ? perm[J] : J] = J;
  chm_start(&cm);
  A = block_matrix(nfc, kptr, rows, bs, CHOLMOD_PATTERN, aoff, ald, &cm);
  if (A) L = cholmod_analyze(A, &cm);
  if (L) { /* each block where its first scalar column is */
    const int *Perm = L->Perm;
    for (q = 0, P = 0; q < (size_t)nfc * bs; ++q) {
      const int B = (Perm ? Perm[q] : (int)q) / bs;
      if (cam[B] < 0) continue;
      order[P++] = cam[B];
      cam[B] = -1;
    }
    ret = P == nfc ? 0 : SBA_ERROR;
  }
  if (A) cholmod_free_sparse(&A, &cm);
  if (L) cholmod_free_factor(&L, &cm);
  cholmod_finish(&cm);
done:
  free(perm);
  free(kptr);
  free(rows);
  free(aoff);
  free(ald);
  free(cam);
  return ret;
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
