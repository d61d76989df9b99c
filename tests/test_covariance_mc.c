/*
 * test_covariance_mc.c: the covariance predicted by sba_covariance() is
 * the covariance of the estimate, by Monte Carlo.  A synthetic scene (6
 * cameras, the first two held fixed, so the gauge is fixed; 40 points) is
 * measured TRIALS times with fresh Gaussian noise of known sigma (the
 * covariances given as sigma^2 I), each copy adjusted from the truth by
 * sba_ext_levmar; the sample covariance of the estimates is compared with
 * the predicted one at the truth, within its statistical tolerance:
 * - per block (cameras 2 and 5, points 0 and 23, a camera-point pair):
 *   the mean Mahalanobis distance d^2 = e^T C^-1 e of the errors e
 *   against the truth is chi^2(dim) on average, dim, with standard error
 *   sqrt(2 dim / TRIALS);
 * - each predicted variance within 4 standard errors (sqrt(2 / TRIALS))
 *   of the sample one;
 * - and with the a posteriori variance factor and no covariances given
 *   the blocks come out the same on average (sigma^2 estimated).
 * The noise is drawn from a fixed seed: the test is deterministic.
 *
 * Copyright (c) 2026 The sba developers.  BSD-2-Clause, see LICENSE.
 */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "sba_covariance.h"
#include "synth_scene.h"

#define TRIALS 400
#define SIGMA 0.5
#define CNP SYNTH_CNP
#define PNP SYNTH_PNP

static double gauss(synth_rng *r)
{
  double u = synth_uniform(r), v = synth_uniform(r);
  if (u < 1e-300) u = 1e-300;
  return sqrt(-2.0 * log(u)) * cos(6.283185307179586 * v);
}

/* the solution of the dim x dim SPD system C y = e (Cholesky, in place
   on a copy), and e^T y */
static double mahalanobis(const double *C, const double *e, int dim)
{
  double L[81], y[9], s = 0.0;
  int a, b, k;
  memcpy(L, C, (size_t)dim * dim * sizeof(double));
  for (a = 0; a < dim; ++a) {
    for (b = 0; b <= a; ++b) {
      double v = L[a * dim + b];
      for (k = 0; k < b; ++k) v -= L[a * dim + k] * L[b * dim + k];
      L[a * dim + b] = a == b ? sqrt(v) : v / L[b * dim + b];
    }
  }
  for (a = 0; a < dim; ++a) {
    double v = e[a];
    for (k = 0; k < a; ++k) v -= L[a * dim + k] * y[k];
    y[a] = v / L[a * dim + a];
    s += y[a] * y[a];
  }
  return s;
}

int main(void)
{
  synth_params sp;
  synth_scene sc;
  synth_adata ad;
  synth_rng rng;
  struct sba_problem pr;
  struct sba_options o;
  struct sba_cov_options co;
  struct sba_covariance cov, post;
  char camfix[6] = {1, 1, 0, 0, 0, 0};
  /* the parameter sets tested: start index and size in p, and (for the
     joint camera-point set) a second start */
  const int np = 6 * CNP + 40 * PNP;
  const int sets[5][3] = {{2 * CNP, CNP, -1},
                          {5 * CNP, CNP, -1},
                          {6 * CNP + 0 * PNP, PNP, -1},
                          {6 * CNP + 23 * PNP, PNP, -1},
                          {3 * CNP, CNP, 6 * CNP + 11 * PNP}};
  double *x, *covx, *p, *err, Cset[5][81], post_ratio = 0.0;
  int t, k, s, a, b, ret, bad = 0;

  synth_begin("test_covariance_mc");
  synth_default_params(&sp, 40, 6, 11);
  sp.noise = 0.0;
  if (synth_make_scene(&sc, &sp)) {
    printf("test_covariance_mc: cannot make the scene\n");
    return 1;
  }
  synth_adata_init(&ad, &sc, SYNTH_MOTSTR);
  x = malloc(2 * sc.nvis * sizeof(double));
  covx = malloc(4 * sc.nvis * sizeof(double));
  p = malloc(np * sizeof(double));
  err = malloc((size_t)TRIALS * np * sizeof(double));
  for (k = 0; k < sc.nvis; ++k) {
    covx[4 * k] = covx[4 * k + 3] = SIGMA * SIGMA;
    covx[4 * k + 1] = covx[4 * k + 2] = 0.0;
  }
  memset(&pr, 0, sizeof pr);
  pr.n = sc.n, pr.m = sc.m, pr.cnp = CNP, pr.pnp = PNP, pr.mnp = 2;
  pr.vmask = sc.vmask, pr.x = sc.x, pr.covx = covx;
  pr.func = synth_func_motstr, pr.fjac = synth_fjac_motstr, pr.adata = &ad;
  sba_options_default(&o);
  o.cam_fixed = camfix;
  o.itmax = 100;

  /* the prediction at the truth (noise-free measurements) */
  sba_cov_options_default(&co);
  co.cross_cam = (const int[]){3};
  co.cross_pt = (const int[]){11};
  co.ncross = 1;
  ret = sba_covariance(&pr, sc.ptrue, &o, &co, &cov);
  CHECK(ret == 0, "sba_covariance at the truth: %d", ret);
  if (ret) return synth_finish("test_covariance_mc");
  for (s = 0; s < 5; ++s) {
    const int d1 = sets[s][1], d = sets[s][2] < 0 ? d1 : d1 + PNP;
    const double *blk =
        s < 2 ? cov.camera_block + (sets[s][0] / CNP) * CNP * CNP
        : s < 4 ? cov.point_block + ((sets[s][0] - 6 * CNP) / PNP) * PNP * PNP
                : NULL;
    for (a = 0; a < d; ++a)
      for (b = 0; b < d; ++b) {
        double v;
        if (blk) {
          v = blk[a * d + b];
        } else if (a < CNP && b < CNP) {
          v = cov.camera_block[3 * CNP * CNP + a * CNP + b];
        } else if (a >= CNP && b >= CNP) {
          v = cov.point_block[11 * PNP * PNP + (a - CNP) * PNP + b - CNP];
        } else if (a < CNP) {
          v = cov.cross_block[a * PNP + b - CNP];
        } else {
          v = cov.cross_block[b * PNP + a - CNP];
        }
        Cset[s][a * d + b] = v;
      }
  }

  synth_rng_seed(&rng, 20261218ULL);
  for (t = 0; t < TRIALS && !bad; ++t) {
    for (k = 0; k < sc.nvis; ++k) {
      const int i = sc.meas_i[k], j = sc.meas_j[k];
      synth_proj(sc.ptrue + j * CNP, sc.ptrue + sc.m * CNP + i * PNP,
                 x + 2 * k);
      x[2 * k] += SIGMA * gauss(&rng);
      x[2 * k + 1] += SIGMA * gauss(&rng);
    }
    pr.x = x;
    memcpy(p, sc.ptrue, np * sizeof(double));
    ret = sba_ext_levmar(&pr, p, &o, NULL);
    if (ret < 0) bad = 1;
    for (k = 0; k < np; ++k) err[(size_t)t * np + k] = p[k] - sc.ptrue[k];
    if (t == 0) { /* with no covariances and sigma^2 estimated */
      struct sba_problem pr2 = pr;
      struct sba_cov_options co2;
      sba_cov_options_default(&co2);
      co2.variance_factor = 1;
      pr2.covx = NULL;
      ret = sba_covariance(&pr2, p, &o, &co2, &post);
      CHECK(ret == 0, "sba_covariance with the variance factor: %d", ret);
      if (ret == 0) {
        post_ratio = post.sigma2_post / (SIGMA * SIGMA);
        CHECK(fabs(post.sigma2 - post.sigma2_post) == 0.0,
              "variance_factor: the blocks do not carry sigma2_post");
      }
    }
  }
  CHECK(!bad, "an adjustment failed");
  /* sigma^2 estimated from one copy: chi^2(r) / r, r ~ 300 */
  CHECK(fabs(post_ratio - 1.0) < 4.0 * sqrt(2.0 / (double)post.redundancy),
        "a posteriori sigma^2 / true: %g (redundancy %ld)", post_ratio,
        post.redundancy);
  if (post.camera_block) { /* blocks scale with it exactly */
    const double r = post.camera_block[2 * CNP * CNP] /
                     cov.camera_block[2 * CNP * CNP];
    CHECK(r > 0.5 * post_ratio && r < 2.0 * post_ratio,
          "the a posteriori blocks: ratio %g against %g", r, post_ratio);
  }
  sba_covariance_free(&post);

  for (s = 0; s < 5; ++s) {
    const int d1 = sets[s][1], d = sets[s][2] < 0 ? d1 : d1 + PNP;
    double mean = 0.0, e[9], tol = 4.0 * sqrt(2.0 * d / TRIALS);
    for (t = 0; t < TRIALS; ++t) {
      const double *et = err + (size_t)t * np;
      for (a = 0; a < d1; ++a) e[a] = et[sets[s][0] + a];
      for (a = d1; a < d; ++a) e[a] = et[sets[s][2] + a - d1];
      mean += mahalanobis(Cset[s], e, d) / TRIALS;
    }
    CHECK(fabs(mean - d) < tol,
          "set %d: mean Mahalanobis distance %g, expected %d +- %g", s, mean,
          d, tol);
    for (a = 0; a < d; ++a) { /* each variance */
      const int q = a < d1 ? sets[s][0] + a : sets[s][2] + a - d1;
      double var = 0.0;
      for (t = 0; t < TRIALS; ++t)
        var += err[(size_t)t * np + q] * err[(size_t)t * np + q] / TRIALS;
      CHECK(fabs(var / Cset[s][a * d + a] - 1.0) < 4.0 * sqrt(2.0 / TRIALS),
            "set %d parameter %d: sample variance %g, predicted %g", s, a,
            var, Cset[s][a * d + a]);
    }
  }
  sba_covariance_free(&cov);
  free(x);
  free(covx);
  free(p);
  free(err);
  synth_free_scene(&sc);
  return synth_finish("test_covariance_mc");
}
