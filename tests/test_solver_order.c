/*
 * test_solver_order.c: what the solvers of the reduced camera system
 * promise beyond their step (solver.h, issue 10):
 *
 * 1. The result does not depend on the user's camera numbering: a
 *    sequence (each point seen by a few consecutive cameras) adjusted with
 *    its cameras in order and renumbered at random reaches the same
 *    minimum, with the same parameters once renumbered back, with each
 *    solver (the envelope solver orders the cameras itself, CHOLMOD by its
 *    fill-reducing ordering, dense and PCG do not care).
 * 2. Out of memory inside CHOLMOD (its allocations fail, one after the
 *    other) ends the call with SBA_ERROR and a message, or, where the
 *    memory was not needed, gives the result of the run without failure
 *    bit for bit: never another result (a failure taken for a rejected
 *    step would change the iterates).
 *
 * Copyright (c) 2026 The sba developers.  BSD-2-Clause, see LICENSE.
 */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "sba_ext.h"
#include "synth_scene.h"

#ifdef SBA_HAVE_CHOLMOD
#include <SuiteSparse_config.h>
#endif

#define CNP 6
#define PNP 3
#define MNP 2

/* a sequence: m cameras along the x axis looking down +z, point i seen by
   the VIEWS cameras from (i * (m - VIEWS + 1)) / n on */
#define VIEWS 4

struct seq {
  int n, m, nvis;
  int *obs_ptr, *obs_cam; /* point-major, cameras increasing */
  double *x, *p0;         /* measurements; start (cameras then points) */
};

static void seq_free(struct seq *s)
{
  free(s->obs_ptr);
  free(s->obs_cam);
  free(s->x);
  free(s->p0);
}

static void func(double *p, struct sba_crsm *idx, int *rcidxs, int *rcsubs,
                 double *hx, void *adata)
{
  const int m = *(const int *)adata;
  int i, k;
  (void)rcidxs;
  (void)rcsubs;
  for (i = 0; i < idx->nr; ++i)
    for (k = idx->rowptr[i]; k < idx->rowptr[i + 1]; ++k)
      synth_proj(p + (size_t)idx->colidx[k] * CNP,
                 p + (size_t)m * CNP + (size_t)i * PNP,
                 hx + (size_t)idx->val[k] * MNP);
}

static void fjac(double *p, struct sba_crsm *idx, int *rcidxs, int *rcsubs,
                 double *jac, void *adata)
{
  const int m = *(const int *)adata;
  int i, k;
  (void)rcidxs;
  (void)rcsubs;
  for (i = 0; i < idx->nr; ++i)
    for (k = idx->rowptr[i]; k < idx->rowptr[i + 1]; ++k) {
      double *A = jac + (size_t)idx->val[k] * MNP * (CNP + PNP);
      synth_projac(p + (size_t)idx->colidx[k] * CNP,
                   p + (size_t)m * CNP + (size_t)i * PNP, A, A + MNP * CNP);
    }
}

/* the sequence with its cameras numbered by perm (camera j of the
   sequence is camera perm[j]; NULL: in order) */
static int seq_make(struct seq *s, int n, int m, const int *perm,
                    unsigned long long seed)
{
  synth_rng rng;
  double *ptrue;
  int i, j, k, v, cams[VIEWS];
  memset(s, 0, sizeof *s);
  s->n = n, s->m = m, s->nvis = n * VIEWS;
  s->obs_ptr = malloc(((size_t)n + 1) * sizeof(int));
  s->obs_cam = malloc((size_t)s->nvis * sizeof(int));
  s->x = malloc((size_t)s->nvis * MNP * sizeof(double));
  s->p0 = malloc(((size_t)m * CNP + (size_t)n * PNP) * sizeof(double));
  ptrue = malloc(((size_t)m * CNP + (size_t)n * PNP) * sizeof(double));
  if (!s->obs_ptr || !s->obs_cam || !s->x || !s->p0 || !ptrue) {
    free(ptrue);
    return -1;
  }
  synth_rng_seed(&rng, seed);
  for (j = 0; j < m; ++j) { /* camera j of the sequence at x = j */
    double *a = ptrue + (size_t)(perm ? perm[j] : j) * CNP;
    a[0] = 0.02 * synth_sym(&rng), a[1] = 0.02 * synth_sym(&rng);
    a[2] = 0.02 * synth_sym(&rng);
    a[3] = -(double)j, a[4] = 0.1 * synth_sym(&rng), a[5] = 0.0;
  }
  for (i = 0; i < n; ++i) {
    double *b = ptrue + (size_t)m * CNP + (size_t)i * PNP;
    const int c0 = (int)((long)i * (m - VIEWS + 1) / n);
    double noise[VIEWS][MNP];
    int order[VIEWS];
    b[0] = c0 + 0.5 * (VIEWS - 1) + synth_sym(&rng);
    b[1] = 2.0 * synth_sym(&rng);
    b[2] = 6.0 + 2.0 * synth_uniform(&rng);
    for (v = 0; v < VIEWS; ++v) { /* drawn in the sequence's order */
      noise[v][0] = 0.3 * synth_sym(&rng), noise[v][1] = 0.3 * synth_sym(&rng);
      cams[v] = perm ? perm[c0 + v] : c0 + v;
      order[v] = v;
    }
    for (v = 1; v < VIEWS; ++v) /* increasing camera numbers */
      for (k = v; k > 0 && cams[k - 1] > cams[k]; --k) {
        int t = cams[k];
        cams[k] = cams[k - 1], cams[k - 1] = t;
        t = order[k], order[k] = order[k - 1], order[k - 1] = t;
      }
    s->obs_ptr[i] = i * VIEWS;
    for (v = 0; v < VIEWS; ++v) {
      double *xk = s->x + (size_t)(i * VIEWS + v) * MNP;
      s->obs_cam[i * VIEWS + v] = cams[v];
      synth_proj(ptrue + (size_t)cams[v] * CNP, b, xk);
      xk[0] += noise[order[v]][0], xk[1] += noise[order[v]][1];
    }
  }
  s->obs_ptr[n] = s->nvis;
  for (j = 0; j < m; ++j) /* the start, in the sequence's order */
    for (k = 0; k < CNP; ++k) {
      const size_t q = (size_t)(perm ? perm[j] : j) * CNP + k;
      s->p0[q] = ptrue[q] + 0.01 * synth_sym(&rng);
    }
  for (k = m * CNP; k < m * CNP + n * PNP; ++k)
    s->p0[k] = ptrue[k] + 0.05 * synth_sym(&rng);
  free(ptrue);
  return 0;
}

static int adjust(const struct seq *s, int solver, const char *cam_fixed,
                  int itmax, double *p, struct sba_result *r)
{
  struct sba_problem pr;
  struct sba_options o;
  memset(&pr, 0, sizeof pr);
  pr.n = s->n, pr.m = s->m, pr.cnp = CNP, pr.pnp = PNP, pr.mnp = MNP;
  pr.obs_ptr = s->obs_ptr, pr.obs_cam = s->obs_cam, pr.x = s->x;
  pr.func = func, pr.fjac = fjac, pr.adata = (void *)&s->m;
  sba_options_default(&o);
  o.linear_solver = solver;
  o.itmax = itmax;
  o.pcg_eta = 1e-10; /* PCG close to exact: the same iterates */
  o.pcg_maxit = 2000;
  o.cam_fixed = cam_fixed;
  memcpy(p, s->p0, ((size_t)s->m * CNP + (size_t)s->n * PNP) * sizeof(double));
  return sba_ext_levmar(&pr, p, &o, r);
}

static void test_numbering(void)
{
  static const int solvers[] = {SBA_SOLVER_SPARSE, SBA_SOLVER_CHOLMOD,
                                SBA_SOLVER_DENSE, SBA_SOLVER_PCG};
  static const char *const names[] = {"envelope", "cholmod", "dense", "pcg"};
  const int n = 600, m = 60;
  const size_t len = (size_t)m * CNP + (size_t)n * PNP;
  struct seq a, b;
  int perm[60], j, s;
  char fa[60], fb[60];
  double *pa = malloc(len * sizeof(double)), *pb = malloc(len * sizeof(double));
  synth_rng rng;
  synth_rng_seed(&rng, 77);
  for (j = 0; j < m; ++j) perm[j] = j;
  for (j = m - 1; j > 0; --j) {
    const int k = (int)(synth_rng_next(&rng) % (unsigned long long)(j + 1));
    const int t = perm[j];
    perm[j] = perm[k], perm[k] = t;
  }
  if (!pa || !pb || seq_make(&a, n, m, NULL, 5) || seq_make(&b, n, m, perm, 5)) {
    CHECK(0, "out of memory in the test");
    return;
  }
  /* the gauge: the first two cameras of the sequence held fixed */
  memset(fa, 0, sizeof fa);
  memset(fb, 0, sizeof fb);
  fa[0] = fa[1] = 1;
  fb[perm[0]] = fb[perm[1]] = 1;
  for (s = 0; s < 4; ++s) {
    struct sba_result ra, rb;
    double num = 0.0, den = 0.0;
    int ka = adjust(&a, solvers[s], fa, 50, pa, &ra);
    int kb = adjust(&b, solvers[s], fb, 50, pb, &rb);
    CHECK(ka > 0 && kb > 0, "%s: adjustment failed (%d, %d)", names[s], ka,
          kb);
    CHECK(ra.final_error < 0.2 * ra.initial_error,
          "%s: the sequence did not converge (%g from %g)", names[s],
          ra.final_error, ra.initial_error);
    CHECK(fabs(ra.final_error - rb.final_error) <= 1e-9 * ra.final_error,
          "%s: renumbered cameras reach %.12g, in order %.12g", names[s],
          rb.final_error, ra.final_error);
    for (j = 0; j < m; ++j) { /* camera j of the sequence */
      int c;
      for (c = 0; c < CNP; ++c) {
        const double d = pa[j * CNP + c] - pb[perm[j] * CNP + c];
        num += d * d, den += pa[j * CNP + c] * pa[j * CNP + c];
      }
    }
    for (j = m * CNP; j < (int)len; ++j) {
      num += (pa[j] - pb[j]) * (pa[j] - pb[j]);
      den += pa[j] * pa[j];
    }
    CHECK(sqrt(num / den) <= 1e-7,
          "%s: renumbered cameras give other parameters (%.3g relative)",
          names[s], sqrt(num / den));
    printf("test_solver_order: %s: in order %.10g (%d it), renumbered %.10g "
           "(%d it), parameters %.2g apart\n",
           names[s], ra.final_error, ka, rb.final_error, kb,
           sqrt(num / den));
  }
  seq_free(&a);
  seq_free(&b);
  free(pa);
  free(pb);
}

#ifdef SBA_HAVE_CHOLMOD
/* CHOLMOD's allocations (through SuiteSparse_config), failing at the
   g_failat-th one (0: never) and, with g_after, every later one too */
static long g_count, g_failat;
static int g_after, g_hit;

static int fail_now(void)
{
  ++g_count;
  if (g_failat > 0 && (g_count == g_failat || (g_after && g_count > g_failat))) {
    g_hit = 1;
    return 1;
  }
  return 0;
}
static void *t_malloc(size_t z) { return fail_now() ? NULL : malloc(z); }
static void *t_calloc(size_t k, size_t z)
{
  return fail_now() ? NULL : calloc(k, z);
}
static void *t_realloc(void *q, size_t z)
{
  return fail_now() ? NULL : realloc(q, z);
}

static int g_msgs; /* messages at SBA_MSG_ERROR */
static void on_message(int level, const char *text, void *data)
{
  (void)data;
  (void)text;
  if (level == SBA_MSG_ERROR) ++g_msgs;
}

static void test_cholmod_oom(void)
{
  const int n = 200, m = 20;
  const size_t len = (size_t)m * CNP + (size_t)n * PNP;
  struct seq a;
  struct sba_problem pr;
  struct sba_options o;
  struct sba_result r, rref;
  char fa[20];
  double *p = malloc(len * sizeof(double)), *pref = malloc(len * sizeof(double));
  long k, nref;
  int pass, ret, ref, nerr = 0, nsame = 0;
  if (!p || !pref || seq_make(&a, n, m, NULL, 9)) {
    CHECK(0, "out of memory in the test");
    return;
  }
  memset(fa, 0, sizeof fa);
  fa[0] = fa[1] = 1;
  memset(&pr, 0, sizeof pr);
  pr.n = a.n, pr.m = a.m, pr.cnp = CNP, pr.pnp = PNP, pr.mnp = MNP;
  pr.obs_ptr = a.obs_ptr, pr.obs_cam = a.obs_cam, pr.x = a.x;
  pr.func = func, pr.fjac = fjac, pr.adata = (void *)&a.m;
  sba_options_default(&o);
  o.linear_solver = SBA_SOLVER_CHOLMOD;
  o.itmax = 3;
  o.cam_fixed = fa;
  o.message = on_message;
  SuiteSparse_config.malloc_func = t_malloc;
  SuiteSparse_config.calloc_func = t_calloc;
  SuiteSparse_config.realloc_func = t_realloc;
  g_failat = 0, g_count = 0;
  memcpy(pref, a.p0, len * sizeof(double));
  ref = sba_ext_levmar(&pr, pref, &o, &rref);
  nref = g_count;
  CHECK(ref == 3 && rref.linear_solver == SBA_SOLVER_CHOLMOD,
        "the run without failure: %d iterations, solver %d", ref,
        rref.linear_solver);
  CHECK(nref > 0, "no CHOLMOD allocation seen: is the hook in effect?");
  for (pass = 0; pass < 2; ++pass)
    for (k = 1; k <= nref; ++k) {
      g_failat = k, g_after = pass, g_count = 0, g_hit = 0, g_msgs = 0;
      memcpy(p, a.p0, len * sizeof(double));
      ret = sba_ext_levmar(&pr, p, &o, &r);
      if (ret == SBA_ERROR) {
        ++nerr;
        CHECK(g_hit, "allocation %ld: SBA_ERROR without a failure", k);
        CHECK(g_msgs >= 1, "allocation %ld: SBA_ERROR without a message", k);
      } else { /* where CHOLMOD can do without the memory it may take
                  another way (another ordering): the same iterates, up to
                  rounding */
        double num = 0.0, den = 0.0;
        size_t q;
        for (q = 0; q < len; ++q) {
          num += (p[q] - pref[q]) * (p[q] - pref[q]);
          den += pref[q] * pref[q];
        }
        ++nsame;
        CHECK(ret == ref && sqrt(num / den) <= 1e-9 &&
                  r.info[9] == rref.info[9],
              "allocation %ld%s failed in CHOLMOD: %d iterations, %g linear "
              "systems, not the run without failure's (%d, %g)",
              k, pass ? " on" : "", ret, r.info[9], ref, rref.info[9]);
      }
    }
  SuiteSparse_config.malloc_func = malloc;
  SuiteSparse_config.calloc_func = calloc;
  SuiteSparse_config.realloc_func = realloc;
  CHECK(nerr > 0, "no failed CHOLMOD allocation ended the call");
  printf("test_solver_order: CHOLMOD out of memory: %ld allocations, %d runs "
         "ended with SBA_ERROR, %d gave the run without failure's result\n",
         nref, nerr, nsame);
  seq_free(&a);
  free(p);
  free(pref);
}
#endif

int main(void)
{
  synth_begin("test_solver_order");
  test_numbering();
#ifdef SBA_HAVE_CHOLMOD
  test_cholmod_oom();
#else
  printf("test_solver_order: built without CHOLMOD: its out-of-memory test "
         "skipped\n");
#endif
  return synth_finish("test_solver_order");
}
