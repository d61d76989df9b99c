/*
 * schur.c: the elimination of the points from the augmented normal
 * equations and the back substitution, paper eqs. 18-23 (Triggs et al.,
 * section 6.1, the reduced camera system):
 *
 *   V*_i = V_i + mu I,  Y_ij = W_ij V*_i^-1,
 *   S = U* - W V*^-1 W^T:  S_jk = delta_jk U*_j - sum_i Y_ij W_ik^T   (21)
 *   S da = eps_a - sum_i Y_ij eps_b_i                                  (21)
 *   db_i = V*_i^-1 (eps_b_i - sum_j W_ij^T da_j)                       (23)
 *
 * Used by the Cholesky solvers (solver_dense.c, solver_envelope.c,
 * solver_cholmod.c), which own the storage of S (schur_store.h) and factor
 * it; this file only writes blocks.
 *
 * Inactive camera parameters: a parameter c whose Jacobian column is zero
 * for every measurement of every free camera (U_j(c,c) == 0 for all free
 * j, such as intrinsics held fixed by the camera model) has zero rows in
 * W and U, so its equation is (U_j(c,c) + mu) da_c = eps_a_c: it is solved
 * so and left out of S, which then has bs <= cnp parameters per camera.
 *
 * The cameras may be ordered in S by a permutation of the solver's
 * (perm[J] = the block of free camera J); each point's cameras are then
 * sorted by block before its pairs are formed.
 *
 * S is formed in one pass over the points, in increasing order: for each
 * point, V*_i^-1, the Y_ij and the W_ik^T of its cameras (active
 * parameters) go into a small buffer, and each pair j <= k of its cameras
 * gets S_jk -= Y_ij^T' W_ik^T (the product kernels of envchol.c, inner
 * dimension pnp).  Neither W nor Y is stored: each W_ij is formed from
 * A_ij and B_ij where it is used (the back substitution applies
 * B_ij^T A_ij directly).  With threads, each thread forms a fixed range of
 * block columns (ranges of equal work, found once) and runs over all the
 * points, doing only the pairs of its columns: every block is then the
 * same sum in the same order (increasing points) whatever the number of
 * threads, and so is the back substitution (one point at a time), so
 * results do not depend on the number of threads.
 *
 * Copyright (c) 2026 The sba developers.  BSD-2-Clause, see LICENSE.
 */
#include <limits.h>
#include <stdlib.h>
#include <string.h>

#ifdef _OPENMP
#include <omp.h>
#endif

#include "schur.h"
#include "smallmat.h"

/* room for one W_ij, or for the mnp numbers A_ij da_j */
#define SCHUR_WLEN(pb)                                                        \
  ((size_t)(pb)->cnp * (pb)->pnp > (size_t)(pb)->mnp                          \
       ? (size_t)(pb)->cnp * (pb)->pnp                                        \
       : (size_t)(pb)->mnp)

/* below this many multiply-adds per solve in forming S (about 1 ms on
   one core), threads are not worth starting */
#define SCHUR_MIN_PARALLEL 5.0e6

/* the block of free camera J in S */
#define BLK(sc, J) ((sc)->perm ? (sc)->perm[J] : (J))

/* the pairs of free cameras j <= k seeing a free point, summed over the
   points: the blocks S_jk gets from them */
static double pair_count(const struct sbai_problem *pb)
{
  double pairs = 0.0;
  int i, k, q;
  for (i = pb->ncon; i < pb->n; ++i) {
    for (k = pb->idx.rowptr[i], q = 0; k < pb->idx.rowptr[i + 1]; ++k)
      q += pb->idx.colidx[k] >= pb->mcon;
    pairs += 0.5 * q * (q + 1.0);
  }
  return pairs;
}

/* the first[] of the envelope of S in the order of perm (NULL: camera
   order): first[K] = the first block sharing a free point with block K;
   and the most free cameras of a point.  SBA_ERROR when out of memory. */
int sbai_schur_envelope(const struct sbai_problem *pb, const int *perm,
                        int **first_out, int *maxq)
{
  const int nfc = pb->m - pb->mcon;
  int *first = malloc(((size_t)nfc + 1) * sizeof(int)), i, k, K;
  if (!first) return SBA_ERROR;
  *maxq = 0;
  for (K = 0; K < nfc; ++K) first[K] = K;
  for (i = pb->ncon; i < pb->n; ++i) {
    int f = nfc, q = 0;
    for (k = pb->idx.rowptr[i]; k < pb->idx.rowptr[i + 1]; ++k) {
      const int J = pb->idx.colidx[k] - pb->mcon;
      if (J < 0) continue;
      K = perm ? perm[J] : J;
      if (K < f) f = K;
      ++q;
    }
    for (k = pb->idx.rowptr[i]; q && k < pb->idx.rowptr[i + 1]; ++k) {
      const int J = pb->idx.colidx[k] - pb->mcon;
      if (J < 0) continue;
      K = perm ? perm[J] : J;
      if (f < first[K]) first[K] = f;
    }
    if (q > *maxq) *maxq = q;
  }
  *first_out = first;
  return 0;
}

static int cmp_int(const void *a, const void *b)
{
  const int x = *(const int *)a, y = *(const int *)b;
  return (x > y) - (x < y);
}

/* the block pattern of S by block column K: the free cameras J <= K that
   share a free point with K (K itself always), increasing; and the most
   free cameras of a point.  Each column is gathered once with a marker
   per camera (camera K's points, their cameras), so the memory is that of
   the distinct blocks, not of every camera pair of every point; one pass
   over the measurements (memory-latency bound at city scale), the rows
   growing as needed.  0 or SBA_ERROR.  (schur.h) */
int sbai_schur_pattern(const struct sbai_problem *pb, const int *perm,
                       int **kptr_out, int **rows_out, int *maxq)
{
  const int mcon = pb->mcon, nfc = pb->m - pb->mcon;
  int *iperm = perm ? malloc(((size_t)nfc + 1) * sizeof(int)) : NULL;
  int *kptr = calloc((size_t)nfc + 1, sizeof(int)), *rows = NULL;
  int *mark = malloc(((size_t)nfc + 1) * sizeof(int));
  int *ptof = malloc(((size_t)pb->nvis + 1) * sizeof(int)); /* k: point */
  int i, k, l, K;
  size_t tot = 0, cap = 4 * (size_t)nfc + 16;
  *maxq = 0;
  rows = malloc(cap * sizeof(int));
  if (!kptr || !mark || !ptof || !rows || (perm && !iperm)) goto fail;
  for (K = 0; perm && K < nfc; ++K) iperm[perm[K]] = K;
  *maxq = sbai_schur_maxq(pb);
  for (i = 0; i < pb->n; ++i)
    for (k = pb->idx.rowptr[i]; k < pb->idx.rowptr[i + 1]; ++k) ptof[k] = i;
  for (K = 0; K < nfc; ++K) mark[K] = -1;
  for (K = 0; K < nfc; ++K) {
    const int j = (iperm ? iperm[K] : K) + mcon;
    size_t n0 = tot;
    /* room for every camera of this column: at most K + 1 */
    if (cap - tot < (size_t)K + 1) {
      int *grown;
      while (cap - tot < (size_t)K + 1) cap *= 2;
      if (!(grown = realloc(rows, cap * sizeof(int)))) goto fail;
      rows = grown;
    }
    mark[K] = K;
    rows[tot++] = K;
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
        rows[tot++] = J;
      }
    }
    qsort(rows + n0, tot - n0, sizeof(int), cmp_int);
    if (tot > INT_MAX) goto fail;
    kptr[K + 1] = (int)tot;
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

int sbai_schur_maxq(const struct sbai_problem *pb)
{
  int i, k, q, maxq = 0;
  for (i = pb->ncon; i < pb->n; ++i) {
    for (k = pb->idx.rowptr[i], q = 0; k < pb->idx.rowptr[i + 1]; ++k)
      q += pb->idx.colidx[k] >= pb->mcon;
    if (q > maxq) maxq = q;
  }
  return maxq;
}

/* krange[0..nt]: nt ranges of block columns of about equal forming work
   (pairs j <= k of each free point, counted in the column of k) */
static void make_ranges(const struct sbai_problem *pb,
                        const struct sbai_schur *sc, int nt, int *krange)
{
  const int nfc = sc->nfc;
  double *work = calloc((size_t)nfc + 1, sizeof(double)), tot = 0.0, acc;
  int *blk = malloc(((size_t)sc->maxq + 1) * sizeof(int));
  int i, k, q, K, t, a, b;
  if (!work || !blk) { /* no balancing: even ranges */
    free(work);
    free(blk);
    for (t = 0; t <= nt; ++t) krange[t] = (int)((long)nfc * t / nt);
    return;
  }
  for (i = pb->ncon; i < pb->n; ++i) {
    for (k = pb->idx.rowptr[i], q = 0; k < pb->idx.rowptr[i + 1]; ++k)
      if (pb->idx.colidx[k] >= pb->mcon)
        blk[q++] = BLK(sc, pb->idx.colidx[k] - pb->mcon);
    for (a = 1; a < q; ++a) /* sorted: the pairs of block K are its rank */
      for (b = a; b > 0 && blk[b - 1] > blk[b]; --b)
        K = blk[b], blk[b] = blk[b - 1], blk[b - 1] = K;
    for (a = 0; a < q; ++a) work[blk[a]] += a + 1;
  }
  for (K = 0; K < nfc; ++K) tot += (work[K] += 1.0);
  krange[0] = 0;
  for (K = 0, t = 1, acc = 0.0; K < nfc && t < nt; ++K) {
    acc += work[K];
    while (t < nt && acc >= tot * t / nt) krange[t++] = K + 1;
  }
  while (t <= nt) krange[t++] = nfc;
  free(work);
  free(blk);
}

int sbai_schur_init(struct sbai_schur *sc, const struct sbai_problem *pb,
                    const int *perm, int maxq)
{
  const size_t cnp = (size_t)pb->cnp, pnp = (size_t)pb->pnp;
  const size_t wmax = (size_t)sbai_env_width(pb->cnp);
  const int nfc = pb->m - pb->mcon;
  size_t nc = (size_t)nfc * cnp, q;
  int nt = pb->nthreads > 1 ? pb->nthreads : 1, J;

  memset(sc, 0, sizeof *sc);
  sc->nfc = nfc;
  sc->bs = (int)cnp;
  sc->maxq = maxq;
  if (pair_count(pb) * (double)(cnp * cnp * pnp) < SCHUR_MIN_PARALLEL)
    nt = 1; /* small problems: no threads */
  sc->nthreads = nt;
  sc->act = malloc((cnp + 1) * sizeof(int));
  sc->rhs = malloc((nc + 1) * sizeof(double));
  sc->Vinv = malloc(((size_t)pb->n * pnp * pnp + 1) * sizeof(double));
  sc->krange = malloc(((size_t)nt + 1) * sizeof(int));
  /* per thread: the Y_ij and W_ik^T of a point, V*_i^-1, a residual, one
     W_ij (or A da); the block pointers, row strides and sorted cameras */
  sc->tmpsz = 2 * (size_t)maxq * pnp * wmax + pnp * pnp + pnp + 8 +
              SCHUR_WLEN(pb);
  sc->tmp = malloc((size_t)nt * sc->tmpsz * sizeof(double));
  sc->cptr = malloc(((size_t)nt * maxq + 1) * sizeof(double *));
  sc->iscr = malloc(((size_t)nt * 5 * maxq + 1) * sizeof(int));
  if (perm) {
    sc->perm = malloc(((size_t)nfc + 1) * sizeof(int));
    sc->iperm = malloc(((size_t)nfc + 1) * sizeof(int));
  }
  if (!sc->act || !sc->rhs || !sc->Vinv || !sc->krange || !sc->tmp ||
      !sc->cptr || !sc->iscr || (perm && (!sc->perm || !sc->iperm))) {
    sbai_schur_free(sc);
    return SBA_ERROR;
  }
  if (perm) {
    memcpy(sc->perm, perm, (size_t)nfc * sizeof(int));
    for (J = 0; J < nfc; ++J) sc->iperm[perm[J]] = J;
  }
  for (q = 0; q < cnp; ++q) sc->act[q] = (int)q;
  if (nt > 1)
    make_ranges(pb, sc, nt, sc->krange);
  else
    sc->krange[0] = 0, sc->krange[1] = nfc;
  return 0;
}

void sbai_schur_free(struct sbai_schur *sc)
{
  free(sc->act);
  free(sc->perm);
  free(sc->iperm);
  free(sc->krange);
  free(sc->Vinv);
  free(sc->rhs);
  free(sc->tmp);
  free(sc->cptr);
  free(sc->iscr);
  memset(sc, 0, sizeof *sc);
}

int sbai_schur_active(struct sbai_schur *sc, const struct sbai_problem *pb,
                      const struct sbai_normal *ne)
{
  const int cnp = pb->cnp;
  const size_t ucnt = (size_t)cnp * cnp;
  int a, j, bs;
  for (a = 0, bs = 0; a < cnp; ++a) {
    for (j = pb->mcon; j < pb->m; ++j)
      if (ne->U[(size_t)j * ucnt + (size_t)a * (cnp + 1)] != 0.0) break;
    if (j < pb->m) sc->act[bs++] = a;
  }
  sc->actid = bs == 0 || sc->act[bs - 1] == bs - 1;
  return sc->bs = bs;
}

/* the slot of the calling thread in the per-thread scratch: its number in
   the library's team, 0 when the library runs no team (then the caller may
   itself be a thread of an OpenMP team of its own, whose number is not
   ours) */
static int thread_id(const struct sbai_schur *sc,
                     const struct sbai_problem *pb)
{
#ifdef _OPENMP
  return sbai_team(pb, sc->nthreads) > 1 ? omp_get_thread_num() : 0;
#else
  (void)sc, (void)pb;
  return 0;
#endif
}

/* S and rhs, block columns K0 .. K1-1 (the file's comment).  0, or 1
   when some V*_i is not positive definite. */
static int form_columns(const struct sbai_problem *pb,
                        const struct sbai_normal *ne, double mu,
                        struct sbai_schur *sc, const struct sbai_store *st,
                        int K0, int K1, sbai_env_rankcol_fn rankcol,
                        sbai_env_yw_fn yw)
{
  const int cnp = pb->cnp, pnp = pb->pnp, mcon = pb->mcon;
  const int bs = sc->bs, w = sbai_env_width(bs), ncol = st ? st->ncol : 0;
  const size_t ucnt = (size_t)cnp * cnp;
  const size_t ycnt = (size_t)pnp * w;
  const double *ga = ne->g, *gb = ne->g + (size_t)pb->m * cnp;
  const int *act = sc->act, tid = thread_id(sc, pb);
  double *ybuf = sc->tmp + (size_t)tid * sc->tmpsz;
  double *wbuf = ybuf + (size_t)sc->maxq * ycnt;
  double *const vscr = wbuf + (size_t)sc->maxq * ycnt;
  double *wblk = ybuf + sc->tmpsz - SCHUR_WLEN(pb);
  double **cptr = sc->cptr + (size_t)tid * sc->maxq;
  int *ldc = sc->iscr + (size_t)tid * 5 * sc->maxq;
  int *blk = ldc + sc->maxq, *meas = blk + sc->maxq, *ins = meas + sc->maxq;
  int *slot = ins + sc->maxq;
  int K, i, a, b, ld;

  /* the padding of the rows of Y_ij^T, W_ik^T stays zero */
  memset(ybuf, 0, 2 * (size_t)sc->maxq * ycnt * sizeof(double));

  /* S_KK := U*_k, the rest of the columns 0; rhs_K := eps_a_k */
  for (K = K0; st && K < K1; ++K) {
    const int k = (sc->iperm ? sc->iperm[K] : K) + mcon;
    const double *Uk = ne->U + (size_t)k * ucnt, *gak = ga + (size_t)k * cnp;
    double *c, *rhs = sc->rhs + (size_t)K * bs;
    sbai_store_zero_col(st, K);
    c = sbai_store_block(st, K, K, &ld);
    for (a = 0; a < bs; ++a) {
      for (b = 0; b < bs; ++b)
        c[(size_t)a * ld + b] = Uk[(size_t)act[a] * cnp + act[b]];
      c[(size_t)a * ld + a] += mu;
      rhs[a] = gak[act[a]];
    }
  }

  for (i = pb->ncon; i < pb->n; ++i) {
    const int l0 = pb->idx.rowptr[i], l1 = pb->idx.rowptr[i + 1];
    const int *cam = pb->idx.colidx;
    const double *gbi = gb + (size_t)i * pnp;
    int q, qk, nq, nall, t, s, u;
    double *vi;
    /* the point's free cameras by block: blk[q], measurement meas[q];
       slot[u]: the q of its u-th free camera in storage order */
    if (!sc->perm) { /* the cameras' own order: sorted already */
      for (t = l0, nall = 0; t < l1; ++t)
        if (cam[t] >= mcon) {
          blk[nall] = cam[t] - mcon;
          meas[nall] = t;
          slot[nall] = nall;
          ++nall;
        }
    } else {
      for (t = l0, nall = 0; t < l1; ++t) {
        if (cam[t] < mcon) continue;
        blk[nall] = sc->perm[cam[t] - mcon];
        meas[nall] = t;
        ins[nall] = nall;
        for (q = nall++; q > 0 && blk[q - 1] > blk[q]; --q) {
          s = blk[q], blk[q] = blk[q - 1], blk[q - 1] = s;
          s = meas[q], meas[q] = meas[q - 1], meas[q - 1] = s;
          s = ins[q], ins[q] = ins[q - 1], ins[q - 1] = s;
        }
      }
      for (q = 0; q < nall; ++q) slot[ins[q]] = q;
    }
    if (nall == 0 || blk[0] >= K1 || blk[nall - 1] < K0)
      continue; /* no pair in these columns */
    /* one thread keeps V*_i^-1 for the back substitution: the first
       camera's */
    vi = blk[0] >= K0 ? sc->Vinv + (size_t)i * pnp * pnp : vscr;
    if (sbai_vstar_inverse(ne, i, pnp, mu, vi)) return 1;
    /* W_ij^T and Y_ij^T = V*_i^-1 W_ij^T for the cameras of blocks < K1,
       active parameters, rows padded with zeros to w, into their slots by
       block; in storage order, which reads the Jacobian blocks forward */
    for (u = 0, nq = 0; u < nall; ++u) {
      const int l = meas[q = slot[u]], J = blk[q];
      const double *Wl;
      double *y = ybuf + (size_t)q * ycnt, *wt = wbuf + (size_t)q * ycnt;
      if (J >= K1) continue;
      ++nq;
      if (pnp == 3 && pb->mnp == 2 && sc->actid) { /* the same, W_ij
                                                       formed on the spot,
                                                       vectorized */
        yw(ne->jac + (size_t)l * 2 * (cnp + 3), cnp, bs, vi, gbi,
           J >= K0 ? sc->rhs + (size_t)J * bs : NULL, wt, y, w);
        continue;
      }
      if (pnp == 3 && pb->mnp == 2) { /* the same, unrolled, W_ij's row of
                                          each active parameter formed from
                                          A_ij, B_ij on the spot */
        double *y1 = y + w, *y2 = y + 2 * w, *wt1 = wt + w, *wt2 = wt + 2 * w;
        double *rhs = sc->rhs + (size_t)J * bs;
        const double *A = ne->jac + (size_t)l * 2 * (cnp + 3);
        const double *B = A + 2 * cnp;
        const int keep = J >= K0;
        for (a = 0; a < bs; ++a) {
          const double a0 = A[act[a]], a1 = A[cnp + act[a]];
          const double w0 = a0 * B[0] + a1 * B[3], w1 = a0 * B[1] + a1 * B[4];
          const double w2 = a0 * B[2] + a1 * B[5];
          const double u0 = vi[0] * w0 + vi[1] * w1 + vi[2] * w2;
          const double u1 = vi[3] * w0 + vi[4] * w1 + vi[5] * w2;
          const double u2 = vi[6] * w0 + vi[7] * w1 + vi[8] * w2;
          wt[a] = w0;
          wt1[a] = w1;
          wt2[a] = w2;
          y[a] = u0;
          y1[a] = u1;
          y2[a] = u2;
          if (keep) rhs[a] -= u0 * gbi[0] + u1 * gbi[1] + u2 * gbi[2];
        }
        continue; /* the padding: zeroed once, above */
      }
      Wl = sbai_w_block(ne->jac + (size_t)l * pb->mnp * (cnp + pnp), cnp,
                        pnp, pb->mnp, wblk);
      for (t = 0; t < pnp; ++t) {
        double *wtt = wt + (size_t)t * w;
        for (b = 0; b < bs; ++b) wtt[b] = Wl[(size_t)act[b] * pnp + t];
        for (; b < w; ++b) wtt[b] = 0.0;
      }
      for (t = 0; t < pnp; ++t) {
        double *yt = y + (size_t)t * w;
        const double v0 = vi[t * pnp];
        for (a = 0; a < w; ++a) yt[a] = v0 * wt[a];
        for (s = 1; s < pnp; ++s) {
          const double v = vi[t * pnp + s];
          const double *wts = wt + (size_t)s * w;
          for (a = 0; a < w; ++a) yt[a] += v * wts[a];
        }
      }
      if (J < K0) continue;
      /* rhs_j -= Y_ij eps_b_i */
      for (a = 0; a < bs; ++a) {
        double v = 0.0;
        for (t = 0; t < pnp; ++t) v += y[(size_t)t * w + a] * gbi[t];
        sc->rhs[(size_t)J * bs + a] -= v;
      }
    }
    /* S_jk -= Y_ij^T' W_ik^T, j <= k, k in K0 .. K1-1: the slots 0 ..
       nq-1 */
    for (qk = 0; st && qk < nq; ++qk) {
      K = blk[qk];
      if (K < K0) continue;
      sbai_store_blocks(st, K, blk, qk + 1, cptr, ldc);
      rankcol(cptr, ldc, qk + 1, ybuf, ycnt, wbuf + (size_t)qk * ycnt, pnp,
              bs, ncol, w);
    }
  }
  return 0;
}

int sbai_schur_eliminate(struct sbai_schur *sc, const struct sbai_problem *pb,
                         const struct sbai_normal *ne, double mu,
                         const struct sbai_store *st)
{
  const sbai_env_rankcol_fn rankcol = sbai_env_rankcol_kernel();
  const sbai_env_yw_fn yw = sbai_env_yw_kernel();
  const int nt = sc->nthreads;
  int t, bad = 0;
  if (sbai_team(pb, nt) <= 1) /* one range: a point whose cameras span
                                 several ranges is then worked on once */
    return form_columns(pb, ne, mu, sc, st, 0, sc->nfc, rankcol, yw);
  SBAI_PARALLEL_FOR(sbai_team(pb, nt), schedule(static, 1)
                    reduction(| : bad), t, 0, nt,
                    bad |= form_columns(pb, ne, mu, sc, st, sc->krange[t],
                                        sc->krange[t + 1], rankcol, yw););
  return bad;
}

/* eq. 23 for the points i0 .. i1-1 (r, u: pnp and mnp scratch); 0, or 1
   when some V*_i is not positive definite.  Compiled with constant block
   sizes for the common models (so that the small products unroll; the
   same operations in the same order), and once generic. */
#define DEFINE_BACK(SUF, CNP, PNP, MNP)                                       \
  static int back##SUF(const struct sbai_schur *sc,                           \
                       const struct sbai_problem *pb,                         \
                       const struct sbai_normal *ne, double mu, int i,        \
                       const double *da, double *db, double *vt, double *r,   \
                       double *u)                                             \
  {                                                                           \
    const int cnp = CNP, pnp = PNP, mnp = MNP, mcon = pb->mcon;              \
    const size_t jstride = (size_t)mnp * (cnp + pnp);                        \
    const double *gb = ne->g + (size_t)pb->m * pb->cnp + (size_t)i * pnp;   \
    const double *vi = vt;                                                    \
    const int k0 = pb->idx.rowptr[i], k1 = pb->idx.rowptr[i + 1];            \
    int k, c;                                                                 \
    for (k = k0; k < k1; ++k)                                                 \
      if (pb->idx.colidx[k] >= mcon) break;                                   \
    if (k < k1) /* V*_i^-1 kept by form_columns */                            \
      vi = sc->Vinv + (size_t)i * pnp * pnp;                                  \
    else if (sbai_vstar_inverse(ne, i, pnp, mu, vt))                          \
      return 1;                                                               \
    for (c = 0; c < pnp; ++c) r[c] = gb[c];                                   \
    /* r -= W_ij^T da_j = B_ij^T (A_ij da_j): cheaper than forming W_ij */   \
    for (k = k0; k < k1; ++k) {                                               \
      const int jj = pb->idx.colidx[k];                                       \
      const double *A = ne->jac + (size_t)k * jstride;                        \
      if (jj < mcon) continue;                                                \
      sbai_sub_btax(r, A, A + (size_t)mnp * cnp, da + (size_t)jj * cnp, u,   \
                    cnp, pnp, mnp);                                           \
    }                                                                         \
    sbai_matvec(db + (size_t)i * pnp, vi, r, pnp, pnp);                       \
    return 0;                                                                 \
  }
#define BACK_FOR(a, b, C, P, M) DEFINE_BACK(_##C##_##P##_##M, C, P, M)
SBAI_BLOCK_SIZES(BACK_FOR, ~, ~)
DEFINE_BACK(_gen, pb->cnp, pb->pnp, pb->mnp)

typedef int (*back_fn)(const struct sbai_schur *, const struct sbai_problem *,
                       const struct sbai_normal *, double, int,
                       const double *, double *, double *, double *,
                       double *);

int sbai_schur_back(const struct sbai_schur *sc, const struct sbai_problem *pb,
                    const struct sbai_normal *ne, double mu, double *dp)
{
  const int cnp = pb->cnp, pnp = pb->pnp, m = pb->m, n = pb->n;
  const int mcon = pb->mcon, ncon = pb->ncon, bs = sc->bs;
  const int nt = sc->nthreads, mnp = pb->mnp;
  const size_t ucnt = (size_t)cnp * cnp;
  const double *ga = ne->g;
  double *da = dp, *db = dp + (size_t)m * cnp;
  const int *act = sc->act;
  back_fn back = back_gen;
  int i, j, a, bad = 0;

#define BACK_IF(a, b, C, P, M)                                                \
  if (cnp == C && pnp == P && mnp == M) back = back_##C##_##P##_##M;
  SBAI_BLOCK_SIZES(BACK_IF, ~, ~)
#undef BACK_IF

  for (j = mcon; j < m; ++j) {
    const double *x = sc->rhs + (size_t)BLK(sc, j - mcon) * bs;
    const double *Uj = ne->U + (size_t)j * ucnt;
    double *daj = da + (size_t)j * cnp;
    int c;
    for (c = 0; c < cnp; ++c) /* inactive: (U_j(c,c) + mu) da_c = eps_a_c */
      daj[c] = ga[(size_t)j * cnp + c] / (Uj[(size_t)c * (cnp + 1)] + mu);
    for (a = 0; a < bs; ++a) daj[act[a]] = x[a];
  }

  /* eq. 23 */
  SBAI_PARALLEL_FOR(sbai_team(pb, nt), schedule(dynamic, 256)
                    reduction(| : bad), i, ncon, n,
    double *vt = sc->tmp + (size_t)thread_id(sc, pb) * sc->tmpsz;
    bad |= back(sc, pb, ne, mu, i, da, db, vt, vt + (size_t)pnp * pnp,
                vt + sc->tmpsz - SCHUR_WLEN(pb)););
  return bad;
}
