/*
 * test_ordering.c: the reverse Cuthill-McKee ordering of the free cameras
 * (src/ordering.c) on hand-made index structures: the result is a
 * permutation; on banded camera graphs given in random camera order it
 * brings the envelope of S back to about that of the sequence order;
 * disconnected graphs, isolated cameras, fixed cameras and points,
 * nfc = 0 and 1; two calls agree; and, when built with
 * TEST_ORDERING_WRAP (linked with -Wl,--wrap=malloc,...), every failed
 * allocation gives SBA_ERROR with nothing leaked.
 *
 * The envelope is computed here independently of the library: for the
 * camera at new position K, first[K] = the least new position of a free
 * camera sharing a free point with it (K itself when none), and the
 * envelope size is sum_K (K - first[K]).
 *
 * Copyright (c) 2026 The sba developers.  BSD-2-Clause, see LICENSE.
 */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "check.h"
#include "ordering.h"
#include "sba_internal.h"

#ifdef TEST_ORDERING_WRAP
void *__real_malloc(size_t size);
void *__real_calloc(size_t nmemb, size_t size);
void *__real_realloc(void *ptr, size_t size);
void __real_free(void *ptr);
void *__wrap_malloc(size_t size);
void *__wrap_calloc(size_t nmemb, size_t size);
void *__wrap_realloc(void *ptr, size_t size);
void __wrap_free(void *ptr);

static int g_armed;   /* count and inject only while set */
static long g_nalloc; /* allocations while armed */
static long g_failat; /* fail allocation number g_failat (0: none) */
static long g_live;   /* blocks allocated and not freed while armed */

static int inject(void)
{
  return ++g_nalloc == g_failat;
}
void *__wrap_malloc(size_t size)
{
  void *p;
  if (!g_armed) return __real_malloc(size);
  if (inject()) return NULL;
  if ((p = __real_malloc(size)) != NULL) ++g_live;
  return p;
}
void *__wrap_calloc(size_t nmemb, size_t size)
{
  void *p;
  if (!g_armed) return __real_calloc(nmemb, size);
  if (inject()) return NULL;
  if ((p = __real_calloc(nmemb, size)) != NULL) ++g_live;
  return p;
}
void *__wrap_realloc(void *ptr, size_t size)
{
  void *p;
  if (!g_armed) return __real_realloc(ptr, size);
  if (inject()) return NULL;
  p = __real_realloc(ptr, size);
  if (p && !ptr) ++g_live;
  return p;
}
void __wrap_free(void *ptr)
{
  if (g_armed && ptr) --g_live;
  __real_free(ptr);
}
#endif

static unsigned long long g_rs = 0x9e3779b97f4a7c15ULL;

static double urand(void)
{
  g_rs ^= g_rs >> 12;
  g_rs ^= g_rs << 25;
  g_rs ^= g_rs >> 27;
  return (double)((g_rs * 2685821657736338717ULL) >> 11) *
         (1.0 / 9007199254740992.0);
}
static int irand(int lo, int hi) /* lo .. hi */
{
  int v = lo + (int)(urand() * (hi - lo + 1));
  return v > hi ? hi : v;
}
/* p[0..k-1]: a random permutation of 0..k-1 */
static void shuffle(int *p, int k)
{
  int a;
  for (a = 0; a < k; ++a) p[a] = a;
  for (a = k - 1; a > 0; --a) {
    const int b = irand(0, a), t = p[a];
    p[a] = p[b], p[b] = t;
  }
}

/* a problem built from a dense mask, filled by the caller */
struct tprob {
  struct sbai_problem pb;
  char *vmask; /* n*m, point-major */
};

static int tprob_init(struct tprob *T, int n, int m, int ncon, int mcon)
{
  memset(T, 0, sizeof *T);
  T->pb.n = n, T->pb.m = m, T->pb.ncon = ncon, T->pb.mcon = mcon;
  T->pb.cnp = 6, T->pb.pnp = 3, T->pb.mnp = 2;
  T->pb.nparams = (size_t)m * 6 + (size_t)n * 3;
  T->vmask = calloc((size_t)n * m + 1, 1);
  return T->vmask ? 0 : -1;
}
static void see(struct tprob *T, int i, int j)
{
  T->vmask[(size_t)i * T->pb.m + j] = 1;
}
static int tprob_index(struct tprob *T)
{
  return sbai_index_from_mask(&T->pb, T->vmask);
}
static void tprob_free(struct tprob *T)
{
  sbai_index_free(&T->pb);
  free(T->vmask);
}

/* perm (nfc entries) is a permutation of 0..nfc-1 */
static int is_perm(const int *perm, int nfc)
{
  char *seen = calloc((size_t)nfc + 1, 1);
  int J, ok = seen != NULL;
  for (J = 0; ok && J < nfc; ++J) {
    if (perm[J] < 0 || perm[J] >= nfc || seen[perm[J]]) ok = 0;
    else seen[perm[J]] = 1;
  }
  free(seen);
  return ok;
}

/* sum_K (K - first[K]) with free camera J at position perm[J] (perm NULL:
   J itself); -1 when out of memory */
static double envelope(const struct sbai_problem *pb, const int *perm)
{
  const int nfc = pb->m - pb->mcon;
  int *first = malloc(((size_t)nfc + 1) * sizeof(int)), i, k, K;
  double sum = 0.0;
  if (!first) return -1.0;
  for (K = 0; K < nfc; ++K) first[K] = K;
  for (i = pb->ncon; i < pb->n; ++i) {
    int lo = nfc;
    for (k = pb->idx.rowptr[i]; k < pb->idx.rowptr[i + 1]; ++k) {
      const int J = pb->idx.colidx[k] - pb->mcon;
      if (J >= 0 && (perm ? perm[J] : J) < lo) lo = perm ? perm[J] : J;
    }
    for (k = pb->idx.rowptr[i]; k < pb->idx.rowptr[i + 1]; ++k) {
      const int J = pb->idx.colidx[k] - pb->mcon;
      if (J < 0) continue;
      K = perm ? perm[J] : J;
      if (lo < first[K]) first[K] = lo;
    }
  }
  for (K = 0; K < nfc; ++K) sum += K - first[K];
  free(first);
  return sum;
}

/* Cameras of a street: ns cameras in sequence, camera at sequence position
   s is camera id[s] (+ mcon); ppc points per position, each seen by a
   run of 3 to 5 consecutive cameras from s (so camera s shares points
   with s-4 .. s+4, at least s +- 2).  Points beyond n are not made. */
static int street(struct tprob *T, int first_point, int ns, int ppc,
                  const int *id)
{
  int s, c, t, i = first_point;
  for (s = 0; s < ns; ++s)
    for (c = 0; c < ppc; ++c, ++i) {
      const int len = irand(3, 5);
      if (i >= T->pb.n) return i;
      for (t = 0; t < len && s + t < ns; ++t)
        see(T, i, id[s + t] + T->pb.mcon);
      if (s + 1 >= ns) see(T, i, id[s > 0 ? s - 1 : 0] + T->pb.mcon);
    }
  return i;
}

/* seq[J] = the sequence position of free camera J given id[s] = J */
static void inverse(const int *id, int *seq, int k)
{
  int s;
  for (s = 0; s < k; ++s) seq[id[s]] = s;
}

static void test_banded(int m, int ppc)
{
  struct tprob T;
  const int n = m * ppc;
  int *id = malloc((size_t)m * sizeof(int));
  int *seq = malloc((size_t)m * sizeof(int));
  int *perm = malloc(((size_t)m + 1) * sizeof(int));
  int *perm2 = malloc(((size_t)m + 1) * sizeof(int));
  double eseq, erand, ercm;
  if (!id || !seq || !perm || !perm2 || tprob_init(&T, n, m, 0, 0)) {
    CHECK(0, "out of memory");
    goto done;
  }
  shuffle(id, m);
  street(&T, 0, m, ppc, id);
  if (tprob_index(&T)) {
    CHECK(0, "index: out of memory");
    goto done;
  }
  inverse(id, seq, m);
  perm[m] = perm2[m] = -77; /* not written */
  CHECK(sbai_order_rcm(&T.pb, perm) == 0, "banded %d", m);
  CHECK(is_perm(perm, m), "banded %d: not a permutation", m);
  CHECK(perm[m] == -77, "banded %d: wrote past nfc", m);
  eseq = envelope(&T.pb, seq);
  erand = envelope(&T.pb, NULL);
  ercm = envelope(&T.pb, perm);
  printf("banded m=%d: envelope sequence %.0f, random %.0f, RCM %.0f\n", m,
         eseq, erand, ercm);
  CHECK(ercm <= 1.5 * eseq, "banded %d: RCM %g vs sequence %g", m, ercm,
        eseq);
  CHECK(ercm * 10.0 <= erand, "banded %d: RCM %g vs random %g", m, ercm,
        erand);
  /* deterministic */
  CHECK(sbai_order_rcm(&T.pb, perm2) == 0, "banded %d again", m);
  CHECK(memcmp(perm, perm2, (size_t)m * sizeof(int)) == 0,
        "banded %d: two calls differ", m);
  /* the sequence order itself: RCM keeps it about as good */
  {
    struct tprob S;
    int s;
    if (tprob_init(&S, n, m, 0, 0) == 0) {
      for (s = 0; s < m; ++s) id[s] = s;
      street(&S, 0, m, ppc, id);
      if (tprob_index(&S) == 0 && sbai_order_rcm(&S.pb, perm2) == 0) {
        const double e0 = envelope(&S.pb, NULL), e1 = envelope(&S.pb, perm2);
        CHECK(is_perm(perm2, m), "sequence %d: not a permutation", m);
        CHECK(e1 <= 1.5 * e0, "sequence %d: RCM %g vs identity %g", m, e1,
              e0);
      } else {
        CHECK(0, "sequence %d: out of memory", m);
      }
    }
    tprob_free(&S);
  }
done:
  tprob_free(&T);
  free(id);
  free(seq);
  free(perm);
  free(perm2);
}

/* A grid of a x b cameras (aerial strips): each point seen by a 2x2 or
   2x3 patch of neighbouring cameras.  Cameras given in random order;
   RCM within 1.5x of the row-major numbering along the short side. */
static void test_grid(int a, int b)
{
  struct tprob T;
  const int m = a * b, n = 3 * m;
  int *id = malloc((size_t)m * sizeof(int));
  int *seq = malloc((size_t)m * sizeof(int));
  int *perm = malloc((size_t)m * sizeof(int));
  int r, c, i = 0, dr, dc;
  double eseq, erand, ercm;
  if (!id || !seq || !perm || tprob_init(&T, n, m, 0, 0)) {
    CHECK(0, "out of memory");
    goto done;
  }
  shuffle(id, m);
  /* sequence position r + a*c: columns of a cameras one after the other */
  for (c = 0; c < b; ++c)
    for (r = 0; r < a; ++r) {
      int q;
      for (q = 0; q < 3; ++q, ++i) {
        const int w = irand(2, 3);
        for (dc = 0; dc < w && c + dc < b; ++dc)
          for (dr = 0; dr < 2 && r + dr < a; ++dr)
            see(&T, i, id[(r + dr) + a * (c + dc)]);
        if (c + 1 >= b && r + 1 >= a) see(&T, i, id[r - 1 + a * c]);
      }
    }
  if (tprob_index(&T)) {
    CHECK(0, "index: out of memory");
    goto done;
  }
  inverse(id, seq, m);
  CHECK(sbai_order_rcm(&T.pb, perm) == 0, "grid");
  CHECK(is_perm(perm, m), "grid: not a permutation");
  eseq = envelope(&T.pb, seq);
  erand = envelope(&T.pb, NULL);
  ercm = envelope(&T.pb, perm);
  printf("grid %dx%d: envelope column-major %.0f, random %.0f, RCM %.0f\n",
         a, b, eseq, erand, ercm);
  CHECK(ercm <= 1.5 * eseq, "grid: RCM %g vs sequence %g", ercm, eseq);
  CHECK(ercm * 3.0 <= erand, "grid: RCM %g vs random %g", ercm, erand);
done:
  tprob_free(&T);
  free(id);
  free(seq);
  free(perm);
}

/* Three streets (60, 40 and 25 cameras) and 7 isolated cameras (one sees
   nothing, two see points of their own only, four share only a fixed
   point with the others), all numbered at random, with 2 fixed cameras
   that see points of every street and 1 fixed point seen by all. */
static void test_components(void)
{
  enum { NA = 60, NB = 40, NC = 25, NISO = 7, MCON = 2, NCON = 1, PPC = 4 };
  const int nfc = NA + NB + NC + NISO, m = nfc + MCON;
  const int n = NCON + PPC * (NA + NB + NC) + 2 + 3;
  struct tprob T;
  int *id = malloc((size_t)nfc * sizeof(int));
  int *seq = malloc((size_t)nfc * sizeof(int));
  int *perm = malloc(((size_t)nfc + 1) * sizeof(int));
  int *comp = malloc((size_t)nfc * sizeof(int));
  int i, j, s, c, lo, hi, cnt;
  double eseq, erand, ercm;
  if (!id || !seq || !perm || !comp || tprob_init(&T, n, m, NCON, MCON)) {
    CHECK(0, "out of memory");
    goto done;
  }
  shuffle(id, nfc);
  for (j = 0; j < m; ++j) see(&T, 0, j); /* the fixed point: everyone */
  i = NCON;
  i = street(&T, i, NA, PPC, id);
  i = street(&T, i, NB, PPC, id + NA);
  i = street(&T, i, NC, PPC, id + NA + NB);
  /* isolated: id[NA+NB+NC] sees nothing; the next two one point each of
     their own (seen by a fixed camera too) */
  see(&T, i, id[NA + NB + NC + 1] + MCON), see(&T, i++, 0);
  see(&T, i, id[NA + NB + NC + 2] + MCON), see(&T, i++, 1);
  /* a point seen by the fixed cameras only, one by nobody free, one by a
     single free camera of street A */
  see(&T, i, 0), see(&T, i++, 1);
  see(&T, i++, 1);
  see(&T, i, id[0] + MCON), see(&T, i++, 0);
  CHECK(i == n, "components: %d points made, %d expected", i, n);
  /* the fixed cameras see a point of each street */
  for (c = 0; c < 3; ++c) {
    const int p = NCON + PPC * (c == 0 ? 0 : c == 1 ? NA : NA + NB);
    see(&T, p, 0), see(&T, p + 1, 1);
  }
  if (tprob_index(&T)) {
    CHECK(0, "index: out of memory");
    goto done;
  }
  inverse(id, seq, nfc);
  perm[nfc] = -77;
  CHECK(sbai_order_rcm(&T.pb, perm) == 0, "components");
  CHECK(is_perm(perm, nfc), "components: not a permutation");
  CHECK(perm[nfc] == -77, "components: wrote past nfc");
  eseq = envelope(&T.pb, seq);
  erand = envelope(&T.pb, NULL);
  ercm = envelope(&T.pb, perm);
  printf("components: envelope sequence %.0f, random %.0f, RCM %.0f\n",
         eseq, erand, ercm);
  /* the fixed cameras and the fixed point would join everything (and fill
     the envelope) if they counted */
  CHECK(ercm <= 1.5 * eseq, "components: RCM %g vs sequence %g", ercm,
        eseq);
  CHECK(ercm * 10.0 <= erand, "components: RCM %g vs random %g", ercm,
        erand);
  /* each street takes a contiguous range of new positions */
  for (s = 0; s < nfc; ++s)
    comp[id[s]] = s < NA ? 0 : s < NA + NB ? 1 : s < NA + NB + NC ? 2 : 3;
  for (c = 0; c < 3; ++c) {
    lo = nfc, hi = -1, cnt = 0;
    for (j = 0; j < nfc; ++j)
      if (comp[j] == c) {
        if (perm[j] < lo) lo = perm[j];
        if (perm[j] > hi) hi = perm[j];
        ++cnt;
      }
    CHECK(hi - lo + 1 == cnt, "component %d: positions %d..%d for %d cameras",
          c, lo, hi, cnt);
  }
  /* isolated cameras: first[K] = K, contributing nothing; Cuthill-McKee
     numbers them first (degree 0), so they are last after the reversal */
  for (j = 0; j < nfc; ++j)
    if (comp[j] == 3)
      CHECK(perm[j] >= nfc - NISO, "isolated camera %d at %d", j, perm[j]);
done:
  tprob_free(&T);
  free(id);
  free(seq);
  free(perm);
  free(comp);
}

/* the smallest cases: every camera fixed (nfc = 0: perm not written), one
   free camera, two (connected or not), and cameras without points */
static void test_small(void)
{
  struct tprob T;
  int perm[4], j;
  /* nfc = 0: nothing written */
  if (tprob_init(&T, 3, 4, 0, 4) == 0) {
    for (j = 0; j < 4; ++j) see(&T, 0, j), see(&T, 1, j);
    if (tprob_index(&T) == 0) {
      perm[0] = -5;
      CHECK(sbai_order_rcm(&T.pb, perm) == 0, "nfc 0");
      CHECK(perm[0] == -5, "nfc 0: wrote %d", perm[0]);
    }
  }
  tprob_free(&T);
  /* nfc = 1 */
  if (tprob_init(&T, 3, 4, 1, 3) == 0) {
    for (j = 0; j < 4; ++j) see(&T, 0, j), see(&T, 1, j);
    if (tprob_index(&T) == 0) {
      perm[0] = -5, perm[1] = -6;
      CHECK(sbai_order_rcm(&T.pb, perm) == 0, "nfc 1");
      CHECK(perm[0] == 0 && perm[1] == -6, "nfc 1: %d %d", perm[0], perm[1]);
    }
  }
  tprob_free(&T);
  /* nfc = 2, connected and not */
  for (j = 0; j < 2; ++j)
    if (tprob_init(&T, 2, 3, 0, 1) == 0) {
      see(&T, 0, 0), see(&T, 0, 1), see(&T, 1, 2);
      if (j) see(&T, 1, 1);
      if (tprob_index(&T) == 0) {
        perm[2] = -6;
        CHECK(sbai_order_rcm(&T.pb, perm) == 0, "nfc 2");
        CHECK(is_perm(perm, 2) && perm[2] == -6, "nfc 2: %d %d %d", perm[0],
              perm[1], perm[2]);
      }
      tprob_free(&T);
    }
  /* no measurements at all */
  if (tprob_init(&T, 1, 4, 0, 0) == 0) {
    if (tprob_index(&T) == 0) {
      CHECK(sbai_order_rcm(&T.pb, perm) == 0, "no points");
      CHECK(is_perm(perm, 4), "no points: not a permutation");
    }
  }
  tprob_free(&T);
}

/* a dense camera graph (every camera sees a common point): still a
   permutation, and the reversed order of equal degrees by index */
static void test_dense(void)
{
  enum { M = 30 };
  struct tprob T;
  int perm[M], j;
  if (tprob_init(&T, 2, M, 0, 0) == 0) {
    for (j = 0; j < M; ++j) see(&T, 0, j);
    see(&T, 1, 0), see(&T, 1, 1);
    if (tprob_index(&T) == 0) {
      CHECK(sbai_order_rcm(&T.pb, perm) == 0, "dense");
      CHECK(is_perm(perm, M), "dense: not a permutation");
    }
  }
  tprob_free(&T);
}

#ifdef TEST_ORDERING_WRAP
/* every allocation of sbai_order_rcm made to fail in turn */
static void test_alloc_fail(void)
{
  struct tprob T;
  enum { M = 40 };
  int id[M], perm[M], ref[M], rc, s;
  long k;
  if (tprob_init(&T, M * 3, M, 2, 3)) return;
  shuffle(id, M - 3);
  for (s = 0; s < 3; ++s) id[M - 3 + s] = M - 3 + s; /* unused */
  street(&T, 0, M - 3, 3, id);
  if (tprob_index(&T)) {
    tprob_free(&T);
    return;
  }
  CHECK(sbai_order_rcm(&T.pb, ref) == 0, "alloc: reference");
  for (k = 1;; ++k) {
    g_nalloc = 0, g_live = 0, g_failat = k, g_armed = 1;
    rc = sbai_order_rcm(&T.pb, perm);
    g_armed = 0;
    CHECK(g_live == 0, "allocation %ld failed: %ld blocks leaked", k, g_live);
    if (g_nalloc < k) { /* no allocation failed: the full result */
      CHECK(rc == 0 && memcmp(perm, ref, (M - 3) * sizeof(int)) == 0,
            "allocation %ld: rc %d", k, rc);
      break;
    }
    CHECK(rc == SBA_ERROR, "allocation %ld failed: rc %d", k, rc);
  }
  printf("alloc: %ld allocations, each failed once\n", k - 1);
  tprob_free(&T);
}
#endif

int main(void)
{
  test_small();
  test_dense();
  test_banded(200, 4);
  test_banded(1000, 2);
  test_grid(12, 40);
  test_components();
#ifdef TEST_ORDERING_WRAP
  test_alloc_fail();
#endif
  printf("%d checks, %d failed\n", nchecks, nfail);
  return nfail ? 1 : 0;
}
