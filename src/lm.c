/*
 * lm.c: the Levenberg-Marquardt loop of the sba paper (section 2, Fig. 1),
 * with Nielsen's damping update, serving motion-and-structure, motion-only
 * and structure-only adjustment alike (sba_internal.h).
 *
 * Each iteration solves the augmented normal equations
 * (J^T W J + mu I) dp = J^T W e (paper eq. 8) through the reduced camera
 * system (schur.c), and accepts the step when the gain ratio
 *   rho = (F(p) - F(p + dp)) / (dp^T (mu dp + g))
 * is positive: then mu *= max(1/3, 1 - (2 rho - 1)^3), nu = 2; otherwise
 * (also when the augmented matrix is not positive definite) mu *= nu,
 * nu *= 2.  Stops: ||g||_inf <= eps1 (1), ||dp|| <= eps2 ||p|| (2), itmax
 * (3), relative reduction of ||e|| below eps4, or a predicted reduction
 * below the rounding noise of the cost (4), ||e|| <= eps3 (5), the
 * damping cannot grow further (6), a non-finite prediction or Jacobian (7),
 * the iteration callback (8), stagnation over stall_window accepted steps
 * (9; 10 when the steps lay in the null space of J: stalled()).
 *
 * Extensions (sba_ext.h), each reducing to a plain least-squares problem so
 * that the step, the gain ratio and the reported cost stay consistent:
 * - Robust costs F = sum rho(s_ij), s_ij the squared whitened error
 *   (Triggs et al. section 3.3 / 4.3): the residual and Jacobian blocks of
 *   each measurement are scaled by sqrt(rho'(s_ij)) at the linearization
 *   point (iteratively reweighted least squares).  Then J^T e is exactly
 *   -1/2 dF/dp, and J^T J drops only the rho'' term, which is <= 0 for
 *   Huber and Cauchy (a positive definite, conservative model); the gain
 *   ratio compares the actual change of F with this model's prediction.
 * - Marquardt damping J^T J + mu D, D = diag(J^T J): the same as sba's
 *   additive damping on the Jacobian with unit-norm columns, J' = J D^-1/2,
 *   dp = D^-1/2 dp'; so it is done by scaling the columns.  D_qq is
 *   floored at MARQ_FLOOR times the largest value it had in the run (Moré
 *   1978 keeps the running maximum itself, which on Ladybug slows the far
 *   points): a point drifting away, whose column norm falls as 1/depth,
 *   would otherwise get ever less damping and a step proportional to its
 *   depth (on a city with outliers, 2-view points of one outlier went to
 *   1e90 in 100 iterations, the norm of dp with them, issue 15); with the
 *   floor such a point stops being scale-free once it has moved ~1000
 *   times farther than it was.
 * - Fixed cameras and points by mask: their Jacobian blocks are zeroed,
 *   which decouples them exactly (their dp is 0).
 * - With sba_options.backtrack (never for the compatible drivers, whose
 *   steps stay sba 1.6's), a rejected step is first backtracked: the cost
 *   along dp is modelled by the quadratic through F(p), its slope
 *   -2 g^T dp and F(p + dp), and p + alpha dp tried at its minimum, alpha
 *   clamped to [0.1, 0.5]; it is accepted when it lowers the cost by more
 *   than its rounding noise with a gain ratio of at least BT_MIN_RHO
 *   against the model's prediction for alpha dp,
 *   2 alpha g^T dp - alpha^2 ||J dp||^2.  mu then stays, unless the
 *   previous step was backtracked too: then mu /= alpha (keeping mu after
 *   every backtrack took 2.3 times the iterations to the minimum of
 *   test_stagnation's slow scene).  A backtrack costs one projection
 *   instead of another linear system: on the 500-camera city with a Huber
 *   cost, where the exact steps hovered about the largest mu the
 *   problem's nonlinearity allows and 72 of 172 systems were rejected in
 *   100 iterations, it reached a cost within 1% of the best with 79
 *   systems instead of 120 (issue 15, docs/performance.md).
 */
#define _POSIX_C_SOURCE 199309L
#include <float.h>
#include <stdio.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "sba_internal.h"
#include "solver.h"
#include "tuner.h"

#ifdef _OPENMP
#include <omp.h>
#endif

#define NU_MAX 1073741824.0 /* 2^30: ~30 consecutive rejections */

/* Marquardt damping: D_qq never below MARQ_FLOOR times the largest
   diag(J^T J)_qq of the run (see the header comment) */
#define MARQ_FLOOR 1e-6

/* sba_options.backtrack: the gain ratio a backtracked step needs (with 0,
   a far start of test_backtrack's kind crawled on at 3.6e6 after 100
   iterations where the plain schedule reached 1122 in 68) */
#define BT_MIN_RHO 0.5

/* The verbose levels of the progress lines.  The extended interface: 1 a
   line at the start and per iteration, 2 also each step tried and the
   thread choices.  The compatible drivers print at verbose 1 only the
   start (the initial error, as sba 1.6's documentation has it), so that a
   pipeline's log is not flooded: the iteration lines come at 2, the steps
   at 3. */
#define SAY_ITER(pb) ((pb)->direct_only ? 2 : SBA_MSG_INFO)
#define SAY_STEP(pb) ((pb)->direct_only ? 3 : SBA_MSG_DEBUG)

struct lm_work {
  double *e; /* residuals: current, then each trial's (g, in ne, is all
                that is kept of the current ones once formed) */
  double *jac, *pnew, *dp;
  double *fdp, *fdm; /* finite differences' scratch, or NULL */
  double *sw, *swnew; /* robust: sqrt(rho'(s)) per measurement, or NULL */
  double *dscale;     /* Marquardt: D^-1/2 per parameter, or NULL */
  double *dmax;       /* Marquardt: the largest column norm^2 so far */
  double *costs;      /* stall_tol > 0: rings over the last nstall + 1
                         accepted steps of the cost after each, or NULL */
  char *nullstep;     /* and whether each lay in J's null space (stalled) */
  int nstall;         /* the window, at most itmax */
  struct sbai_normal ne;
  struct sbai_solver solver; /* of the reduced camera system */
};

static void work_free(struct lm_work *w)
{
  free(w->e);
  sbai_big_free(w->jac);
  free(w->pnew);
  free(w->dp);
  free(w->fdp);
  free(w->fdm);
  free(w->sw);
  free(w->swnew);
  free(w->dscale);
  free(w->dmax);
  free(w->costs);
  free(w->nullstep);
  sbai_normal_free(&w->ne);
  sbai_solver_close(&w->solver);
}

static int work_alloc(const struct sbai_problem *pb,
                      const struct sba_options *o, struct lm_work *w)
{
  const size_t nx = (size_t)pb->nvis * pb->mnp + 1;
  const size_t nj =
      (size_t)pb->nvis * pb->mnp * (pb->cnp + pb->pnp + pb->gnp) + 1;
  memset(w, 0, sizeof *w);
  w->e = malloc(nx * sizeof(double));
  w->jac = sbai_big_alloc(nj * sizeof(double)); /* the largest buffer */
  w->pnew = malloc((pb->nparams + 1) * sizeof(double));
  w->dp = malloc((pb->nparams + 1) * sizeof(double));
  if (!pb->fjac) {
    w->fdp = malloc(nx * sizeof(double));
    w->fdm = malloc(nx * sizeof(double));
  }
  if (o->robust != SBA_ROBUST_NONE) {
    w->sw = malloc(((size_t)pb->nvis + 1) * sizeof(double));
    w->swnew = malloc(((size_t)pb->nvis + 1) * sizeof(double));
  }
  if (o->damping == SBA_DAMP_MARQUARDT) {
    w->dscale = malloc((pb->nparams + 1) * sizeof(double));
    w->dmax = calloc(pb->nparams + 1, sizeof(double));
  }
  if (o->stall_tol > 0.0) { /* a window beyond itmax never closes */
    w->nstall = o->stall_window < o->itmax ? o->stall_window : o->itmax;
    w->costs = malloc(((size_t)w->nstall + 1) * sizeof(double));
    w->nullstep = malloc((size_t)w->nstall + 1);
  }
  if (!w->e || !w->jac || !w->pnew || !w->dp ||
      (!pb->fjac && (!w->fdp || !w->fdm)) ||
      (o->robust != SBA_ROBUST_NONE && (!w->sw || !w->swnew)) ||
      (o->damping == SBA_DAMP_MARQUARDT && (!w->dscale || !w->dmax)) ||
      (o->stall_tol > 0.0 && (!w->costs || !w->nullstep)) ||
      sbai_normal_alloc(pb, &w->ne) || sbai_solver_open(&w->solver, pb, o)) {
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

static double sq_norm(const double *v, size_t len)
{
  double s = 0.0;
  size_t q;
  for (q = 0; q < len; ++q) s += v[q] * v[q];
  return s;
}

/* A distributed adjustment (pb->dist, sba_internal.h): every scalar the
   loop tests is summed (or maximized) over the ranks, so that every rank
   takes the same branch; serially these are the local values. */
static void all_reduce(const struct sbai_problem *pb, double *v, int n,
                       int max)
{
  if (pb->dist) pb->dist->reduce(pb->dist->ctx, v, n, max);
}

static double all_sum(const struct sbai_problem *pb, double v)
{
  all_reduce(pb, &v, 1, 0);
  return v;
}

/* ok on every rank */
static int all_true(const struct sbai_problem *pb, int ok)
{
  double bad = !ok;
  all_reduce(pb, &bad, 1, 1);
  return bad == 0.0;
}

/* ||v||^2 over the parameters, the ghost cameras' copies left out */
static double par_norm2(const struct sbai_problem *pb, const double *v,
                        size_t np)
{
  const size_t lo = pb->dist ? pb->dist->ghost_lo : np;
  const size_t hi = pb->dist ? pb->dist->ghost_hi : np;
  return all_sum(pb, sq_norm(v, lo) + sq_norm(v + hi, np - hi));
}

/* the camera sums of the normal equations (U_j, eps_a_j) completed over
   the ranks, and diagmax with them: 0 or SBA_ERROR */
static int normal_sums(const struct sbai_problem *pb, struct sbai_normal *ne)
{
  const int cnp = pb->cnp;
  int j, c;
  if (!pb->dist) return 0;
  if (pb->dist->cam_sum(pb->dist->ctx, ne->U, cnp * cnp) ||
      pb->dist->cam_sum(pb->dist->ctx, ne->g, cnp))
    return SBA_ERROR;
  for (j = 0; j < pb->m; ++j)
    for (c = 0; c < cnp; ++c) {
      const double d = ne->U[((size_t)j * cnp + c) * cnp + c];
      if (d > ne->diagmax) ne->diagmax = d;
    }
  all_reduce(pb, &ne->diagmax, 1, 1);
  return 0;
}

/* rho(s) and sqrt(rho'(s)) of the robust cost with scale c */
static double robust_rho(int kind, double s, double c, double *sqrtw)
{
  const double c2 = c * c;
  if (kind == SBA_ROBUST_HUBER) {
    if (s <= c2) {
      *sqrtw = 1.0;
      return s;
    }
    *sqrtw = sqrt(c / sqrt(s));
    return 2.0 * c * sqrt(s) - c2;
  }
  if (kind == SBA_ROBUST_CAUCHY) {
    *sqrtw = 1.0 / sqrt(1.0 + s / c2);
    return c2 * log1p(s / c2);
  }
  *sqrtw = 1.0;
  return s;
}

/* e = R (x - hx) for every measurement (e may be hx), then, with a robust
   cost, scaled by sqrt(rho'(s)) (sqrt weights into sw).  Returns the cost
   F = sum rho(s) and puts the plain sum of s into *sq. */
static double residuals(const struct sbai_problem *pb,
                        const struct sba_options *o, const double *hx,
                        double *e, double *sw, double *sq)
{
  const int mnp = pb->mnp;
  const size_t len = (size_t)pb->nvis * mnp;
  double cost = 0.0, plain = 0.0;
  size_t q;
  int k, r, t;

  for (q = 0; q < len; ++q) e[q] = pb->x[q] - hx[q];
  for (k = 0; k < pb->nvis; ++k) {
    double *ek = e + (size_t)k * mnp, s2 = 0.0;
    if (pb->wfac) {
      const double *R = pb->wfac + (size_t)k * mnp * mnp;
      for (r = mnp - 1; r >= 0; --r) { /* R lower: row r needs ek[0..r] */
        double v = 0.0;
        for (t = 0; t <= r; ++t) v += R[r * mnp + t] * ek[t];
        ek[r] = v;
      }
    }
    for (r = 0; r < mnp; ++r) s2 += ek[r] * ek[r];
    plain += s2;
    if (sw) {
      const double c =
          o->robust_scales ? o->robust_scales[k] : o->robust_scale;
      cost += robust_rho(o->robust, s2, c, &sw[k]);
      for (r = 0; r < mnp; ++r) ek[r] *= sw[k];
    }
  }
  *sq = plain;
  return sw ? cost : plain;
}

/* residuals() of e in place, then the cost F and the plain sum of squares
   (*sq), summed over the ranks */
static double cost_all(const struct sbai_problem *pb,
                       const struct sba_options *o, double *e, double *sw,
                       double *sq)
{
  double sums[2];
  sums[0] = residuals(pb, o, e, e, sw, &sums[1]);
  all_reduce(pb, sums, 2, 0);
  *sq = sums[1];
  return sums[0];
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

/* measurement k's Jacobian blocks whitened and robustly weighted */
static void weigh_block(const struct sbai_problem *pb, const struct lm_work *w,
                        int k)
{
  const int mnp = pb->mnp, cnp = pb->cnp, pnp = pb->pnp, gnp = pb->gnp;
  const size_t jstride = (size_t)mnp * (cnp + pnp);
  const size_t ccnt = (size_t)mnp * gnp;
  double *A = w->jac + (size_t)k * jstride;
  double *C = w->jac + pb->coff + (size_t)k * ccnt;
  size_t q;
  if (pb->wfac) {
    const double *R = pb->wfac + (size_t)k * mnp * mnp;
    whiten_block(R, A, mnp, cnp);
    whiten_block(R, A + (size_t)mnp * cnp, mnp, pnp);
    if (pb->ng) whiten_block(R, C, mnp, gnp);
  }
  if (w->sw) {
    for (q = 0; q < jstride; ++q) A[q] *= w->sw[k];
    for (q = 0; pb->ng && q < ccnt; ++q) C[q] *= w->sw[k];
  }
}

/* Jacobian at p (analytic or finite differences, whose func calls are
   added to *nfev), whitened, robustly weighted, masked and column-scaled
   as the options ask.  Returns 0 or SBA_ERROR (out of memory). */
static int jacobian(const struct sbai_problem *pb, const struct sba_options *o,
                    double *p, struct lm_work *w, int *nfev)
{
  const int mnp = pb->mnp, cnp = pb->cnp, pnp = pb->pnp;
  const size_t jstride = (size_t)mnp * (cnp + pnp);
  const size_t acnt = (size_t)mnp * cnp, bcnt = (size_t)mnp * pnp;
  const int gnp = pb->gnp;
  const size_t ccnt = (size_t)mnp * gnp;
  int i, k, r, c;
  size_t q;

  if (pb->fjac) {
    pb->fjac(p, (struct sba_crsm *)&pb->idx, pb->rcidxs, pb->rcsubs, w->jac,
             pb->adata);
  } else {
    const int calls = sbai_fdjac(pb, p, w->fdp, w->fdm, w->jac);
    if (calls < 0) return SBA_ERROR;
    *nfev += calls;
  }
  /* the blocks of fixed cameras and points may be garbage (sba's
     contract): zeroed, they take no part in anything, the finite check
     included */
  if (pb->mcon || pb->ncon || o->cam_fixed || o->pt_fixed)
    for (i = 0; i < pb->n; ++i) /* measurement k: point i, camera colidx[k] */
      for (k = pb->idx.rowptr[i]; k < pb->idx.rowptr[i + 1]; ++k) {
        double *A = w->jac + (size_t)k * jstride, *B = A + acnt;
        const int j = pb->idx.colidx[k];
        if (j < pb->mcon || (o->cam_fixed && o->cam_fixed[j]))
          memset(A, 0, acnt * sizeof(double));
        if (i < pb->ncon || (o->pt_fixed && o->pt_fixed[i]))
          memset(B, 0, bcnt * sizeof(double));
      }
  if (pb->ng) /* C_ij: zero for a camera without a block, or a fixed one */
    for (k = 0; k < pb->nvis; ++k) {
      const int h = pb->cam_group[pb->idx.colidx[k]];
      if (h < 0 || (pb->gfix && pb->gfix[h]))
        memset(w->jac + pb->coff + (size_t)k * ccnt, 0, ccnt * sizeof(double));
    }
  /* the finite check is made on the normal equations (normal_ok); the
     weights are applied in the pass of the column norms with Marquardt
     damping (one pass over the Jacobian fewer), else here */
  if ((pb->wfac || w->sw) && !w->dscale)
    for (k = 0; k < pb->nvis; ++k) weigh_block(pb, w, k);
  if (w->dscale) { /* Marquardt: unit-norm columns, D^-1/2 in dscale */
    double *ds = w->dscale, *dsb = ds + (size_t)pb->m * cnp;
    const int weigh = pb->wfac || w->sw;
    memset(ds, 0, pb->nparams * sizeof(double));
    for (i = 0; i < pb->n; ++i)
      for (k = pb->idx.rowptr[i]; k < pb->idx.rowptr[i + 1]; ++k) {
        const double *A = w->jac + (size_t)k * jstride, *B = A + acnt;
        double *da = ds + (size_t)pb->idx.colidx[k] * cnp;
        double *db = dsb + (size_t)i * pnp;
        if (weigh) weigh_block(pb, w, k);
        for (r = 0; r < mnp; ++r) {
          for (c = 0; c < cnp; ++c) da[c] += A[r * cnp + c] * A[r * cnp + c];
          for (c = 0; c < pnp; ++c) db[c] += B[r * pnp + c] * B[r * pnp + c];
        }
      }
    for (k = 0; pb->ng && k < pb->nvis; ++k) {
      const int h = pb->cam_group[pb->idx.colidx[k]];
      const double *C = w->jac + pb->coff + (size_t)k * ccnt;
      double *dg = ds + pb->goff + (size_t)(h < 0 ? 0 : h) * gnp;
      if (h < 0) continue;
      for (r = 0; r < mnp; ++r)
        for (c = 0; c < gnp; ++c) dg[c] += C[r * gnp + c] * C[r * gnp + c];
    }
    if (pb->dist && pb->dist->cam_sum(pb->dist->ctx, ds, cnp))
      return SBA_ERROR;
    for (q = 0; q < pb->nparams; ++q) { /* the floor of D */
      if (ds[q] > w->dmax[q]) w->dmax[q] = ds[q];
      if (ds[q] < MARQ_FLOOR * w->dmax[q]) ds[q] = MARQ_FLOOR * w->dmax[q];
    }
    for (q = 0; q < pb->nparams; ++q)
      ds[q] = ds[q] > 0.0 ? 1.0 / sqrt(ds[q]) : 1.0;
    for (k = 0; pb->ng && k < pb->nvis; ++k) {
      const int h = pb->cam_group[pb->idx.colidx[k]];
      double *C = w->jac + pb->coff + (size_t)k * ccnt;
      const double *dg = ds + pb->goff + (size_t)(h < 0 ? 0 : h) * gnp;
      if (h < 0) continue;
      for (r = 0; r < mnp; ++r)
        for (c = 0; c < gnp; ++c) C[r * gnp + c] *= dg[c];
    }
    for (i = 0; i < pb->n; ++i)
      for (k = pb->idx.rowptr[i]; k < pb->idx.rowptr[i + 1]; ++k) {
        double *A = w->jac + (size_t)k * jstride, *B = A + acnt;
        const double *da = ds + (size_t)pb->idx.colidx[k] * cnp;
        const double *db = dsb + (size_t)i * pnp;
        for (r = 0; r < mnp; ++r) {
          for (c = 0; c < cnp; ++c) A[r * cnp + c] *= da[c];
          for (c = 0; c < pnp; ++c) B[r * pnp + c] *= db[c];
        }
      }
  }
  return 0;
}

/* Every entry of the Jacobian (its blocks of free cameras and points) is
   squared into exactly one diagonal element of U_j or V_i: so J and g =
   J^T e are finite exactly when these diagonals and g are, unless a square
   overflows, which would make S unusable all the same.  Checking them
   instead of the nvis*mnp*(cnp+pnp) entries saves a pass over the largest
   buffer each iteration. */
static int normal_ok(const struct sbai_problem *pb,
                     const struct sbai_normal *ne)
{
  const int cnp = pb->cnp, pnp = pb->pnp;
  const size_t ucnt = (size_t)cnp * cnp, vcnt = (size_t)pnp * pnp;
  int j, i, c;
  for (j = 0; j < pb->m; ++j)
    for (c = 0; c < cnp; ++c)
      if (!isfinite(ne->U[(size_t)j * ucnt + (size_t)c * (cnp + 1)]))
        return 0;
  for (i = 0; i < pb->n; ++i)
    for (c = 0; c < pnp; ++c)
      if (!isfinite(ne->V[(size_t)i * vcnt + (size_t)c * (pnp + 1)]))
        return 0;
  for (i = 0; i < pb->ng; ++i)
    for (c = 0; c < pb->gnp; ++c)
      if (!isfinite(ne->G[(size_t)i * pb->gnp * pb->gnp +
                          (size_t)c * (pb->gnp + 1)]))
        return 0;
  return all_finite(ne->g, pb->nparams);
}

/* Where the step dp (in the scale of ne, the normal equations it was
   solved with, dL their predicted reduction) lies against J: *ddp2 =
   dp^T D dp, D = diag(J^T J) from the diagonals of U and V, and *jdp2 =
   ||J dp||^2 = 2 dp^T g - dL, since the model's reduction is
   dL = 2 dp^T g - ||J dp||^2 (for the direct solvers up to the rounding
   of the solve).  O(parameters), no pass over the Jacobian.  Their ratio
   is the Rayleigh quotient of the column-normalized D^-1/2 J^T J D^-1/2
   along D^1/2 dp, invariant to the units of the parameters: about 1 for
   a step the measurements determine, near 0 for one in the null space of
   J (the gauge, the depths of points seen from one centre). */
static void step_in_j(const struct sbai_problem *pb,
                      const struct sbai_normal *ne, const double *dp,
                      double dL, double *jdp2, double *ddp2)
{
  const int cnp = pb->cnp, pnp = pb->pnp;
  const double *db = dp + (size_t)pb->m * cnp;
  double d = 0.0, dg = 0.0;
  size_t q;
  int j, i, c;
  double sums[2];
  for (j = 0; j < pb->m; ++j)
    for (c = 0; c < cnp; ++c)
      if (!pb->dist || (size_t)j * cnp < pb->dist->ghost_lo ||
          (size_t)j * cnp >= pb->dist->ghost_hi)
        d += ne->U[((size_t)j * cnp + c) * cnp + c] *
             dp[(size_t)j * cnp + c] * dp[(size_t)j * cnp + c];
  for (i = 0; i < pb->n; ++i)
    for (c = 0; c < pnp; ++c)
      d += ne->V[((size_t)i * pnp + c) * pnp + c] * db[(size_t)i * pnp + c] *
           db[(size_t)i * pnp + c];
  for (q = 0; q < pb->nparams; ++q)
    if (!pb->dist || q < pb->dist->ghost_lo || q >= pb->dist->ghost_hi)
      dg += dp[q] * ne->g[q];
  sums[0] = d, sums[1] = dg;
  all_reduce(pb, sums, 2, 0);
  d = sums[0], dg = sums[1];
  *ddp2 = d;
  *jdp2 = 2.0 * dg - dL > 0.0 ? 2.0 * dg - dL : 0.0;
}

static double now(void)
{
  struct timespec ts;
  clock_gettime(CLOCK_MONOTONIC, &ts);
  return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

/* ||J^T e||_inf of the unscaled problem (g is J'^T e' with Marquardt) */
static double grad_inf(const struct lm_work *w, size_t np)
{
  double s = 0.0, v;
  size_t q;
  for (q = 0; q < np; ++q) {
    v = fabs(w->dscale ? w->ne.g[q] / w->dscale[q] : w->ne.g[q]);
    if (v > s) s = v;
  }
  return s;
}

static double grad_inf_all(const struct sbai_problem *pb,
                           const struct lm_work *w, size_t np)
{
  double s = grad_inf(w, np);
  all_reduce(pb, &s, 1, 1);
  return s;
}

/* The stagnation stop (stall_tol > 0), after the nacc-th accepted step,
   of cost e2 and step_in_j's jdp2, ddp2: records them, then returns 0
   while the cost fell by stall_tol * e2 or more over the last nstall
   accepted steps.  Else the stop: SBA_STOP_NULL_SPACE when at least half
   of these steps lay in the null space of J -- large, dp^T D dp >= e2 /
   10 (had J seen the step, it would have been worth a tenth of the cost
   or more), with a negligible predicted reduction, ||J dp||^2 <= 1e-3
   dp^T D dp: the parameters drift along directions the measurements do
   not determine, such as the gauge or the depths of a scene seen from one
   centre -- and SBA_STOP_STAGNATION otherwise (steps that shrink as they
   converge are small).  The constants are measured (docs/algorithm.md,
   "Stagnation"). */
static int stalled(struct lm_work *w, const struct sba_options *o, int nacc,
                   double e2, double jdp2, double ddp2)
{
  const int W = w->nstall;
  int a, nnull = 0;
  w->costs[nacc % (W + 1)] = e2;
  w->nullstep[nacc % (W + 1)] = ddp2 >= 0.1 * e2 && jdp2 <= 1e-3 * ddp2;
  if (nacc < W || w->costs[(nacc - W) % (W + 1)] - e2 >= o->stall_tol * e2)
    return 0;
  for (a = nacc - W + 1; a <= nacc; ++a) nnull += w->nullstep[a % (W + 1)];
  return 2 * nnull >= W ? SBA_STOP_NULL_SPACE : SBA_STOP_STAGNATION;
}

static int levmar(struct sbai_problem *pb, double *p,
                  const struct sba_options *o, struct sba_result *res,
                  struct sbai_tuner *tu);

/* The one place the threads of a call are decided: o->nthreads (0: the
   OpenMP default of the calling thread, used or not as tuner.h says;
   n: n, at most that default), kept in pb->nthreads for the call's work
   ranges and scratch, and in pb->team for each phase; the caller's
   OpenMP settings are not changed. */
int sbai_levmar(struct sbai_problem *pb, double *p,
                const struct sba_options *o, struct sba_result *res)
{
  struct sbai_tuner tu;
#ifdef _OPENMP
  const int nmax = omp_get_max_threads();
  pb->nthreads = o->nthreads > 0 && o->nthreads < nmax ? o->nthreads : nmax;
#else
  pb->nthreads = 1;
#endif
  if (pb->nthreads < 1) pb->nthreads = 1;
  pb->team = sbai_tune_init(&tu, pb->nthreads, o->nthreads > 0,
                            sbai_tune_work(pb), SAY_STEP(pb));
  /* a problem too small for threads gets no per-thread scratch or work
     ranges either */
  pb->nthreads = tu.nmax;
  return levmar(pb, p, o, res, &tu);
}

/* the parameters of the cameras and points not held fixed */
static long free_parameters(const struct sbai_problem *pb,
                            const struct sba_options *o)
{
  long cams = 0, pts = 0, shr = 0;
  int j, i, h;
  for (j = pb->mcon; j < pb->m; ++j) cams += !(o->cam_fixed && o->cam_fixed[j]);
  for (i = pb->ncon; i < pb->n; ++i) pts += !(o->pt_fixed && o->pt_fixed[i]);
  for (h = 0; h < pb->ng; ++h) shr += !(pb->gfix && pb->gfix[h]);
  return cams * pb->cnp + pts * pb->pnp + shr * pb->gnp;
}

/* The state after iteration it->iteration (0: the start): the progress
   line (verbose >= 1) and the callback.  Returns SBA_STOP_CALLBACK when
   the callback asks to stop an adjustment that would go on, else 0. */
static int tell(const struct sbai_problem *pb, const struct sba_options *o,
                const struct sbai_solver *sv, struct sba_iteration *it)
{
  char cg[48] = "", sq[48] = "";
  if (sv->type->iterative)
    snprintf(cg, sizeof cg, ", %ld CG iterations", it->cg_iterations);
  if (o->robust != SBA_ROBUST_NONE)
    snprintf(sq, sizeof sq, " (squared error %.6g)", it->sqerror);
  if (it->iteration == 0)
    sbai_say(&pb->log, SBA_MSG_INFO,
             "sba: start: cost %.6g%s, ||J^T e||_inf %.4g, mu %.4g, "
             "solver %s", it->error, sq, it->grad_inf, it->mu,
             sv->type->name);
  else
    sbai_say(&pb->log, SAY_ITER(pb),
             "sba: iteration %d: cost %.6g%s, ||J^T e||_inf %.4g, ||dp|| "
             "%.4g, mu %.4g, %s (%d solve%s%s), %.3f s",
             it->iteration, it->error, sq, it->grad_inf, sqrt(it->dp_norm2),
             it->mu, it->accepted ? "step accepted" : "no step accepted",
             it->solves, it->solves == 1 ? "" : "s", cg, it->elapsed);
  if (o->callback && o->callback(it, o->cbdata) && !it->stop_reason)
    return SBA_STOP_CALLBACK;
  return 0;
}

static int levmar(struct sbai_problem *pb, double *p,
                  const struct sba_options *o, struct sba_result *res,
                  struct sbai_tuner *tu)
{
  const double eps1 = o->eps1, eps2 = o->eps2, eps3 = o->eps3;
  const double eps4 = o->eps4;
  const size_t np = pb->nparams, nx = (size_t)pb->nvis * pb->mnp;
  /* relative rounding noise of a sum of nx squared residuals */
  const double noise = 10.0 * DBL_EPSILON * sqrt(all_sum(pb, (double)nx) + 1.0);
  struct lm_work w;
  double e2, e2init, sq, sqinit, enew2 = 0.0, sqnew = 0.0, p2, dp2 = 0.0;
  double ginf = 0.0, mu = 0.0, nu = 2.0, dL = 0.0, rho = 0.0, t, t0;
  double tf = 0.0, tj = 0.0, tn = 0.0, ts = 0.0, tstart = now();
  double gnorm = 0.0, gnorm0 = 1.0, dmax;
  int stop = 0, k = 0, nfev = 0, njev = 0, nlss = 0, rc, fail, st;
  int nacc = 0, prevback = 0;
  long cgits = 0;
  struct sba_iteration it;
  struct sbai_solve_in in;
  struct sbai_solve_out out;
  size_t q;

#define TIMED(acc, stmt) (t0 = now(), (stmt), t0 = now() - t0, (acc) += t0)
#define TUNED(ph, acc, stmt) (TIMED(acc, stmt), sbai_tune_add(tu, ph, t0, 1))
  rc = work_alloc(pb, o, &w);
  if (pb->dist && !all_true(pb, rc == 0)) { /* on any rank */
    if (rc == 0) work_free(&w);
    rc = SBA_ERROR;
  }
  if (rc) {
    sbai_error(&pb->log, "out of memory");
    return SBA_ERROR;
  }

  /* the predictions go straight into the residual buffer, which
     residuals() turns into x - hx in place */
  TUNED(PH_FUNC, tf,
        pb->func(p, &pb->idx, pb->rcidxs, pb->rcsubs, w.e, pb->adata));
  ++nfev;
  rc = all_true(pb, all_finite(w.e, nx));
  e2init = e2 = cost_all(pb, o, w.e, w.sw, &sq);
  sqinit = sq;
  if (!rc) {
    stop = SBA_STOP_NONFINITE;
    goto done;
  }
  if (!isfinite(e2)) { /* finite predictions, yet: */
    sbai_error(&pb->log,
               "the initial cost is not finite (%g): the residuals, the "
               "covariances' weights or the robust scales are out of range",
               e2);
    work_free(&w);
    return SBA_ERROR;
  }
  TUNED(PH_JAC, tj, rc = jacobian(pb, o, p, &w, &nfev));
  if (rc == SBA_ERROR) goto nomem;
  ++njev;
  TUNED(PH_NORMAL, tn, sbai_normal_build(pb, w.jac, w.e, &w.ne));
  if (normal_sums(pb, &w.ne)) goto fatal;
  if (!all_true(pb, normal_ok(pb, &w.ne))) {
    w.ne.diagmax = 0.0;
    stop = SBA_STOP_NONFINITE;
    goto done;
  }
  ginf = grad_inf_all(pb, &w, np);
  gnorm0 = gnorm = sqrt(par_norm2(pb, w.ne.g, np));
  if (!(gnorm0 > 0.0)) gnorm0 = 1.0;
  mu = o->tau * w.ne.diagmax;
  p2 = par_norm2(pb, p, np);
  if (ginf <= eps1) stop = SBA_STOP_SMALL_GRADIENT;
  else if (e2 <= eps3 * eps3) stop = SBA_STOP_SMALL_ERROR;
  else if (o->itmax <= 0) stop = SBA_STOP_ITMAX;
  memset(&it, 0, sizeof it);
  it.error = e2, it.sqerror = sq, it.grad_inf = ginf, it.mu = mu, it.p = p;
  it.elapsed = now() - tstart, it.stop_reason = stop;
  rc = tell(pb, o, &w.solver, &it);
  if (!stop) stop = rc;
  if (w.costs) w.costs[0] = e2;

  while (!stop) {
    int accepted = 0, backtracked = 0;
    double alpha = 1.0;
    const int nlss0 = nlss;
    const long cg0 = cgits;
    ++k;
    pb->team = sbai_tune_choose(tu, &pb->log, k);
    for (;;) { /* until a step is accepted or a stop test holds */
      ++nlss;
      in.mu = mu, in.gnorm = gnorm, in.gnorm0 = gnorm0;
      out.iters = 0;
      TIMED(ts, st = w.solver.type->solve(w.solver.state, pb, &w.ne, &in,
                                            w.dp, &out));
      sbai_tune_add(tu, PH_SOLVE, t0,
                    w.solver.type->iterative ? 2 + out.iters : 1);
      if (st == SBAI_FATAL) goto fatal;
      fail = st != SBAI_OK;
      cgits += out.iters;
      dL = out.dL; /* of the scaled problem: dp = D^-1/2 dp' */
      if (!fail) {
        if (w.dscale)
          for (q = 0; q < np; ++q) w.dp[q] *= w.dscale[q];
        dp2 = par_norm2(pb, w.dp, np);
        if (dp2 <= eps2 * eps2 * p2) {
          stop = SBA_STOP_SMALL_DP;
          break;
        }
        for (q = 0; q < np; ++q) w.pnew[q] = p[q] + w.dp[q];
        TUNED(PH_FUNC, tf,
              pb->func(w.pnew, &pb->idx, pb->rcidxs, pb->rcsubs, w.e,
                       pb->adata));
        ++nfev;
        if (!all_true(pb, all_finite(w.e, nx))) {
          stop = SBA_STOP_NONFINITE;
          break;
        }
        enew2 = cost_all(pb, o, w.e, w.swnew, &sqnew);
        rho = dL > 0.0 ? (e2 - enew2) / dL : -1.0;
        /* a gain predicted below the rounding noise of the cost itself
           cannot be verified: such a step counts as rejected */
        accepted = rho > 0.0 && enew2 < e2 && dL > noise * e2;
        if (!accepted && o->backtrack && !pb->direct_only && dL > noise * e2) {
          /* backtrack along dp (see the header comment) */
          double gtd = 0.0, cq, ea, sqa, dLa;
          for (q = 0; q < np; ++q) /* g^T dp', the ghost copies left out */
            if (!pb->dist || q < pb->dist->ghost_lo || q >= pb->dist->ghost_hi)
              gtd += w.ne.g[q] * (w.dscale ? w.dp[q] / w.dscale[q] : w.dp[q]);
          gtd = all_sum(pb, gtd);
          cq = enew2 - e2 + 2.0 * gtd;
          if (gtd > 0.0 && cq > 0.0) {
            const double jdp2 = 2.0 * gtd - dL;
            alpha = gtd / cq;
            if (alpha < 0.1) alpha = 0.1;
            if (alpha > 0.5) alpha = 0.5;
            for (q = 0; q < np; ++q) w.pnew[q] = p[q] + alpha * w.dp[q];
            TUNED(PH_FUNC, tf,
                  pb->func(w.pnew, &pb->idx, pb->rcidxs, pb->rcsubs, w.e,
                           pb->adata));
            ++nfev;
            if (all_true(pb, all_finite(w.e, nx))) {
              ea = cost_all(pb, o, w.e, w.swnew, &sqa);
              dLa = 2.0 * alpha * gtd - alpha * alpha * jdp2;
              sbai_say(&pb->log, SAY_STEP(pb),
                       "sba:   backtrack %.3g: actual gain %.3g, predicted %.3g",
                       alpha, e2 - ea, dLa);
              if (dLa > noise * e2 && ea < e2 && e2 - ea >= BT_MIN_RHO * dLa) {
                rho = (e2 - ea) / dLa;
                accepted = 1, backtracked = 1;
                enew2 = ea, sqnew = sqa, dL = dLa;
                for (q = 0; q < np; ++q) w.dp[q] *= alpha;
                dp2 = par_norm2(pb, w.dp, np);
              }
            }
          }
        }
        /* More damping only lowers the predicted gain: over the eigenpairs
           (l_k, v_k) of J^T J, dL = sum (v_k^T g)^2 (l_k + 2 mu) /
           (l_k + mu)^2 decreases with mu.  So once it is below the
           rounding noise of the cost, no step of this iteration can be
           accepted: the cost has reached its rounding noise, and the call
           stops here (sba 1.6 stops such runs with this reason too)
           instead of raising mu until dp is small.  Only for the exact
           (direct) solves: an inexact PCG step's dL need not decrease so. */
        if (!accepted && dL <= noise * e2 && !w.solver.type->iterative) {
          sbai_say(&pb->log, SAY_STEP(pb),
                   "sba:   try mu %.6g: predicted gain %.3g below the "
                   "rounding noise of the cost (%.3g): stop",
                   mu, dL, noise * e2);
          stop = SBA_STOP_SMALL_REDUCTION;
          break;
        }
      }
      sbai_say(&pb->log, SAY_STEP(pb),
               "sba:   try mu %.6g: %s (actual gain %.3g, predicted %.3g)",
               mu,
               fail ? "augmented system not positive definite"
                    : accepted ? "accepted" : "rejected",
               fail ? 0.0 : e2 - enew2, fail ? 0.0 : dL);
      if (accepted) {
        double *tmp;
        if (eps4 > 0.0 && sqrt(e2) - sqrt(enew2) < eps4 * sqrt(e2))
          stop = SBA_STOP_SMALL_REDUCTION;
        memcpy(p, w.pnew, np * sizeof(double));
        if (w.costs) { /* ne is still the one the step was solved with */
          double jdp2, ddp2, *dps = w.dp;
          int why;
          if (w.dscale) /* Marquardt: J D^-1/2, so the step D^1/2 dp */
            for (dps = w.pnew, q = 0; q < np; ++q)
              dps[q] = w.dp[q] / w.dscale[q];
          step_in_j(pb, &w.ne, dps, dL, &jdp2, &ddp2);
          why = stalled(&w, o, nacc + 1, enew2, jdp2, ddp2);
          if (!stop) stop = why;
        }
        tmp = w.sw, w.sw = w.swnew, w.swnew = tmp;
        e2 = enew2;
        sq = sqnew;
        p2 = par_norm2(pb, p, np);
        t = 2.0 * rho - 1.0;
        t = 1.0 - t * t * t;
        if (!backtracked) mu *= t > 1.0 / 3.0 ? t : 1.0 / 3.0;
        else if (prevback) mu /= alpha; /* overshooting persists */
        prevback = backtracked;
        nu = 2.0;
        if (!stop) {
          TUNED(PH_JAC, tj, rc = jacobian(pb, o, p, &w, &nfev));
          if (rc == SBA_ERROR) goto nomem;
          ++njev;
          dmax = w.ne.diagmax;
          TUNED(PH_NORMAL, tn, sbai_normal_build(pb, w.jac, w.e, &w.ne));
          if (normal_sums(pb, &w.ne)) goto fatal;
          if (!all_true(pb, normal_ok(pb, &w.ne))) {
            w.ne.diagmax = dmax; /* info[4] as before the Jacobian */
            stop = SBA_STOP_NONFINITE;
            break;
          }
          ginf = grad_inf_all(pb, &w, np);
          gnorm = sqrt(par_norm2(pb, w.ne.g, np));
          if (ginf <= eps1) stop = SBA_STOP_SMALL_GRADIENT;
        }
        break;
      }
      mu *= nu;
      nu *= 2.0;
      if (nu > NU_MAX || !isfinite(mu)) {
        stop = SBA_STOP_DAMPING;
        break;
      }
    }
    if (accepted) ++nacc;
    if (!stop && e2 <= eps3 * eps3) stop = SBA_STOP_SMALL_ERROR;
    if (!stop && k >= o->itmax) stop = SBA_STOP_ITMAX;
    it.iteration = k, it.error = e2, it.sqerror = sq, it.grad_inf = ginf;
    it.mu = mu, it.dp_norm2 = dp2, it.accepted = accepted, it.p = p;
    it.elapsed = now() - tstart, it.solves = nlss - nlss0;
    it.cg_iterations = cgits - cg0, it.stop_reason = stop;
    rc = tell(pb, o, &w.solver, &it);
    if (!stop) stop = rc;
  }

done:
  res->info[0] = res->initial_error = e2init;
  res->info[1] = res->final_error = e2;
  res->info[2] = ginf;
  res->info[3] = dp2;
  res->info[4] = w.ne.diagmax > 0.0 ? mu / w.ne.diagmax : mu;
  res->info[5] = res->iterations = k;
  res->info[6] = res->stop_reason = stop;
  res->info[7] = nfev;
  res->info[8] = njev;
  res->info[9] = nlss;
  res->initial_sqerror = sqinit;
  res->final_sqerror = sq;
  res->time_func = tf;
  res->time_jac = tj;
  res->time_normal = tn;
  res->time_solve = ts;
  res->time_total = now() - tstart;
  res->linear_solver = w.solver.type->id;
  res->cg_iterations = cgits;
  res->cameras = pb->m, res->points = pb->n;
  res->measurements = pb->nvis;
  res->parameters = free_parameters(pb, o);
  res->accepted = nacc, res->rejected = nlss - nacc;
  res->threads = tu->most;
  sbai_say(&pb->log, SAY_ITER(pb),
           "sba: stopped after %d iterations: %s (reason %d); cost %.6g "
           "(initial %.6g)",
           k, sba_stop_text(stop), stop, e2, e2init);
  work_free(&w);
  return k;
#undef TIMED
#undef TUNED

fatal: /* a solver's SBAI_FATAL */
  sbai_error(&pb->log, "the linear solver failed (out of memory, or its "
             "library reported an error)");
  work_free(&w);
  return SBA_ERROR;
nomem:
  sbai_error(&pb->log, "out of memory");
  work_free(&w);
  return SBA_ERROR;
}

/* ---- the linearization alone, for covariance.c (sba_internal.h) ---- */

void sbai_linear_free(struct sbai_linear *lin)
{
  free(lin->e);
  sbai_big_free(lin->jac);
  free(lin->sw);
  sbai_normal_free(&lin->ne);
  memset(lin, 0, sizeof *lin);
}

int sbai_linearize(const struct sbai_problem *pb, const struct sba_options *o,
                   double *p, struct sbai_linear *lin)
{
  const size_t nx = (size_t)pb->nvis * pb->mnp;
  struct lm_work w;
  int nfev = 0, ret = SBA_ERROR;

  memset(lin, 0, sizeof *lin);
  memset(&w, 0, sizeof w);
  w.e = malloc((nx + 1) * sizeof(double));
  w.jac = sbai_big_alloc(((size_t)pb->nvis * pb->mnp *
                              (pb->cnp + pb->pnp + pb->gnp) +
                          1) * sizeof(double));
  if (!pb->fjac) {
    w.fdp = malloc((nx + 1) * sizeof(double));
    w.fdm = malloc((nx + 1) * sizeof(double));
  }
  if (o->robust != SBA_ROBUST_NONE)
    w.sw = malloc(((size_t)pb->nvis + 1) * sizeof(double));
  if (!w.e || !w.jac || (!pb->fjac && (!w.fdp || !w.fdm)) ||
      (o->robust != SBA_ROBUST_NONE && !w.sw) ||
      sbai_normal_alloc(pb, &w.ne))
    goto nomem;
  pb->func(p, (struct sba_crsm *)&pb->idx, pb->rcidxs, pb->rcsubs, w.e,
           pb->adata);
  if (!all_finite(w.e, nx)) {
    sbai_error(&pb->log, "the predictions at p are not finite");
    goto done;
  }
  lin->cost = residuals(pb, o, w.e, w.e, w.sw, &lin->sqerror);
  if (!isfinite(lin->cost)) {
    sbai_error(&pb->log, "the cost at p is not finite (%g)", lin->cost);
    goto done;
  }
  if (jacobian(pb, o, p, &w, &nfev)) goto nomem;
  sbai_normal_build(pb, w.jac, w.e, &w.ne);
  if (!normal_ok(pb, &w.ne)) {
    sbai_error(&pb->log, "the Jacobian at p is not finite");
    goto done;
  }
  lin->e = w.e, lin->jac = w.jac, lin->sw = w.sw, lin->ne = w.ne;
  w.e = w.jac = w.sw = NULL; /* now lin's */
  memset(&w.ne, 0, sizeof w.ne);
  ret = 0;
  goto done;
nomem:
  sbai_error(&pb->log, "out of memory");
done:
  work_free(&w);
  return ret;
}
