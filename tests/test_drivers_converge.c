/*
 * test_drivers_converge.c: every driver converges, from a perturbed start
 * with exact projections, to a vanishing reprojection error and recovers
 * the true parameters where the problem determines them:
 *  - mot (points known) and str (cameras known): unique, compared to truth;
 *  - motstr with the first two cameras fixed at the truth (that fixes the
 *    similarity gauge, scale included): compared to truth;
 *  - motstr with mcon = 1 (scale free) or mcon = ncon = 0 (free gauge):
 *    only the reprojection error is checked.
 * The simple drivers must produce the same iterates as the expert ones
 * (same info[], same final p), and finite-difference Jacobians
 * (fjac / projac NULL) must reach the same minimum.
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

typedef struct {
  int ret;
  double info[SBA_INFOSZ];
  double *p;
} result;

/* runs one driver from the start and checks convergence; the result is
   kept in *res (res->p allocated) */
static void run_case(const synth_scene *sc, int mode, int expert,
                     int analytic, int cov, int mcon, int ncon,
                     int compare_truth, result *res)
{
  size_t plen = synth_plen(sc, mode), k;
  double *truth = malloc(plen * sizeof(double));
  double *p0 = malloc(plen * sizeof(double));
  double *covx = cov ? sc->covx : NULL;
  double err;
  synth_adata ad;
  char tag[160];
  int fixed_ok = 1;

  res->p = malloc(plen * sizeof(double));
  sprintf(tag, "%s %s %s cov=%d mcon=%d ncon=%d", mode_name[mode],
          expert ? "expert" : "simple", analytic ? "analytic" : "fd", cov,
          mcon, ncon);
  if (!truth || !p0 || !res->p) {
    CHECK(0, "%s: out of memory in the test", tag);
    res->ret = SBA_ERROR;
    goto done;
  }
  synth_pvec(sc, mode, sc->ptrue, truth);
  synth_start(sc, mode, mcon, ncon, 1, p0);
  memcpy(res->p, p0, plen * sizeof(double));
  synth_adata_init(&ad, sc, mode);
  ad.check_idx = expert;
  for (k = 0; k < SBA_INFOSZ; k++) res->info[k] = -1.0;
  res->ret = synth_run(mode, expert, analytic, sc, mcon, ncon, res->p, covx,
                       &ad, 300, 0, NULL, res->info);
  CHECK(res->ret >= 1, "%s: driver returned %d", tag, res->ret);
  if (res->ret < 1) goto done;
  CHECK(res->info[5] == res->ret, "%s: info[5] = %g but returned %d", tag,
        res->info[5], res->ret);
  CHECK(res->info[6] == 1 || res->info[6] == 2 || res->info[6] == 4 ||
            res->info[6] == 5,
        "%s: stopped for reason %g (expected a convergence criterion)", tag,
        res->info[6]);
  CHECK(res->info[0] > 1.0, "%s: initial error %g suspiciously small", tag,
        res->info[0]);
  CHECK(res->info[1] < 1e-12 * sc->nvis, "%s: final error %g not tiny "
        "(initial %g, %g iterations, stop %g)", tag, res->info[1],
        res->info[0], res->info[5], res->info[6]);
  err = synth_weighted_error(sc, mode, p0, covx, &ad);
  CHECK(fabs(res->info[0] - err) <= 1e-10 * err, "%s: info[0] = %.17g, "
        "independent initial error %.17g", tag, res->info[0], err);
  err = synth_weighted_error(sc, mode, res->p, covx, &ad);
  CHECK(fabs(res->info[1] - err) <= 1e-6 * err + 1e-18, "%s: info[1] = %g, "
        "independent error at the returned p %g", tag, res->info[1], err);
  if (compare_truth) {
    double d = synth_dist(res->p, truth, plen), nt = synth_norm(truth, plen);
    double tol = analytic ? 1e-8 : 1e-6;
    CHECK(d <= tol * nt, "%s: parameters not recovered: ||p - ptrue|| / "
          "||ptrue|| = %g (start %g)", tag, d / nt,
          synth_dist(p0, truth, plen) / nt);
  }
  if (mode != SYNTH_STR)
    for (k = 0; k < (size_t)mcon * 6; k++)
      if (res->p[k] != p0[k]) fixed_ok = 0;
  if (mode != SYNTH_MOT) {
    size_t off = mode == SYNTH_MOTSTR ? 6 * (size_t)sc->m : 0;
    for (k = off; k < off + (size_t)ncon * 3; k++)
      if (res->p[k] != p0[k]) fixed_ok = 0;
  }
  CHECK(fixed_ok, "%s: a fixed camera or point was modified", tag);
  if (expert)
    CHECK(ad.idx_errors == 0, "%s: idxij handed to the callbacks does not "
          "match vmask (%d discrepancies)", tag, ad.idx_errors);
  if (!analytic)
    CHECK(ad.njac == 0, "%s: NULL Jacobian but the Jacobian callback was "
          "called", tag);
  else
    CHECK(ad.njac > 0, "%s: the Jacobian callback was never called", tag);
done:
  free(truth);
  free(p0);
}

static double relerr(double a, double b)
{
  double s = fabs(a) > fabs(b) ? fabs(a) : fabs(b);
  return s > 0 ? fabs(a - b) / s : 0.0;
}

/* expert vs simple: the same iterates */
static void compare_same(const synth_scene *sc, int mode, const result *x,
                         const result *s, const char *what)
{
  size_t plen = synth_plen(sc, mode);
  int k;
  if (x->ret < 1 || s->ret < 1) return;
  CHECK(x->ret == s->ret, "%s %s: expert %d vs simple %d iterations",
        mode_name[mode], what, x->ret, s->ret);
  /* info[7], info[8] of the simple drivers: calls of the per-measurement
     callbacks, as sba 1.6 counts */
  for (k = 5; k < SBA_INFOSZ; k++)
    CHECK((k == 7 || k == 8 ? x->info[k] * sc->nvis : x->info[k]) ==
              s->info[k],
          "%s %s: info[%d] expert %g vs simple %g", mode_name[mode], what, k,
          x->info[k], s->info[k]);
  CHECK(relerr(x->info[0], s->info[0]) <= 1e-12, "%s %s: info[0] expert %.17g "
        "vs simple %.17g", mode_name[mode], what, x->info[0], s->info[0]);
  CHECK(fabs(x->info[1] - s->info[1]) <= 1e-12 * x->info[0],
        "%s %s: info[1] expert %.17g vs simple %.17g", mode_name[mode], what,
        x->info[1], s->info[1]);
  CHECK(synth_dist(x->p, s->p, plen) <= 1e-12 * synth_norm(x->p, plen),
        "%s %s: final p differs between expert and simple: %g relative",
        mode_name[mode], what,
        synth_dist(x->p, s->p, plen) / synth_norm(x->p, plen));
}

static void compare_fd(const synth_scene *sc, int mode, const result *an,
                       const result *fd, const char *what)
{
  size_t plen = synth_plen(sc, mode);
  double d;
  if (an->ret < 1 || fd->ret < 1) return;
  d = synth_dist(an->p, fd->p, plen) / synth_norm(an->p, plen);
  CHECK(d <= 1e-6, "%s %s: finite-difference minimum differs from the "
        "analytic one by %g relative", mode_name[mode], what, d);
}

/* all four flavours of one configuration */
static void family(const synth_scene *sc, int mode, int cov, int mcon,
                   int ncon, int compare_truth)
{
  result r[4]; /* expert analytic, simple analytic, expert fd, simple fd */
  char what[64];
  int k;
  run_case(sc, mode, 1, 1, cov, mcon, ncon, compare_truth, &r[0]);
  run_case(sc, mode, 0, 1, cov, mcon, ncon, compare_truth, &r[1]);
  run_case(sc, mode, 1, 0, cov, mcon, ncon, compare_truth, &r[2]);
  run_case(sc, mode, 0, 0, cov, mcon, ncon, compare_truth, &r[3]);
  sprintf(what, "cov=%d mcon=%d ncon=%d analytic", cov, mcon, ncon);
  compare_same(sc, mode, &r[0], &r[1], what);
  sprintf(what, "cov=%d mcon=%d ncon=%d fd", cov, mcon, ncon);
  compare_same(sc, mode, &r[2], &r[3], what);
  if (compare_truth) {
    sprintf(what, "cov=%d mcon=%d ncon=%d", cov, mcon, ncon);
    compare_fd(sc, mode, &r[0], &r[2], what);
  }
  for (k = 0; k < 4; k++) free(r[k].p);
}

/* the stopping criteria of opts[] and their reasons in info[6] */
static void stop_criteria(const synth_scene *sc, int expert)
{
  const int mode = SYNTH_MOTSTR, mcon = 2, ncon = 0;
  size_t plen = synth_plen(sc, mode);
  double *p0 = malloc(plen * sizeof(double)), *p = malloc(plen * sizeof(double));
  double *p1 = malloc(plen * sizeof(double)), *p2 = malloc(plen * sizeof(double));
  double opts[SBA_OPTSSZ], info[SBA_INFOSZ], i1[SBA_INFOSZ], i2[SBA_INFOSZ];
  double *covx = sc->covx, g;
  const char *tag = expert ? "stop criteria (expert)" : "stop criteria (simple)";
  synth_adata ad;
  int ret;
#define SETOPTS(a, b, c, d, e) \
  (opts[0] = (a), opts[1] = (b), opts[2] = (c), opts[3] = (d), opts[4] = (e))
  if (!p0 || !p || !p1 || !p2) {
    CHECK(0, "out of memory in the test");
    goto done;
  }
  synth_start(sc, mode, mcon, ncon, 1, p0);
  synth_adata_init(&ad, sc, mode);
  /* reference: one and two iterations with every test disabled */
  SETOPTS(1e-3, 0, 0, 0, 0);
  memcpy(p1, p0, plen * sizeof(double));
  ret = synth_run(mode, expert, 1, sc, mcon, ncon, p1, covx, &ad, 1, 0, opts, i1);
  CHECK(ret == 1 && i1[6] == 3, "%s: itmax = 1: returned %d, reason %g", tag,
        ret, i1[6]);
  memcpy(p2, p0, plen * sizeof(double));
  ret = synth_run(mode, expert, 1, sc, mcon, ncon, p2, covx, &ad, 2, 0, opts, i2);
  CHECK(ret == 2 && i2[6] == 3, "%s: itmax = 2: returned %d, reason %g", tag,
        ret, i2[6]);
  CHECK(i2[1] < i1[1] && i1[1] < i1[0], "%s: errors %g, %g, %g do not "
        "decrease", tag, i1[0], i1[1], i2[1]);
  /* info[2] is ||J^T W e||_inf at the returned p */
  g = synth_grad_inf(sc, mode, mcon, ncon, covx, &ad, p2);
  CHECK(fabs(i2[2] - g) <= 1e-6 * g, "%s: info[2] = %.17g, independent "
        "||J^T W e||_inf at the returned p = %.17g", tag, i2[2], g);

  /* eps1 huge: stop at once with reason 1, p untouched */
  SETOPTS(1e-3, 1e300, 0, 0, 0);
  memcpy(p, p0, plen * sizeof(double));
  ret = synth_run(mode, expert, 1, sc, mcon, ncon, p, covx, &ad, 50, 0, opts, info);
  CHECK(ret == 0 && info[6] == 1 && info[9] == 0 &&
            memcmp(p, p0, plen * sizeof(double)) == 0 && info[1] == info[0],
        "%s: eps1 = 1e300: returned %d, reason %g, %g linear systems", tag,
        ret, info[6], info[9]);
  /* eps3 huge: stop at once with reason 5 */
  SETOPTS(1e-3, 0, 0, 1e300, 0);
  memcpy(p, p0, plen * sizeof(double));
  ret = synth_run(mode, expert, 1, sc, mcon, ncon, p, covx, &ad, 50, 0, opts, info);
  CHECK(ret == 0 && info[6] == 5 && info[9] == 0 &&
            memcmp(p, p0, plen * sizeof(double)) == 0,
        "%s: eps3 = 1e300: returned %d, reason %g, %g linear systems", tag,
        ret, info[6], info[9]);
  /* eps2 huge: the first step is "too small": reason 2, p untouched */
  SETOPTS(1e-3, 0, 1e300, 0, 0);
  memcpy(p, p0, plen * sizeof(double));
  ret = synth_run(mode, expert, 1, sc, mcon, ncon, p, covx, &ad, 50, 0, opts, info);
  CHECK(ret >= 0 && ret <= 1 && info[6] == 2 && info[9] == 1 &&
            memcmp(p, p0, plen * sizeof(double)) == 0,
        "%s: eps2 = 1e300: returned %d, reason %g, %g linear systems", tag,
        ret, info[6], info[9]);
  /* eps4 close to 1: the first accepted step reduces ||e|| by less than
     that: reason 4 after exactly the first iteration */
  SETOPTS(1e-3, 0, 0, 0, 1.0 - 1e-9);
  memcpy(p, p0, plen * sizeof(double));
  ret = synth_run(mode, expert, 1, sc, mcon, ncon, p, covx, &ad, 50, 0, opts, info);
  CHECK(ret == 1 && info[6] == 4 && memcmp(p, p1, plen * sizeof(double)) == 0,
        "%s: eps4 = 1-1e-9: returned %d, reason %g, p %s the one-step p",
        tag, ret, info[6],
        memcmp(p, p1, plen * sizeof(double)) == 0 ? "equals" : "differs from");
  /* eps4 = 0.99 * the relative reduction of ||e|| of the second
     iteration, which is the smaller of the two: stops after 2 */
  {
    double r1 = (sqrt(i1[0]) - sqrt(i1[1])) / sqrt(i1[0]);
    double r2 = (sqrt(i1[1]) - sqrt(i2[1])) / sqrt(i1[1]);
    if (r2 < r1) {
      SETOPTS(1e-3, 0, 0, 0, 0.5 * (r1 + r2));
      memcpy(p, p0, plen * sizeof(double));
      ret = synth_run(mode, expert, 1, sc, mcon, ncon, p, covx, &ad, 50, 0,
                      opts, info);
      CHECK(ret == 2 && info[6] == 4 &&
                memcmp(p, p2, plen * sizeof(double)) == 0,
            "%s: eps4 between the relative reductions %g and %g: returned "
            "%d, reason %g", tag, r1, r2, ret, info[6]);
    }
  }
  /* eps3 just above the error after two iterations: reason 5 after 2 */
  SETOPTS(1e-3, 0, 0, sqrt(i2[1]) * (1 + 1e-9), 0);
  memcpy(p, p0, plen * sizeof(double));
  ret = synth_run(mode, expert, 1, sc, mcon, ncon, p, covx, &ad, 50, 0, opts, info);
  CHECK(ret == 2 && info[6] == 5 && memcmp(p, p2, plen * sizeof(double)) == 0,
        "%s: eps3 = ||e|| after 2 iterations: returned %d, reason %g", tag,
        ret, info[6]);
  /* eps3 just above the error after one iteration: reason 5 after 1 */
  SETOPTS(1e-3, 0, 0, sqrt(i1[1]) * (1 + 1e-9), 0);
  memcpy(p, p0, plen * sizeof(double));
  ret = synth_run(mode, expert, 1, sc, mcon, ncon, p, covx, &ad, 50, 0, opts, info);
  CHECK(ret == 1 && info[6] == 5 && memcmp(p, p1, plen * sizeof(double)) == 0,
        "%s: eps3 = ||e|| after 1 iteration (%g): returned %d, reason %g",
        tag, opts[3], ret, info[6]);
  /* eps1 just above the gradient after two iterations (and below the
     earlier ones): reason 1 after 2 */
  SETOPTS(1e-3, i2[2] * (1 + 1e-9), 0, 0, 0);
  if (i1[2] > opts[1] && synth_grad_inf(sc, mode, mcon, ncon, covx, &ad, p0) > opts[1]) {
    memcpy(p, p0, plen * sizeof(double));
    ret = synth_run(mode, expert, 1, sc, mcon, ncon, p, covx, &ad, 50, 0, opts,
                    info);
    CHECK(ret == 2 && info[6] == 1 && memcmp(p, p2, plen * sizeof(double)) == 0,
          "%s: eps1 = ||g|| after 2 iterations: returned %d, reason %g", tag,
          ret, info[6]);
  }
#undef SETOPTS
done:
  free(p0);
  free(p);
  free(p1);
  free(p2);
}

int main(void)
{
  synth_params sp;
  synth_scene sc;
  int cov;

  synth_begin("test_drivers_converge");
  CHECK(synth_selftest() == 0, "camera model self-test failed");
  synth_default_params(&sp, 40, 6, 4242ULL);
  sp.with_cov = 1;
  if (synth_make_scene(&sc, &sp) != 0) {
    printf("test_drivers_converge: cannot make the scene\n");
    return 1;
  }
  for (cov = 0; cov < 2; cov++) {
    family(&sc, SYNTH_MOT, cov, 0, 0, 1);
    family(&sc, SYNTH_MOT, cov, 1, 0, 1);
    family(&sc, SYNTH_STR, cov, 0, 0, 1);
    family(&sc, SYNTH_STR, cov, 0, 5, 1);
    family(&sc, SYNTH_MOTSTR, cov, 2, 0, 1);
    family(&sc, SYNTH_MOTSTR, cov, 2, 3, 1);
    family(&sc, SYNTH_MOTSTR, cov, 1, 0, 0);
    family(&sc, SYNTH_MOTSTR, cov, 0, 0, 0);
  }
  stop_criteria(&sc, 1);
  stop_criteria(&sc, 0);
  synth_free_scene(&sc);

  /* a larger, sparser scene: more cameras, fewer views per point */
  synth_default_params(&sp, 120, 12, 99ULL);
  sp.vis_prob = 0.3;
  sp.arc = 2.5;
  if (synth_make_scene(&sc, &sp) != 0) {
    printf("test_drivers_converge: cannot make the second scene\n");
    return 1;
  }
  family(&sc, SYNTH_MOTSTR, 0, 2, 0, 1);
  family(&sc, SYNTH_MOT, 0, 0, 0, 1);
  family(&sc, SYNTH_STR, 0, 0, 0, 1);
  synth_free_scene(&sc);
  return synth_finish("test_drivers_converge");
}
