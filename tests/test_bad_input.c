/*
 * test_bad_input.c: invalid arguments make every driver return SBA_ERROR
 * (without crashing or touching p); degenerate but valid inputs work;
 * opts == NULL and info == NULL use the defaults; a projection that
 * returns NaN stops the adjustment with reason 7 and leaves p at the last
 * good estimate.
 *
 * Copyright (c) 2026 The sba developers.  BSD-2-Clause, see LICENSE.
 */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "sba.h"
#include "synth_scene.h"

static const char *mode_name[] = {"motstr", "mot", "str"};

/* argument set of one call, edited to make it bad */
typedef struct {
  int n, ncon, m, mcon, cnp, pnp, mnp;
  char *vmask;
  double *p, *x, *covx;
  int nofunc; /* pass NULL as func / proj */
  int analytic;
} args;

static void defaults(args *a, const synth_scene *sc, double *p)
{
  memset(a, 0, sizeof *a);
  a->n = sc->n;
  a->m = sc->m;
  a->cnp = 6;
  a->pnp = 3;
  a->mnp = 2;
  a->vmask = sc->vmask;
  a->p = p;
  a->x = sc->x;
  a->analytic = 1;
}

static int call(int mode, int expert, const args *a, synth_adata *ad,
                int itmax, const double *opts, double *info)
{
  if (expert) {
    switch (mode) {
    case SYNTH_MOTSTR:
      return sba_motstr_levmar_x(a->n, a->ncon, a->m, a->mcon, a->vmask, a->p,
                                 a->cnp, a->pnp, a->x, a->covx, a->mnp,
                                 a->nofunc ? NULL : synth_func_motstr,
                                 a->analytic ? synth_fjac_motstr : NULL, ad,
                                 itmax, 0, opts, info);
    case SYNTH_MOT:
      return sba_mot_levmar_x(a->n, a->m, a->mcon, a->vmask, a->p, a->cnp,
                              a->x, a->covx, a->mnp,
                              a->nofunc ? NULL : synth_func_mot,
                              a->analytic ? synth_fjac_mot : NULL, ad, itmax,
                              0, opts, info);
    default:
      return sba_str_levmar_x(a->n, a->ncon, a->m, a->vmask, a->p, a->pnp,
                              a->x, a->covx, a->mnp,
                              a->nofunc ? NULL : synth_func_str,
                              a->analytic ? synth_fjac_str : NULL, ad, itmax,
                              0, opts, info);
    }
  }
  switch (mode) {
  case SYNTH_MOTSTR:
    return sba_motstr_levmar(a->n, a->ncon, a->m, a->mcon, a->vmask, a->p,
                             a->cnp, a->pnp, a->x, a->covx, a->mnp,
                             a->nofunc ? NULL : synth_proj_motstr,
                             a->analytic ? synth_projac_motstr : NULL, ad,
                             itmax, 0, opts, info);
  case SYNTH_MOT:
    return sba_mot_levmar(a->n, a->m, a->mcon, a->vmask, a->p, a->cnp, a->x,
                          a->covx, a->mnp, a->nofunc ? NULL : synth_proj_mot,
                          a->analytic ? synth_projac_mot : NULL, ad, itmax, 0,
                          opts, info);
  default:
    return sba_str_levmar(a->n, a->ncon, a->m, a->vmask, a->p, a->pnp, a->x,
                          a->covx, a->mnp, a->nofunc ? NULL : synth_proj_str,
                          a->analytic ? synth_projac_str : NULL, ad, itmax, 0,
                          opts, info);
  }
}

/* expects SBA_ERROR and p untouched, for the expert and the simple driver */
static void expect_error(const synth_scene *sc, int mode, const char *what,
                         void (*edit)(args *, const synth_scene *, int))
{
  size_t plen = synth_plen(sc, mode);
  double *p = malloc(plen * sizeof(double));
  double *p0 = malloc(plen * sizeof(double));
  double info[SBA_INFOSZ];
  int expert, ret;
  if (!p || !p0) {
    CHECK(0, "out of memory in the test");
    free(p);
    free(p0);
    return;
  }
  synth_start(sc, mode, 0, 0, 0, p0);
  for (expert = 1; expert >= 0; expert--) {
    args a;
    synth_adata ad;
    memcpy(p, p0, plen * sizeof(double));
    defaults(&a, sc, p);
    edit(&a, sc, mode);
    synth_adata_init(&ad, sc, mode);
    ret = call(mode, expert, &a, &ad, 20, NULL, info);
    CHECK(ret == SBA_ERROR, "%s %s, %s: returned %d, expected SBA_ERROR",
          mode_name[mode], expert ? "expert" : "simple", what, ret);
    CHECK(memcmp(p, p0, plen * sizeof(double)) == 0,
          "%s %s, %s: p modified by a failing call", mode_name[mode],
          expert ? "expert" : "simple", what);
  }
  free(p);
  free(p0);
}

/* the edits */
static void e_n0(args *a, const synth_scene *s, int md) { (void)s; (void)md; a->n = 0; }
static void e_nneg(args *a, const synth_scene *s, int md) { (void)s; (void)md; a->n = -3; }
static void e_m0(args *a, const synth_scene *s, int md) { (void)s; (void)md; a->m = 0; }
static void e_mneg(args *a, const synth_scene *s, int md) { (void)s; (void)md; a->m = -1; }
static void e_nconneg(args *a, const synth_scene *s, int md) { (void)s; (void)md; a->ncon = -1; }
static void e_nconbig(args *a, const synth_scene *s, int md) { (void)md; a->ncon = s->n + 1; }
static void e_nconall(args *a, const synth_scene *s, int md) { (void)md; a->ncon = s->n; }
static void e_mconneg(args *a, const synth_scene *s, int md) { (void)s; (void)md; a->mcon = -1; }
static void e_mconbig(args *a, const synth_scene *s, int md) { (void)md; a->mcon = s->m + 1; }
static void e_mconall(args *a, const synth_scene *s, int md) { (void)md; a->mcon = s->m; }
static void e_allfixed(args *a, const synth_scene *s, int md) { (void)md; a->mcon = s->m; a->ncon = s->n; }
static void e_cnp0(args *a, const synth_scene *s, int md) { (void)s; (void)md; a->cnp = 0; }
static void e_pnp0(args *a, const synth_scene *s, int md) { (void)s; (void)md; a->pnp = 0; }
static void e_mnp0(args *a, const synth_scene *s, int md) { (void)s; (void)md; a->mnp = 0; }
static void e_mnpneg(args *a, const synth_scene *s, int md) { (void)s; (void)md; a->mnp = -2; }
static void e_vmask(args *a, const synth_scene *s, int md) { (void)s; (void)md; a->vmask = NULL; }
static void e_p(args *a, const synth_scene *s, int md) { (void)s; (void)md; a->p = NULL; }
static void e_x(args *a, const synth_scene *s, int md) { (void)s; (void)md; a->x = NULL; }
static void e_func(args *a, const synth_scene *s, int md) { (void)s; (void)md; a->nofunc = 1; }
static void e_func_fd(args *a, const synth_scene *s, int md) { (void)s; (void)md; a->nofunc = 1; a->analytic = 0; }

/* a covariance set where measurement 3 has [[1,2],[2,1]] (indefinite) */
static double *g_badcov;
static void e_cov_indef(args *a, const synth_scene *s, int md)
{
  (void)md;
  memcpy(g_badcov, s->covx, (size_t)s->nvis * 4 * sizeof(double));
  g_badcov[12] = 1.0;
  g_badcov[13] = 2.0;
  g_badcov[14] = 2.0;
  g_badcov[15] = 1.0;
  a->covx = g_badcov;
}
static void e_cov_zero(args *a, const synth_scene *s, int md)
{
  (void)md;
  memcpy(g_badcov, s->covx, (size_t)s->nvis * 4 * sizeof(double));
  g_badcov[4 * (s->nvis - 1) + 0] = 0.0;
  g_badcov[4 * (s->nvis - 1) + 1] = 0.0;
  g_badcov[4 * (s->nvis - 1) + 2] = 0.0;
  g_badcov[4 * (s->nvis - 1) + 3] = 0.0;
  a->covx = g_badcov;
}
static void e_cov_negdiag(args *a, const synth_scene *s, int md)
{
  (void)md;
  memcpy(g_badcov, s->covx, (size_t)s->nvis * 4 * sizeof(double));
  g_badcov[0] = -1.0;
  g_badcov[1] = g_badcov[2] = 0.0;
  g_badcov[3] = 1.0;
  a->covx = g_badcov;
}
static void e_cov_nan(args *a, const synth_scene *s, int md)
{
  (void)md;
  memcpy(g_badcov, s->covx, (size_t)s->nvis * 4 * sizeof(double));
  g_badcov[4 * 5] = NAN;
  a->covx = g_badcov;
}

/* sizes at the limits (issue 11): refused before any product wraps (the
   UBSan build in CI checks that none overflows on the way) */
static void e_mnp_big(args *a, const synth_scene *s, int md)
{
  (void)s, (void)md;
  a->mnp = 65536; /* mnp * mnp wraps to 0 in 32 bits */
}
static void e_cnp_max(args *a, const synth_scene *s, int md)
{
  (void)s;
  if (md != SYNTH_STR) a->cnp = 2147483647;
  else a->pnp = 2147483647;
}
static void e_mnp_max(args *a, const synth_scene *s, int md)
{
  (void)s, (void)md;
  a->mnp = 2147483647;
}

/* non-finite numbers in the input (issue 11): refused up front */
static double *g_badx, *g_badp;
static void e_x_nan(args *a, const synth_scene *s, int md)
{
  (void)md;
  memcpy(g_badx, s->x, (size_t)s->nvis * 2 * sizeof(double));
  g_badx[2 * s->nvis - 1] = NAN; /* the last number */
  a->x = g_badx;
}
static void e_x_inf(args *a, const synth_scene *s, int md)
{
  (void)md;
  memcpy(g_badx, s->x, (size_t)s->nvis * 2 * sizeof(double));
  g_badx[3] = -INFINITY;
  a->x = g_badx;
}
static void e_p_nan(args *a, const synth_scene *s, int md)
{
  const size_t len = synth_plen(s, md);
  memcpy(g_badp, a->p, len * sizeof(double));
  g_badp[len - 1] = NAN; /* the last parameter: a point's, or a camera's */
  a->p = g_badp;
}
static void e_p_inf0(args *a, const synth_scene *s, int md)
{
  const size_t len = synth_plen(s, md);
  memcpy(g_badp, a->p, len * sizeof(double));
  g_badp[0] = INFINITY; /* the first: a camera's, or a point's */
  a->p = g_badp;
}

static void bad_inputs(const synth_scene *sc)
{
  int mode;
  for (mode = 0; mode < 3; mode++) {
    expect_error(sc, mode, "n = 0", e_n0);
    expect_error(sc, mode, "n < 0", e_nneg);
    expect_error(sc, mode, "m = 0", e_m0);
    expect_error(sc, mode, "m < 0", e_mneg);
    expect_error(sc, mode, "mnp = 0", e_mnp0);
    expect_error(sc, mode, "mnp < 0", e_mnpneg);
    expect_error(sc, mode, "vmask NULL", e_vmask);
    expect_error(sc, mode, "p NULL", e_p);
    expect_error(sc, mode, "x NULL", e_x);
    expect_error(sc, mode, "func NULL", e_func);
    expect_error(sc, mode, "func NULL, fjac NULL", e_func_fd);
    expect_error(sc, mode, "indefinite covariance [[1,2],[2,1]]", e_cov_indef);
    expect_error(sc, mode, "zero covariance", e_cov_zero);
    expect_error(sc, mode, "negative variance", e_cov_negdiag);
    expect_error(sc, mode, "NaN in a covariance", e_cov_nan);
    expect_error(sc, mode, "mnp = 65536", e_mnp_big);
    expect_error(sc, mode, "cnp (pnp) = INT_MAX", e_cnp_max);
    expect_error(sc, mode, "mnp = INT_MAX", e_mnp_max);
    expect_error(sc, mode, "NaN in x", e_x_nan);
    expect_error(sc, mode, "-Inf in x", e_x_inf);
    expect_error(sc, mode, "NaN in the initial p", e_p_nan);
    expect_error(sc, mode, "Inf in the initial p", e_p_inf0);
    if (mode != SYNTH_MOT) {
      expect_error(sc, mode, "ncon < 0", e_nconneg);
      expect_error(sc, mode, "ncon > n", e_nconbig);
      expect_error(sc, mode, "pnp = 0", e_pnp0);
    }
    if (mode != SYNTH_STR) {
      expect_error(sc, mode, "mcon < 0", e_mconneg);
      expect_error(sc, mode, "mcon > m", e_mconbig);
      expect_error(sc, mode, "cnp = 0", e_cnp0);
    }
  }
  expect_error(sc, SYNTH_MOT, "mcon = m (nothing free)", e_mconall);
  expect_error(sc, SYNTH_STR, "ncon = n (nothing free)", e_nconall);
  expect_error(sc, SYNTH_MOTSTR, "mcon = m and ncon = n (nothing free)",
               e_allfixed);
}

static void e_none(args *a, const synth_scene *s, int md)
{
  (void)a;
  (void)s;
  (void)md;
}

/* fewer measurements than free parameters: 3 cameras, 4 points, each
   point seen by two cameras: 8 measurements * 2 = 16 < 18 + 12 */
static void underdetermined(void)
{
  synth_params sp;
  synth_scene sc;
  synth_default_params(&sp, 4, 3, 5ULL);
  sp.vis_prob = 0.0;
  sp.min_views = 2;
  sp.min_pts = 1;
  if (synth_make_scene(&sc, &sp) != 0) {
    CHECK(0, "cannot make the small scene");
    return;
  }
  CHECK(sc.nvis * 2 < 3 * 6 + 4 * 3, "test setup: %d measurements",
        sc.nvis);
  expect_error(&sc, SYNTH_MOTSTR, "fewer measurements than parameters",
               e_none);
  synth_free_scene(&sc);
}

/* removes every measurement of point pi (pi >= 0) or camera cj (cj >= 0)
   from the scene, in place */
static void drop_views(synth_scene *sc, int pi, int cj)
{
  int k, w = 0;
  for (k = 0; k < sc->nvis; k++) {
    int i = sc->meas_i[k], j = sc->meas_j[k];
    if (i == pi || j == cj) {
      sc->vmask[i * sc->m + j] = 0;
      continue;
    }
    sc->meas_i[w] = i;
    sc->meas_j[w] = j;
    sc->x[2 * w] = sc->x[2 * k];
    sc->x[2 * w + 1] = sc->x[2 * k + 1];
    if (sc->covx) memmove(sc->covx + 4 * w, sc->covx + 4 * k, 4 * sizeof(double));
    w++;
  }
  sc->nvis = w;
}

/* a valid call: converges, the listed blocks stay unchanged, the others
   reach the truth when `truth` is set */
static void expect_ok(const synth_scene *sc, int mode, int expert, int mcon,
                      int ncon, int still_pt, int still_cam, int truth,
                      const char *what)
{
  size_t plen = synth_plen(sc, mode), k;
  double *p = malloc(plen * sizeof(double));
  double *p0 = malloc(plen * sizeof(double));
  double *pt = malloc(plen * sizeof(double));
  double info[SBA_INFOSZ];
  synth_adata ad;
  int ret;
  if (!p || !p0 || !pt) {
    CHECK(0, "out of memory in the test");
    goto done;
  }
  synth_start(sc, mode, mcon, ncon, 1, p0);
  synth_pvec(sc, mode, sc->ptrue, pt);
  memcpy(p, p0, plen * sizeof(double));
  synth_adata_init(&ad, sc, mode);
  ret = synth_run(mode, expert, 1, sc, mcon, ncon, p, NULL, &ad, 200, 0, NULL,
                  info);
  CHECK(ret >= 1, "%s %s, %s: returned %d, expected a normal run",
        mode_name[mode], expert ? "expert" : "simple", what, ret);
  if (ret < 1) goto done;
  CHECK(info[1] < 1e-12 * sc->nvis, "%s %s, %s: final error %g not tiny",
        mode_name[mode], expert ? "expert" : "simple", what, info[1]);
  if (still_pt >= 0) {
    size_t off = (mode == SYNTH_MOTSTR ? 6 * (size_t)sc->m : 0) + 3 * (size_t)still_pt;
    CHECK(memcmp(p + off, p0 + off, 3 * sizeof(double)) == 0,
          "%s %s, %s: the unobserved point %d moved", mode_name[mode],
          expert ? "expert" : "simple", what, still_pt);
    memcpy(pt + off, p0 + off, 3 * sizeof(double));
  }
  if (still_cam >= 0) {
    size_t off = 6 * (size_t)still_cam;
    CHECK(memcmp(p + off, p0 + off, 6 * sizeof(double)) == 0,
          "%s %s, %s: the camera %d that sees nothing moved",
          mode_name[mode], expert ? "expert" : "simple", what, still_cam);
    memcpy(pt + off, p0 + off, 6 * sizeof(double));
  }
  for (k = 0; k < plen; k++)
    if (!(fabs(p[k]) < 1e100)) break;
  CHECK(k == plen, "%s %s, %s: non-finite parameter %d", mode_name[mode],
        expert ? "expert" : "simple", what, (int)k);
  if (truth)
    CHECK(synth_dist(p, pt, plen) <= 1e-8 * synth_norm(pt, plen),
          "%s %s, %s: parameters not recovered (%g relative)",
          mode_name[mode], expert ? "expert" : "simple", what,
          synth_dist(p, pt, plen) / synth_norm(pt, plen));
done:
  free(p);
  free(p0);
  free(pt);
}

typedef struct {
  const synth_scene *sc;
  int mode, expert, mcon, ncon, still_pt, still_cam;
  const char *what;
} edge_case;

static void edge_fn(void *arg)
{
  const edge_case *e = arg;
  expect_ok(e->sc, e->mode, e->expert, e->mcon, e->ncon, e->still_pt,
            e->still_cam, 1, e->what);
}

/* each case in a child process: an exit() in the library must not hide
   the other cases */
static void edge(const synth_scene *sc, int mode, int expert, int mcon,
                 int ncon, int still_pt, int still_cam, const char *what)
{
  edge_case e;
  char tag[160];
  e.sc = sc;
  e.mode = mode;
  e.expert = expert;
  e.mcon = mcon;
  e.ncon = ncon;
  e.still_pt = still_pt;
  e.still_cam = still_cam;
  e.what = what;
  sprintf(tag, "%s %s, %s", mode_name[mode], expert ? "expert" : "simple",
          what);
  synth_isolated(tag, edge_fn, &e);
}

static void valid_edges(void)
{
  synth_params sp;
  synth_scene sc;
  int expert;
  synth_default_params(&sp, 25, 5, 8080ULL);
  sp.min_pts = 8;
  if (synth_make_scene(&sc, &sp) != 0) {
    CHECK(0, "cannot make the edge scene");
    return;
  }
  for (expert = 1; expert >= 0; expert--) {
    /* every camera fixed (structure only through motstr) */
    edge(&sc, SYNTH_MOTSTR, expert, sc.m, 0, -1, -1, "mcon = m");
    /* every point fixed (motion only through motstr) */
    edge(&sc, SYNTH_MOTSTR, expert, 0, sc.n, -1, -1, "ncon = n");
  }
  /* a point listed but seen by no camera */
  drop_views(&sc, 7, -1);
  for (expert = 1; expert >= 0; expert--) {
    edge(&sc, SYNTH_MOTSTR, expert, 2, 0, 7, -1, "point 7 unseen");
    edge(&sc, SYNTH_STR, expert, 0, 0, 7, -1, "point 7 unseen");
    edge(&sc, SYNTH_MOT, expert, 0, 0, -1, -1, "point 7 unseen");
  }
  /* a camera that sees no point */
  drop_views(&sc, -1, 3);
  for (expert = 1; expert >= 0; expert--) {
    edge(&sc, SYNTH_MOTSTR, expert, 2, 0, 7, 3, "point 7 and camera 3 unseen");
    edge(&sc, SYNTH_MOT, expert, 0, 0, -1, 3, "camera 3 unseen");
    edge(&sc, SYNTH_STR, expert, 0, 0, 7, -1, "camera 3 unseen");
  }
  synth_free_scene(&sc);
}

/* opts == NULL and info == NULL: the defaults */
static void null_opts_info(const synth_scene *sc)
{
  static const double defopts[SBA_OPTSSZ] = {SBA_INIT_MU, SBA_STOP_THRESH,
                                             SBA_STOP_THRESH, SBA_STOP_THRESH,
                                             0.0};
  size_t plen = synth_plen(sc, SYNTH_MOTSTR);
  double *p1 = malloc(plen * sizeof(double)), *p2 = malloc(plen * sizeof(double));
  double *pt = malloc(plen * sizeof(double)), info[SBA_INFOSZ];
  int expert, r1, r2;
  synth_adata ad;
  if (!p1 || !p2 || !pt) {
    CHECK(0, "out of memory in the test");
    goto done;
  }
  synth_pvec(sc, SYNTH_MOTSTR, sc->ptrue, pt);
  for (expert = 1; expert >= 0; expert--) {
    synth_start(sc, SYNTH_MOTSTR, 2, 0, 1, p1);
    memcpy(p2, p1, plen * sizeof(double));
    synth_adata_init(&ad, sc, SYNTH_MOTSTR);
    r1 = synth_run(SYNTH_MOTSTR, expert, 1, sc, 2, 0, p1, sc->covx, &ad, 200,
                   0, NULL, NULL);
    r2 = synth_run(SYNTH_MOTSTR, expert, 1, sc, 2, 0, p2, sc->covx, &ad, 200,
                   0, defopts, info);
    CHECK(r1 >= 1, "%s: opts = info = NULL returned %d",
          expert ? "expert" : "simple", r1);
    CHECK(r1 == r2, "%s: opts NULL: %d iterations, the documented defaults: %d",
          expert ? "expert" : "simple", r1, r2);
    CHECK(memcmp(p1, p2, plen * sizeof(double)) == 0,
          "%s: opts = NULL differs from the documented defaults",
          expert ? "expert" : "simple");
    CHECK(synth_dist(p1, pt, plen) <= 1e-8 * synth_norm(pt, plen),
          "%s: opts = info = NULL did not converge to the truth",
          expert ? "expert" : "simple");
  }
done:
  free(p1);
  free(p2);
  free(pt);
}

/* NaN / Inf from the projections */
static void nan_case(const synth_scene *sc, int mode, int expert, int inf,
                     int stage)
{
  size_t plen = synth_plen(sc, mode);
  double *p0 = malloc(plen * sizeof(double)), *p1 = malloc(plen * sizeof(double));
  double *p = malloc(plen * sizeof(double));
  double info[SBA_INFOSZ], opts[SBA_OPTSSZ] = {1e-3, 0, 0, 0, 0};
  const double *expect;
  synth_adata ad;
  int ret, mcon = mode == SYNTH_MOTSTR ? 1 : 0;
  char tag[128];
  sprintf(tag, "%s %s %s %s", mode_name[mode], expert ? "expert" : "simple",
          inf ? "Inf" : "NaN",
          stage == 0 ? "at the start"
                     : stage == 1 ? "at the first trial" : "after one step");
  if (!p0 || !p1 || !p) {
    CHECK(0, "out of memory in the test");
    goto done;
  }
  synth_start(sc, mode, mcon, 0, 1, p0);
  expect = p0;
  synth_adata_init(&ad, sc, mode);
  if (stage == 2) { /* p1: the estimate after one clean iteration */
    memcpy(p1, p0, plen * sizeof(double));
    ret = synth_run(mode, expert, 1, sc, mcon, 0, p1, NULL, &ad, 1, 0, opts,
                    info);
    if (ret != 1 || info[9] != synth_systems_per_solve(sc, mode, mcon, 0)) {
      CHECK(0, "%s: test setup: the clean first step was not accepted "
            "(ret %d, info[9] %g)", tag, ret, info[9]);
      goto done;
    }
    expect = p1;
  }
  memcpy(p, p0, plen * sizeof(double));
  synth_adata_init(&ad, sc, mode);
  ad.use_inf = inf;
  ad.nan_mode = stage == 0 ? 1 : 2;
  ad.good[0] = p0;
  ad.good[1] = p1;
  ad.ngood = stage == 2 ? 2 : 1;
  info[6] = -1;
  ret = synth_run(mode, expert, 1, sc, mcon, 0, p, NULL, &ad, 50, 0, opts,
                  info);
  CHECK(ret != SBA_ERROR || stage == 0, "%s: returned SBA_ERROR", tag);
  CHECK(info[6] == 7.0, "%s: stop reason info[6] = %g, expected 7 (ret %d)",
        tag, info[6], ret);
  CHECK(memcmp(p, expect, plen * sizeof(double)) == 0,
        "%s: p is not the last good estimate (%g from it)", tag,
        synth_dist(p, expect, plen));
  if (stage == 2 && ret >= 0)
    CHECK(info[1] < info[0], "%s: info[1] = %g is not the error of the "
          "accepted estimate (initial %g)", tag, info[1], info[0]);
done:
  free(p0);
  free(p1);
  free(p);
}

int main(void)
{
  synth_params sp;
  synth_scene sc;
  int mode, expert, stage;
  synth_begin("test_bad_input");
  CHECK(synth_selftest() == 0, "camera model self-test failed");
  synth_default_params(&sp, 20, 4, 31337ULL);
  sp.with_cov = 1;
  sp.min_pts = 8;
  if (synth_make_scene(&sc, &sp) != 0) {
    printf("test_bad_input: cannot make the scene\n");
    return 1;
  }
  g_badcov = malloc((size_t)sc.nvis * 4 * sizeof(double));
  g_badx = malloc((size_t)sc.nvis * 2 * sizeof(double));
  g_badp = malloc(synth_plen(&sc, SYNTH_MOTSTR) * sizeof(double));
  if (!g_badcov || !g_badx || !g_badp) return 1;
  bad_inputs(&sc);
  underdetermined();
  valid_edges();
  null_opts_info(&sc);
  for (mode = 0; mode < 3; mode++)
    for (expert = 1; expert >= 0; expert--)
      for (stage = 0; stage < 3; stage++)
        nan_case(&sc, mode, expert, 0, stage);
  nan_case(&sc, SYNTH_MOTSTR, 1, 1, 0);
  nan_case(&sc, SYNTH_MOTSTR, 1, 1, 1);
  nan_case(&sc, SYNTH_MOT, 0, 1, 2);
  free(g_badcov);
  free(g_badx);
  free(g_badp);
  synth_free_scene(&sc);
  return synth_finish("test_bad_input");
}
