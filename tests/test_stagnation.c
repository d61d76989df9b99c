/*
 * test_stagnation.c: the extended interface's default stagnation stop
 * (sba_options.stall_tol, reasons 9 and 10; lm.c, stalled()) against
 * independent computations, on three synthetic scenes:
 * - degenerate: every camera has the same centre, so the depths of the
 *   points along their rays are determined only by the noise (Triggs et
 *   al. section 9, gauge and weakly observable parameters).  With the
 *   defaults the adjustment stops with SBA_STOP_NULL_SPACE within 100 of
 *   the 150 iterations it otherwise takes, within 0.1% of the cost those
 *   reach; at least half of the steps of the last window lie in the null
 *   space of J by the test's own Jacobian (||J dp||^2 <= 1e-3 dp^T D dp,
 *   dp^T D dp >= cost / 10); the compatible driver keeps sba 1.6's tests
 *   and runs to itmax on it.
 * - slow but steady: the same kind of scene with 6 cameras, whose cost
 *   falls by 27% over some 500 iterations, 0.3% to 0.01% a step: the
 *   default lets it run past the 150 iterations that leave it 0.2% above
 *   its minimum, and stops within 0.1% of that minimum (found by a run
 *   without the stop, and a minimum: no dense long-double LM step of the
 *   test's own, synth_dense_lm_step, lowers its cost by 1e-8).
 * - well posed: the default stops where the compatible driver does, at
 *   the minimum (the test's dense gradient vanishes there), from a start
 *   far enough for many iterations; with exact measurements the cost goes
 *   to zero.
 */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "sba_ext.h"
#include "synth_scene.h"

/* the steps taken: p before each accepted step, and the costs */
struct steps {
  const synth_scene *sc;
  size_t len;
  double *prev;   /* p before the latest accepted step */
  int n;          /* accepted steps seen */
  int nnull[16];  /* a ring: 1 if the step lay in J's null space */
  double first_cost;
};

/* ||J dp||^2 and dp^T diag(J^T J) dp at p0, dp = p1 - p0, from the
   scene's analytic blocks (synth_projac), independently of the library */
static void step_in_j(const synth_scene *sc, const double *p0,
                      const double *p1, double *jdp2, double *ddp2)
{
  int k, r, c;
  *jdp2 = *ddp2 = 0.0;
  for (k = 0; k < sc->nvis; ++k) {
    const int i = sc->meas_i[k], j = sc->meas_j[k];
    const double *a0 = p0 + 6 * j, *b0 = p0 + 6 * sc->m + 3 * i;
    const double *a1 = p1 + 6 * j, *b1 = p1 + 6 * sc->m + 3 * i;
    double A[12], B[6];
    synth_projac(a0, b0, A, B);
    for (r = 0; r < 2; ++r) {
      double v = 0.0, t;
      for (c = 0; c < 6; ++c) {
        t = A[r * 6 + c] * (a1[c] - a0[c]);
        v += t, *ddp2 += t * t;
      }
      for (c = 0; c < 3; ++c) {
        t = B[r * 3 + c] * (b1[c] - b0[c]);
        v += t, *ddp2 += t * t;
      }
      *jdp2 += v * v;
    }
  }
}

static int record(const struct sba_iteration *it, void *data)
{
  struct steps *s = data;
  if (it->iteration == 0) s->first_cost = it->error;
  if (it->iteration > 0 && it->accepted) {
    double j2, d2;
    step_in_j(s->sc, s->prev, it->p, &j2, &d2);
    s->nnull[s->n % 16] = d2 >= 0.1 * it->error && j2 <= 1e-3 * d2;
    ++s->n;
  }
  if (it->iteration == 0 || it->accepted)
    memcpy(s->prev, it->p, s->len * sizeof(double));
  return 0;
}

static void scene(synth_scene *sc, int n, int m, int one_centre, double vis,
                  double noise, double pert)
{
  synth_params sp;
  synth_default_params(&sp, n, m, 7);
  sp.one_centre = one_centre;
  if (one_centre) sp.arc = 0.4; /* the points stay in front */
  sp.vis_prob = vis;
  sp.noise = noise;
  sp.rot_pert *= pert, sp.tr_pert *= pert, sp.pt_pert *= pert;
  if (synth_make_scene(sc, &sp)) {
    printf("test_stagnation: cannot make the scene\n");
    exit(1);
  }
}

/* sba_ext_levmar from the scene's start with o (callback set here) */
static int run(const synth_scene *sc, synth_adata *ad, struct sba_options *o,
               struct steps *s, double *p, struct sba_result *r)
{
  struct sba_problem pr;
  memset(&pr, 0, sizeof pr);
  pr.n = sc->n, pr.m = sc->m;
  pr.cnp = SYNTH_CNP, pr.pnp = SYNTH_PNP, pr.mnp = SYNTH_MNP;
  pr.vmask = sc->vmask;
  pr.x = sc->x;
  pr.func = synth_func_motstr;
  pr.fjac = synth_fjac_motstr;
  pr.adata = ad;
  s->sc = sc, s->n = 0;
  o->callback = record, o->cbdata = s;
  memcpy(p, sc->pstart, s->len * sizeof(double));
  return sba_ext_levmar(&pr, p, o, r);
}

static void degenerate(void)
{
  synth_scene sc;
  synth_adata ad;
  struct sba_options o;
  struct sba_result r, r0;
  struct steps s;
  double *p, info[SBA_INFOSZ];
  const double opts[SBA_OPTSSZ] = {1e-3, 1e-12, 1e-12, 1e-12, 0.0};
  int ret, ret0, a, nnull = 0, damp;

  scene(&sc, 100, 20, 1, 0.6, 0.5, 1.0);
  synth_adata_init(&ad, &sc, SYNTH_MOTSTR);
  s.len = synth_plen(&sc, SYNTH_MOTSTR);
  p = malloc(s.len * sizeof(double));
  s.prev = malloc(s.len * sizeof(double));
  if (!p || !s.prev) exit(1);

  sba_options_default(&o);
  CHECK(o.stall_tol == 1e-4 && o.stall_window == 10,
        "defaults stall_tol %g, stall_window %d", o.stall_tol,
        o.stall_window);
  o.itmax = 150;
  o.stall_tol = 0.0;
  ret0 = run(&sc, &ad, &o, &s, p, &r0);
  for (damp = 0; damp < 2; ++damp) {
    sba_options_default(&o);
    o.itmax = 150;
    o.damping = damp ? SBA_DAMP_MARQUARDT : SBA_DAMP_ADDITIVE;
    ret = run(&sc, &ad, &o, &s, p, &r);
    for (nnull = 0, a = s.n - 10; a < s.n; ++a) nnull += s.nnull[a % 16];
    printf("degenerate scene (%s damping): %d iterations, reason %d, cost "
           "%.8g; without the stop %d iterations (reason %d), %.8g; %d of "
           "the last 10 steps in J's null space\n",
           damp ? "Marquardt" : "additive", ret, r.stop_reason,
           r.final_error, ret0, r0.stop_reason, r0.final_error, nnull);
    CHECK(r.stop_reason == SBA_STOP_NULL_SPACE && ret > 10 && ret <= 100,
          "degenerate (damping %d): reason %d after %d iterations, not the "
          "null-space stop within 100", damp, r.stop_reason, ret);
    CHECK(s.n >= 10 && 2 * nnull >= 10,
          "degenerate: only %d of the last 10 steps in the null space by the "
          "test's Jacobian", nnull);
    if (!damp)
      CHECK(ret0 == 150 && r.final_error <= 1.001 * r0.final_error,
            "degenerate: cost %.10g more than 0.1%% above %.10g (%d "
            "iterations without the stop)", r.final_error, r0.final_error,
            ret0);
  }

  /* the compatible driver: sba 1.6's tests only, to itmax as before */
  memcpy(p, sc.pstart, s.len * sizeof(double));
  ret = sba_motstr_levmar_x(sc.n, 0, sc.m, 0, sc.vmask, p, SYNTH_CNP,
                            SYNTH_PNP, sc.x, NULL, SYNTH_MNP,
                            synth_func_motstr, synth_fjac_motstr, &ad, 150, 0,
                            opts, info);
  CHECK(ret == 150 && info[6] == SBA_STOP_ITMAX &&
            info[1] == r0.final_error,
        "compatible driver on the degenerate scene: %d iterations, reason "
        "%g, cost %.10g (the extended one without the stop: %.10g)", ret,
        info[6], info[1], r0.final_error);
  free(p);
  free(s.prev);
  synth_free_scene(&sc);
}

static void slow_steady(void)
{
  synth_scene sc;
  synth_adata ad;
  struct sba_options o;
  struct sba_result r, rmin;
  struct steps s;
  double *p, *pmin, *p1, e0, e1 = 0.0, dp2, mu, tau;
  int ret, retmin;

  scene(&sc, 60, 6, 1, 0.6, 0.5, 1.0);
  synth_adata_init(&ad, &sc, SYNTH_MOTSTR);
  s.len = synth_plen(&sc, SYNTH_MOTSTR);
  p = malloc(s.len * sizeof(double));
  pmin = malloc(s.len * sizeof(double));
  p1 = malloc(s.len * sizeof(double));
  s.prev = malloc(s.len * sizeof(double));
  if (!p || !pmin || !p1 || !s.prev) exit(1);

  /* the minimum: without the stop, to convergence */
  sba_options_default(&o);
  o.stall_tol = 0.0;
  o.itmax = 3000;
  retmin = run(&sc, &ad, &o, &s, pmin, &rmin);
  /* a minimum: no dense long-double LM step from it lowers the cost by
     1e-8 of itself (0.1% is the claim below) */
  for (tau = 1e-9; tau < 1.0; tau *= 100.0) {
    CHECK(synth_dense_lm_step(&sc, SYNTH_MOTSTR, 0, 0, NULL, &ad, pmin, tau,
                              0, p1, &e0, &dp2, &mu) == 0,
          "the dense step failed");
    e1 = synth_weighted_error(&sc, SYNTH_MOTSTR, p1, NULL, &ad);
    CHECK(e1 >= e0 * (1.0 - 1e-8) && fabs(e0 - rmin.final_error) <=
              1e-9 * e0,
          "slow scene: a dense step (tau %g) from the minimum %.12g lowers "
          "the cost to %.12g", tau, e0, e1);
  }
  /* the cost at 150 iterations, the crawl not over */
  o.itmax = 150;
  run(&sc, &ad, &o, &s, p, &r);
  CHECK(retmin > 300 && r.final_error > 1.001 * rmin.final_error,
        "slow scene: the minimum %.10g after %d iterations; at 150 "
        "iterations %.10g", rmin.final_error, retmin, r.final_error);

  sba_options_default(&o);
  o.itmax = 3000;
  ret = run(&sc, &ad, &o, &s, p, &r);
  printf("slow but steady scene: %d iterations, reason %d, cost %.8g; the "
         "minimum %.8g after %d iterations\n", ret, r.stop_reason,
         r.final_error, rmin.final_error, retmin);
  CHECK(ret > 150 && ret < retmin &&
            r.final_error <= 1.001 * rmin.final_error,
        "slow scene: stopped after %d iterations (reason %d) at %.10g, more "
        "than 0.1%% above the minimum %.10g", ret, r.stop_reason,
        r.final_error, rmin.final_error);
  free(p);
  free(pmin);
  free(p1);
  free(s.prev);
  synth_free_scene(&sc);
}

static void well_posed(void)
{
  synth_scene sc;
  synth_adata ad;
  struct sba_options o;
  struct sba_result r;
  struct steps s;
  double *p, *q, info[SBA_INFOSZ], g0, g1;
  const double opts[SBA_OPTSSZ] = {1e-3, 1e-12, 1e-12, 1e-12, 0.0};
  int ret, retc, exact;

  for (exact = 0; exact < 2; ++exact) {
    scene(&sc, 200, 12, 0, 0.6, exact ? 0.0 : 0.5, 5.0);
    synth_adata_init(&ad, &sc, SYNTH_MOTSTR);
    s.len = synth_plen(&sc, SYNTH_MOTSTR);
    p = malloc(s.len * sizeof(double));
    q = malloc(s.len * sizeof(double));
    s.prev = malloc(s.len * sizeof(double));
    if (!p || !q || !s.prev) exit(1);
    sba_options_default(&o);
    o.itmax = 500;
    ret = run(&sc, &ad, &o, &s, p, &r);
    memcpy(q, sc.pstart, s.len * sizeof(double));
    retc = sba_motstr_levmar_x(sc.n, 0, sc.m, 0, sc.vmask, q, SYNTH_CNP,
                               SYNTH_PNP, sc.x, NULL, SYNTH_MNP,
                               synth_func_motstr, synth_fjac_motstr, &ad, 500,
                               0, opts, info);
    g0 = synth_grad_inf(&sc, SYNTH_MOTSTR, 0, 0, NULL, &ad, sc.pstart);
    g1 = synth_grad_inf(&sc, SYNTH_MOTSTR, 0, 0, NULL, &ad, p);
    printf("well-posed scene (%s): %d iterations, reason %d, cost %.10g "
           "from %.6g (compatible driver: %d, %.10g); gradient %g of %g\n",
           exact ? "exact measurements" : "noise 0.5 px", ret,
           r.stop_reason, r.final_error, r.initial_error, retc, info[1], g1,
           g0);
    CHECK(r.stop_reason != SBA_STOP_NULL_SPACE &&
              r.stop_reason != SBA_STOP_STAGNATION,
          "well posed: stopped for stagnation (reason %d)", r.stop_reason);
    CHECK(ret > 5 && g1 <= 1e-7 * g0,
          "well posed: %d iterations, gradient %g of %g at the stop", ret,
          g1, g0);
    if (exact)
      CHECK(r.final_error <= 1e-16 * r.initial_error,
            "exact measurements: cost %g of %g, not zero", r.final_error,
            r.initial_error);
    else
      CHECK(fabs(r.final_error - info[1]) <= 1e-9 * info[1],
            "well posed: %.12g, the compatible driver %.12g", r.final_error,
            info[1]);
    free(p);
    free(q);
    free(s.prev);
    synth_free_scene(&sc);
  }
}

int main(void)
{
  synth_begin("test_stagnation");
  degenerate();
  slow_steady();
  well_posed();
  return synth_finish("test_stagnation");
}
