/*
 * selinv.c: S^-1, in full or selected on the pattern of its Cholesky
 * factor (selinv.h gives the recurrences).
 *
 * Copyright (c) 2026 The sba developers.  BSD-2-Clause, see LICENSE.
 */
#include <limits.h>
#include <stdlib.h>
#include <string.h>

#include "lapack.h"
#include "selinv.h"
#include "solver.h"

#ifdef SBA_HAVE_CHOLMOD
#include <cholmod.h>

struct chm_inv {
  cholmod_common cm;
  cholmod_sparse *A;  /* S, upper triangle (stype 1) */
  cholmod_factor *L;  /* supernodal */
  double *Zx;         /* S^-1 (permuted) in L's supernodal layout */
  int *iperm;         /* n: the position of scalar q in L's order */
  int *sup;           /* n: the supernode of each column of L */
};

static void chm_inv_free(struct chm_inv *c)
{
  if (!c) return;
  if (c->A) cholmod_free_sparse(&c->A, &c->cm);
  if (c->L) cholmod_free_factor(&c->L, &c->cm);
  cholmod_finish(&c->cm);
  free(c->Zx);
  free(c->iperm);
  free(c->sup);
  free(c);
}

/* S's upper triangle from the block-sparse store: scalar column (K, b)
   holds the rows (J, a) of the blocks (J, K), J <= K, of block column K
   (a <= b in the diagonal block) */
static cholmod_sparse *upper_matrix(const struct sbai_store *st,
                                    cholmod_common *cm)
{
  const int nb = st->nb, bs = st->bs, w = st->ncol;
  const size_t n = (size_t)nb * bs;
  size_t nnz = 0, q = 0;
  cholmod_sparse *A;
  int K, t, a, b, *Ap, *Ai;
  double *Ax;
  for (K = 0; K < nb; ++K)
    nnz += (size_t)(st->kptr[K + 1] - st->kptr[K] - 1) * bs * bs +
           (size_t)bs * (bs + 1) / 2;
  if (nnz > INT_MAX || n > INT_MAX) return NULL;
  A = cholmod_allocate_sparse(n, n, nnz, 1, 1, 1, CHOLMOD_REAL, cm);
  if (!A) return NULL;
  Ap = A->p, Ai = A->i, Ax = A->x;
  for (K = 0; K < nb; ++K)
    for (b = 0; b < bs; ++b) {
      Ap[(size_t)K * bs + b] = (int)q;
      for (t = st->kptr[K]; t < st->kptr[K + 1]; ++t) {
        const int J = st->rows[t];
        const double *blk = st->val + (size_t)t * bs * w;
        const int amax = J == K ? b + 1 : bs;
        for (a = 0; a < amax; ++a, ++q) {
          Ai[q] = J * bs + a;
          Ax[q] = blk[a * w + b];
        }
      }
    }
  Ap[n] = (int)q;
  return A;
}

static int chm_factor(struct sbai_selinv *si, const struct sbai_store *st,
                      int *bad)
{
  struct chm_inv *c = calloc(1, sizeof *c);
  si->chm = c;
  if (!c) return SBAI_FATAL;
  cholmod_start(&c->cm);
  c->cm.print = 0;
  c->cm.error_handler = NULL;
  c->cm.supernodal = CHOLMOD_SUPERNODAL; /* the recurrences' layout */
  c->A = upper_matrix(st, &c->cm);
  if (!c->A) return SBAI_FATAL;
  c->L = cholmod_analyze(c->A, &c->cm);
  if (!c->L) return SBAI_FATAL;
  if (!cholmod_factorize(c->A, c->L, &c->cm) || c->cm.status < 0)
    return c->cm.status == CHOLMOD_NOT_POSDEF ? SBAI_NOT_PD : SBAI_FATAL;
  if (c->cm.status == CHOLMOD_NOT_POSDEF || !c->L->is_super) {
    const int *Perm = c->L->Perm;
    const size_t k = c->L->minor;
    if (c->cm.status == CHOLMOD_NOT_POSDEF && k < c->L->n)
      *bad = Perm ? Perm[k] : (int)k;
    return c->L->is_super ? SBAI_NOT_PD : SBAI_FATAL;
  }
  cholmod_free_sparse(&c->A, &c->cm); /* the factor is all that is needed */
  return SBAI_OK;
}

/* the selected inverse, supernode by supernode from the last (selinv.h) */
static int chm_invert(struct sbai_selinv *si)
{
  struct chm_inv *c = si->chm;
  const cholmod_factor *L = c->L;
  const int ns = (int)L->nsuper, n = si->n;
  const int *super = L->super, *Lpi = L->pi, *Ls = L->s;
  const int *Lpx = L->px, *Perm = L->Perm;
  const double *Lx = L->x, one = 1.0, mone = -1.0, zero = 0.0;
  double *Zx, *Zrr = NULL, *T = NULL, *Li = NULL;
  size_t maxrr = 1, maxrc = 1, maxcc = 1;
  int s, q, info = 0, ret = SBAI_FATAL;

  c->Zx = Zx = malloc((L->xsize + 1) * sizeof(double));
  c->iperm = malloc(((size_t)n + 1) * sizeof(int));
  c->sup = malloc(((size_t)n + 1) * sizeof(int));
  if (!Zx || !c->iperm || !c->sup) return SBAI_FATAL;
  for (q = 0; q < n; ++q) c->iperm[Perm ? Perm[q] : q] = q;
  for (s = 0; s < ns; ++s) {
    const size_t nsc = (size_t)(super[s + 1] - super[s]);
    const size_t nr = (size_t)(Lpi[s + 1] - Lpi[s]) - nsc;
    for (q = super[s]; q < super[s + 1]; ++q) c->sup[q] = s;
    if (nr * nr > maxrr) maxrr = nr * nr;
    if (nr * nsc > maxrc) maxrc = nr * nsc;
    if (nsc * nsc > maxcc) maxcc = nsc * nsc;
    for (q = Lpi[s] + (int)nsc + 1; q < Lpi[s + 1]; ++q)
      if (Ls[q] <= Ls[q - 1]) return SBAI_FATAL; /* rows must increase */
  }
  Zrr = malloc(maxrr * sizeof(double));
  T = malloc(maxrc * sizeof(double));
  Li = malloc(maxcc * sizeof(double));
  if (!Zrr || !T || !Li) goto done;

  for (s = ns - 1; s >= 0; --s) {
    const int k1 = super[s], nsc = super[s + 1] - k1;
    const int nsrow = Lpi[s + 1] - Lpi[s], nr = nsrow - nsc;
    const int *R = Ls + Lpi[s] + nsc;
    const double *Ls_ = Lx + Lpx[s];
    double *Zs = Zx + Lpx[s];
    int a, b, cc;
    /* Li = L_CC^-1 */
    for (b = 0; b < nsc; ++b)
      for (a = 0; a < nsc; ++a)
        Li[(size_t)b * nsc + a] = a >= b ? Ls_[(size_t)b * nsrow + a] : 0.0;
    dtrtri_("L", "N", &nsc, Li, &nsc, &info, 1, 1);
    if (info) goto done;
    if (nr > 0) {
      /* T = L_RC L_CC^-1 */
      for (b = 0; b < nsc; ++b)
        memcpy(T + (size_t)b * nr, Ls_ + (size_t)b * nsrow + nsc,
               (size_t)nr * sizeof(double));
      dtrsm_("R", "L", "N", "N", &nr, &nsc, &one, Ls_, &nsrow, T, &nr, 1, 1,
             1, 1);
      /* Z_RR (lower) from the later supernodes: column R[cc] lives in
         supernode t, whose rows contain every R[c2], c2 > cc */
      for (cc = 0; cc < nr; ++cc) {
        const int col = R[cc], t = c->sup[col];
        const int tsrow = Lpi[t + 1] - Lpi[t];
        const int *rows = Ls + Lpi[t];
        const double *zc = Zx + Lpx[t] + (size_t)(col - super[t]) * tsrow;
        int pos = col - super[t], c2;
        for (c2 = cc; c2 < nr; ++c2) {
          while (pos < tsrow && rows[pos] < R[c2]) ++pos;
          if (pos == tsrow || rows[pos] != R[c2]) goto done;
          Zrr[(size_t)cc * nr + c2] = zc[pos];
        }
      }
      /* Z_RC = -Z_RR T, into Z's rows R of the supernode */
      dsymm_("L", "L", &nr, &nsc, &mone, Zrr, &nr, T, &nr, &zero, Zs + nsc,
             &nsrow, 1, 1);
    }
    /* Z_CC = Li^T Li - T^T Z_RC (lower) */
    dlauum_("L", &nsc, Li, &nsc, &info, 1);
    if (info) goto done;
    if (nr > 0)
      dgemm_("T", "N", &nsc, &nsc, &nr, &mone, T, &nr, Zs + nsc, &nsrow, &one,
             Li, &nsc, 1, 1);
    for (b = 0; b < nsc; ++b)
      for (a = b; a < nsc; ++a)
        Zs[(size_t)b * nsrow + a] = Li[(size_t)b * nsc + a];
  }
  ret = SBAI_OK;
done:
  free(Zrr);
  free(T);
  free(Li);
  return ret;
}

/* entry (r, q) of S^-1, scalars in S's numbering, on L's pattern */
static double chm_entry(const struct chm_inv *c, int r, int q)
{
  const cholmod_factor *L = c->L;
  const int *super = L->super, *Lpi = L->pi, *Ls = L->s, *Lpx = L->px;
  int pr = c->iperm[r], pq = c->iperm[q], s, nsc, nsrow, lo, hi;
  if (pr < pq) {
    const int tmp = pr;
    pr = pq, pq = tmp;
  }
  s = c->sup[pq];
  nsc = super[s + 1] - super[s];
  nsrow = Lpi[s + 1] - Lpi[s];
  if (pr < super[s + 1]) {
    lo = pr - super[s];
  } else {
    const int *rows = Ls + Lpi[s];
    if (nsrow <= nsc) return 0.0; /* no rows below: off the pattern */
    lo = nsc, hi = nsrow - 1;
    while (lo < hi) {
      const int mid = lo + (hi - lo) / 2;
      if (rows[mid] < pr) lo = mid + 1;
      else hi = mid;
    }
    if (rows[lo] != pr) return 0.0; /* off the pattern: never asked */
  }
  return c->Zx[Lpx[s] + (size_t)(pq - super[s]) * nsrow + lo];
}
#endif /* SBA_HAVE_CHOLMOD */

int sbai_selinv_factor(struct sbai_selinv *si, const struct sbai_store *st,
                       int dense, int *bad)
{
  memset(si, 0, sizeof *si);
  si->nb = st->nb, si->bs = st->bs, si->n = st->nb * st->bs;
  si->dense = dense;
  *bad = -1;
  if (dense) {
    const int n = si->n;
    const size_t len = (size_t)n * n;
    int info = 0;
    if (st->kind != SBAI_STORE_DENSE) return SBAI_FATAL;
    si->F = malloc((len + 1) * sizeof(double));
    if (!si->F) return SBAI_FATAL;
    /* S's upper triangle row-major is LAPACK's lower column-major */
    memcpy(si->F, st->val, len * sizeof(double));
    dpotrf_("L", &n, si->F, &n, &info, 1);
    if (info > 0) *bad = info - 1;
    return info == 0 ? SBAI_OK : info > 0 ? SBAI_NOT_PD : SBAI_FATAL;
  }
#ifdef SBA_HAVE_CHOLMOD
  if (st->kind != SBAI_STORE_BSPARSE) return SBAI_FATAL;
  return chm_factor(si, st, bad);
#else
  return SBAI_FATAL;
#endif
}

int sbai_selinv_invert(struct sbai_selinv *si)
{
  if (si->dense) {
    const int n = si->n;
    int info = 0, a, b;
    si->Z = malloc(((size_t)n * n + 1) * sizeof(double));
    if (!si->Z) return SBAI_FATAL;
    memcpy(si->Z, si->F, (size_t)n * n * sizeof(double));
    dpotri_("L", &n, si->Z, &n, &info, 1);
    if (info) return SBAI_FATAL;
    for (b = 0; b < n; ++b) /* both triangles */
      for (a = b + 1; a < n; ++a)
        si->Z[(size_t)a * n + b] = si->Z[(size_t)b * n + a];
    return SBAI_OK;
  }
#ifdef SBA_HAVE_CHOLMOD
  return chm_invert(si);
#else
  return SBAI_FATAL;
#endif
}

void sbai_selinv_block(const struct sbai_selinv *si, int J, int K,
                       double *out)
{
  const int bs = si->bs;
  int a, b;
  if (si->dense) {
    const double *z = si->Z + ((size_t)K * bs) * si->n + (size_t)J * bs;
    for (a = 0; a < bs; ++a) /* column-major: (J a, K b) at z[b n + a] */
      for (b = 0; b < bs; ++b) out[a * bs + b] = z[(size_t)b * si->n + a];
    return;
  }
#ifdef SBA_HAVE_CHOLMOD
  for (a = 0; a < bs; ++a)
    for (b = 0; b < bs; ++b)
      out[a * bs + b] = chm_entry(si->chm, J * bs + a, K * bs + b);
#endif
}

int sbai_selinv_solve(const struct sbai_selinv *si, double *b, int nrhs)
{
  const int n = si->n;
  if (nrhs < 1 || n < 1) return SBAI_OK;
  if (si->dense) {
    int info = 0;
    dpotrs_("L", &n, &nrhs, si->F, &n, b, &n, &info, 1);
    return info ? SBAI_FATAL : SBAI_OK;
  }
#ifdef SBA_HAVE_CHOLMOD
  {
    struct chm_inv *c = si->chm;
    cholmod_dense bd, *x;
    memset(&bd, 0, sizeof bd);
    bd.nrow = bd.d = (size_t)n;
    bd.ncol = (size_t)nrhs;
    bd.nzmax = (size_t)n * nrhs;
    bd.x = b;
    bd.xtype = CHOLMOD_REAL;
    bd.dtype = CHOLMOD_DOUBLE;
    x = cholmod_solve(CHOLMOD_A, c->L, &bd, &c->cm);
    if (!x) return SBAI_FATAL;
    memcpy(b, x->x, (size_t)n * nrhs * sizeof(double));
    cholmod_free_dense(&x, &c->cm);
    return SBAI_OK;
  }
#else
  return SBAI_FATAL;
#endif
}

size_t sbai_selinv_bytes(const struct sbai_selinv *si)
{
  size_t n2 = (size_t)si->n * si->n;
  if (si->dense) return (si->F ? n2 : 0) * 8 + (si->Z ? n2 : 0) * 8;
#ifdef SBA_HAVE_CHOLMOD
  if (si->chm) {
    const struct chm_inv *c = si->chm;
    return c->L ? c->L->xsize * 8 * (c->Zx ? 2 : 1) : 0;
  }
#endif
  return 0;
}

void sbai_selinv_free(struct sbai_selinv *si)
{
  free(si->F);
  free(si->Z);
#ifdef SBA_HAVE_CHOLMOD
  chm_inv_free(si->chm);
#endif
  memset(si, 0, sizeof *si);
}
