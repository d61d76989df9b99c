/*
 * test_lm_step_dense.c: one Levenberg-Marquardt step of the sparse (Schur
 * complement) engine equals the solution of the full augmented normal
 * equations (J^T W J + mu I) dp = J^T W e, built densely over the free
 * parameters and solved by an independent long double Cholesky
 * (synth_dense_lm_step), with mu = tau * max diag(J^T W J).
 *
 * For motstr, mot and str; expert and simple drivers; with and without
 * covariances; with and without fixed cameras / points.  The scene is made
 * so that the fixed camera 0 and the fixed first points have the largest
 * diagonal entries: an engine taking the maximum over all parameters (not
 * just the free ones) gets a different mu and fails.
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

static double rel(double a, double b)
{
  double d = fabs(a - b), s = fabs(b) > 1e-300 ? fabs(b) : 1e-300;
  return d / s;
}

static void one_case(const synth_scene *sc, int mode, int expert, int cov,
                     int mcon, int ncon, double tau)
{
  size_t plen = synth_plen(sc, mode), k;
  double *p0 = malloc(plen * sizeof(double));
  double *p1 = malloc(plen * sizeof(double));
  double *p = malloc(plen * sizeof(double));
  double err0, dp2, mu, err1, info[SBA_INFOSZ], opts[SBA_OPTSSZ], d, dstep;
  double *covx = cov ? sc->covx : NULL;
  synth_adata ad;
  int ret, fixed_ok = 1;
  char tag[160];

  sprintf(tag, "%s %s cov=%d mcon=%d ncon=%d tau=%g", mode_name[mode],
          expert ? "expert" : "simple", cov, mcon, ncon, tau);
  if (!p0 || !p1 || !p) {
    CHECK(0, "%s: out of memory in the test", tag);
    goto done;
  }
  synth_adata_init(&ad, sc, mode);
  ad.check_idx = 1;
  synth_start(sc, mode, mcon, ncon, 0, p0);
  if (synth_dense_lm_step(sc, mode, mcon, ncon, covx, &ad, p0, tau, 0, p1,
                          &err0, &dp2, &mu) != 0) {
    CHECK(0, "%s: test setup: dense system not positive definite", tag);
    goto done;
  }
  err1 = synth_weighted_error(sc, mode, p1, covx, &ad);
  CHECK(err1 < err0, "%s: test setup wrong: the dense step does not reduce "
        "the error (%g -> %g), the engine would reject it", tag, err0, err1);

  memcpy(p, p0, plen * sizeof(double));
  opts[0] = tau;
  opts[1] = opts[2] = opts[3] = opts[4] = 0.0;
  for (k = 0; k < SBA_INFOSZ; k++) info[k] = -12345.0;
  ret = synth_run(mode, expert, 1, sc, mcon, ncon, p, covx, &ad, 1, 0, opts,
                  info);
  CHECK(ret == 1, "%s: itmax=1 returned %d, expected 1", tag, ret);
  if (ret == SBA_ERROR) goto done;
  CHECK(info[5] == 1.0, "%s: info[5] (iterations) = %g, expected 1", tag,
        info[5]);
  CHECK(info[6] == 3.0, "%s: info[6] (stop reason) = %g, expected 3 "
        "(itmax reached)", tag, info[6]);
  if (info[9] != synth_systems_per_solve(sc, mode, mcon, ncon)) {
    CHECK(0, "%s: info[9] (linear systems) = %g, expected one solve: the engine "
          "rejected its first step although the independent dense step "
          "reduces the error from %.17g to %.17g", tag, info[9], err0, err1);
    goto done;
  }
  CHECK(rel(info[0], err0) < 1e-10, "%s: info[0] = %.17g, independent "
        "e^T W e = %.17g (rel %g)", tag, info[0], err0, rel(info[0], err0));
  d = synth_dist(p, p1, plen);
  dstep = synth_dist(p1, p0, plen);
  CHECK(d <= 1e-9 * dstep, "%s: p after one step differs from the dense "
        "solution: ||p - p1|| / ||p1 - p0|| = %g (||dp|| = %g, mu = %g)",
        tag, d / dstep, dstep, mu);
  CHECK(rel(info[3], dp2) < 1e-8, "%s: info[3] = %.17g, independent "
        "||dp||^2 = %.17g", tag, info[3], dp2);
  err1 = synth_weighted_error(sc, mode, p, covx, &ad);
  CHECK(rel(info[1], err1) < 1e-9, "%s: info[1] = %.17g, independent error "
        "at the returned p = %.17g", tag, info[1], err1);
  CHECK(info[7] >= 2.0, "%s: info[7] (function evaluations) = %g < 2", tag,
        info[7]);
  /* fixed parameters are returned unchanged, bit for bit */
  if (mode != SYNTH_STR)
    for (k = 0; k < (size_t)mcon * 6; k++)
      if (p[k] != p0[k]) fixed_ok = 0;
  if (mode != SYNTH_MOT) {
    size_t off = mode == SYNTH_MOTSTR ? 6 * (size_t)sc->m : 0;
    for (k = off; k < off + (size_t)ncon * 3; k++)
      if (p[k] != p0[k]) fixed_ok = 0;
  }
  CHECK(fixed_ok, "%s: a fixed camera or point was modified", tag);
  if (expert)
    CHECK(ad.idx_errors == 0, "%s: the idxij handed to the callbacks does "
          "not match vmask (%d discrepancies)", tag, ad.idx_errors);
done:
  free(p0);
  free(p1);
  free(p);
}

int main(void)
{
  synth_params sp;
  synth_scene sc;
  static const double taus[] = {1e-3, 1e-1};
  int t, cov, expert;

  synth_begin("test_lm_step_dense");
  CHECK(synth_selftest() == 0, "camera model self-test failed");
  synth_default_params(&sp, 30, 5, 20260001ULL);
  sp.cam0_all = 1;
  sp.npts_all = 5;
  sp.with_cov = 1;
  sp.rot_pert = 2e-3;
  sp.tr_pert = 1e-2;
  sp.pt_pert = 1e-2;
  if (synth_make_scene(&sc, &sp) != 0) {
    printf("test_lm_step_dense: cannot make the scene\n");
    return 1;
  }
  for (t = 0; t < 2; t++)
    for (cov = 0; cov < 2; cov++)
      for (expert = 1; expert >= 0; expert--) {
        one_case(&sc, SYNTH_MOTSTR, expert, cov, 0, 0, taus[t]);
        one_case(&sc, SYNTH_MOTSTR, expert, cov, 1, 3, taus[t]);
        one_case(&sc, SYNTH_MOTSTR, expert, cov, 2, 0, taus[t]);
        one_case(&sc, SYNTH_MOT, expert, cov, 0, 0, taus[t]);
        one_case(&sc, SYNTH_MOT, expert, cov, 2, 0, taus[t]);
        one_case(&sc, SYNTH_STR, expert, cov, 0, 0, taus[t]);
        one_case(&sc, SYNTH_STR, expert, cov, 0, 4, taus[t]);
      }
  synth_free_scene(&sc);

  /* a noisy scene (nonzero residual at the optimum) and more cameras */
  synth_default_params(&sp, 25, 7, 777ULL);
  sp.with_cov = 1;
  sp.noise = 0.5;
  sp.rot_pert = 3e-3;
  sp.tr_pert = 2e-2;
  sp.pt_pert = 2e-2;
  if (synth_make_scene(&sc, &sp) != 0) {
    printf("test_lm_step_dense: cannot make the second scene\n");
    return 1;
  }
  for (cov = 0; cov < 2; cov++) {
    one_case(&sc, SYNTH_MOTSTR, 1, cov, 1, 2, 1e-3);
    one_case(&sc, SYNTH_MOT, 1, cov, 1, 0, 1e-2);
    one_case(&sc, SYNTH_STR, 1, cov, 0, 1, 1e-2);
  }
  synth_free_scene(&sc);
  return synth_finish("test_lm_step_dense");
}
