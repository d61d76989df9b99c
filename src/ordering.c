/*
 * ordering.c: reverse Cuthill-McKee ordering of the free cameras, so that
 * the envelope of the reduced camera system S stays narrow whatever the
 * numbering of the cameras in the input (ordering.h).
 *
 * The envelope Cholesky of envchol.c costs time and memory following
 * sum_K (K - first[K]), first[K] the first camera sharing a free point
 * with camera K.  With cameras numbered at random (image ids, photo
 * collections) first[K] is near 0 for most K and the envelope is nearly
 * full, even when the camera graph is a long thin band (a street, an
 * aerial strip).  Cuthill-McKee numbers the graph breadth first, so that
 * neighbours get nearby numbers; reversing that numbering gives the same
 * bandwidth and an envelope never larger, usually much smaller (George
 * 1971; Liu and Sherman, SIAM J. Numer. Anal. 13, 1976).
 *
 * Steps, all deterministic:
 *  1. the free points of each free camera (a camera-major transpose of
 *     idx restricted to free points and cameras);
 *  2. the adjacency: for each free camera, the distinct free cameras that
 *     see one of its free points (a per-camera marker), counted in a first
 *     pass and stored in a second (compressed rows, size_t offsets);
 *     each list sorted by (degree, index);
 *  3. the cameras sorted by (degree, index): taken in that order, the
 *     first one not yet numbered is a node of minimum degree of a
 *     component not yet numbered;
 *  4. from it, a pseudo-peripheral node (George and Liu 1979): the
 *     breadth-first level structure is rebuilt from a node of minimum
 *     degree of the last level for as long as the number of levels grows;
 *  5. Cuthill-McKee: breadth first from that node, the neighbours of each
 *     node appended in the order of its sorted list; components one after
 *     the other;
 *  6. the reverse of the whole numbering.
 * Memory: O(n + m + nvis + edges); no n*m or nfc^2 array.
 *
 * Copyright (c) 2026 The sba developers.  BSD-2-Clause, see LICENSE.
 */
#include <stdint.h>
#include <stdlib.h>

#include "ordering.h"

/* the free camera graph in compressed rows: the neighbours of node J are
   adj[aptr[J] .. aptr[J+1]-1], no self loops, no duplicates */
struct graph {
  int nfc;
  size_t *aptr;
  int *adj;
};

/* node a comes before node b: smaller degree, ties by smaller index */
static int before(const size_t *aptr, int a, int b)
{
  const size_t da = aptr[a + 1] - aptr[a], db = aptr[b + 1] - aptr[b];
  return da < db || (da == db && a < b);
}

static void sift_down(int *v, size_t root, size_t len, const size_t *aptr)
{
  for (;;) {
    size_t c = 2 * root + 1;
    int t;
    if (c >= len) return;
    if (c + 1 < len && before(aptr, v[c], v[c + 1])) ++c;
    if (!before(aptr, v[root], v[c])) return;
    t = v[root], v[root] = v[c], v[c] = t;
    root = c;
  }
}

/* v[0..len-1] in the order of before(): insertion sort for short lists,
   heap sort (in place, O(len log len)) for long ones */
static void sort_nodes(int *v, size_t len, const size_t *aptr)
{
  size_t k, end;
  if (len <= 16) {
    for (k = 1; k < len; ++k) {
      const int x = v[k];
      size_t h = k;
      while (h > 0 && before(aptr, x, v[h - 1])) {
        v[h] = v[h - 1];
        --h;
      }
      v[h] = x;
    }
    return;
  }
  for (k = len / 2; k-- > 0;) sift_down(v, k, len, aptr);
  for (end = len - 1; end > 0; --end) {
    const int t = v[0];
    v[0] = v[end], v[end] = t;
    sift_down(v, 0, end, aptr);
  }
}

/* The graph of the nfc >= 1 free cameras.  0, or SBA_ERROR (nothing left
   allocated). */
static int build_graph(const struct sbai_problem *pb, int nfc,
                       struct graph *g)
{
  const int *rowptr = pb->idx.rowptr, *colidx = pb->idx.colidx;
  const int mcon = pb->mcon, n = pb->n;
  const int ncon = pb->ncon > 0 ? pb->ncon : 0;
  int *cptr = calloc((size_t)nfc + 1, sizeof(int));
  int *mark = malloc((size_t)nfc * sizeof(int));
  int *cpts = NULL;
  int i, J, k, q, pass;

  g->nfc = nfc;
  g->aptr = malloc(((size_t)nfc + 1) * sizeof(size_t));
  g->adj = NULL;
  if (!cptr || !mark || !g->aptr) goto fail;

  /* 1: the free points of each free camera (at most nvis entries) */
  for (i = ncon; i < n; ++i)
    for (k = rowptr[i]; k < rowptr[i + 1]; ++k)
      if (colidx[k] >= mcon) ++cptr[colidx[k] - mcon + 1];
  for (J = 0; J < nfc; ++J) cptr[J + 1] += cptr[J];
  cpts = malloc(((size_t)cptr[nfc] + 1) * sizeof(int));
  if (!cpts) goto fail;
  for (J = 0; J < nfc; ++J) mark[J] = cptr[J]; /* cursors */
  for (i = ncon; i < n; ++i)
    for (k = rowptr[i]; k < rowptr[i + 1]; ++k)
      if (colidx[k] >= mcon) cpts[mark[colidx[k] - mcon]++] = i;

  /* 2: pass 0 counts the distinct neighbours, pass 1 stores them; mark[L]
     == J: camera L already met from camera J */
  g->aptr[0] = 0;
  for (pass = 0; pass < 2; ++pass) {
    for (J = 0; J < nfc; ++J) mark[J] = -1;
    for (J = 0; J < nfc; ++J) {
      size_t d = 0, at = g->aptr[J];
      mark[J] = J; /* no self loop */
      for (q = cptr[J]; q < cptr[J + 1]; ++q) {
        i = cpts[q];
        for (k = rowptr[i]; k < rowptr[i + 1]; ++k) {
          const int L = colidx[k] - mcon;
          if (L < 0 || mark[L] == J) continue;
          mark[L] = J;
          if (pass) g->adj[at++] = L;
          ++d;
        }
      }
      if (!pass) {
        if (d > SIZE_MAX / sizeof(int) - 1 - g->aptr[J]) goto fail;
        g->aptr[J + 1] = g->aptr[J] + d;
      }
    }
    if (!pass) {
      g->adj = malloc((g->aptr[nfc] + 1) * sizeof(int));
      if (!g->adj) goto fail;
    }
  }
  for (J = 0; J < nfc; ++J)
    sort_nodes(g->adj + g->aptr[J], g->aptr[J + 1] - g->aptr[J], g->aptr);
  free(cptr);
  free(mark);
  free(cpts);
  return 0;

fail:
  free(cptr);
  free(mark);
  free(cpts);
  free(g->aptr);
  free(g->adj);
  g->aptr = NULL;
  g->adj = NULL;
  return SBA_ERROR;
}

/* The breadth-first level structure of the component of r: its nodes in
   lev[0 .. *cnt-1] level by level, the last level from lev[*last].  seen
   is all zero on entry and on return.  Returns the number of levels. */
static int levels(const struct graph *g, int r, int *lev, unsigned char *seen,
                  int *last, int *cnt)
{
  int lo = 0, hi = 1, nlev = 1, nq = 1, h;
  size_t a;
  lev[0] = r;
  seen[r] = 1;
  for (;;) {
    for (h = lo; h < hi; ++h) {
      const int v = lev[h];
      for (a = g->aptr[v]; a < g->aptr[v + 1]; ++a)
        if (!seen[g->adj[a]]) {
          seen[g->adj[a]] = 1;
          lev[nq++] = g->adj[a];
        }
    }
    if (nq == hi) break; /* no further level */
    lo = hi;
    hi = nq;
    ++nlev;
  }
  for (h = 0; h < nq; ++h) seen[lev[h]] = 0;
  *last = lo;
  *cnt = nq;
  return nlev;
}

/* George and Liu's pseudo-peripheral node of the component of r */
static int peripheral(const struct graph *g, int r, int *lev,
                      unsigned char *seen)
{
  int last, cnt, h, nlev = levels(g, r, lev, seen, &last, &cnt);
  for (;;) {
    int x = lev[last], e;
    for (h = last + 1; h < cnt; ++h)
      if (before(g->aptr, lev[h], x)) x = lev[h];
    e = levels(g, x, lev, seen, &last, &cnt);
    if (e <= nlev) return r;
    r = x;
    nlev = e;
  }
}

int sbai_order_rcm(const struct sbai_problem *pb, int *perm)
{
  const int nfc = pb->m - (pb->mcon > 0 ? pb->mcon : 0);
  struct graph g;
  int *ord = NULL, *queue = NULL, *lev = NULL;
  unsigned char *seen = NULL;
  int J, t, nq;

  if (nfc <= 0) return 0;
  if (nfc == 1) {
    perm[0] = 0;
    return 0;
  }
  if (build_graph(pb, nfc, &g)) return SBA_ERROR;
  ord = malloc((size_t)nfc * sizeof(int));
  queue = malloc((size_t)nfc * sizeof(int));
  lev = malloc((size_t)nfc * sizeof(int));
  seen = calloc((size_t)nfc, 1);
  if (!ord || !queue || !lev || !seen) {
    free(ord);
    free(queue);
    free(lev);
    free(seen);
    free(g.aptr);
    free(g.adj);
    return SBA_ERROR;
  }

  /* 3: the start candidates, minimum degree first */
  for (J = 0; J < nfc; ++J) ord[J] = J, perm[J] = -1;
  sort_nodes(ord, (size_t)nfc, g.aptr);

  /* 4, 5: Cuthill-McKee component by component; perm[J] >= 0: numbered
     (its Cuthill-McKee position) */
  for (t = 0, nq = 0; t < nfc; ++t) {
    int head = nq, r = ord[t];
    if (perm[r] >= 0) continue;
    r = peripheral(&g, r, lev, seen);
    perm[r] = nq;
    queue[nq++] = r;
    while (head < nq) {
      const int v = queue[head++];
      size_t a;
      for (a = g.aptr[v]; a < g.aptr[v + 1]; ++a) {
        const int w = g.adj[a];
        if (perm[w] < 0) {
          perm[w] = nq;
          queue[nq++] = w;
        }
      }
    }
  }
  /* 6: reversed */
  for (J = 0; J < nfc; ++J) perm[J] = nfc - 1 - perm[J];

  free(ord);
  free(queue);
  free(lev);
  free(seen);
  free(g.aptr);
  free(g.adj);
  return 0;
}
