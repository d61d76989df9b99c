/*
 * test_rcs_pattern.c: sba_rcs_pattern() against independent computations.
 *
 * On random camera graphs (sequences numbered at random, scattered
 * collections, disconnected groups; with held cameras and points or not;
 * mask or lists) and for every solver:
 * - the order is a permutation of the free cameras;
 * - S's pattern equals a brute-force scan of every pair of free cameras for
 *   a common free point, in the returned order;
 * - L's pattern against a dense symbolic Cholesky (elimination on a boolean
 *   matrix) of S in the returned order: for the envelope solver exactly the
 *   envelope of that S (a superset of the symbolic factor), for CHOLMOD
 *   exactly the symbolic factor, for dense the full triangle, for PCG none;
 * - the solver is the one sba_ext_levmar reports on a real scene, AUTO
 *   included, and AUTO's rule beyond 3000 camera parameters (the envelope
 *   for a sequence, whose S is banded; PCG for a scattered collection);
 * - the border of shared blocks against a scan of the cameras;
 * - motion only and structure only; bad input: SBA_ERROR with a message,
 *   the pattern left empty; nothing is said on success.
 *
 * Copyright (c) 2026 The sba developers.  BSD-2-Clause, see LICENSE.
 */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "sba.h"
#include "sba_ext.h"
#include "synth_scene.h"

/* ---- random observation structures ---- */
struct graph {
  int n, m;
  int *ptr, *cam; /* point-major lists */
  char *vmask;    /* the same as a mask */
};

static void graph_free(struct graph *g)
{
  free(g->ptr);
  free(g->cam);
  free(g->vmask);
  memset(g, 0, sizeof *g);
}

static int cmp_int(const void *a, const void *b)
{
  const int x = *(const int *)a, y = *(const int *)b;
  return (x > y) - (x < y);
}

/* kind 0: a sequence (each point seen by 2..4 consecutive cameras, some
   longer tracks), cameras renumbered at random; 1: each point seen by 2..5
   random cameras; 2: two disconnected sequences, renumbered at random.
   Each camera also sees 3 points shared with a neighbour. */
static int graph_make(struct graph *g, int kind, int m, int n,
                      unsigned long long seed)
{
  synth_rng r;
  const int half = kind == 2 ? m / 2 : m; /* the groups [0, half), [half, m) */
  int *relabel = malloc((size_t)m * sizeof(int)), i, j, k, t;
  int cams[8];
  memset(g, 0, sizeof *g);
  synth_rng_seed(&r, seed);
  g->m = m;
  g->n = n + 3 * m;
  g->ptr = malloc(((size_t)g->n + 1) * sizeof(int));
  g->cam = malloc((size_t)g->n * 8 * sizeof(int));
  g->vmask = calloc((size_t)g->n * m, 1);
  if (!relabel || !g->ptr || !g->cam || !g->vmask) {
    free(relabel);
    return -1;
  }
  for (j = 0; j < m; ++j) relabel[j] = j;
  for (j = m - 1; kind != 1 && j > 0; --j) { /* a random numbering */
    k = (int)(synth_rng_next(&r) % (unsigned)(j + 1));
    t = relabel[j], relabel[j] = relabel[k], relabel[k] = t;
  }
  g->ptr[0] = 0;
  for (i = 0; i < g->n; ++i) {
    int q = 0;
    if (i >= n) { /* camera c and a neighbour */
      const int c = (i - n) / 3, lo = c < half ? 0 : half;
      const int hi = c < half ? half : m;
      cams[q++] = c;
      if (kind == 1)
        cams[q++] = (c + 1 + (int)(synth_rng_next(&r) % (unsigned)(m - 1))) % m;
      else
        cams[q++] = c + 1 < hi ? c + 1 : (c - 1 >= lo ? c - 1 : c);
    } else if (kind == 1) {
      const int want = 2 + (int)(synth_rng_next(&r) % 4);
      while (q < want && q < m) {
        const int c = (int)(synth_rng_next(&r) % (unsigned)m);
        for (k = 0; k < q && cams[k] != c; ++k) continue;
        if (k == q) cams[q++] = c;
      }
    } else {
      const int grp = kind == 2 ? (int)(synth_rng_next(&r) % 2) : 0;
      const int lo = grp ? half : 0, size = grp ? m - half : half;
      int len = 2 + (int)(synth_rng_next(&r) % (i % 17 ? 3 : 6));
      int c0;
      if (len > size) len = size;
      c0 = lo + (int)(synth_rng_next(&r) % (unsigned)(size - len + 1));
      for (k = 0; k < len; ++k) cams[q++] = c0 + k;
    }
    for (k = 0; k < q; ++k) cams[k] = relabel[cams[k]];
    qsort(cams, (size_t)q, sizeof(int), cmp_int);
    for (k = 0, t = 0; k < q; ++k) /* distinct */
      if (k == 0 || cams[k] != cams[k - 1]) cams[t++] = cams[k];
    for (k = 0; k < t; ++k) {
      g->cam[g->ptr[i] + k] = cams[k];
      g->vmask[(size_t)i * m + cams[k]] = 1;
    }
    g->ptr[i + 1] = g->ptr[i] + t;
  }
  free(relabel);
  return 0;
}

/* ---- the independent computations ---- */
/* S in block positions pos[] (-1: held camera), lower triangle, by brute
   force over camera pairs: s[K * nb + J] for J <= K */
static char *brute_s(const struct graph *g, const char *cf, const char *pf,
                     const int *pos, int nb)
{
  char *s = calloc((size_t)nb * nb + 1, 1);
  int j, k, i, a, b;
  if (!s) return NULL;
  for (j = 0; j < g->m; ++j)
    for (k = j; k < g->m; ++k) {
      int shared = j == k;
      if (pos[j] < 0 || pos[k] < 0) continue;
      for (i = 0; i < g->n && !shared; ++i) {
        int sj = 0, sk = 0, l;
        if (pf && pf[i]) continue;
        for (l = g->ptr[i]; l < g->ptr[i + 1]; ++l)
          sj |= g->cam[l] == j, sk |= g->cam[l] == k;
        shared = sj && sk;
      }
      if (!shared) continue;
      a = pos[j] > pos[k] ? pos[j] : pos[k];
      b = pos[j] > pos[k] ? pos[k] : pos[j];
      s[(size_t)a * nb + b] = 1;
    }
  (void)cf;
  return s;
}

/* the symbolic Cholesky factor of the lower pattern s by elimination on
   the boolean matrix */
static char *dense_symbolic(const char *s, int nb)
{
  char *l = malloc((size_t)nb * nb + 1);
  int i, j, k;
  if (!l) return NULL;
  memcpy(l, s, (size_t)nb * nb);
  for (k = 0; k < nb; ++k)
    for (i = k + 1; i < nb; ++i)
      if (l[(size_t)i * nb + k])
        for (j = k + 1; j <= i; ++j)
          if (l[(size_t)j * nb + k]) l[(size_t)i * nb + j] = 1;
  return l;
}

/* the pattern ptr/idx as a boolean lower triangle; -1 when it is not
   well formed (rows not increasing, not ending with the diagonal, or an
   entry above it) */
static int to_dense(const size_t *ptr, const int *idx, int nb, char *out)
{
  int K;
  size_t t;
  memset(out, 0, (size_t)nb * nb);
  if (ptr[0] != 0) return -1;
  for (K = 0; K < nb; ++K) {
    if (ptr[K + 1] <= ptr[K] || idx[ptr[K + 1] - 1] != K) return -1;
    for (t = ptr[K]; t < ptr[K + 1]; ++t) {
      if (idx[t] < 0 || idx[t] > K || (t > ptr[K] && idx[t] <= idx[t - 1]))
        return -1;
      out[(size_t)K * nb + idx[t]] = 1;
    }
  }
  return 0;
}

static int msg_count;
static char msg_last[512];
static void on_message(int level, const char *text, void *data)
{
  (void)data;
  (void)level;
  ++msg_count;
  snprintf(msg_last, sizeof msg_last, "%s", text);
}

static const char *solver_name(int s)
{
  static const char *const names[] = {"auto", "dense", "sparse", "pcg",
                                      "cholmod"};
  return s >= 0 && s <= 4 ? names[s] : "?";
}

/* one pattern of g with solver `solver`, checked against the independent
   computations; returns the solver reported */
static int check_one(const char *what, const struct graph *g, int lists,
                     int solver, const char *cf, const char *pf)
{
  struct sba_problem pr;
  struct sba_options o;
  struct sba_rcs_pattern pat;
  int *pos = malloc((size_t)g->m * sizeof(int)), nb = 0, j, K, ret, got;
  char *s = NULL, *l = NULL, *sym = NULL, *buf = NULL;
  size_t cnt = 0, q;
  memset(&pr, 0, sizeof pr);
  pr.n = g->n, pr.m = g->m, pr.cnp = 6, pr.pnp = 3, pr.mnp = 2;
  if (lists)
    pr.obs_ptr = g->ptr, pr.obs_cam = g->cam;
  else
    pr.vmask = g->vmask;
  sba_options_default(&o);
  o.linear_solver = solver;
  o.cam_fixed = cf, o.pt_fixed = pf;
  o.message = on_message;
  o.verbose = 2;
  msg_count = 0;
  ret = sba_rcs_pattern(&pr, &o, &pat);
  CHECK(ret == 0, "%s, %s: returned %d (%s)", what, solver_name(solver), ret,
        msg_last);
  CHECK(msg_count == 0, "%s: %d messages on success", what, msg_count);
  got = pat.solver;
  if (ret != 0 || !pos) goto done;
  for (j = 0; j < g->m; ++j) nb += !(cf && cf[j]);
  CHECK(pat.ncams == nb && pat.block_size == 6, "%s: ncams %d (want %d), "
        "block size %d", what, pat.ncams, nb, pat.block_size);
  if (pat.ncams != nb) goto done;
  /* the order: a permutation of the free cameras */
  for (j = 0; j < g->m; ++j) pos[j] = -1;
  for (K = 0; K < nb; ++K) {
    const int c = pat.order[K];
    const int ok = c >= 0 && c < g->m && pos[c] < 0 && !(cf && cf[c]);
    CHECK(ok, "%s: order[%d] = %d is not a new free camera", what, K, c);
    if (!ok) goto done;
    pos[c] = K;
  }
  if (solver == SBA_SOLVER_DENSE || solver == SBA_SOLVER_PCG)
    for (K = 0; K < nb; ++K)
      CHECK(K == 0 || pat.order[K] > pat.order[K - 1],
            "%s: %s keeps the camera order", what, solver_name(solver));
  /* S */
  s = brute_s(g, cf, pf, pos, nb);
  buf = malloc((size_t)nb * nb + 1);
  if (!s || !buf) {
    CHECK(0, "out of memory in the test");
    goto done;
  }
  for (q = 0; q < (size_t)nb * nb; ++q) cnt += s[q] != 0;
  CHECK(pat.s_blocks == cnt && pat.s_ptr[nb] == cnt,
        "%s: %lu blocks of S, brute force %lu", what,
        (unsigned long)pat.s_blocks, (unsigned long)cnt);
  CHECK(to_dense(pat.s_ptr, pat.s_idx, nb, buf) == 0,
        "%s: S's pattern is not well formed", what);
  CHECK(memcmp(buf, s, (size_t)nb * nb) == 0,
        "%s: S's pattern differs from the brute-force scan", what);
  /* L */
  sym = dense_symbolic(s, nb);
  if (!sym) goto done;
  if (got == SBA_SOLVER_PCG) {
    CHECK(!pat.l_ptr && !pat.l_idx && pat.l_blocks == 0,
          "%s: PCG has no factor", what);
    goto done;
  }
  CHECK(pat.l_ptr && pat.l_idx && pat.l_ptr[nb] == pat.l_blocks,
        "%s: L's counts", what);
  if (!pat.l_ptr || !pat.l_idx) goto done;
  CHECK(to_dense(pat.l_ptr, pat.l_idx, nb, buf) == 0,
        "%s: L's pattern is not well formed", what);
  l = malloc((size_t)nb * nb + 1);
  if (!l) goto done;
  memset(l, 0, (size_t)nb * nb);
  if (got == SBA_SOLVER_SPARSE) { /* the envelope of S */
    for (K = 0; K < nb; ++K) {
      int f = K, J;
      for (J = 0; J < K && !s[(size_t)K * nb + J]; ++J) continue;
      f = J;
      for (J = f; J <= K; ++J) l[(size_t)K * nb + J] = 1;
    }
  } else if (got == SBA_SOLVER_CHOLMOD) {
    memcpy(l, sym, (size_t)nb * nb);
  } else { /* dense */
    for (K = 0; K < nb; ++K)
      for (j = 0; j <= K; ++j) l[(size_t)K * nb + j] = 1;
  }
  CHECK(memcmp(buf, l, (size_t)nb * nb) == 0,
        "%s, %s: L's pattern is not the expected one", what,
        solver_name(got));
  for (q = 0, cnt = 0; q < (size_t)nb * nb; ++q) {
    cnt += buf[q] != 0;
    if (sym[q] && !buf[q]) {
      CHECK(0, "%s: L misses the symbolic fill at %lu", what,
            (unsigned long)q);
      break;
    }
  }
  CHECK(cnt == pat.l_blocks, "%s: l_blocks %lu, counted %lu", what,
        (unsigned long)pat.l_blocks, (unsigned long)cnt);
done:
  sba_rcs_pattern_free(&pat);
  CHECK(!pat.order && !pat.s_ptr && !pat.l_ptr && pat.ncams == 0,
        "sba_rcs_pattern_free empties the pattern");
  sba_rcs_pattern_free(&pat); /* twice: nothing */
  free(pos);
  free(s);
  free(l);
  free(sym);
  free(buf);
  return got;
}

static void test_graphs(void)
{
  static const int kinds[][3] = {{0, 40, 300}, {1, 30, 200}, {2, 36, 250},
                                 {0, 3, 20},   {1, 2, 10},   {2, 7, 60}};
  int t, s, h;
  for (t = 0; t < (int)(sizeof kinds / sizeof kinds[0]); ++t) {
    struct graph g;
    char *cf, *pf, what[128];
    if (graph_make(&g, kinds[t][0], kinds[t][1], kinds[t][2],
                   1000ULL + (unsigned long long)t)) {
      CHECK(0, "out of memory in the test");
      graph_free(&g);
      return;
    }
    cf = calloc((size_t)g.m, 1);
    pf = calloc((size_t)g.n, 1);
    if (!cf || !pf) return;
    for (h = 0; h < 3; ++h) { /* none held; some cameras; cameras and points */
      int j;
      memset(cf, 0, (size_t)g.m);
      memset(pf, 0, (size_t)g.n);
      if (h > 0 && g.m > 2)
        for (j = 0; j < g.m; j += 5) cf[(j * 7) % g.m] = 1;
      if (h > 1)
        for (j = 0; j < g.n; j += 4) pf[j] = 1;
      for (s = SBA_SOLVER_AUTO; s <= SBA_SOLVER_CHOLMOD; ++s) {
        int got;
        snprintf(what, sizeof what, "graph kind %d, %d cameras, held %d",
                 kinds[t][0], g.m, h);
        got = check_one(what, &g, (s + h) % 2, s, h ? cf : NULL,
                        h > 1 ? pf : NULL);
        if (s == SBA_SOLVER_AUTO)
          CHECK(got == SBA_SOLVER_SPARSE, "%s: AUTO gave %s, not the "
                "envelope", what, solver_name(got));
        else
#ifdef SBA_HAVE_CHOLMOD
          CHECK(got == s, "%s: %s gave %s", what, solver_name(s),
                solver_name(got));
#else
          CHECK(got == (s == SBA_SOLVER_CHOLMOD ? SBA_SOLVER_SPARSE : s),
                "%s: %s gave %s", what, solver_name(s), solver_name(got));
#endif
      }
    }
    free(cf);
    free(pf);
    graph_free(&g);
  }
}

/* AUTO on a large scattered collection: 334 cameras of 9 (3006
   parameters), 300000 points of 5 random cameras each (1.5M
   observations): S is full, where the work model alone would price the
   exact solve below PCG's; the dense Cholesky that a full envelope leads
   to is many times slower than PCG there, so AUTO must take PCG */
static void test_scattered_large(void)
{
  const int m = 334, n = 300000, t = 5;
  int *ptr = malloc(((size_t)n + 1) * sizeof(int));
  int *cam = malloc((size_t)n * t * sizeof(int));
  struct sba_problem pr;
  struct sba_rcs_pattern pat;
  synth_rng r;
  int i, k, q, ret;
  if (!ptr || !cam) {
    CHECK(0, "out of memory in the test");
    free(ptr);
    free(cam);
    return;
  }
  synth_rng_seed(&r, 79ULL);
  for (i = 0, q = 0; i < n; ++i) { /* t distinct cameras, increasing */
    int c[5], a, b;
    ptr[i] = q;
    for (k = 0; k < t;) {
      const int j = (int)(synth_rng_next(&r) % (unsigned)m);
      for (a = 0; a < k && c[a] != j; ++a) continue;
      if (a == k) c[k++] = j;
    }
    for (a = 1; a < t; ++a)
      for (b = a; b > 0 && c[b - 1] > c[b]; --b) {
        const int x = c[b];
        c[b] = c[b - 1], c[b - 1] = x;
      }
    for (a = 0; a < t; ++a) cam[q++] = c[a];
  }
  ptr[n] = q;
  memset(&pr, 0, sizeof pr);
  pr.n = n, pr.m = m, pr.cnp = 9, pr.pnp = 3, pr.mnp = 2;
  pr.obs_ptr = ptr, pr.obs_cam = cam;
  ret = sba_rcs_pattern(&pr, NULL, &pat);
  CHECK(ret == 0 && pat.solver == SBA_SOLVER_PCG,
        "a scattered collection of 334 cameras of 9 and 1.5M observations: "
        "AUTO gave %d (returned %d), not PCG", pat.solver, ret);
  sba_rcs_pattern_free(&pat);
  free(ptr);
  free(cam);
}

/* AUTO above 3000 camera parameters: the envelope for a (shuffled)
   sequence, whose envelope is far from full; PCG, with its order the
   camera order and no factor, for a scattered collection */
static void test_large(void)
{
  struct graph g;
  struct sba_problem pr;
  struct sba_rcs_pattern pat;
  struct sba_options o;
  int ret;
  if (graph_make(&g, 0, 501, 3000, 77ULL)) {
    CHECK(0, "out of memory in the test");
    graph_free(&g);
    return;
  }
  check_one("501 cameras", &g, 1, SBA_SOLVER_AUTO, NULL, NULL);
  memset(&pr, 0, sizeof pr);
  pr.n = g.n, pr.m = g.m, pr.cnp = 6, pr.pnp = 3, pr.mnp = 2;
  pr.obs_ptr = g.ptr, pr.obs_cam = g.cam;
  ret = sba_rcs_pattern(&pr, NULL, &pat);
  CHECK(ret == 0 && pat.solver == SBA_SOLVER_SPARSE && pat.ncams == 501,
        "a sequence of 501 cameras of 6: AUTO is the envelope (got %d, "
        "solver %d)", ret, pat.solver);
  sba_rcs_pattern_free(&pat);
  sba_options_default(&o);
  o.linear_solver = SBA_SOLVER_SPARSE;
  ret = sba_rcs_pattern(&pr, &o, &pat);
  CHECK(ret == 0 && pat.l_blocks < 501UL * 502 / 2 / 10,
        "a shuffled sequence of 501 cameras: an envelope of %lu blocks "
        "(full: %lu)", (unsigned long)pat.l_blocks, 501UL * 502 / 2);
  sba_rcs_pattern_free(&pat);
  check_one("501 cameras", &g, 0, SBA_SOLVER_SPARSE, NULL, NULL);
  check_one("501 cameras", &g, 1, SBA_SOLVER_CHOLMOD, NULL, NULL);
  graph_free(&g);
  if (graph_make(&g, 1, 501, 3000, 78ULL)) {
    CHECK(0, "out of memory in the test");
    graph_free(&g);
    return;
  }
  check_one("501 scattered cameras", &g, 1, SBA_SOLVER_AUTO, NULL, NULL);
  pr.n = g.n, pr.obs_ptr = g.ptr, pr.obs_cam = g.cam;
  ret = sba_rcs_pattern(&pr, NULL, &pat);
  CHECK(ret == 0 && pat.solver == SBA_SOLVER_PCG && pat.ncams == 501 &&
            pat.l_blocks == 0,
        "a scattered collection of 501 cameras of 6: AUTO is PCG (got %d, "
        "solver %d, %lu blocks of L)", ret, pat.solver,
        (unsigned long)pat.l_blocks);
  sba_rcs_pattern_free(&pat);
  graph_free(&g);
}

/* motion only (block diagonal), structure only (no S) */
static void test_kinds(void)
{
  struct graph g;
  struct sba_problem pr;
  struct sba_rcs_pattern pat;
  int ret, K;
  if (graph_make(&g, 1, 10, 60, 5ULL)) {
    CHECK(0, "out of memory in the test");
    graph_free(&g);
    return;
  }
  memset(&pr, 0, sizeof pr);
  pr.n = g.n, pr.m = g.m, pr.cnp = 6, pr.pnp = 0, pr.mnp = 2;
  pr.vmask = g.vmask;
  ret = sba_rcs_pattern(&pr, NULL, &pat);
  CHECK(ret == 0 && pat.solver == SBA_SOLVER_DENSE && pat.ncams == 10 &&
            pat.s_blocks == 10 && pat.l_blocks == 10,
        "motion only: block diagonal (ret %d, solver %d, %d cameras, %lu "
        "and %lu blocks)", ret, pat.solver, pat.ncams,
        (unsigned long)pat.s_blocks, (unsigned long)pat.l_blocks);
  for (K = 0; ret == 0 && K < pat.ncams; ++K)
    CHECK(pat.order[K] == K && pat.s_ptr[K + 1] == (size_t)K + 1 &&
              pat.s_idx[K] == K && pat.l_idx[K] == K,
          "motion only: block %d", K);
  sba_rcs_pattern_free(&pat);
  pr.cnp = 0, pr.pnp = 3;
  ret = sba_rcs_pattern(&pr, NULL, &pat);
  CHECK(ret == 0 && pat.ncams == 0 && pat.s_blocks == 0 &&
            pat.l_blocks == 0 && pat.s_ptr && pat.s_ptr[0] == 0,
        "structure only: no S (ret %d, %d cameras)", ret, pat.ncams);
  sba_rcs_pattern_free(&pat);
  graph_free(&g);
}

/* the solver is the one sba_ext_levmar uses, on a scene it adjusts */
static void test_same_solver(void)
{
  synth_params sp;
  synth_scene sc;
  synth_adata ad;
  struct sba_problem pr;
  struct sba_options o;
  struct sba_result res;
  struct sba_rcs_pattern pat;
  double *p;
  int s, ret;
  synth_default_params(&sp, 60, 8, 4242ULL);
  if (synth_make_scene(&sc, &sp)) {
    CHECK(0, "cannot make the scene");
    return;
  }
  p = malloc(synth_plen(&sc, SYNTH_MOTSTR) * sizeof(double));
  if (!p) return;
  memset(&pr, 0, sizeof pr);
  pr.n = sc.n, pr.m = sc.m, pr.cnp = 6, pr.pnp = 3, pr.mnp = 2;
  pr.vmask = sc.vmask, pr.x = sc.x;
  pr.func = synth_func_motstr, pr.fjac = synth_fjac_motstr;
  pr.adata = &ad;
  for (s = SBA_SOLVER_AUTO; s <= SBA_SOLVER_CHOLMOD; ++s) {
    sba_options_default(&o);
    o.linear_solver = s;
    o.itmax = 2;
    synth_adata_init(&ad, &sc, SYNTH_MOTSTR);
    synth_start(&sc, SYNTH_MOTSTR, 0, 0, 1, p);
    ret = sba_ext_levmar(&pr, p, &o, &res);
    CHECK(ret >= 0, "sba_ext_levmar with %s: %d", solver_name(s), ret);
    ret = sba_rcs_pattern(&pr, &o, &pat);
    CHECK(ret == 0 && pat.solver == res.linear_solver,
          "%s: sba_rcs_pattern says solver %d, sba_ext_levmar used %d",
          solver_name(s), pat.solver, res.linear_solver);
    sba_rcs_pattern_free(&pat);
  }
  free(p);
  synth_free_scene(&sc);
}

/* bad input: SBA_ERROR with a message naming the function, pat empty */
static void expect_error(const char *what, const struct sba_problem *pr,
                         const struct sba_options *o, int pat_given)
{
  struct sba_rcs_pattern pat;
  struct sba_options oo;
  int ret;
  if (o)
    oo = *o;
  else
    sba_options_default(&oo);
  oo.message = on_message;
  memset(&pat, 0x5a, sizeof pat); /* garbage in */
  msg_count = 0;
  msg_last[0] = '\0';
  ret = sba_rcs_pattern(pr, &oo, pat_given ? &pat : NULL);
  CHECK(ret == SBA_ERROR, "%s: returned %d", what, ret);
  CHECK(msg_count == 1 && !strncmp(msg_last, "sba_rcs_pattern: ", 17),
        "%s: %d messages, the last '%s'", what, msg_count, msg_last);
  if (pat_given)
    CHECK(!pat.order && !pat.s_ptr && !pat.s_idx && !pat.l_ptr &&
              !pat.l_idx && pat.ncams == 0,
          "%s: the pattern is not left empty", what);
}

static void test_bad_input(void)
{
  struct graph g;
  struct sba_problem pr, bad;
  struct sba_options o;
  int *cam2;
  if (graph_make(&g, 1, 6, 30, 9ULL)) {
    CHECK(0, "out of memory in the test");
    graph_free(&g);
    return;
  }
  memset(&pr, 0, sizeof pr);
  pr.n = g.n, pr.m = g.m, pr.cnp = 6, pr.pnp = 3, pr.mnp = 2;
  pr.obs_ptr = g.ptr, pr.obs_cam = g.cam;
  expect_error("prob NULL", NULL, NULL, 1);
  expect_error("pat NULL", &pr, NULL, 0);
  bad = pr, bad.n = 0;
  expect_error("n = 0", &bad, NULL, 1);
  bad = pr, bad.m = 0;
  expect_error("m = 0", &bad, NULL, 1);
  bad = pr, bad.mnp = 0;
  expect_error("mnp = 0", &bad, NULL, 1);
  bad = pr, bad.cnp = -1;
  expect_error("cnp = -1", &bad, NULL, 1);
  bad = pr, bad.cnp = 0, bad.pnp = 0;
  expect_error("cnp = pnp = 0", &bad, NULL, 1);
  bad = pr, bad.cnp = 100000;
  expect_error("blocks too large", &bad, NULL, 1);
  bad = pr, bad.vmask = g.vmask;
  expect_error("mask and lists", &bad, NULL, 1);
  bad = pr, bad.obs_cam = NULL;
  expect_error("obs_cam NULL", &bad, NULL, 1);
  bad = pr, bad.m = 3; /* cameras out of range */
  expect_error("camera out of range", &bad, NULL, 1);
  cam2 = malloc((size_t)g.ptr[g.n] * sizeof(int));
  if (cam2) {
    memcpy(cam2, g.cam, (size_t)g.ptr[g.n] * sizeof(int));
    cam2[1] = cam2[0]; /* point 0's cameras not increasing */
    bad = pr, bad.obs_cam = cam2;
    expect_error("cameras not increasing", &bad, NULL, 1);
    free(cam2);
  }
  bad = pr, bad.n = 1, bad.pnp = 30; /* point 0: 2 or so obs for 30 */
  expect_error("a point with too few observations", &bad, NULL, 1);
  sba_options_default(&o);
  o.linear_solver = 9;
  expect_error("linear_solver = 9", &pr, &o, 1);
  sba_options_default(&o);
  o.tau = -1.0;
  expect_error("tau < 0", &pr, &o, 1);
  {
    char *all = malloc((size_t)g.m), *allp = malloc((size_t)g.n);
    if (all && allp) {
      memset(all, 1, (size_t)g.m);
      memset(allp, 1, (size_t)g.n);
      sba_options_default(&o);
      o.cam_fixed = all, o.pt_fixed = allp;
      expect_error("everything held", &pr, &o, 1);
    }
    free(all);
    free(allp);
  }
  sba_rcs_pattern_free(NULL); /* nothing */
  graph_free(&g);
}

/* The border of shared blocks: on two disconnected halves of cameras,
   block h of the cameras j with j % 7 == h (h < 3; the others of none),
   each half's cameras holding some: every free block is listed (block 1
   held: not), and its E pattern equals a scan over the free cameras for
   one of the block's own, or a free point shared with one of them (a
   held camera's too); without shared blocks the border is empty. */
static void test_border(void)
{
  struct graph g;
  struct sba_problem pr;
  struct sba_options o;
  struct sba_rcs_pattern pat;
  int *grp, *pos, j, K, i, l, h, b, held, ret;
  char *cf, gfix[3] = {0, 1, 0};
  if (graph_make(&g, 2, 24, 150, 77ULL)) {
    CHECK(0, "out of memory in the test");
    graph_free(&g);
    return;
  }
  grp = malloc((size_t)g.m * sizeof(int));
  pos = malloc((size_t)g.m * sizeof(int));
  cf = calloc((size_t)g.m, 1);
  if (!grp || !pos || !cf) return;
  for (j = 0; j < g.m; ++j) grp[j] = j % 7 < 3 ? j % 7 : -1;
  for (j = 0; j < g.m; j += 5) cf[j] = 1;
  for (held = 0; held < 2; ++held) {
    memset(&pr, 0, sizeof pr);
    pr.n = g.n, pr.m = g.m, pr.cnp = 6, pr.pnp = 3, pr.mnp = 2;
    pr.obs_ptr = g.ptr, pr.obs_cam = g.cam;
    pr.ng = 3, pr.gnp = 3, pr.cam_group = grp;
    sba_options_default(&o);
    o.cam_fixed = cf;
    if (held) o.shared_fixed = gfix;
    o.message = on_message;
    ret = sba_rcs_pattern(&pr, &o, &pat);
    CHECK(ret == 0, "border: returned %d (%s)", ret, msg_last);
    if (ret) continue;
    CHECK(pat.nborder == (held ? 2 : 3) && pat.border_size == 3,
          "border: %d blocks of %d", pat.nborder, pat.border_size);
    for (j = 0; j < g.m; ++j) pos[j] = -1;
    for (K = 0; K < pat.ncams; ++K) pos[pat.order[K]] = K;
    for (b = 0, h = 0; h < 3 && b < pat.nborder; ++h) {
      char *want;
      size_t t, cnt = 0;
      if (held && gfix[h]) continue;
      want = calloc((size_t)pat.ncams + 1, 1);
      CHECK(pat.border[b] == h, "border %d: block %d, not %d", b,
            pat.border[b], h);
      for (j = 0; want && j < g.m; ++j) { /* camera j coupled to h? */
        int c = 0;
        if (pos[j] < 0) continue;
        c = grp[j] == h;
        for (i = 0; i < g.n && !c; ++i) {
          int sees = 0, of_h = 0;
          for (l = g.ptr[i]; l < g.ptr[i + 1]; ++l)
            sees |= g.cam[l] == j, of_h |= grp[g.cam[l]] == h;
          c = sees && of_h;
        }
        if (c) want[pos[j]] = 1, ++cnt;
      }
      CHECK(want && pat.e_ptr[b + 1] - pat.e_ptr[b] == cnt,
            "border %d: %d camera blocks, not %d", b,
            (int)(pat.e_ptr[b + 1] - pat.e_ptr[b]), (int)cnt);
      for (t = pat.e_ptr[b]; want && t < pat.e_ptr[b + 1]; ++t)
        CHECK(want[pat.e_idx[t]] &&
                  (t == pat.e_ptr[b] || pat.e_idx[t] > pat.e_idx[t - 1]),
              "border %d: camera block %d not coupled, or out of order", b,
              pat.e_idx[t]);
      CHECK(cnt > 0 && cnt < (size_t)pat.ncams,
            "border %d: the test's %d blocks of %d say nothing", b, (int)cnt,
            pat.ncams);
      free(want);
      ++b;
    }
    sba_rcs_pattern_free(&pat);
  }
  pr.ng = 0;
  ret = sba_rcs_pattern(&pr, &o, &pat);
  CHECK(ret == 0 && pat.nborder == 0 && !pat.border && !pat.e_ptr &&
            !pat.e_idx,
        "no shared blocks: a border");
  sba_rcs_pattern_free(&pat);
  free(grp);
  free(pos);
  free(cf);
  graph_free(&g);
}

int main(void)
{
  synth_begin("test_rcs_pattern");
  test_border();
  test_graphs();
  test_large();
  test_scattered_large();
  test_kinds();
  test_same_solver();
  test_bad_input();
  return synth_finish("test_rcs_pattern");
}
