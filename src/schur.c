/*
 * schur.c: the augmented normal equations solved through the reduced
 * camera system, paper eqs. 18-23.
 *
 *   V*_i = V_i + mu I,  Y_ij = W_ij V*_i^-1,
 *   S = U* - W V*^-1 W^T:  S_jk = delta_jk U*_j - sum_i Y_ij W_ik^T   (21)
 *   S da = eps_a - sum_i Y_ij eps_b_i                                  (21)
 *   db_i = V*_i^-1 (eps_b_i - sum_j W_ij^T da_j)                       (23)
 *
 * Inactive camera parameters: a parameter c whose Jacobian column is zero
 * for every measurement of every free camera (U_j(c,c) == 0 for all free
 * j, such as intrinsics held fixed by the camera model) has zero rows in
 * W and U, so its equation is (U_j(c,c) + mu) da_c = eps_a_c: it is solved
 * so and left out of S, which then has bs <= cnp parameters per camera.
 *
 * S is block sparse: S_jk != 0 only for cameras j, k that share a free
 * point.  Its blocks are kept by the block envelope of envchol.h (block
 * column k from the first camera sharing a point with k down to k; found
 * once in sbai_schur_alloc) and factored there by the envelope Cholesky of
 * envchol.c, or, when the envelope is nearly full and large, densely by
 * LAPACK's dpotrf.  Both are addressed block by block in O(1), row-major
 * (for LAPACK: its lower triangle, column-major).
 *
 * S is formed in one pass over the points, in increasing order: for each
 * point, V*_i^-1, the Y_ij and the W_ik^T of its cameras (active
 * parameters) go into a small buffer, and each pair j <= k of its cameras
 * gets S_jk -= Y_ij^T' W_ik^T (the product kernel of envchol.c, inner
 * dimension pnp).  Neither W nor Y is stored: each W_ij is formed from
 * A_ij and B_ij where it is used (the back substitution applies
 * B_ij^T A_ij directly).
 * With threads, each thread forms a fixed range of block columns (ranges of
 * equal work, found once) and runs over all the points, doing only the
 * pairs of its columns: every block is then the same sum in the same order
 * (increasing points) whatever the number of threads, and so is everything
 * else (the factorization: envchol.c; the back substitution: one point at
 * a time), so results do not depend on the number of threads.
 *
 * Motion only (pnp == 0) makes S block diagonal, structure only (cnp == 0)
 * leaves only the V*_i: both are solved block by block.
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
#include "lapack.h"
#include "sba_internal.h"

/* room for one W_ij, or for the mnp numbers A_ij da_j */
#define SCHUR_WLEN(pb)                                                        \
  ((size_t)(pb)->cnp * (pb)->pnp > (size_t)(pb)->mnp                          \
       ? (size_t)(pb)->cnp * (pb)->pnp                                        \
       : (size_t)(pb)->mnp)


/* below this many multiply-adds per solve in forming S (about 1 ms on
   one core), threads are not worth starting */
#define SCHUR_MIN_PARALLEL 5.0e6

/* and below this many in the factorization (about 0.1 ms) */
#define SCHUR_MIN_PARALLEL_FACTOR 2.0e6

/* AUTO takes the envelope when its factorization work is at most this
   fraction of the dense one, or when S is not large (nc <= this): on this
   project's machine (2-core Xeon, AVX2, reference BLAS) the envelope
   factorization of a full 864 x 864 S takes 8.2 ms, dpotrf 60 ms; only an
   optimized BLAS on a large, nearly full S can make LAPACK worth it */
#define SCHUR_ENV_FRACTION 0.7
#define SCHUR_ENV_SMALL 3000

/* the envelope of S: first[K] = the first free camera sharing a free
   point with free camera K (K itself if none); and the most free cameras
   of a point */
static int make_envelope(const struct sbai_problem *pb, int nfc,
                         struct sbai_env *env, int *maxq)
{
  int *first = malloc(((size_t)nfc + 1) * sizeof(int)), i, k, K, rc;
  if (!first) return SBA_ERROR;
  *maxq = 0;
  for (K = 0; K < nfc; ++K) first[K] = K;
  for (i = pb->ncon; i < pb->n; ++i) {
    int f = -1, q = 0;
    for (k = pb->idx.rowptr[i]; k < pb->idx.rowptr[i + 1]; ++k) {
      const int fj = pb->idx.colidx[k] - pb->mcon; /* increasing */
      if (fj < 0) continue;
      if (f < 0) f = fj;
      if (f < first[fj]) first[fj] = f;
      ++q;
    }
    if (q > *maxq) *maxq = q;
  }
  rc = sbai_env_alloc(env, nfc, first);
  free(first);
  return rc;
}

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

/* krange[0..nt]: nt ranges of block columns of about equal forming work
   (pairs j <= k of each free point, counted in column k) */
static void make_ranges(const struct sbai_problem *pb, int nfc, int nt,
                        int *krange)
{
  double *work = calloc((size_t)nfc + 1, sizeof(double)), tot = 0.0, acc;
  int i, k, q, K, t;
  if (!work) { /* no balancing: even ranges */
    for (t = 0; t <= nt; ++t) krange[t] = (int)((long)nfc * t / nt);
    return;
  }
  for (i = pb->ncon; i < pb->n; ++i)
    for (k = pb->idx.rowptr[i], q = 0; k < pb->idx.rowptr[i + 1]; ++k)
      if (pb->idx.colidx[k] >= pb->mcon)
        work[pb->idx.colidx[k] - pb->mcon] += ++q; /* pairs (j <= k) */
  for (K = 0; K < nfc; ++K) tot += (work[K] += 1.0);
  krange[0] = 0;
  for (K = 0, t = 1, acc = 0.0; K < nfc && t < nt; ++K) {
    acc += work[K];
    while (t < nt && acc >= tot * t / nt) krange[t++] = K + 1;
  }
  while (t <= nt) krange[t++] = nfc;
  free(work);
}

int sbai_schur_threads(const struct sbai_problem *pb, struct sbai_schur *sc,
                       int nt)
{
  const size_t cnp = (size_t)pb->cnp, pnp = (size_t)pb->pnp;
  const size_t wmax = (size_t)sbai_env_width(pb->cnp);
  int *kr;
  double *tmp;
  if (nt < 1 || !cnp || !pnp) nt = 1; /* mot, str: block by block */
  kr = malloc(((size_t)nt + 1) * sizeof(int));
  /* per thread: the Y_ij and W_ik^T of a point, V*_i^-1, a residual */
  sc->tmpsz = 2 * (size_t)sc->maxq * pnp * wmax + pnp * pnp + pnp + 8 +
              SCHUR_WLEN(pb); /* the last: one W_ij (w_block), or A da */
  tmp = malloc((size_t)nt * sc->tmpsz * sizeof(double));
  if (!kr || !tmp) {
    free(kr);
    free(tmp);
    return SBA_ERROR;
  }
  free(sc->krange);
  free(sc->tmp);
  sc->krange = kr;
  sc->tmp = tmp;
  sc->nthreads = nt;
  if (nt > 1)
    make_ranges(pb, sc->nfc, nt, kr);
  else
    kr[0] = 0, kr[1] = sc->nfc;
  return 0;
}

int sbai_schur_alloc_solver(const struct sbai_problem *pb,
                            struct sbai_schur *sc, int solver)
{
  const size_t cnp = (size_t)pb->cnp, pnp = (size_t)pb->pnp;
  const size_t wmax = (size_t)sbai_env_width(pb->cnp);
  size_t nc, len;
  int nt = 1;

  memset(sc, 0, sizeof *sc);
  sc->nfc = cnp ? pb->m - pb->mcon : 0;
  nc = (size_t)sc->nfc * cnp;
  sc->bs = (int)cnp;
#ifdef _OPENMP
  nt = omp_get_max_threads();
#endif
  sc->act = malloc((cnp + 1) * sizeof(int));
  sc->rhs = malloc((nc + 1) * sizeof(double));
  if (cnp && pnp)
    sc->Vinv = malloc(((size_t)pb->n * pnp * pnp + 1) * sizeof(double));
  if (!sc->act || !sc->rhs || (cnp && pnp && !sc->Vinv)) goto fail;

  if (cnp && pnp) {
    sc->env = malloc(sizeof *sc->env);
    if (!sc->env) goto fail;
    if (make_envelope(pb, sc->nfc, sc->env, &sc->maxq)) {
      free(sc->env);
      sc->env = NULL;
      goto fail;
    }
    if (solver == SBAI_SCHUR_CHOLMOD) { /* formed as the envelope */
#ifdef SBA_HAVE_CHOLMOD
      sc->chm = sbai_chm_alloc(pb, sc->nfc);
      if (!sc->chm) goto fail;
#endif
      solver = SBAI_SCHUR_ENVELOPE;
    }
    if (solver != SBAI_SCHUR_DENSE && solver != SBAI_SCHUR_ENVELOPE) {
      const double nb = sc->nfc;
      const double dense = nb * (nb + 1.0) * (nb + 2.0) / 6.0;
      solver = (sbai_env_work(sc->env) <= SCHUR_ENV_FRACTION * dense ||
                nc <= SCHUR_ENV_SMALL)
                   ? SBAI_SCHUR_ENVELOPE
                   : SBAI_SCHUR_DENSE;
    }
    sc->solver = solver;
    len = solver == SBAI_SCHUR_ENVELOPE ? sbai_env_blocks(sc->env) * cnp * wmax
                                        : nc * nc;
    sc->S = malloc((len + 1) * sizeof(double));
    if (!sc->S) goto fail;
    /* small problems: no threads */
    if (pair_count(pb) * (double)(cnp * cnp * pnp) < SCHUR_MIN_PARALLEL)
      nt = 1;
  } else if (cnp) {
    sc->S = malloc((cnp * cnp + 1) * sizeof(double)); /* one block */
    sc->solver = SBAI_SCHUR_DENSE;
    if (!sc->S) goto fail;
  }
  if (sbai_schur_threads(pb, sc, nt)) goto fail;
  return 0;

fail:
  sbai_schur_free(sc);
  return SBA_ERROR;
}

int sbai_schur_alloc(const struct sbai_problem *pb, struct sbai_schur *sc)
{
  return sbai_schur_alloc_solver(pb, sc, SBAI_SCHUR_AUTO);
}

void sbai_schur_free(struct sbai_schur *sc)
{
#ifdef SBA_HAVE_CHOLMOD
  sbai_chm_free(sc->chm);
#endif
  if (sc->env) sbai_env_free(sc->env);
  free(sc->env);
  free(sc->act);
  free(sc->krange);
  free(sc->Vinv);
  free(sc->S);
  free(sc->rhs);
  free(sc->tmp);
  memset(sc, 0, sizeof *sc);
}

/* y (p) = a x for a (p x q) row-major */
static void matvec(double *y, const double *a, const double *x, int p, int q)
{
  int r, c;
  for (r = 0; r < p; ++r) {
    double s = 0.0;
    for (c = 0; c < q; ++c) s += a[r * q + c] * x[c];
    y[r] = s;
  }
}

/* solve the k x k SPD system a x = b in place of b; a (row-major) is
   destroyed.  0 or -1 */
static int spd_solve_small(double *a, double *b, int k)
{
  int r, t;
  if (sbai_chol_lower(a, k)) return -1;
  for (r = 0; r < k; ++r) { /* L y = b */
    double s = b[r];
    for (t = 0; t < r; ++t) s -= a[r * k + t] * b[t];
    b[r] = s / a[r * k + r];
  }
  for (r = k - 1; r >= 0; --r) { /* L^T x = y */
    double s = b[r];
    for (t = r + 1; t < k; ++t) s -= a[t * k + r] * b[t];
    b[r] = s / a[r * k + r];
  }
  return 0;
}

/* in-place inverse of the SPD 3 x 3 a (row-major), by a = L D L^T (L unit
   lower) and X = L^-1: a^-1 = X^T D^-1 X.  0 or -1 */
static int spd_inverse3(double *a)
{
  double r0, r1, r2, l10, l20, l21, e21, d, x10, x20, x21;
  if (!((d = a[0]) > 0.0)) return -1;
  r0 = 1.0 / d;
  l10 = a[3] * r0;
  l20 = a[6] * r0;
  if (!((d = a[4] - l10 * a[3]) > 0.0)) return -1;
  r1 = 1.0 / d;
  e21 = a[7] - l20 * a[3];
  l21 = e21 * r1;
  if (!((d = a[8] - l20 * a[6] - l21 * e21) > 0.0)) return -1;
  r2 = 1.0 / d;
  x10 = -l10;
  x21 = -l21;
  x20 = l21 * l10 - l20;
  a[0] = r0 + x10 * x10 * r1 + x20 * x20 * r2;
  a[1] = a[3] = x10 * r1 + x20 * x21 * r2;
  a[2] = a[6] = x20 * r2;
  a[4] = r1 + x21 * x21 * r2;
  a[5] = a[7] = x21 * r2;
  a[8] = r2;
  return 0;
}

/* vi := (V_i + mu I)^-1; 0 or -1 */
static int vstar_inverse(const struct sbai_normal *ne, int i, int pnp,
                         double mu, double *vi)
{
  const size_t vcnt = (size_t)pnp * pnp;
  int a;
  memcpy(vi, ne->V + (size_t)i * vcnt, vcnt * sizeof(double));
  for (a = 0; a < pnp; ++a) vi[a * pnp + a] += mu;
  return pnp == 3 ? spd_inverse3(vi) : sbai_spd_inverse(vi, pnp);
}

/* W_ij = A_ij^T B_ij of measurement k (cnp x pnp, row-major), from the
   whitened Jacobian blocks (normal_eqs.c stores no W) */
static const double *w_block(const struct sbai_problem *pb,
                             const struct sbai_normal *ne, int k, double *w)
{
  const int cnp = pb->cnp, pnp = pb->pnp, mnp = pb->mnp;
  const double *A = ne->jac + (size_t)k * mnp * (cnp + pnp);
  const double *B = A + (size_t)mnp * cnp;
  int r, c, t;
  if (mnp == 2) {
    for (r = 0; r < cnp; ++r) {
      const double a0 = A[r], a1 = A[cnp + r];
      for (c = 0; c < pnp; ++c) w[r * pnp + c] = a0 * B[c] + a1 * B[pnp + c];
    }
    return w;
  }
  for (r = 0; r < cnp; ++r)
    for (c = 0; c < pnp; ++c) {
      double v = 0.0;
      for (t = 0; t < mnp; ++t) v += A[t * cnp + r] * B[t * pnp + c];
      w[r * pnp + c] = v;
    }
  return w;
}

/* the scratch of the calling thread */
static double *thread_tmp(const struct sbai_schur *sc)
{
#ifdef _OPENMP
  return sc->tmp + (size_t)omp_get_thread_num() * sc->tmpsz;
#else
  return sc->tmp;
#endif
}

/* block (J, K), J <= K, of S and its row stride */
static double *sblock(const struct sbai_schur *sc, int bs, int J, int K,
                      int *ld)
{
  if (sc->solver == SBAI_SCHUR_ENVELOPE) {
    *ld = sbai_env_width(bs);
    return sbai_env_block(sc->env, sc->S, bs, J, K);
  }
  *ld = sc->nfc * bs; /* dense, row-major: LAPACK's lower column-major */
  return sc->S + (size_t)J * bs * (size_t)*ld + (size_t)K * bs;
}

/* S and rhs, block columns K0 .. K1-1 (sbai_schur's comment).  0, or 1
   when some V*_i is not positive definite. */
static int form_columns(const struct sbai_problem *pb,
                        const struct sbai_normal *ne, double mu,
                        struct sbai_schur *sc, int K0, int K1,
                        sbai_env_rankcol_fn rankcol)
{
  const int cnp = pb->cnp, pnp = pb->pnp, mcon = pb->mcon;
  const int bs = sc->bs, w = sbai_env_width(bs);
  const int ncol = sc->solver == SBAI_SCHUR_ENVELOPE ? w : bs;
  const size_t ucnt = (size_t)cnp * cnp;
  const size_t ycnt = (size_t)pnp * w;
  const double *ga = ne->g, *gb = ne->g + (size_t)pb->m * cnp;
  const int *act = sc->act;
  double *ybuf = thread_tmp(sc), *wbuf = ybuf + (size_t)sc->maxq * ycnt;
  double *vi = wbuf + (size_t)sc->maxq * ycnt;
  double *wblk = thread_tmp(sc) + sc->tmpsz - SCHUR_WLEN(pb);
  int K, i, a, b, ld = sc->solver == SBAI_SCHUR_ENVELOPE ? w : sc->nfc * bs;

  /* the padding of the rows of Y_ij^T, W_ik^T stays zero */
  memset(ybuf, 0, 2 * (size_t)sc->maxq * ycnt * sizeof(double));

  /* S_KK := U*_k, the rest of the columns 0; rhs_K := eps_a_k */
  for (K = K0; K < K1; ++K) {
    const int k = K + mcon;
    const double *Uk = ne->U + (size_t)k * ucnt, *gak = ga + (size_t)k * cnp;
    double *c, *rhs = sc->rhs + (size_t)K * bs;
    if (sc->solver == SBAI_SCHUR_ENVELOPE) {
      c = sblock(sc, bs, sc->env->first[K], K, &ld);
      memset(c, 0,
             (size_t)(K - sc->env->first[K] + 1) * bs * w * sizeof(double));
    } else { /* dense: from the top */
      c = sblock(sc, bs, 0, K, &ld);
      for (a = 0; a < (K + 1) * bs; ++a)
        memset(c + (size_t)a * ld, 0, (size_t)bs * sizeof(double));
    }
    c = sblock(sc, bs, K, K, &ld);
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
    int lf = l0, q, qk, nq, t, s;
    while (lf < l1 && cam[lf] < mcon) ++lf; /* the first free camera */
    if (lf == l1 || cam[lf] - mcon >= K1 || cam[l1 - 1] - mcon < K0)
      continue; /* no pair in these columns */
    if (vstar_inverse(ne, i, pnp, mu, vi)) return 1;
    if (cam[lf] - mcon >= K0) /* one thread keeps it: the first camera's */
      memcpy(sc->Vinv + (size_t)i * pnp * pnp, vi,
             (size_t)pnp * pnp * sizeof(double));
    /* W_ij^T and Y_ij^T = V*_i^-1 W_ij^T for the cameras j < K1, active
       parameters, rows padded with zeros to w */
    for (q = 0; lf + q < l1 && cam[lf + q] - mcon < K1; ++q) {
      const int l = lf + q, J = cam[l] - mcon;
      const double *Wl;
      double *y = ybuf + (size_t)q * ycnt, *wt = wbuf + (size_t)q * ycnt;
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
        continue; /* the padding: zeroed once, below */
      }
      Wl = w_block(pb, ne, l, wblk);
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
    nq = q;
    /* S_jk -= Y_ij^T' W_ik^T, j <= k, k in K0 .. K1-1 */
    for (qk = 0; qk < nq; ++qk) {
      const int K = cam[lf + qk] - mcon;
      ptrdiff_t off, jstride;
      if (K < K0) continue;
      if (sc->solver == SBAI_SCHUR_ENVELOPE) { /* sbai_env_block */
        jstride = (ptrdiff_t)bs * w;
        off = ((ptrdiff_t)sc->env->bstart[K] - sc->env->first[K] - mcon) *
              jstride;
      } else { /* sblock */
        jstride = (ptrdiff_t)bs * ld;
        off = (ptrdiff_t)K * bs - (ptrdiff_t)mcon * jstride;
      }
      rankcol(sc->S, off, jstride, cam + lf, qk + 1, ld, ybuf, ycnt,
              wbuf + (size_t)qk * ycnt, pnp, bs, ncol, w);
    }
  }
  return 0;
}

/* motion and structure: everything but the final check */
static int solve_motstr(const struct sbai_problem *pb,
                        const struct sbai_normal *ne, double mu,
                        struct sbai_schur *sc, double *dp)
{
  const int cnp = pb->cnp, pnp = pb->pnp, m = pb->m, n = pb->n;
  const int mcon = pb->mcon, ncon = pb->ncon, nfc = sc->nfc;
  const int nt = sc->nthreads, mnp = pb->mnp;
  const size_t ucnt = (size_t)cnp * cnp;
  const size_t jstride = (size_t)mnp * (cnp + pnp);
  const double *ga = ne->g, *gb = ne->g + (size_t)m * cnp;
  double *da = dp, *db = dp + (size_t)m * cnp;
  const int *act = sc->act;
  const sbai_env_rankcol_fn rankcol = sbai_env_rankcol_kernel();
  int i, j, a, bs, t, bad = 0;

  /* the active camera parameters */
  for (a = 0, bs = 0; a < cnp; ++a) {
    for (j = mcon; j < m; ++j)
      if (ne->U[(size_t)j * ucnt + (size_t)a * (cnp + 1)] != 0.0) break;
    if (j < m) sc->act[bs++] = a;
  }
  sc->bs = bs;

  /* S and its right-hand side, each thread its columns */
  SBAI_OMP(omp parallel for schedule(static, 1) num_threads(nt) if (nt > 1)
           reduction(| : bad))
  for (t = 0; t < nt; ++t)
    bad |= form_columns(pb, ne, mu, sc, sc->krange[t], sc->krange[t + 1],
                        rankcol);
  if (bad) return 1;

  /* S x = rhs */
  if (nfc > 0 && bs > 0) {
#ifdef SBA_HAVE_CHOLMOD
    if (sc->chm) { /* CHOLMOD out of memory too counts as a failed step:
                      the damping rises and the run ends (reason 6) if
                      it persists */
      if (sbai_chm_solve(sc->chm, sc->env, sc->S, bs, sc->rhs)) return 1;
    } else
#endif
    if (sc->solver == SBAI_SCHUR_ENVELOPE) {
      const double work = sbai_env_work(sc->env) * bs * bs * bs;
      if (sbai_env_factor(sc->env, bs, sc->S,
                          work >= SCHUR_MIN_PARALLEL_FACTOR ? nt : 1))
        return 1;
      sbai_env_solve(sc->env, bs, sc->S, sc->rhs);
    } else {
      const int ncn = nfc * bs, one = 1;
      int info = 0;
      dpotrf_("L", &ncn, sc->S, &ncn, &info, 1);
      if (info != 0) return 1;
      dpotrs_("L", &ncn, &one, sc->S, &ncn, sc->rhs, &ncn, &info, 1);
      if (info != 0) return 1;
    }
  }
  for (j = mcon; j < m; ++j) {
    const double *x = sc->rhs + (size_t)(j - mcon) * bs;
    const double *Uj = ne->U + (size_t)j * ucnt;
    double *daj = da + (size_t)j * cnp;
    int c;
    for (c = 0; c < cnp; ++c) /* inactive: (U_j(c,c) + mu) da_c = eps_a_c */
      daj[c] = ga[(size_t)j * cnp + c] / (Uj[(size_t)c * (cnp + 1)] + mu);
    for (a = 0; a < bs; ++a) daj[act[a]] = x[a];
  }

  /* back substitution, eq. 23 */
  SBAI_OMP(omp parallel for schedule(dynamic, 256) num_threads(nt)
           if (nt > 1) reduction(| : bad) private(a))
  for (i = ncon; i < n; ++i) {
    double *vi = thread_tmp(sc), *r = vi + (size_t)pnp * pnp;
    double *u = thread_tmp(sc) + sc->tmpsz - SCHUR_WLEN(pb);
    int k, b;
    for (k = pb->idx.rowptr[i]; k < pb->idx.rowptr[i + 1]; ++k)
      if (pb->idx.colidx[k] >= mcon) break;
    if (k < pb->idx.rowptr[i + 1]) { /* V*_i^-1 kept by form_columns */
      vi = sc->Vinv + (size_t)i * pnp * pnp;
    } else if (vstar_inverse(ne, i, pnp, mu, vi)) {
      bad |= 1;
      continue;
    }
    memcpy(r, gb + (size_t)i * pnp, (size_t)pnp * sizeof(double));
    /* r -= W_ij^T da_j = B_ij^T (A_ij da_j): cheaper than forming W_ij */
    for (k = pb->idx.rowptr[i]; k < pb->idx.rowptr[i + 1]; ++k) {
      const int jj = pb->idx.colidx[k];
      const double *A = ne->jac + (size_t)k * jstride, *B, *daj;
      int t;
      if (jj < mcon) continue;
      B = A + (size_t)mnp * cnp;
      daj = da + (size_t)jj * cnp;
      for (t = 0; t < mnp; ++t) {
        double v = 0.0;
        for (a = 0; a < cnp; ++a) v += A[t * cnp + a] * daj[a];
        u[t] = v;
      }
      for (b = 0; b < pnp; ++b) {
        double v = 0.0;
        for (t = 0; t < mnp; ++t) v += B[t * pnp + b] * u[t];
        r[b] -= v;
      }
    }
    matvec(db + (size_t)i * pnp, vi, r, pnp, pnp);
  }
  return bad;
}

int sbai_schur_solve(const struct sbai_problem *pb,
                     const struct sbai_normal *ne, double mu,
                     struct sbai_schur *sc, double *dp)
{
  const int cnp = pb->cnp, pnp = pb->pnp, m = pb->m, n = pb->n;
  const int mcon = pb->mcon, ncon = pb->ncon;
  const size_t ucnt = (size_t)cnp * cnp;
  const double *ga = ne->g, *gb = ne->g + (size_t)m * cnp;
  double *da = dp, *db = dp + (size_t)m * cnp;
  int i, j, a;
  size_t q;

  memset(dp, 0, pb->nparams * sizeof(double));

  if (!cnp) { /* structure only: db_i = V*_i^-1 eps_b_i */
    for (i = ncon; i < n; ++i) {
      if (vstar_inverse(ne, i, pnp, mu, sc->tmp)) return 1;
      matvec(db + (size_t)i * pnp, sc->tmp, gb + (size_t)i * pnp, pnp, pnp);
    }
  } else if (!pnp) { /* motion only: S = U*, block diagonal */
    for (j = mcon; j < m; ++j) {
      memcpy(sc->S, ne->U + (size_t)j * ucnt, ucnt * sizeof(double));
      for (a = 0; a < cnp; ++a) sc->S[a * cnp + a] += mu;
      memcpy(da + (size_t)j * cnp, ga + (size_t)j * cnp,
             (size_t)cnp * sizeof(double));
      if (spd_solve_small(sc->S, da + (size_t)j * cnp, cnp)) return 1;
    }
  } else if (solve_motstr(pb, ne, mu, sc, dp)) {
    return 1;
  }

  for (q = 0; q < pb->nparams; ++q)
    if (!isfinite(dp[q])) return 1;
  return 0;
}
