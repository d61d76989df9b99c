/*
 * test_alloc_fail.c: the library survives the failure of any of its
 * allocations: it returns SBA_ERROR (or, if it can do without the memory,
 * the normal result), never crashes, never calls exit(), and leaks nothing.
 *
 * The test is linked with -Wl,--wrap=malloc,--wrap=calloc,--wrap=realloc,
 * --wrap=free, which redirects the references from statically linked
 * objects (libsba.a and this program) to the __wrap_ functions below;
 * shared libraries (libc, LAPACK, BLAS) are not affected.  Allocations are
 * counted and tracked only while `g_armed` is set, i.e. during a driver
 * call.  For k = 1, 2, ... the k-th allocation of the call fails (and, in a
 * second pass, every allocation from the k-th on), until a run completes
 * without reaching the k-th allocation.  The same for sba_rcs_pattern and
 * sba_covariance (with a shared block too).
 *
 * Copyright (c) 2026 The sba developers.  BSD-2-Clause, see LICENSE.
 */
#define _POSIX_C_SOURCE 200809L
#include <fcntl.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "sba.h"
#include "sba_covariance.h"
#include "synth_scene.h"

#include "alloc_wrap.h"

/* ------------------------------------------------------------------ */

typedef struct {
  const char *name;
  int mode, expert, analytic, cov, mcon, ncon, itmax;
  int ext; /* 0: the sba 1.6 drivers; else sba_ext_levmar (motstr) with
              linear solver ext - 1 (SBA_SOLVER_*), mcon cameras fixed by
              mask */
  int lists; /* ext: the observations as sparse lists, not the mask */
  int shared; /* ext: one shared block, a shift of every projection (gnp
                 2, C_ij = I) */
} scenario;

static const scenario scen[] = {
    {"motstr expert analytic cov", SYNTH_MOTSTR, 1, 1, 1, 1, 2, 100, 0, 0, 0},
    {"motstr simple analytic cov", SYNTH_MOTSTR, 0, 1, 1, 1, 2, 100, 0, 0, 0},
    {"motstr expert fd cov", SYNTH_MOTSTR, 1, 0, 1, 1, 0, 100, 0, 0, 0},
    {"motstr simple fd", SYNTH_MOTSTR, 0, 0, 0, 2, 0, 100, 0, 0, 0},
    {"motstr expert analytic free gauge", SYNTH_MOTSTR, 1, 1, 0, 0, 0, 100, 0, 0, 0},
    {"mot expert analytic cov", SYNTH_MOT, 1, 1, 1, 1, 0, 100, 0, 0, 0},
    {"mot simple fd", SYNTH_MOT, 0, 0, 0, 0, 0, 100, 0, 0, 0},
    {"str expert analytic cov", SYNTH_STR, 1, 1, 1, 0, 1, 100, 0, 0, 0},
    {"str simple fd cov", SYNTH_STR, 0, 0, 1, 0, 0, 100, 0, 0, 0},
    {"motstr expert itmax=0 (Jacobian check)", SYNTH_MOTSTR, 1, 1, 0, 1, 0, 0, 0, 0, 0},
    {"str simple itmax=0 (Jacobian check)", SYNTH_STR, 0, 1, 0, 0, 0, 0, 0, 0, 0},
    /* the extended driver, every solver, mask and sparse lists */
    {"ext dense", SYNTH_MOTSTR, 1, 1, 1, 1, 0, 100, 1 + SBA_SOLVER_DENSE, 0, 0},
    {"ext envelope", SYNTH_MOTSTR, 1, 1, 1, 1, 0, 100, 1 + SBA_SOLVER_SPARSE, 0, 0},
    {"ext envelope, lists", SYNTH_MOTSTR, 1, 1, 0, 1, 0, 100,
     1 + SBA_SOLVER_SPARSE, 1, 0},
    {"ext PCG", SYNTH_MOTSTR, 1, 1, 1, 1, 0, 100, 1 + SBA_SOLVER_PCG, 0, 0},
    {"ext PCG, lists, fd", SYNTH_MOTSTR, 1, 0, 0, 1, 0, 100,
     1 + SBA_SOLVER_PCG, 1, 0},
    {"ext CHOLMOD", SYNTH_MOTSTR, 1, 1, 1, 1, 0, 100, 1 + SBA_SOLVER_CHOLMOD, 0, 0},
    {"ext CHOLMOD, lists", SYNTH_MOTSTR, 1, 1, 0, 1, 0, 100,
     1 + SBA_SOLVER_CHOLMOD, 1, 0},
    /* a shared block (sba_ext.h's ng, gnp, cam_group) */
    {"ext shared, envelope", SYNTH_MOTSTR, 1, 1, 1, 1, 0, 100,
     1 + SBA_SOLVER_SPARSE, 0, 1},
    {"ext shared, dense, lists, fd", SYNTH_MOTSTR, 1, 0, 0, 1, 0, 100,
     1 + SBA_SOLVER_DENSE, 1, 1},
    {"ext shared, PCG", SYNTH_MOTSTR, 1, 1, 1, 1, 0, 100,
     1 + SBA_SOLVER_PCG, 0, 1},
    {"ext shared, CHOLMOD", SYNTH_MOTSTR, 1, 1, 0, 1, 0, 100,
     1 + SBA_SOLVER_CHOLMOD, 0, 1},
};

/* the shared scenarios' model: synth's projections shifted by the block
   (p's last 2 numbers), the same for every camera */
static void shift_func(double *p, struct sba_crsm *idx, int *ri, int *rs,
                       double *hx, void *adata)
{
  const double *g = p + (size_t)idx->nc * 6 + (size_t)idx->nr * 3;
  int k;
  synth_func_motstr(p, idx, ri, rs, hx, adata);
  for (k = 0; k < idx->nnz; ++k) hx[2 * k] += g[0], hx[2 * k + 1] += g[1];
}

static void shift_fjac(double *p, struct sba_crsm *idx, int *ri, int *rs,
                       double *jac, void *adata)
{
  double *C = jac + (size_t)idx->nnz * 18;
  int k;
  synth_fjac_motstr(p, idx, ri, rs, jac, adata);
  for (k = 0; k < idx->nnz; ++k)
    C[4 * k] = C[4 * k + 3] = 1.0, C[4 * k + 1] = C[4 * k + 2] = 0.0;
}

/* the sparse lists of sc's mask (made before arming: the test's own) */
static int *g_obs_ptr, *g_obs_cam, *g_group;
static char *g_cam_fixed;

static int ext_run(const synth_scene *sc, const scenario *s, double *p,
                   synth_adata *ad, double *info)
{
  struct sba_problem pr;
  struct sba_options o;
  struct sba_result r;
  int j, ret;
  memset(&pr, 0, sizeof pr);
  pr.n = sc->n, pr.m = sc->m, pr.cnp = 6, pr.pnp = 3, pr.mnp = 2;
  if (s->lists)
    pr.obs_ptr = g_obs_ptr, pr.obs_cam = g_obs_cam;
  else
    pr.vmask = sc->vmask;
  pr.x = sc->x;
  pr.covx = s->cov ? sc->covx : NULL;
  pr.func = synth_func_motstr;
  pr.fjac = s->analytic ? synth_fjac_motstr : NULL;
  pr.adata = ad;
  if (s->shared) {
    pr.ng = 1, pr.gnp = 2, pr.cam_group = g_group;
    pr.func = shift_func;
    pr.fjac = s->analytic ? shift_fjac : NULL;
  }
  sba_options_default(&o);
  o.linear_solver = s->ext - 1;
  o.itmax = s->itmax;
  o.pcg_eta = 1e-10;
  for (j = 0; j < sc->m; ++j) g_cam_fixed[j] = j < s->mcon;
  o.cam_fixed = g_cam_fixed;
  ret = sba_ext_levmar(&pr, p, &o, &r);
  if (ret >= 0) memcpy(info, r.info, sizeof r.info);
  return ret;
}

/* one armed call; stdout is sent to /dev/null for the Jacobian checks */
static int armed_run(const synth_scene *sc, const scenario *s, double *p,
                     double *info, long failat, int failafter)
{
  synth_adata ad;
  int ret, saved = -1, devnull;
  synth_adata_init(&ad, sc, s->mode);
  if (s->itmax == 0) {
    fflush(stdout);
    saved = dup(1);
    devnull = open("/dev/null", O_WRONLY);
    if (devnull >= 0) {
      dup2(devnull, 1);
      close(devnull);
    }
  }
  g_nalloc = 0;
  g_failat = failat;
  g_failafter = failafter;
  g_hit = 0;
  g_badfree = 0;
  g_armed = 1;
  if (s->ext)
    ret = ext_run(sc, s, p, &ad, info);
  else
    ret = synth_run(s->mode, s->expert, s->analytic, sc, s->mcon, s->ncon, p,
                    s->cov ? sc->covx : NULL, &ad, s->itmax, 0, NULL, info);
  g_armed = 0;
  if (saved >= 0) {
    fflush(stdout);
    dup2(saved, 1);
    close(saved);
  }
  return ret;
}

static void run_scenario(const synth_scene *sc, const scenario *s)
{
  size_t plen = synth_plen(sc, s->mode) + (s->shared ? 2 : 0);
  double *p0 = malloc(plen * sizeof(double));
  double *pref = malloc(plen * sizeof(double));
  double *p = malloc(plen * sizeof(double));
  double info[SBA_INFOSZ], iref[SBA_INFOSZ];
  long k, nref;
  int ret, ref, pass, nerr = 0, nok = 0;
  if (!p0 || !pref || !p) {
    CHECK(0, "out of memory in the test");
    goto done;
  }
  synth_start(sc, s->mode, s->mcon, s->ncon, 1, p0);
  if (s->shared) p0[plen - 2] = 0.5, p0[plen - 1] = -0.25; /* pixels */
  memcpy(pref, p0, plen * sizeof(double));
  ref = armed_run(sc, s, pref, iref, 0, 0);
  nref = g_nalloc;
  CHECK(ref >= 0, "%s: the reference run (no failure) returned %d", s->name,
        ref);
  CHECK(g_nlive == 0, "%s: the reference run leaked %d blocks", s->name,
        g_nlive);
  CHECK(!g_badfree, "%s: the reference run freed memory it did not "
        "allocate", s->name);
  if (ref < 0) goto done;
  if (s->itmax > 0)
    CHECK(iref[1] < 1e-12 * sc->nvis, "%s: reference run final error %g",
          s->name, iref[1]);
  for (pass = 0; pass < 2; pass++) {
    for (k = 1;; k++) {
      memcpy(p, p0, plen * sizeof(double));
      g_nlive = 0;
      ret = armed_run(sc, s, p, info, k, pass);
      CHECK(g_nlive == 0, "%s: failing allocation %ld%s: %d blocks leaked "
            "(returned %d)", s->name, k, pass ? " and later" : "", g_nlive,
            ret);
      CHECK(!g_badfree, "%s: failing allocation %ld: freed memory it did not "
            "allocate", s->name, k);
      CHECK(!g_overflow, "%s: allocation table overflow", s->name);
      g_nlive = 0;
      if (!g_hit) {
        /* the run went past its last allocation: a normal, identical run */
        CHECK(ret == ref && memcmp(p, pref, plen * sizeof(double)) == 0,
              "%s: run without any failure differs from the reference",
              s->name);
        CHECK(k == nref + 1, "%s: %ld allocations in the reference run, but "
              "the failure at %ld was not reached", s->name, nref, k);
        break;
      }
      if (ret == SBA_ERROR) {
        nerr++;
      } else {
        /* the library did without the memory: the result must be right */
        nok++;
        CHECK(ret >= 0 &&
                  synth_dist(p, pref, plen) <= 1e-6 * synth_norm(pref, plen),
              "%s: failing allocation %ld%s: returned %d with a result "
              "%g away from the reference", s->name, k,
              pass ? " and later" : "", ret,
              synth_dist(p, pref, plen) / synth_norm(pref, plen));
      }
      if (k > 100000) {
        CHECK(0, "%s: runaway allocation count", s->name);
        break;
      }
    }
  }
  printf("%s: %ld allocations per run; failures gave %d SBA_ERROR, %d "
         "normal results\n", s->name, nref, nerr, nok);
  CHECK(nref > 0, "%s: no allocation observed: is --wrap in effect?",
        s->name);
done:
  free(p0);
  free(pref);
  free(p);
}

/* sba_rcs_pattern with every solver, cameras and a point held or not:
   each allocation failed in turn (and every one from it on) gives
   SBA_ERROR and an empty pattern, or the reference pattern; no leak */
static int same_pattern(const struct sba_rcs_pattern *a,
                        const struct sba_rcs_pattern *b)
{
  const size_t nb = (size_t)a->ncams;
  return a->solver == b->solver && a->ncams == b->ncams &&
         a->s_blocks == b->s_blocks && a->l_blocks == b->l_blocks &&
         !memcmp(a->order, b->order, nb * sizeof(int)) &&
         !memcmp(a->s_ptr, b->s_ptr, (nb + 1) * sizeof(size_t)) &&
         !memcmp(a->s_idx, b->s_idx, a->s_blocks * sizeof(int)) &&
         (!a->l_ptr ||
          (!memcmp(a->l_ptr, b->l_ptr, (nb + 1) * sizeof(size_t)) &&
           !memcmp(a->l_idx, b->l_idx, a->l_blocks * sizeof(int)))) &&
         a->nborder == b->nborder &&
         (!a->nborder ||
          (!memcmp(a->e_ptr, b->e_ptr, (a->nborder + 1) * sizeof(size_t)) &&
           !memcmp(a->e_idx, b->e_idx, a->e_ptr[a->nborder] * sizeof(int))));
}

static void quiet(int level, const char *text, void *data)
{
  (void)level, (void)text, (void)data;
}

static void run_pattern(const synth_scene *sc, int solver, int held)
{
  struct sba_problem pr;
  struct sba_options o;
  struct sba_rcs_pattern ref, pat;
  char *pf = calloc((size_t)sc->n, 1);
  long k, nref;
  int ret, pass, j, nerr = 0;
  if (!pf) return;
  memset(&pr, 0, sizeof pr);
  pr.n = sc->n, pr.m = sc->m, pr.cnp = 6, pr.pnp = 3, pr.mnp = 2;
  pr.obs_ptr = g_obs_ptr, pr.obs_cam = g_obs_cam;
  if (held) /* and a shared block: its border */
    pr.ng = 1, pr.gnp = 2, pr.cam_group = g_group;
  sba_options_default(&o);
  o.linear_solver = solver;
  o.message = quiet;
  for (j = 0; j < sc->m; ++j) g_cam_fixed[j] = held && j == 1;
  pf[0] = (char)held;
  o.cam_fixed = g_cam_fixed, o.pt_fixed = pf;
  g_nalloc = 0, g_failat = 0, g_failafter = 0, g_hit = 0, g_badfree = 0;
  g_nlive = 0;
  g_armed = 1;
  ret = sba_rcs_pattern(&pr, &o, &ref);
  g_armed = 0;
  nref = g_nalloc;
  CHECK(ret == 0, "pattern %d/%d: the reference call returned %d", solver,
        held, ret);
  if (ret != 0) {
    free(pf);
    return;
  }
  for (pass = 0; pass < 2; pass++)
    for (k = 1; k <= nref + 1; k++) {
      g_nalloc = 0, g_failat = k, g_failafter = pass, g_hit = 0;
      g_badfree = 0, g_nlive = 0;
      g_armed = 1;
      ret = sba_rcs_pattern(&pr, &o, &pat);
      g_armed = 0;
      if (ret == 0) {
        CHECK(same_pattern(&pat, &ref) && pat.nborder == held,
              "pattern %d/%d: failing allocation %ld: a different pattern",
              solver, held, k);
        sba_rcs_pattern_free(&pat);
      } else {
        ++nerr;
        CHECK(ret == SBA_ERROR && !pat.order && !pat.s_ptr && !pat.l_ptr &&
                  !pat.border && !pat.e_ptr,
              "pattern %d/%d: failing allocation %ld: returned %d, pattern "
              "not empty", solver, held, k, ret);
      }
      CHECK(g_nlive == 0, "pattern %d/%d: failing allocation %ld%s: %d "
            "blocks leaked", solver, held, k, pass ? " and later" : "",
            g_nlive);
      CHECK(!g_badfree, "pattern %d/%d: a bad free", solver, held);
      CHECK(g_hit == (k <= nref), "pattern %d/%d: failure %ld %s", solver,
            held, k, g_hit ? "hit past the last allocation" : "not reached");
    }
  printf("sba_rcs_pattern, solver %d, %d cameras%s: %ld allocations; "
         "failures gave %d SBA_ERROR\n", solver, sc->m,
         held ? ", held camera and point, a shared block" : "", nref, nerr);
  CHECK(nerr > 0, "pattern %d/%d: no failure observed", solver, held);
  sba_rcs_pattern_free(&ref);
  free(pf);
}

/* sba_covariance with every allocation failing in turn: SBA_ERROR with
   an empty result, or the same result; nothing leaked.  gauge: the
   numeric null space (one camera held: the scale remains) or fixed by two
   held cameras; method dense or sparse; with the quality control; with
   shared: one shared block (the shift model), its border. */
static void run_covariance(const synth_scene *sc, int method, int gauge,
                           int shared)
{
  struct sba_problem pr;
  struct sba_options o;
  struct sba_cov_options co;
  struct sba_covariance ref, cov;
  synth_adata ad;
  long k, nref;
  int ret, pass, j, nerr = 0;
  const int cross_cam[2] = {2, 3}, cross_pt[2] = {1, 1};
  const size_t np = (size_t)sc->m * 6 + (size_t)sc->n * 3;
  double *p = calloc(np + 2, sizeof(double)); /* the shift 0 */
  if (!p) return;
  memcpy(p, sc->ptrue, np * sizeof(double));
  memset(&pr, 0, sizeof pr);
  synth_adata_init(&ad, sc, SYNTH_MOTSTR);
  pr.n = sc->n, pr.m = sc->m, pr.cnp = 6, pr.pnp = 3, pr.mnp = 2;
  pr.obs_ptr = g_obs_ptr, pr.obs_cam = g_obs_cam;
  pr.x = sc->x, pr.covx = sc->covx;
  pr.func = synth_func_motstr, pr.fjac = synth_fjac_motstr, pr.adata = &ad;
  if (shared) {
    pr.ng = 1, pr.gnp = 2, pr.cam_group = g_group;
    pr.func = shift_func, pr.fjac = shift_fjac;
  }
  sba_options_default(&o);
  o.message = quiet;
  for (j = 0; j < sc->m; ++j) g_cam_fixed[j] = j == 0 || (gauge == 0 && j == 1);
  o.cam_fixed = g_cam_fixed;
  sba_cov_options_default(&co);
  co.method = method;
  co.gauge = gauge ? SBA_GAUGE_NUMERIC : SBA_GAUGE_FIXED;
  co.cross_cam = cross_cam, co.cross_pt = cross_pt, co.ncross = 2;
  g_nalloc = 0, g_failat = 0, g_failafter = 0, g_hit = 0, g_badfree = 0;
  g_nlive = 0;
  g_armed = 1;
  ret = sba_covariance(&pr, p, &o, &co, &ref);
  g_armed = 0;
  nref = g_nalloc;
  CHECK(ret == 0, "covariance %d/%d: the reference call returned %d", method,
        gauge, ret);
  if (ret != 0) {
    free(p);
    return;
  }
  for (pass = 0; pass < 2; pass++)
    for (k = 1; k <= nref + 1; k++) {
      g_nalloc = 0, g_failat = k, g_failafter = pass, g_hit = 0;
      g_badfree = 0, g_nlive = 0;
      g_armed = 1;
      ret = sba_covariance(&pr, p, &o, &co, &cov);
      g_armed = 0;
      if (ret == 0) {
        CHECK(!memcmp(cov.camera_block, ref.camera_block,
                      (size_t)sc->m * 36 * sizeof(double)) &&
                  !memcmp(cov.point_block, ref.point_block,
                          (size_t)sc->n * 9 * sizeof(double)) &&
                  (!shared || !memcmp(cov.shared_block, ref.shared_block,
                                      4 * sizeof(double))),
              "covariance %d/%d: failing allocation %ld: other blocks",
              method, gauge, k);
        g_armed = 1; /* its arrays were tracked */
        sba_covariance_free(&cov);
        g_armed = 0;
      } else {
        ++nerr;
        CHECK(ret == SBA_ERROR && !cov.camera_block && !cov.statistic,
              "covariance %d/%d: failing allocation %ld: returned %d, "
              "result not empty", method, gauge, k, ret);
      }
      CHECK(g_nlive == 0, "covariance %d/%d: failing allocation %ld%s: %d "
            "blocks leaked", method, gauge, k, pass ? " and later" : "",
            g_nlive);
      CHECK(!g_badfree, "covariance %d/%d: a bad free", method, gauge);
    }
  printf("sba_covariance, method %d, gauge %s%s: %ld allocations; "
         "failures gave %d SBA_ERROR\n", method, gauge ? "numeric" : "fixed",
         shared ? ", a shared block" : "", nref, nerr);
  CHECK(nerr > 0, "covariance %d/%d: no failure observed", method, gauge);
  g_armed = 1;
  g_nlive = 0;
  sba_covariance_free(&ref);
  g_armed = 0;
  free(p);
}

/* the sparse lists of sc's mask, point-major, into the globals (NULL: just
   free them); 0, or -1 when out of memory */
static int make_lists(const synth_scene *sc)
{
  int i, j, k = 0;
  free(g_obs_ptr);
  free(g_obs_cam);
  free(g_cam_fixed);
  free(g_group);
  g_obs_ptr = g_obs_cam = g_group = NULL;
  g_cam_fixed = NULL;
  if (!sc) return 0;
  g_obs_ptr = malloc(((size_t)sc->n + 1) * sizeof(int));
  g_obs_cam = malloc(((size_t)sc->nvis + 1) * sizeof(int));
  g_cam_fixed = malloc((size_t)sc->m);
  g_group = calloc((size_t)sc->m, sizeof(int)); /* all in block 0 */
  if (!g_obs_ptr || !g_obs_cam || !g_cam_fixed || !g_group) return -1;
  for (i = 0; i < sc->n; ++i) {
    g_obs_ptr[i] = k;
    for (j = 0; j < sc->m; ++j)
      if (sc->vmask[(size_t)i * sc->m + j]) g_obs_cam[k++] = j;
  }
  g_obs_ptr[sc->n] = k;
  return 0;
}

int main(void)
{
  synth_params sp;
  synth_scene sc;
  size_t s;
  synth_begin("test_alloc_fail");
  CHECK(synth_selftest() == 0, "camera model self-test failed");
  synth_default_params(&sp, 12, 4, 1717ULL);
  sp.with_cov = 1;
  sp.min_pts = 6;
  if (synth_make_scene(&sc, &sp) != 0) {
    printf("test_alloc_fail: cannot make the scene\n");
    return 1;
  }
  if (make_lists(&sc)) return 1;
  for (s = 0; s < sizeof scen / sizeof scen[0]; s++)
    run_scenario(&sc, &scen[s]);
  for (s = SBA_SOLVER_AUTO; s <= SBA_SOLVER_CHOLMOD; s++) {
    run_pattern(&sc, (int)s, 0);
    run_pattern(&sc, (int)s, 1);
  }
  for (s = SBA_COV_DENSE; s <= SBA_COV_SPARSE; s++) {
    run_covariance(&sc, (int)s, 0, 0);
    run_covariance(&sc, (int)s, 1, 0);
    run_covariance(&sc, (int)s, 0, 1);
    run_covariance(&sc, (int)s, 1, 1);
  }
  synth_free_scene(&sc);
  /* beyond 3000 camera parameters AUTO first predicts the envelope's work
     (solver.c): a scattered collection of 501 cameras, where it then takes
     PCG */
  synth_default_params(&sp, 700, 501, 1718ULL);
  sp.vis_prob = 0.008;
  sp.min_views = 2;
  sp.min_pts = 3;
  if (synth_make_scene(&sc, &sp) != 0 || make_lists(&sc)) {
    printf("test_alloc_fail: cannot make the 501-camera scene\n");
    return 1;
  }
  run_pattern(&sc, SBA_SOLVER_AUTO, 0);
  make_lists(NULL);
  synth_free_scene(&sc);
  return synth_finish("test_alloc_fail");
}
