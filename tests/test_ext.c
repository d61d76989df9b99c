/*
 * test_ext.c: the extended interface (sba_ext.h) against independent
 * computations and against the compatible drivers:
 * - with default options it reproduces sba_motstr_levmar_x exactly;
 * - sparse observation lists give the same iterates as the dense mask;
 * - cameras and points fixed by mask (anywhere, not only the first) come
 *   back unchanged, and fixing the first mcon/ncon by mask reaches the
 *   compatible driver's minimum;
 * - the iteration callback sees every iteration and can stop;
 * - Marquardt damping reaches the same minimum;
 * - with gross outliers, Huber and Cauchy costs recover the scene where
 *   plain least squares does not, and the reported cost equals
 *   sum rho(s) recomputed here;
 * - bad options and bad observation lists are refused.
 */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "sba_ext.h"
#include "synth_scene.h"

static void make(synth_scene *sc, int n, int m, unsigned long long seed,
                 double noise)
{
  synth_params sp;
  synth_default_params(&sp, n, m, seed);
  sp.noise = noise;
  if (synth_make_scene(sc, &sp)) {
    printf("test_ext: cannot make the scene\n");
    exit(1);
  }
}

static void problem(struct sba_problem *pr, const synth_scene *sc,
                    synth_adata *ad)
{
  memset(pr, 0, sizeof *pr);
  pr->n = sc->n, pr->m = sc->m;
  pr->cnp = SYNTH_CNP, pr->pnp = SYNTH_PNP, pr->mnp = SYNTH_MNP;
  pr->vmask = sc->vmask;
  pr->x = sc->x;
  pr->func = synth_func_motstr;
  pr->fjac = synth_fjac_motstr;
  pr->adata = ad;
}

/* the Jacobian with NaN in every block of camera 0 and point 0, which the
   drivers must ignore when these are fixed (sba's contract) */
static void nan_fixed_fjac(double *p, struct sba_crsm *idx, int *rcidxs,
                           int *rcsubs, double *jac, void *adata)
{
  int i, k, r;
  synth_fjac_motstr(p, idx, rcidxs, rcsubs, jac, adata);
  for (i = 0; i < idx->nr; ++i)
    for (k = idx->rowptr[i]; k < idx->rowptr[i + 1]; ++k) {
      double *A = jac + (size_t)idx->val[k] * 18, *B = A + 12;
      if (idx->colidx[k] == 0)
        for (r = 0; r < 12; ++r) A[r] = NAN;
      if (i == 0)
        for (r = 0; r < 6; ++r) B[r] = NAN;
    }
}

/* a Jacobian with one non-finite entry in a free block: g_poison_what 0
   NaN in an A_ij, 1 +Inf in a B_ij, 2 -Inf in an A_ij; from call
   g_poison_from on (1: the first) */
static int g_poison_what, g_poison_from, g_poison_calls;
static void poison_fjac(double *p, struct sba_crsm *idx, int *rcidxs,
                        int *rcsubs, double *jac, void *adata)
{
  int k;
  synth_fjac_motstr(p, idx, rcidxs, rcsubs, jac, adata);
  if (++g_poison_calls < g_poison_from) return;
  for (k = idx->rowptr[idx->nr - 1]; k < idx->rowptr[idx->nr]; ++k)
    if (idx->colidx[k] > 0) { /* the last point, a free camera */
      double *A = jac + (size_t)idx->val[k] * 18;
      if (g_poison_what == 1)
        A[12 + 4] = INFINITY;
      else
        A[7] = g_poison_what ? -INFINITY : NAN;
      return;
    }
}

/* the costs after the start and after each accepted step */
struct costlog {
  double c[1000];
  int n, stop;
};
static int log_costs(const struct sba_iteration *it, void *data)
{
  struct costlog *l = data;
  if ((it->iteration == 0 || it->accepted) && l->n < 1000)
    l->c[l->n++] = it->error;
  l->stop = it->stop_reason;
  return 0;
}

struct cbstate {
  int calls, stop_at, last;
  int out_of_order, solves, last_stop, stops_seen;
  double first_error, last_error, last_sq, last_ginf, last_dp2, elapsed;
};

static int callback(const struct sba_iteration *it, void *data)
{
  struct cbstate *s = data;
  if (it->iteration != s->calls || it->elapsed < s->elapsed ||
      (it->iteration == 0 && (it->solves || it->dp_norm2 != 0.0)))
    s->out_of_order = 1;
  if (it->iteration == 0) s->first_error = it->error;
  ++s->calls;
  s->last = it->iteration;
  s->solves += it->solves;
  s->stops_seen += it->stop_reason != 0;
  s->last_stop = it->stop_reason;
  s->last_error = it->error, s->last_sq = it->sqerror;
  s->last_ginf = it->grad_inf, s->last_dp2 = it->dp_norm2;
  s->elapsed = it->elapsed;
  return s->stop_at > 0 && it->iteration >= s->stop_at;
}

/* median of the pixel distances of the measurements with flag == 0 */
static double inlier_median(const synth_scene *sc, const double *p,
                            const char *outlier)
{
  double *d = malloc((size_t)sc->nvis * sizeof(double)), med;
  int k, nd = 0, a, b;
  for (k = 0; k < sc->nvis; ++k) {
    double xp[2];
    if (outlier[k]) continue;
    synth_proj(p + (size_t)sc->meas_j[k] * 6,
               p + (size_t)sc->m * 6 + (size_t)sc->meas_i[k] * 3, xp);
    d[nd++] = hypot(xp[0] - sc->x[2 * k], xp[1] - sc->x[2 * k + 1]);
  }
  for (a = 1; a < nd; ++a) /* insertion sort: small arrays */
    for (b = a; b > 0 && d[b - 1] > d[b]; --b) {
      double t = d[b];
      d[b] = d[b - 1];
      d[b - 1] = t;
    }
  med = d[nd / 2];
  free(d);
  return med;
}

int main(void)
{
  synth_scene sc;
  synth_adata ad;
  struct sba_problem pr;
  struct sba_options o;
  struct sba_result r, r2;
  double info[SBA_INFOSZ], *p, *q, *p0;
  size_t len;
  int ret, ret2, k, i, j;

  synth_begin("test_ext");
  make(&sc, 60, 6, 7, 0.5);
  len = synth_plen(&sc, SYNTH_MOTSTR);
  p = malloc(len * sizeof(double));
  q = malloc(len * sizeof(double));
  p0 = malloc(len * sizeof(double));
  synth_adata_init(&ad, &sc, SYNTH_MOTSTR);
  problem(&pr, &sc, &ad);
  memcpy(p0, sc.pstart, len * sizeof(double));

  /* 1. defaults reproduce the compatible driver (itmax 100 both) */
  memcpy(p, p0, len * sizeof(double));
  memcpy(q, p0, len * sizeof(double));
  ret = sba_ext_levmar(&pr, p, NULL, &r);
  ret2 = sba_motstr_levmar_x(sc.n, 0, sc.m, 0, sc.vmask, q, 6, 3, sc.x, NULL,
                             2, synth_func_motstr, synth_fjac_motstr, &ad,
                             100, 0, NULL, info);
  CHECK(ret > 0 && ret == ret2, "ext %d vs compat %d iterations", ret, ret2);
  CHECK(memcmp(p, q, len * sizeof(double)) == 0, "ext and compat iterates differ");
  for (k = 0; k < SBA_INFOSZ; ++k)
    CHECK(r.info[k] == info[k], "info[%d]: ext %g, compat %g", k, r.info[k],
          info[k]);
  CHECK(r.final_error == r.final_sqerror && r.final_error == info[1],
        "without a robust cost the cost is the squared error");
  CHECK(r.time_total >= r.time_func + r.time_jac + r.time_solve - 1e-9 &&
            r.time_total > 0.0,
        "timings: total %g, parts %g %g %g", r.time_total, r.time_func,
        r.time_jac, r.time_solve);

  /* 2. sparse lists: the same iterates bit for bit */
  {
    int *ptr = malloc(((size_t)sc.n + 1) * sizeof(int));
    int *cam = malloc((size_t)sc.nvis * sizeof(int));
    struct sba_problem ps = pr;
    for (i = 0, k = 0; i < sc.n; ++i) {
      ptr[i] = k;
      for (j = 0; j < sc.m; ++j)
        if (sc.vmask[i * sc.m + j]) cam[k++] = j;
    }
    ptr[sc.n] = k;
    ps.vmask = NULL, ps.obs_ptr = ptr, ps.obs_cam = cam;
    memcpy(q, p0, len * sizeof(double));
    ret2 = sba_ext_levmar(&ps, q, NULL, &r2);
    CHECK(ret2 == ret && memcmp(p, q, len * sizeof(double)) == 0 &&
              r2.final_error == r.final_error,
          "lists and mask give different iterates");
    /* bad lists */
    cam[1] = sc.m;
    CHECK(sba_ext_levmar(&ps, q, NULL, NULL) == SBA_ERROR,
          "camera index out of range accepted");
    cam[1] = cam[0];
    CHECK(sba_ext_levmar(&ps, q, NULL, NULL) == SBA_ERROR,
          "repeated camera within a point accepted");
    ps.vmask = sc.vmask;
    CHECK(sba_ext_levmar(&ps, q, NULL, NULL) == SBA_ERROR,
          "both vmask and lists accepted");
    /* point 0 keeps one observation: 2 numbers for 3 parameters */
    ps.vmask = NULL;
    for (i = 0, k = 0; i < sc.n; ++i) {
      int first = 1;
      ptr[i] = k;
      for (j = 0; j < sc.m; ++j)
        if (sc.vmask[i * sc.m + j] && (i > 0 || first)) {
          cam[k++] = j;
          first = 0;
        }
    }
    ptr[sc.n] = k;
    CHECK(sba_ext_levmar(&ps, q, NULL, NULL) == SBA_ERROR,
          "a point with too few observations accepted");
    {
      struct sba_options of;
      char *pf = calloc((size_t)sc.n, 1);
      pf[0] = 1; /* fixed, it needs none */
      sba_options_default(&of);
      of.pt_fixed = pf;
      of.itmax = 1;
      CHECK(sba_ext_levmar(&ps, q, &of, NULL) >= 0,
            "a fixed point with one observation refused");
      free(pf);
    }
    free(ptr);
    free(cam);
  }

  /* 3. fixed by mask: cameras 2, 4 and points 5..9 unchanged; the first
     camera and point fixed by mask reach the compatible mcon=1, ncon=1
     minimum */
  {
    char *cf = calloc((size_t)sc.m, 1), *pf = calloc((size_t)sc.n, 1);
    sba_options_default(&o);
    cf[2] = cf[4] = 1;
    for (i = 5; i < 10; ++i) pf[i] = 1;
    o.cam_fixed = cf, o.pt_fixed = pf;
    /* the fixed ones start (and stay) at the truth, the others perturbed */
    memcpy(q, p0, len * sizeof(double));
    memcpy(q + 12, sc.ptrue + 12, 6 * sizeof(double));
    memcpy(q + 24, sc.ptrue + 24, 6 * sizeof(double));
    memcpy(q + sc.m * 6 + 15, sc.ptrue + sc.m * 6 + 15, 15 * sizeof(double));
    memcpy(p, q, len * sizeof(double));
    ret2 = sba_ext_levmar(&pr, q, &o, &r2);
    /* holding true values fixed, the noise floor of the free run is reached */
    CHECK(ret2 > 0 && r2.final_error < 1.5 * r.final_error,
          "fixed masks: no convergence (%g -> %g; all free: %g)",
          r2.initial_error, r2.final_error, r.final_error);
    CHECK(memcmp(q + 12, p + 12, 6 * sizeof(double)) == 0 &&
              memcmp(q + 24, p + 24, 6 * sizeof(double)) == 0,
          "a fixed camera moved");
    CHECK(memcmp(q + sc.m * 6 + 15, p + sc.m * 6 + 15, 15 * sizeof(double)) ==
              0,
          "a fixed point moved");
    CHECK(memcmp(q + 6, p + 6, 6 * sizeof(double)) != 0,
          "a free camera did not move");
    memset(cf, 0, (size_t)sc.m);
    memset(pf, 0, (size_t)sc.n);
    cf[0] = 1, pf[0] = 1;
    memcpy(q, p0, len * sizeof(double));
    sba_ext_levmar(&pr, q, &o, &r2);
    memcpy(p, p0, len * sizeof(double));
    sba_motstr_levmar_x(sc.n, 1, sc.m, 1, sc.vmask, p, 6, 3, sc.x, NULL, 2,
                        synth_func_motstr, synth_fjac_motstr, &ad, 100, 0,
                        NULL, info);
    CHECK(fabs(r2.final_error - info[1]) <= 1e-8 * info[1] &&
              synth_dist(p, q, len) <= 1e-6 * synth_norm(p, len),
          "mask of the first camera/point %.12g vs mcon/ncon %.12g",
          r2.final_error, info[1]);
    free(cf);
    free(pf);
  }

  /* 3b. garbage (NaN) in the Jacobian blocks of the fixed camera and point
     changes nothing */
  memcpy(p, p0, len * sizeof(double));
  memcpy(q, p0, len * sizeof(double));
  ret = sba_motstr_levmar_x(sc.n, 1, sc.m, 1, sc.vmask, p, 6, 3, sc.x, NULL, 2,
                            synth_func_motstr, synth_fjac_motstr, &ad, 100, 0,
                            NULL, info);
  ret2 = sba_motstr_levmar_x(sc.n, 1, sc.m, 1, sc.vmask, q, 6, 3, sc.x, NULL,
                             2, synth_func_motstr, nan_fixed_fjac, &ad, 100,
                             0, NULL, r2.info);
  CHECK(ret > 0 && ret == ret2 && r2.info[6] != 7 &&
            memcmp(p, q, len * sizeof(double)) == 0,
        "NaN in the fixed blocks: %d vs %d iterations, reason %g", ret, ret2,
        r2.info[6]);

  /* 3c. a non-finite entry in a free block stops with reason 7 (checked
     on the normal equations' diagonals), p left at the last good
     estimate: at the start (p0) or after one accepted step */
  {
    int what, from;
    for (what = 0; what < 3; ++what)
      for (from = 1; from <= 2; ++from) {
        double info1[SBA_INFOSZ];
        memcpy(p, p0, len * sizeof(double));
        g_poison_what = what, g_poison_from = 1 << 30, g_poison_calls = 0;
        sba_motstr_levmar_x(sc.n, 1, sc.m, 1, sc.vmask, p, 6, 3, sc.x, NULL,
                            2, synth_func_motstr, poison_fjac, &ad, 1, 0,
                            NULL, info1); /* p: the estimate after one step */
        memcpy(q, p0, len * sizeof(double));
        g_poison_from = from, g_poison_calls = 0;
        ret2 = sba_motstr_levmar_x(sc.n, 1, sc.m, 1, sc.vmask, q, 6, 3, sc.x,
                                   NULL, 2, synth_func_motstr, poison_fjac,
                                   &ad, 100, 0, NULL, r2.info);
        CHECK(r2.info[6] == 7.0 && ret2 == from - 1 &&
                  memcmp(q, from == 1 ? p0 : p, len * sizeof(double)) == 0 &&
                  isfinite(r2.info[2]) && isfinite(r2.info[4]),
              "non-finite Jacobian entry (kind %d, from call %d): ret %d, "
              "reason %g, info[2] %g, info[4] %g", what, from, ret2,
              r2.info[6], r2.info[2], r2.info[4]);
      }
  }

  /* 4. the callback sees the start (iteration 0) and each iteration, the
     last with the stop reason and the state the result reports, and
     stops at the third */
  {
    struct cbstate s;
    memset(&s, 0, sizeof s);
    sba_options_default(&o);
    o.callback = callback, o.cbdata = &s;
    memcpy(q, p0, len * sizeof(double));
    ret2 = sba_ext_levmar(&pr, q, &o, &r2);
    CHECK(s.calls == ret2 + 1 && !s.out_of_order,
          "callback called %d times in %d iterations (in order: %d)",
          s.calls, ret2, !s.out_of_order);
    CHECK(s.stops_seen == 1 && s.last_stop == r2.stop_reason &&
              s.first_error == r2.initial_error &&
              s.last_error == r2.final_error &&
              s.last_sq == r2.final_sqerror && s.last_ginf == r2.info[2] &&
              s.last_dp2 == r2.info[3] && s.solves == (int)r2.info[9],
          "the callback's last state differs from the result's (stop %d "
          "vs %d, solves %d vs %g)", s.last_stop, r2.stop_reason, s.solves,
          r2.info[9]);
    CHECK(r2.accepted + r2.rejected == (int)r2.info[9] &&
              r2.accepted <= r2.iterations && r2.cameras == sc.m &&
              r2.points == sc.n && r2.measurements == sc.nvis &&
              r2.parameters == (long)len && r2.threads >= 1,
          "result counts: %d accepted, %d rejected, %g systems; %ld "
          "parameters", r2.accepted, r2.rejected, r2.info[9], r2.parameters);
    memset(&s, 0, sizeof s);
    s.stop_at = 3;
    memcpy(q, p0, len * sizeof(double));
    ret2 = sba_ext_levmar(&pr, q, &o, &r2);
    CHECK(ret2 == 3 && r2.stop_reason == SBA_STOP_CALLBACK && s.calls == 4,
          "callback stop: %d iterations, reason %d", ret2, r2.stop_reason);
  }

  /* 4b. stagnation: stops at the first accepted step whose cost is less
     than stall_tol below that of stall_window accepted steps before, by
     the callback's own record of the costs */
  {
    static struct costlog l;
    const double tol = 1e-3;
    const int W = 3;
    int a, first = -1, ret0;
    sba_options_default(&o);
    o.callback = log_costs, o.cbdata = &l;
    o.stall_tol = 0.0;
    memcpy(q, p0, len * sizeof(double));
    l.n = 0;
    ret0 = sba_ext_levmar(&pr, q, &o, &r2); /* without: the whole run */
    for (a = W; a < l.n && first < 0; ++a)
      if (l.c[a - W] - l.c[a] < tol * l.c[a]) first = a;
    o.stall_tol = tol, o.stall_window = W;
    memcpy(q, p0, len * sizeof(double));
    l.n = 0;
    ret2 = sba_ext_levmar(&pr, q, &o, &r2);
    CHECK(first > 0 && r2.stop_reason == SBA_STOP_STAGNATION &&
              l.stop == SBA_STOP_STAGNATION && l.n == first + 1 &&
              ret2 < ret0,
          "stagnation: stopped after %d accepted steps (reason %d, %d "
          "iterations of %d), expected at the first window closing at %d",
          l.n - 1, r2.stop_reason, ret2, ret0, first);
    o.stall_tol = 1.5;
    CHECK(sba_ext_levmar(&pr, q, &o, &r2) == SBA_ERROR,
          "stall_tol 1.5 accepted");
    o.stall_tol = tol, o.stall_window = 0;
    CHECK(sba_ext_levmar(&pr, q, &o, &r2) == SBA_ERROR,
          "stall_window 0 accepted");
  }

  /* 5. Marquardt damping: the same minimum */
  sba_options_default(&o);
  o.damping = SBA_DAMP_MARQUARDT;
  o.itmax = 200;
  memcpy(q, p0, len * sizeof(double));
  ret2 = sba_ext_levmar(&pr, q, &o, &r2);
  CHECK(ret2 > 0 && fabs(r2.final_error - r.final_error) <= 1e-6 * r.final_error,
        "Marquardt minimum %.12g vs additive %.12g", r2.final_error,
        r.final_error);

  /* 6. outliers: 8% of the measurements moved by 30..80 pixels */
  {
    char *out = calloc((size_t)sc.nvis, 1);
    double *xo = malloc((size_t)sc.nvis * 2 * sizeof(double));
    double med_plain, med_huber = 0.0, med_cauchy = 0.0, cost;
    synth_rng rng;
    int kind;
    synth_rng_seed(&rng, 99);
    memcpy(xo, sc.x, (size_t)sc.nvis * 2 * sizeof(double));
    for (k = 0; k < sc.nvis; ++k)
      if (synth_uniform(&rng) < 0.08) {
        out[k] = 1;
        xo[2 * k] += (30.0 + 50.0 * synth_uniform(&rng)) *
                     (synth_uniform(&rng) < 0.5 ? -1 : 1);
        xo[2 * k + 1] += (30.0 + 50.0 * synth_uniform(&rng)) *
                         (synth_uniform(&rng) < 0.5 ? -1 : 1);
      }
    /* the scene's x is read by the callbacks only through pr.x */
    pr.x = xo;
    sba_options_default(&o);
    o.itmax = 200;
    memcpy(q, p0, len * sizeof(double));
    sba_ext_levmar(&pr, q, &o, &r2);
    pr.x = sc.x;
    med_plain = inlier_median(&sc, q, out);
    for (kind = SBA_ROBUST_HUBER; kind <= SBA_ROBUST_CAUCHY; ++kind) {
      double med;
      pr.x = xo;
      o.robust = kind;
      o.robust_scale = 2.0;
      memcpy(q, p0, len * sizeof(double));
      ret2 = sba_ext_levmar(&pr, q, &o, &r2);
      /* the reported cost is sum rho(s) at the final p */
      for (cost = 0.0, k = 0; k < sc.nvis; ++k) {
        double xp[2], s, c2 = 4.0;
        synth_proj(q + (size_t)sc.meas_j[k] * 6,
                   q + (size_t)sc.m * 6 + (size_t)sc.meas_i[k] * 3, xp);
        s = (xp[0] - xo[2 * k]) * (xp[0] - xo[2 * k]) +
            (xp[1] - xo[2 * k + 1]) * (xp[1] - xo[2 * k + 1]);
        cost += kind == SBA_ROBUST_HUBER
                    ? (s <= c2 ? s : 2.0 * 2.0 * sqrt(s) - c2)
                    : c2 * log(1.0 + s / c2);
      }
      CHECK(ret2 > 0 && fabs(cost - r2.final_error) <= 1e-9 * cost,
            "robust %d: reported cost %.12g, recomputed %.12g", kind,
            r2.final_error, cost);
      pr.x = sc.x;
      med = inlier_median(&sc, q, out);
      if (kind == SBA_ROBUST_HUBER) med_huber = med;
      else med_cauchy = med;
    }
    printf("test_ext: inlier median residual: plain %.3f px, Huber %.3f px, "
           "Cauchy %.3f px (noise 0.5 px uniform)\n",
           med_plain, med_huber, med_cauchy);
    CHECK(med_huber < 0.6 * med_plain && med_cauchy < 0.6 * med_plain,
          "robust costs do not help: plain %g, Huber %g, Cauchy %g", med_plain,
          med_huber, med_cauchy);
    CHECK(med_cauchy < 0.5, "Cauchy inlier median %g above the noise",
          med_cauchy);
    free(out);
    free(xo);
  }

  /* 7. bad options */
  {
    sba_options_default(&o);
    o.tau = 0.0;
    CHECK(sba_ext_levmar(&pr, q, &o, NULL) == SBA_ERROR, "tau 0 accepted");
    sba_options_default(&o);
    o.eps2 = -1.0;
    CHECK(sba_ext_levmar(&pr, q, &o, NULL) == SBA_ERROR, "eps2 < 0 accepted");
    sba_options_default(&o);
    o.eps4 = NAN;
    CHECK(sba_ext_levmar(&pr, q, &o, NULL) == SBA_ERROR, "eps4 NaN accepted");
    sba_options_default(&o);
    o.itmax = -1;
    CHECK(sba_ext_levmar(&pr, q, &o, NULL) == SBA_ERROR, "itmax < 0 accepted");
    sba_options_default(&o);
    o.damping = 7;
    CHECK(sba_ext_levmar(&pr, q, &o, NULL) == SBA_ERROR, "damping 7 accepted");
    sba_options_default(&o);
    o.robust = 9;
    CHECK(sba_ext_levmar(&pr, q, &o, NULL) == SBA_ERROR, "robust 9 accepted");
    sba_options_default(&o);
    o.robust = SBA_ROBUST_HUBER;
    o.robust_scale = -2.0;
    CHECK(sba_ext_levmar(&pr, q, &o, NULL) == SBA_ERROR,
          "robust_scale < 0 accepted");
    /* scales whose square underflows or overflows (issue 11): the cost
       would be NaN or Inf, a false "converged" */
    o.robust = SBA_ROBUST_CAUCHY;
    o.robust_scale = 1e-160;
    CHECK(sba_ext_levmar(&pr, q, &o, NULL) == SBA_ERROR,
          "Cauchy robust_scale 1e-160 accepted");
    o.robust = SBA_ROBUST_HUBER;
    o.robust_scale = 1e160;
    CHECK(sba_ext_levmar(&pr, q, &o, NULL) == SBA_ERROR,
          "Huber robust_scale 1e160 accepted");
    sba_options_default(&o);
    { /* vmask and obs_ptr together, obs_cam missing: not one of the two */
      int optr[2] = {0, 0};
      pr.obs_ptr = optr;
      CHECK(sba_ext_levmar(&pr, q, &o, NULL) == SBA_ERROR,
            "vmask with obs_ptr (no obs_cam) accepted");
      pr.obs_ptr = NULL;
    }
    { /* finite measurements whose squared residual overflows: the initial
         cost is Inf, refused (issue 11) */
      const size_t nx = (size_t)sc.nvis * 2;
      double *xb = malloc(nx * sizeof(double));
      if (xb) {
        memcpy(xb, sc.x, nx * sizeof(double));
        xb[nx / 2] = 1e200;
        pr.x = xb;
        memcpy(q, p0, synth_plen(&sc, SYNTH_MOTSTR) * sizeof(double));
        CHECK(sba_ext_levmar(&pr, q, &o, NULL) == SBA_ERROR,
              "an initial cost of Inf accepted");
        CHECK(memcmp(q, p0, synth_plen(&sc, SYNTH_MOTSTR) * sizeof(double)) ==
                  0,
              "p changed by a refused call");
        pr.x = sc.x;
        free(xb);
      }
    }
    CHECK(sba_ext_levmar(NULL, q, NULL, NULL) == SBA_ERROR, "NULL problem");
    CHECK(sba_ext_levmar(&pr, NULL, NULL, NULL) == SBA_ERROR, "NULL p");
  }

  free(p);
  free(q);
  free(p0);
  synth_free_scene(&sc);
  return synth_finish("test_ext");
}
