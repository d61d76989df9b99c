/*
 * rcs_pattern.c: sba_rcs_pattern(), the block pattern of the reduced
 * camera system S (sba paper eq. 21) as the solver sba_ext_levmar would
 * use factors it, and the pattern of its Cholesky factor L, without
 * adjusting anything (sba_ext.h; in the spirit of sba 1.6's picture of the
 * Hessian's pattern).
 *
 * Block (j, k) of S is structurally nonzero when the free cameras j and k
 * see a common free point (Triggs et al., section 6.3: the network
 * structure of the reduced system).  Nothing here is computed a second
 * way: the checks are the front door's (sbai_front_open), the solver is
 * the factory's decision (sbai_solver_want, sbai_solver_auto_dense on the
 * envelope of camera_order.c, as solver.c takes it), S's pattern is the
 * CHOLMOD solver's (sbai_schur_pattern), the envelope solver's order and
 * envelope are camera_order.c's, CHOLMOD's order comes from the analysis
 * the CHOLMOD solver makes (sbai_cholmod_order).  Only the exact symbolic
 * factor of CHOLMOD's order (elimination tree and row subtrees, Liu's
 * algorithm: J. W. H. Liu, "The role of elimination trees in sparse
 * factorization", SIAM J. Matrix Anal. Appl. 11, 1990) is this file's.
 *
 * Held cameras and points (sba_options.cam_fixed, pt_fixed) are not
 * unknowns: the pattern is that of the free cameras coupled by the free
 * points, computed on a copy of the problem with the held ones numbered
 * first (the prefixes mcon, ncon that the solvers leave out of S).  (The
 * solvers of sba_ext_levmar keep held cameras in S as blocks that no point
 * couples; without held cameras and points the pattern and order are the
 * solvers' exactly.)
 *
 * Copyright (c) 2026 The sba developers.  BSD-2-Clause, see LICENSE.
 */
#include <stdint.h>
#include <stdlib.h>
#include <string.h>

#include "envchol.h"
#include "ordering.h"
#include "schur.h"
#include "solver.h"

#define RCS_NOMEM (-1) /* out of memory: the caller says so */
#define RCS_SAID (-2)  /* failed, the message given */

/* n + 1 elements of size bytes, or NULL (also when the size overflows) */
static void *alloc_n(size_t n, size_t size)
{
  if (n >= SIZE_MAX / size) return NULL;
  return malloc((n + 1) * size);
}

/* The problem without its held cameras and points: the same observations
   with the held cameras numbered first (mcon of them), then the free ones
   in their order, and the held points first (ncon), so that the machinery
   of the fixed prefixes leaves them out.  *fcam: free camera J (0 ..
   m - mcon - 1) is camera fcam[J] of the problem.  0, RCS_NOMEM or
   RCS_SAID. */
static int without_held(const struct sbai_problem *pb,
                        const struct sba_options *o, struct sbai_problem *red,
                        int *fcam)
{
  const char *cf = o->cam_fixed, *pf = o->pt_fixed;
  int *newc = malloc(((size_t)pb->m + 1) * sizeof(int));
  int *ptr = malloc(((size_t)pb->n + 1) * sizeof(int));
  int *cam = malloc(((size_t)pb->nvis + 1) * sizeof(int));
  int hc = 0, hp = 0, nf = 0, i, j, k, q, pass, ret = RCS_NOMEM;
  if (!newc || !ptr || !cam) goto done;
  for (j = 0; j < pb->m; ++j) hc += cf && cf[j];
  for (j = 0, k = 0; j < pb->m; ++j) {
    if (cf && cf[j]) {
      newc[j] = k++;
    } else {
      fcam[nf] = j;
      newc[j] = hc + nf++;
    }
  }
  for (i = 0; i < pb->n; ++i) hp += pf && pf[i];
  /* the held points, then the free ones; each point's held cameras, then
     its free ones (both increasing, as newc is within each kind) */
  ptr[0] = 0;
  for (pass = 0, q = 0, k = 0; pass < 2; ++pass)
    for (i = 0; i < pb->n; ++i) {
      int l, side;
      if ((pf && pf[i]) == pass) continue; /* held ones in pass 0 */
      for (side = 0; side < 2; ++side)
        for (l = pb->idx.rowptr[i]; l < pb->idx.rowptr[i + 1]; ++l) {
          const int c = pb->idx.colidx[l];
          if ((cf && cf[c]) != side) cam[k++] = newc[c]; /* held: 0 */
        }
      ptr[++q] = k;
    }
  memset(red, 0, sizeof *red);
  red->log = pb->log;
  red->n = pb->n, red->m = pb->m;
  red->ncon = hp, red->mcon = hc;
  red->cnp = pb->cnp, red->pnp = pb->pnp, red->mnp = pb->mnp;
  red->nparams = pb->nparams;
  red->direct_only = pb->direct_only;
  ret = sbai_index_from_lists(red, ptr, cam) ? RCS_SAID : 0;
done:
  free(newc);
  free(ptr);
  free(cam);
  return ret;
}

/* The factory's choice for pb (motion and structure): SBA_SOLVER_DENSE,
   SPARSE, PCG or CHOLMOD; < 0 when out of memory. */
static int solver_of(const struct sbai_problem *pb,
                     const struct sba_options *o)
{
  int want = sbai_solver_want(pb, o), *perm = NULL, *first = NULL, dense;
  struct sbai_env env;
  if (want == SBA_ERROR) return RCS_NOMEM;
  if (want != SBA_SOLVER_AUTO) return want;
  /* AUTO among the Cholesky solvers: by the envelope solver's fill */
  if (sbai_camera_order(pb, &perm, &first)) return RCS_NOMEM;
  free(perm);
  if (sbai_env_alloc(&env, pb->m - pb->mcon, first)) {
    free(first);
    return RCS_NOMEM;
  }
  dense = sbai_solver_auto_dense(pb, sbai_envelope_fill_of(&env));
  sbai_env_free(&env);
  free(first);
  return dense ? SBA_SOLVER_DENSE : SBA_SOLVER_SPARSE;
}

static int cmp_int(const void *a, const void *b)
{
  const int x = *(const int *)a, y = *(const int *)b;
  return (x > y) - (x < y);
}

/* The exact symbolic Cholesky factor of the pattern sp/si (rows K: the
   columns J <= K, increasing, ending with K) into *lp, *li, by the
   elimination tree and each row's subtree (Liu 1990).  0 or RCS_NOMEM. */
static int symbolic(int nb, const size_t *sp, const int *si, size_t **lp,
                    int **li)
{
  int *parent = malloc(((size_t)nb + 1) * sizeof(int));
  int *anc = malloc(((size_t)nb + 1) * sizeof(int));
  int *mark = malloc(((size_t)nb + 1) * sizeof(int));
  size_t *p = alloc_n((size_t)nb, sizeof(size_t)), t, len = 0;
  int *idx = NULL, K, J, r, pass, ret = RCS_NOMEM;
  *lp = NULL;
  *li = NULL;
  if (!parent || !anc || !mark || !p) goto done;
  for (K = 0; K < nb; ++K) { /* the elimination tree, ancestors compressed */
    parent[K] = anc[K] = -1;
    for (t = sp[K]; t < sp[K + 1]; ++t)
      for (J = si[t]; J != -1 && J < K; J = r) {
        r = anc[J];
        anc[J] = K;
        if (r == -1) parent[J] = K;
      }
  }
  for (pass = 0; pass < 2; ++pass) { /* count, then fill */
    for (K = 0; K < nb; ++K) mark[K] = -1;
    for (K = 0, len = 0; K < nb; ++K) {
      const size_t start = len;
      p[K] = len;
      mark[K] = K;
      for (t = sp[K]; t < sp[K + 1]; ++t) /* row K's subtree */
        for (J = si[t]; J < K && mark[J] != K; J = parent[J]) {
          mark[J] = K;
          if (pass) idx[len] = J;
          ++len;
        }
      if (pass) idx[len] = K;
      ++len;
      if (pass) qsort(idx + start, len - start, sizeof(int), cmp_int);
    }
    p[nb] = len;
    if (!pass && !(idx = alloc_n(len, sizeof(int)))) goto done;
  }
  *lp = p;
  *li = idx;
  p = NULL;
  ret = 0;
done:
  free(parent);
  free(anc);
  free(mark);
  free(p);
  return ret;
}

/* The border of pat (shared blocks, pb->ng > 0): for each free block h,
   the blocks K of the cameras it couples to, E's pattern (shared.c's E =
   Y - W V^-1 Z): cameras of h (Y), and free cameras seeing a free point
   that a camera of h sees (a held camera's measurements still carry
   C_ij).  pat->order must be set.  0 or RCS_NOMEM. */
static int border(const struct sbai_problem *pb, const struct sba_options *o,
                  struct sba_rcs_pattern *pat)
{
  const int nfc = pat->ncams, *cg = pb->cam_group;
  int *blk = malloc(((size_t)pb->m + 1) * sizeof(int));
  int *mark = malloc(((size_t)nfc + 1) * sizeof(int));
  int h, b, i, k, K, pass, nb = 0, ret = RCS_NOMEM;
  size_t len = 0;
  if (!blk || !mark) goto done;
  for (h = 0; h < pb->ng; ++h) nb += !(pb->gfix && pb->gfix[h]);
  pat->border_size = pb->gnp;
  pat->border = malloc(((size_t)nb + 1) * sizeof(int));
  pat->e_ptr = alloc_n((size_t)nb, sizeof(size_t));
  if (!pat->border || !pat->e_ptr) goto done;
  for (i = 0; i < pb->m; ++i) blk[i] = -1;
  for (K = 0; K < nfc; ++K) blk[pat->order[K]] = K;
  for (pass = 0; pass < 2; ++pass) { /* count, then fill */
    for (h = 0, b = 0, len = 0; h < pb->ng; ++h) {
      if (pb->gfix && pb->gfix[h]) continue;
      pat->border[b] = h;
      pat->e_ptr[b] = len;
      for (K = 0; K < nfc; ++K) mark[K] = cg[pat->order[K]] == h;
      for (i = 0; pb->pnp && i < pb->n; ++i) {
        int seen = 0;
        if (o->pt_fixed && o->pt_fixed[i]) continue;
        for (k = pb->idx.rowptr[i]; k < pb->idx.rowptr[i + 1] && !seen; ++k)
          seen = cg[pb->idx.colidx[k]] == h;
        for (k = pb->idx.rowptr[i]; seen && k < pb->idx.rowptr[i + 1]; ++k)
          if (blk[pb->idx.colidx[k]] >= 0) mark[blk[pb->idx.colidx[k]]] = 1;
      }
      for (K = 0; K < nfc; ++K)
        if (mark[K]) {
          if (pass) pat->e_idx[len] = K;
          ++len;
        }
      ++b;
    }
    pat->e_ptr[nb] = len;
    if (!pass && !(pat->e_idx = alloc_n(len, sizeof(int)))) goto done;
  }
  pat->nborder = nb;
  ret = 0;
done:
  free(blk);
  free(mark);
  return ret;
}

/* pat's arrays for pb (the caller frees them on failure).  0, RCS_NOMEM
   or RCS_SAID. */
static int build(const struct sbai_problem *pb, const struct sba_options *o,
                 struct sba_rcs_pattern *pat)
{
  struct sbai_problem red;
  const struct sbai_problem *rp = pb;
  int held = 0, nfc, want, K, J, ret = RCS_NOMEM, maxq;
  int *fcam = NULL, *perm = NULL, *first = NULL, *kptr = NULL, *rows = NULL;
  size_t t;

  memset(&red, 0, sizeof red);
  pat->block_size = pb->cnp;
  for (J = 0; o->cam_fixed && J < pb->m; ++J) held |= o->cam_fixed[J] != 0;
  for (J = 0; o->pt_fixed && J < pb->n; ++J) held |= o->pt_fixed[J] != 0;
  fcam = malloc(((size_t)pb->m + 1) * sizeof(int));
  if (!fcam) goto done;
  if (held) {
    if ((ret = without_held(pb, o, &red, fcam)) != 0) goto done;
    rp = &red;
    ret = RCS_NOMEM;
  } else {
    for (J = 0; J < pb->m - pb->mcon; ++J) fcam[J] = J + pb->mcon;
  }
  nfc = pb->cnp ? rp->m - rp->mcon : 0; /* structure only: no S */
  pat->ncams = nfc;
  if (!pb->cnp || !pb->pnp) {
    want = sbai_solver_blockdiag.id;
  } else if ((want = solver_of(pb, o)) < 0) {
    goto done;
  }
  pat->solver = want;

  /* the order: perm[J] = the block of free camera J (NULL: J) */
  if (pb->cnp && pb->pnp && want == SBA_SOLVER_SPARSE) {
    if (sbai_camera_order(rp, &perm, &first)) goto done;
  }
#ifdef SBA_HAVE_CHOLMOD /* (without it the factory never chooses CHOLMOD) */
  else if (pb->cnp && pb->pnp && want == SBA_SOLVER_CHOLMOD) {
    int *ord = malloc(((size_t)nfc + 1) * sizeof(int));
    perm = malloc(((size_t)nfc + 1) * sizeof(int));
    if (!ord || !perm || sbai_cholmod_order(rp, pb->cnp, ord)) {
      free(ord);
      goto done;
    }
    for (K = 0; K < nfc; ++K) perm[ord[K]] = K;
    free(ord);
  }
#endif
  pat->order = malloc(((size_t)nfc + 1) * sizeof(int));
  if (!pat->order) goto done;
  for (J = 0; J < nfc; ++J) pat->order[perm ? perm[J] : J] = fcam[J];
  if (pb->ng && pb->cnp && border(pb, o, pat)) goto done;

  /* S: block column K of the upper triangle is block row K of the lower */
  if (pb->cnp && pb->pnp) {
    if (sbai_schur_pattern(rp, perm, &kptr, &rows, &maxq)) goto done;
  } else { /* block diagonal */
    kptr = malloc(((size_t)nfc + 1) * sizeof(int));
    rows = malloc(((size_t)nfc + 1) * sizeof(int));
    if (!kptr || !rows) goto done;
    for (K = 0; K <= nfc; ++K) kptr[K] = K;
    for (K = 0; K < nfc; ++K) rows[K] = K;
  }
  pat->s_blocks = (size_t)kptr[nfc];
  pat->s_ptr = alloc_n((size_t)nfc, sizeof(size_t));
  pat->s_idx = alloc_n(pat->s_blocks, sizeof(int));
  if (!pat->s_ptr || !pat->s_idx) goto done;
  for (K = 0; K <= nfc; ++K) pat->s_ptr[K] = (size_t)kptr[K];
  memcpy(pat->s_idx, rows, pat->s_blocks * sizeof(int));

  /* L */
  if (want == SBA_SOLVER_PCG) { /* no factorization */
    ret = 0;
    goto done;
  }
  if (want == SBA_SOLVER_CHOLMOD) {
    ret = symbolic(nfc, pat->s_ptr, pat->s_idx, &pat->l_ptr, &pat->l_idx);
    if (ret == 0) pat->l_blocks = pat->l_ptr[nfc];
    goto done;
  }
  pat->l_ptr = alloc_n((size_t)nfc, sizeof(size_t));
  if (!pat->l_ptr) goto done;
  pat->l_ptr[0] = 0;
  for (K = 0; K < nfc; ++K) { /* row K from its first block to K: the
                                 envelope, full (dense), or the diagonal */
    const int f = first ? first[K] : want == SBA_SOLVER_DENSE && pb->pnp ? 0
                                                                   : K;
    const size_t w = (size_t)(K - f) + 1;
    if (pat->l_ptr[K] > SIZE_MAX / sizeof(int) - 1 - w) {
      sbai_error(&pb->log, "%d cameras: the factor's pattern is too large "
                 "to address", nfc);
      ret = RCS_SAID;
      goto done;
    }
    pat->l_ptr[K + 1] = pat->l_ptr[K] + w;
  }
  pat->l_blocks = pat->l_ptr[nfc];
  pat->l_idx = alloc_n(pat->l_blocks, sizeof(int));
  if (!pat->l_idx) goto done;
  for (K = 0; K < nfc; ++K)
    for (t = pat->l_ptr[K], J = K - (int)(pat->l_ptr[K + 1] - t) + 1;
         t < pat->l_ptr[K + 1]; ++t)
      pat->l_idx[t] = J++;
  ret = 0;
done:
  if (rp == &red) sbai_index_free(&red);
  free(fcam);
  free(perm);
  free(first);
  free(kptr);
  free(rows);
  return ret;
}

SBA_PUBLIC void sba_rcs_pattern_free(struct sba_rcs_pattern *pat)
{
  if (!pat) return;
  free(pat->order);
  free(pat->s_ptr);
  free(pat->s_idx);
  free(pat->l_ptr);
  free(pat->l_idx);
  free(pat->border);
  free(pat->e_ptr);
  free(pat->e_idx);
  memset(pat, 0, sizeof *pat);
}

SBA_PUBLIC int sba_rcs_pattern(const struct sba_problem *prob,
                               const struct sba_options *opt,
                               struct sba_rcs_pattern *pat)
{
  struct sbai_front how;
  struct sba_options o;
  struct sbai_problem pb;
  int ret;
  if (opt)
    o = *opt;
  else
    sba_options_default(&o);
  memset(&how, 0, sizeof how);
  how.who = "sba_rcs_pattern";
  how.mode = SBAI_FRONT_PATTERN;
  if (!pat) {
    struct sbai_log lg;
    sbai_log_init(&lg, how.who, &o);
    sbai_error(&lg, "pat is NULL");
    return SBA_ERROR;
  }
  memset(pat, 0, sizeof *pat);
  if (sbai_front_open(&pb, prob, NULL, &o, &how)) return SBA_ERROR;
  ret = build(&pb, &o, pat);
  if (ret == RCS_NOMEM) sbai_error(&pb.log, "out of memory");
  if (ret) sba_rcs_pattern_free(pat);
  sbai_front_close(&pb);
  return ret ? SBA_ERROR : 0;
}
