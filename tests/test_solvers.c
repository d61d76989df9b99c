/*
 * test_solvers.c: the three ways of solving the reduced camera system
 * (sba_ext.h: dense Cholesky, envelope Cholesky, PCG on the implicit
 * Schur complement, CHOLMOD's sparse Cholesky) give the same LM step, each to its tolerance, and the
 * same minimum; the step also equals the dense augmented normal equations
 * solved independently (synth_dense_lm_step, long double).
 */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "sba_ext.h"
#include "synth_scene.h"

#ifdef _OPENMP
#include <omp.h>
#endif

static int run(const synth_scene *sc, synth_adata *ad, int solver,
               int itmax, double eta, const double *p0, double *p,
               struct sba_result *r, int fixfirst)
{
  struct sba_problem pr;
  struct sba_options o;
  char *cf = calloc((size_t)sc->m, 1);
  int ret;
  memset(&pr, 0, sizeof pr);
  pr.n = sc->n, pr.m = sc->m, pr.cnp = 6, pr.pnp = 3, pr.mnp = 2;
  pr.vmask = sc->vmask, pr.x = sc->x;
  pr.func = synth_func_motstr, pr.fjac = synth_fjac_motstr, pr.adata = ad;
  sba_options_default(&o);
  o.linear_solver = solver;
  o.itmax = itmax;
  o.eps1 = o.eps2 = o.eps3 = 0.0;
  o.pcg_eta = eta;
  o.pcg_maxit = 1000;
  if (fixfirst) {
    cf[0] = 1;
    o.cam_fixed = cf;
  }
  memcpy(p, p0, synth_plen(sc, SYNTH_MOTSTR) * sizeof(double));
  ret = sba_ext_levmar(&pr, p, &o, r);
  free(cf);
  return ret;
}

int main(void)
{
  synth_scene sc;
  synth_params sp;
  synth_adata ad;
  struct sba_result r[4];
  double *p0, *p[4], *pd, err0, dp2, mu, stepn;
  size_t len;
  int s, ok;
  const int solvers[4] = {SBA_SOLVER_DENSE, SBA_SOLVER_SPARSE,
                          SBA_SOLVER_PCG, SBA_SOLVER_CHOLMOD};
  const char *names[4] = {"dense", "sparse", "pcg", "cholmod"};

  synth_begin("test_solvers");
  synth_default_params(&sp, 80, 12, 21);
  sp.vis_prob = 0.4; /* a sparse pattern of S */
  sp.noise = 0.3;
  if (synth_make_scene(&sc, &sp)) return 1;
  synth_adata_init(&ad, &sc, SYNTH_MOTSTR);
  len = synth_plen(&sc, SYNTH_MOTSTR);
  p0 = malloc(len * sizeof(double));
  pd = malloc(len * sizeof(double));
  for (s = 0; s < 4; ++s) p[s] = malloc(len * sizeof(double));
  synth_start(&sc, SYNTH_MOTSTR, 1, 0, 1, p0);

  /* one step, first camera fixed (mcon = 1 in the dense reference) */
  ok = synth_dense_lm_step(&sc, SYNTH_MOTSTR, 1, 0, NULL, &ad, p0, 1e-3, 0,
                           pd, &err0, &dp2, &mu);
  CHECK(ok == 0, "dense reference step failed");
  stepn = synth_dist(pd, p0, len);
  for (s = 0; s < 4; ++s) {
    int ret = run(&sc, &ad, solvers[s], 1, 1e-13, p0, p[s], &r[s], 1);
    double d = synth_dist(p[s], pd, len) / stepn;
    CHECK(ret == 1 && r[s].info[9] == 1,
          "%s: one step expected, got %d iterations, %g systems", names[s],
          ret, r[s].info[9]);
    /* CHOLMOD is optional at build time: SPARSE stands in without it */
    CHECK(r[s].linear_solver == solvers[s] ||
              (solvers[s] == SBA_SOLVER_CHOLMOD &&
               r[s].linear_solver == SBA_SOLVER_SPARSE),
          "%s: solver %d used", names[s], r[s].linear_solver);
    if (solvers[s] == SBA_SOLVER_CHOLMOD)
      printf("test_solvers: cholmod %s\n",
             r[s].linear_solver == SBA_SOLVER_CHOLMOD
                 ? "built in"
                 : "not built in: the envelope Cholesky stood in");
    CHECK(d <= (s == 2 ? 1e-7 : 1e-9),
          "%s: step differs from the dense normal equations by %.3g "
          "relative", names[s], d);
    printf("test_solvers: %s step vs independent dense solve: %.2e relative\n",
           names[s], d);
  }
  CHECK(r[2].cg_iterations > 0, "pcg: no CG iteration counted");

  /* full runs reach the same minimum (PCG with its forcing sequence) */
  for (s = 0; s < 4; ++s) run(&sc, &ad, solvers[s], 100, 0.1, p0, p[s], &r[s], 1);
  for (s = 1; s < 4; ++s)
    CHECK(fabs(r[s].final_error - r[0].final_error) <=
              1e-7 * r[0].final_error,
          "%s: minimum %.12g vs dense %.12g", names[s], r[s].final_error,
          r[0].final_error);
  printf("test_solvers: minimum dense %.10g (%d it), sparse %.10g (%d it), "
         "pcg %.10g (%d it, %ld CG iterations)\n",
         r[0].final_error, r[0].iterations, r[1].final_error,
         r[1].iterations, r[2].final_error, r[2].iterations,
         r[2].cg_iterations);

#ifdef _OPENMP
  /* the results do not depend on the number of threads, bit for bit */
  for (s = 0; s < 4; ++s) {
    double *p1 = malloc(len * sizeof(double));
    struct sba_result r1, r2;
    omp_set_num_threads(1);
    run(&sc, &ad, solvers[s], 100, 0.1, p0, p1, &r1, 1);
    omp_set_num_threads(2);
    run(&sc, &ad, solvers[s], 100, 0.1, p0, p[s], &r2, 1);
    CHECK(memcmp(p1, p[s], len * sizeof(double)) == 0 &&
              memcmp(r1.info, r2.info, sizeof r1.info) == 0,
          "%s: 1 and 2 threads give different results", names[s]);
    free(p1);
  }
#endif

  /* free gauge (nothing fixed): PCG still solves the damped system */
  run(&sc, &ad, SBA_SOLVER_PCG, 100, 0.1, sc.pstart, p[2], &r[2], 0);
  run(&sc, &ad, SBA_SOLVER_DENSE, 100, 0.1, sc.pstart, p[0], &r[0], 0);
  CHECK(fabs(r[2].final_error - r[0].final_error) <= 1e-6 * r[0].final_error,
        "free gauge: pcg %.12g vs dense %.12g", r[2].final_error,
        r[0].final_error);

  free(p0);
  free(pd);
  for (s = 0; s < 4; ++s) free(p[s]);
  synth_free_scene(&sc);
  return synth_finish("test_solvers");
}
