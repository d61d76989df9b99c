/*
 * lm.c: the Levenberg-Marquardt loop of the sba paper (section 2, Fig. 1),
 * with Nielsen's damping update, serving motion-and-structure, motion-only
 * and structure-only adjustment alike (sba_internal.h).
 *
 * Each iteration solves the augmented normal equations
 * (J^T W J + mu I) dp = J^T W e (paper eq. 8) through the reduced camera
 * system (schur.c), and accepts the step when the gain ratio
 *   rho = (||e||^2 - ||e_new||^2) / (dp^T (mu dp + g))
 * is positive: then mu *= max(1/3, 1 - (2 rho - 1)^3), nu = 2; otherwise
 * (also when the augmented matrix is not positive definite) mu *= nu,
 * nu *= 2.  Stops: ||g||_inf <= eps1 (1), ||dp|| <= eps2 ||p|| (2), itmax
 * (3), relative reduction of ||e|| below eps4 (4), ||e|| <= eps3 (5), the
 * damping cannot grow further (6), a non-finite prediction or Jacobian (7).
 */
#include <float.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "sba_internal.h"

#define NU_MAX 1073741824.0 /* 2^30: ~30 consecutive rejections */

struct lm_work {
  double *hx, *hxnew, *e, *enew, *jac, *pnew, *dp, *hxx;
  struct sbai_normal ne;
  struct sbai_schur sc;
};

static void work_free(struct lm_work *w)
{
  free(w->hx);
  free(w->hxnew);
  free(w->e);
  free(w->enew);
  free(w->jac);
  free(w->pnew);
  free(w->dp);
  free(w->hxx);
  sbai_normal_free(&w->ne);
  sbai_schur_free(&w->sc);
}

static int work_alloc(const struct sbai_problem *pb, struct lm_work *w)
{
  const size_t nx = (size_t)pb->nvis * pb->mnp + 1;
  const size_t nj = (size_t)pb->nvis * pb->mnp * (pb->cnp + pb->pnp) + 1;
  memset(w, 0, sizeof *w);
  w->hx = malloc(nx * sizeof(double));
  w->hxnew = malloc(nx * sizeof(double));
  w->e = malloc(nx * sizeof(double));
  w->enew = malloc(nx * sizeof(double));
  w->jac = malloc(nj * sizeof(double));
  w->pnew = malloc((pb->nparams + 1) * sizeof(double));
  w->dp = malloc((pb->nparams + 1) * sizeof(double));
  if (!pb->fjac) w->hxx = malloc(nx * sizeof(double));
  if (!w->hx || !w->hxnew || !w->e || !w->enew || !w->jac || !w->pnew ||
      !w->dp || (!pb->fjac && !w->hxx) || sbai_normal_alloc(pb, &w->ne) ||
      sbai_schur_alloc(pb, &w->sc)) {
    work_free(w);
    return SBA_ERROR;
  }
  return 0;
}

static int all_finite(const double *v, size_t len)
{
  size_t k;
  for (k = 0; k < len; ++k)
    if (!isfinite(v[k])) return 0;
  return 1;
}

/* e = R (x - hx) for every measurement; returns ||e||^2 */
static double residuals(const struct sbai_problem *pb, const double *hx,
                        double *e)
{
  const int mnp = pb->mnp;
  const size_t len = (size_t)pb->nvis * mnp;
  double s = 0.0;
  size_t q;
  int k, r, t;

  for (q = 0; q < len; ++q) e[q] = pb->x[q] - hx[q];
  if (pb->wfac)
    for (k = 0; k < pb->nvis; ++k) {
      const double *R = pb->wfac + (size_t)k * mnp * mnp;
      double *ek = e + (size_t)k * mnp;
      for (r = mnp - 1; r >= 0; --r) { /* R lower: row r needs ek[0..r] */
        double v = 0.0;
        for (t = 0; t <= r; ++t) v += R[r * mnp + t] * ek[t];
        ek[r] = v;
      }
    }
  for (q = 0; q < len; ++q) s += e[q] * e[q];
  return s;
}

/* a (mnp x ncol) := R a, column by column */
static void whiten_block(const double *R, double *a, int mnp, int ncol)
{
  int c, r, t;
  for (c = 0; c < ncol; ++c)
    for (r = mnp - 1; r >= 0; --r) {
      double v = 0.0;
      for (t = 0; t <= r; ++t) v += R[r * mnp + t] * a[t * ncol + c];
      a[r * ncol + c] = v;
    }
}

/* Jacobian at p (analytic or finite differences), whitened.  Returns 0,
   SBA_ERROR (out of memory), or 7 for a non-finite entry. */
static int jacobian(const struct sbai_problem *pb, double *p,
                    struct lm_work *w)
{
  const int mnp = pb->mnp, cnp = pb->cnp, pnp = pb->pnp;
  const size_t jstride = (size_t)mnp * (cnp + pnp);
  int k;

  if (pb->fjac)
    pb->fjac(p, (struct sba_crsm *)&pb->idx, pb->rcidxs, pb->rcsubs, w->jac,
             pb->adata);
  else if (sbai_fdjac(pb, p, w->hxx, w->hxnew, w->jac) < 0)
    return SBA_ERROR;
  if (!all_finite(w->jac, (size_t)pb->nvis * jstride)) return 7;
  if (pb->wfac)
    for (k = 0; k < pb->nvis; ++k) {
      const double *R = pb->wfac + (size_t)k * mnp * mnp;
      double *A = w->jac + (size_t)k * jstride;
      whiten_block(R, A, mnp, cnp);
      whiten_block(R, A + (size_t)mnp * cnp, mnp, pnp);
    }
  return 0;
}

static double inf_norm(const double *v, size_t len)
{
  double s = 0.0;
  size_t q;
  for (q = 0; q < len; ++q)
    if (fabs(v[q]) > s) s = fabs(v[q]);
  return s;
}

static double sq_norm(const double *v, size_t len)
{
  double s = 0.0;
  size_t q;
  for (q = 0; q < len; ++q) s += v[q] * v[q];
  return s;
}

int sbai_levmar(struct sbai_problem *pb, double *p, int itmax, int verbose,
                const double opts[SBA_OPTSSZ], double info[SBA_INFOSZ])
{
  const double tau = opts[0], eps1 = opts[1], eps2 = opts[2];
  const double eps3 = opts[3], eps4 = opts[4];
  const size_t np = pb->nparams, nx = (size_t)pb->nvis * pb->mnp;
  struct lm_work w;
  double e2, e2init, enew2 = 0.0, p2, dp2 = 0.0, ginf = 0.0, mu = 0.0;
  double nu = 2.0, dL, rho, t;
  /* relative rounding noise of a sum of nx squared residuals */
  const double noise = 10.0 * DBL_EPSILON * sqrt((double)nx + 1.0);
  int stop = 0, k = 0, nfev = 0, njev = 0, nlss = 0, rc, fail;
  size_t q;

  if (work_alloc(pb, &w)) return SBA_ERROR;

  pb->func(p, &pb->idx, pb->rcidxs, pb->rcsubs, w.hx, pb->adata);
  ++nfev;
  e2init = e2 = residuals(pb, w.hx, w.e);
  if (!all_finite(w.hx, nx)) {
    stop = 7;
    goto done;
  }
  if ((rc = jacobian(pb, p, &w)) == SBA_ERROR) goto nomem;
  ++njev;
  if (rc) {
    stop = rc;
    goto done;
  }
  sbai_normal_build(pb, w.jac, w.e, &w.ne);
  ginf = inf_norm(w.ne.g, np);
  mu = tau * w.ne.diagmax;
  p2 = sq_norm(p, np);
  if (verbose > 0)
    printf("sba: initial error %.6g, ||J^T e||_inf %.6g, mu %.6g\n", e2, ginf,
           mu);
  if (ginf <= eps1) stop = 1;
  else if (e2 <= eps3 * eps3) stop = 5;

  while (!stop) {
    if (k >= itmax) {
      stop = 3;
      break;
    }
    ++k;
    for (;;) { /* until a step is accepted or a stop test holds */
      int accepted = 0;
      ++nlss;
      fail = sbai_schur_solve(pb, &w.ne, mu, &w.sc, w.dp);
      if (!fail) {
        dp2 = sq_norm(w.dp, np);
        if (dp2 <= eps2 * eps2 * p2) {
          stop = 2;
          break;
        }
        for (q = 0; q < np; ++q) w.pnew[q] = p[q] + w.dp[q];
        pb->func(w.pnew, &pb->idx, pb->rcidxs, pb->rcsubs, w.hxnew,
                 pb->adata);
        ++nfev;
        if (!all_finite(w.hxnew, nx)) {
          stop = 7;
          break;
        }
        enew2 = residuals(pb, w.hxnew, w.enew);
        for (dL = 0.0, q = 0; q < np; ++q)
          dL += w.dp[q] * (mu * w.dp[q] + w.ne.g[q]);
        rho = dL > 0.0 ? (e2 - enew2) / dL : -1.0;
        /* a gain predicted below the rounding noise of ||e||^2 itself
           cannot be verified: such a step counts as rejected */
        accepted = rho > 0.0 && enew2 < e2 && dL > noise * e2;
      }
      if (verbose > 1)
        printf("sba:   try mu %.6g: %s (actual gain %.3g, predicted %.3g)\n",
               mu,
               fail ? "augmented system not positive definite"
                    : accepted ? "accepted" : "rejected",
               fail ? 0.0 : e2 - enew2, fail ? 0.0 : dL);
      if (accepted) {
        double *sw;
        if (eps4 > 0.0 && sqrt(e2) - sqrt(enew2) < eps4 * sqrt(e2)) stop = 4;
        memcpy(p, w.pnew, np * sizeof(double));
        sw = w.hx, w.hx = w.hxnew, w.hxnew = sw;
        sw = w.e, w.e = w.enew, w.enew = sw;
        e2 = enew2;
        p2 = sq_norm(p, np);
        t = 2.0 * rho - 1.0;
        t = 1.0 - t * t * t;
        mu *= t > 1.0 / 3.0 ? t : 1.0 / 3.0;
        nu = 2.0;
        if (!stop) {
          if ((rc = jacobian(pb, p, &w)) == SBA_ERROR) goto nomem;
          ++njev;
          if (rc) {
            stop = rc;
            break;
          }
          sbai_normal_build(pb, w.jac, w.e, &w.ne);
          ginf = inf_norm(w.ne.g, np);
          if (ginf <= eps1) stop = 1;
        }
        break;
      }
      mu *= nu;
      nu *= 2.0;
      if (nu > NU_MAX || !isfinite(mu)) {
        stop = 6;
        break;
      }
    }
    if (verbose > 0)
      printf("sba: iteration %d: error %.6g, mu %.6g, ||dp||^2 %.6g\n", k, e2,
             mu, dp2);
    if (!stop && e2 <= eps3 * eps3) stop = 5;
  }

done:
  if (info) {
    info[0] = e2init;
    info[1] = e2;
    info[2] = ginf;
    info[3] = dp2;
    info[4] = w.ne.diagmax > 0.0 ? mu / w.ne.diagmax : mu;
    info[5] = k;
    info[6] = stop;
    info[7] = nfev;
    info[8] = njev;
    info[9] = nlss;
  }
  if (verbose > 0)
    printf("sba: stopped after %d iterations, reason %d, error %.6g "
           "(initial %.6g)\n",
           k, stop, e2, e2init);
  work_free(&w);
  return k;

nomem:
  work_free(&w);
  return SBA_ERROR;
}
