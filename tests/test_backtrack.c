/*
 * test_backtrack.c: sba_options.backtrack (lm.c) against independent
 * computations, on far starts of the synthetic scenes (300 points, 12
 * cameras, the start perturbed 45 times the default, 1 px noise):
 * - off (the default): sba_ext_levmar with stall_tol 0 takes exactly the
 *   steps of sba_motstr_levmar_x (every parameter equal);
 * - on: every backtracked step's predicted reduction equals
 *   2 a g^T dp - a^2 ||J dp||^2 computed here from the scene's analytic
 *   Jacobian at p (robust weights rho' included), and its actual gain
 *   F(p) - F(p + a dp) recomputed here, for the envelope, dense and PCG
 *   solvers, additive and Marquardt damping, no robust cost and Huber;
 *   backtracks happen; info[7] counts every func call;
 * - on: every scene the plain schedule brings to its minimum within 100
 *   iterations is brought there too (the cost within 1e-6), seeds 1..12
 *   (with a gain-ratio bar of 0 for the backtracked steps, seed 11
 *   crawled on at 3.6e6 where the plain schedule reached 1122).
 * This file started as the issue 15 review's reproducer.
 *
 * Copyright (c) 2026 The sba developers.  BSD-2-Clause, see LICENSE.
 */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "sba.h"
#include "sba_ext.h"
#include "synth_scene.h"

static const synth_scene *S;
static size_t LEN;
static double *calls[2], *pcur; /* the last two func inputs; p now */
static int robust, nbt, nbad, nfunc;
static const double rscale = 2.0;

static void func(double *p, struct sba_crsm *idx, int *rc, int *rs,
                 double *hx, void *ad)
{
  double *t = calls[0];
  calls[0] = calls[1], calls[1] = t;
  memcpy(calls[1], p, LEN * sizeof(double));
  ++nfunc;
  synth_func_motstr(p, idx, rc, rs, hx, ad);
}

static double wrho(double s, double *w) /* rho(s), w = rho'(s) */
{
  if (robust == SBA_ROBUST_HUBER && s > rscale * rscale) {
    *w = rscale / sqrt(s);
    return 2.0 * rscale * sqrt(s) - rscale * rscale;
  }
  *w = 1.0;
  return s;
}

/* F at p; with gtd: g^T d and ||J d||^2 (weighted by rho') at p */
static double model(const double *p, const double *d, double *gtd,
                    double *jd2)
{
  int k, r, c;
  double F = 0.0;
  if (gtd) *gtd = *jd2 = 0.0;
  for (k = 0; k < S->nvis; ++k) {
    const int i = S->meas_i[k], j = S->meas_j[k];
    const double *a = p + 6 * j, *b = p + 6 * S->m + 3 * i;
    double h[2], A[12], B[6], e[2], s, w;
    synth_proj(a, b, h);
    e[0] = S->x[2 * k] - h[0], e[1] = S->x[2 * k + 1] - h[1];
    s = e[0] * e[0] + e[1] * e[1];
    F += wrho(s, &w);
    if (!gtd) continue;
    synth_projac(a, b, A, B);
    for (r = 0; r < 2; ++r) {
      double v = 0.0;
      for (c = 0; c < 6; ++c) v += A[r * 6 + c] * d[6 * j + c];
      for (c = 0; c < 3; ++c) v += B[r * 3 + c] * d[6 * S->m + 3 * i + c];
      *gtd += w * e[r] * v, *jd2 += w * v * v;
    }
  }
  return F;
}

/* each "backtrack" line: the step tried last (calls[1]) is p + a d, the
   one before (calls[0]) the full step p + d */
static void msg(int level, const char *text, void *data)
{
  double a, act, pred, gtd, jd2, F0, Fa, mine, *d;
  size_t q, qm = 0;
  (void)level, (void)data;
  if (sscanf(text, "sba:   backtrack %lf: actual gain %lf, predicted %lf",
             &a, &act, &pred) != 3)
    return;
  d = calloc(LEN + 1, sizeof(double));
  if (!d) return;
  for (q = 0; q < LEN; ++q) d[q] = calls[0][q] - pcur[q];
  for (q = 1; q < LEN; ++q)
    if (fabs(d[q]) > fabs(d[qm])) qm = q;
  a = (calls[1][qm] - pcur[qm]) / d[qm];
  F0 = model(pcur, d, &gtd, &jd2);
  Fa = model(calls[1], NULL, NULL, NULL);
  mine = 2.0 * a * gtd - a * a * jd2;
  ++nbt;
  /* the message prints 3 digits */
  if (fabs(mine - pred) > 5e-3 * fabs(mine) ||
      fabs((F0 - Fa) - act) > 1e-6 * F0 + 5e-3 * fabs(act))
    ++nbad;
  free(d);
}

static int cb(const struct sba_iteration *it, void *data)
{
  (void)data;
  memcpy(pcur, it->p, LEN * sizeof(double));
  return 0;
}

/* the scene of seed, adjusted by the compatible driver (into p1, info)
   and by sba_ext_levmar with the options asked (p2, r) */
static int run(unsigned long long seed, int backtrack, int solver, int damp,
               double *p1, double *info, double *p2, struct sba_result *r,
               synth_scene *sc)
{
  synth_params sp;
  synth_adata ad;
  struct sba_problem pr;
  struct sba_options o;
  double opts[SBA_OPTSSZ] = {1e-3, 1e-12, 1e-12, 1e-12, 0.0};
  synth_default_params(&sp, 300, 12, seed);
  sp.rot_pert *= 45.0, sp.tr_pert *= 45.0, sp.pt_pert *= 45.0;
  sp.noise = 1.0;
  if (synth_make_scene(sc, &sp)) return -1;
  S = sc;
  synth_adata_init(&ad, sc, SYNTH_MOTSTR);
  LEN = synth_plen(sc, SYNTH_MOTSTR);
  memcpy(p1, sc->pstart, LEN * sizeof(double));
  memcpy(p2, sc->pstart, LEN * sizeof(double));
  sba_motstr_levmar_x(sc->n, 0, sc->m, 0, sc->vmask, p1, SYNTH_CNP,
                      SYNTH_PNP, sc->x, NULL, SYNTH_MNP, synth_func_motstr,
                      synth_fjac_motstr, &ad, 100, 0, opts, info);
  memset(&pr, 0, sizeof pr);
  pr.n = sc->n, pr.m = sc->m, pr.cnp = SYNTH_CNP, pr.pnp = SYNTH_PNP;
  pr.mnp = SYNTH_MNP, pr.vmask = sc->vmask, pr.x = sc->x, pr.func = func;
  pr.fjac = synth_fjac_motstr, pr.adata = &ad;
  sba_options_default(&o);
  o.stall_tol = 0.0;
  o.backtrack = backtrack;
  o.linear_solver = solver, o.damping = damp;
  o.robust = robust, o.robust_scale = rscale;
  o.verbose = 2, o.message = msg, o.callback = cb;
  nbt = nbad = nfunc = 0;
  return sba_ext_levmar(&pr, p2, &o, r);
}

int main(void)
{
  double *p1, *p2, info[SBA_INFOSZ];
  struct sba_result r;
  synth_scene sc;
  const int solvers[3] = {SBA_SOLVER_SPARSE, SBA_SOLVER_DENSE,
                          SBA_SOLVER_PCG};
  int s, d, q, ndiff, allbt = 0;
  unsigned long long seed;
  synth_begin("test_backtrack");
  p1 = malloc(4000 * sizeof(double));
  p2 = malloc(4000 * sizeof(double));
  calls[0] = malloc(4000 * sizeof(double));
  calls[1] = malloc(4000 * sizeof(double));
  pcur = malloc(4000 * sizeof(double));
  if (!p1 || !p2 || !calls[0] || !calls[1] || !pcur) return 1;

  /* off: the compatible driver's steps, to the bit */
  for (seed = 2; seed <= 11; seed += 9) {
    if (run(seed, 0, SBA_SOLVER_AUTO, SBA_DAMP_ADDITIVE, p1, info, p2, &r,
            &sc) < 0)
      return 1;
    for (ndiff = 0, q = 0; q < (int)LEN; ++q) ndiff += p1[q] != p2[q];
    CHECK(ndiff == 0 && nbt == 0 && r.info[7] == info[7],
          "seed %llu, backtrack off: %d parameters differ from the "
          "compatible driver's, %d backtracks", seed, ndiff, nbt);
    synth_free_scene(&sc);
  }
  /* on: the predictions and gains, every solver and damping */
  for (robust = 0; robust <= SBA_ROBUST_HUBER; robust += SBA_ROBUST_HUBER)
    for (s = 0; s < 3; ++s)
      for (d = 0; d < 2; ++d) {
        if (run(11, 1, solvers[s], d, p1, info, p2, &r, &sc) < 0) return 1;
        CHECK(nbad == 0 && r.info[7] == nfunc,
              "solver %d damping %d robust %d: %d of %d backtracked steps "
              "disagree with the independent model; nfev %g, func called "
              "%d times", solvers[s], d, robust, nbad, nbt, r.info[7], nfunc);
        allbt += nbt;
        synth_free_scene(&sc);
      }
  CHECK(allbt > 0, "no step was backtracked");
  robust = 0;
  /* on: the minimum wherever the plain schedule finds it */
  for (seed = 1; seed <= 12; ++seed) {
    if (run(seed, 1, SBA_SOLVER_AUTO, SBA_DAMP_ADDITIVE, p1, info, p2, &r,
            &sc) < 0)
      return 1;
    if (info[1] < 2000.0)
      CHECK(fabs(r.info[1] - info[1]) <= 1e-6 * info[1],
            "seed %llu: backtracking ends at %.10g (%g iterations), the "
            "plain schedule at %.10g (%g)", seed, r.info[1], r.info[5],
            info[1], info[5]);
    printf("seed %llu: plain %g iterations, %g systems, cost %.8g; "
           "backtracking %g, %g, %.8g (%d backtracks)\n", seed, info[5],
           info[9], info[1], r.info[5], r.info[9], r.info[1], nbt);
    synth_free_scene(&sc);
  }
  free(p1);
  free(p2);
  free(calls[0]);
  free(calls[1]);
  free(pcur);
  return synth_finish("test_backtrack");
}
