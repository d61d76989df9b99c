/*
 * normal_eqs.c: the blocks of the normal equations, paper eqs. 11-14:
 *   U_j = sum_i A_ij^T A_ij,  V_i = sum_j B_ij^T B_ij,  W_ij = A_ij^T B_ij,
 *   eps_a_j = sum_i A_ij^T e_ij,  eps_b_i = sum_j B_ij^T e_ij,
 * from Jacobian blocks and residuals already whitened by the measurement
 * covariances (weights.c), so that Sigma^-1 does not appear.  Only the
 * blocks of free cameras (j >= mcon) and points (i >= ncon) are formed.
 */
#include <stdlib.h>
#include <string.h>

#include "sba_internal.h"

int sbai_normal_alloc(const struct sbai_problem *pb, struct sbai_normal *ne)
{
  const size_t cnp = (size_t)pb->cnp, pnp = (size_t)pb->pnp;
  const int needW = cnp && pnp && pb->solver != SBA_SOLVER_PCG;

  memset(ne, 0, sizeof *ne);
  if (cnp) ne->U = malloc((size_t)pb->m * cnp * cnp * sizeof(double));
  if (pnp) ne->V = malloc((size_t)pb->n * pnp * pnp * sizeof(double));
  if (needW) /* PCG applies W through the Jacobian blocks instead */
    ne->W = malloc(((size_t)pb->nvis * cnp * pnp + 1) * sizeof(double));
  ne->g = malloc((pb->nparams + 1) * sizeof(double));
  if ((cnp && !ne->U) || (pnp && !ne->V) || (needW && !ne->W) || !ne->g) {
    sbai_normal_free(ne);
    return SBA_ERROR;
  }
  return 0;
}

void sbai_normal_free(struct sbai_normal *ne)
{
  free(ne->U);
  free(ne->V);
  free(ne->W);
  free(ne->g);
  memset(ne, 0, sizeof *ne);
}

/* c (p x q, row-major) += a^T b for a (r x p), b (r x q); upper triangle
   only when sym (then a == b, p == q) */
static void add_atb(double *c, const double *a, const double *b, int r, int p,
                    int q, int sym)
{
  int i, j, t;
  for (i = 0; i < p; ++i)
    for (j = sym ? i : 0; j < q; ++j) {
      double s = 0.0;
      for (t = 0; t < r; ++t) s += a[t * p + i] * b[t * q + j];
      c[i * q + j] += s;
    }
}

/* y (p) += a^T e for a (r x p) */
static void add_ate(double *y, const double *a, const double *e, int r, int p)
{
  int i, t;
  for (i = 0; i < p; ++i) {
    double s = 0.0;
    for (t = 0; t < r; ++t) s += a[t * p + i] * e[t];
    y[i] += s;
  }
}

/* copy the upper triangle of the k x k block a into its lower one and
   return its largest diagonal element */
static double symmetrize(double *a, int k)
{
  int r, c;
  double dmax = a[0];
  for (r = 0; r < k; ++r) {
    if (a[r * k + r] > dmax) dmax = a[r * k + r];
    for (c = 0; c < r; ++c) a[r * k + c] = a[c * k + r];
  }
  return dmax;
}

void sbai_normal_build(const struct sbai_problem *pb, const double *jac,
                       const double *e, struct sbai_normal *ne)
{
  const int cnp = pb->cnp, pnp = pb->pnp, mnp = pb->mnp;
  const size_t jstride = (size_t)mnp * (cnp + pnp);
  const size_t ucnt = (size_t)cnp * cnp, vcnt = (size_t)pnp * pnp;
  const size_t wcnt = (size_t)cnp * pnp;
  double *ga = ne->g, *gb = ne->g + (size_t)pb->m * cnp, d;
  int k, i, j;

  if (cnp) memset(ne->U, 0, (size_t)pb->m * ucnt * sizeof(double));
  if (pnp) memset(ne->V, 0, (size_t)pb->n * vcnt * sizeof(double));
  memset(ne->g, 0, pb->nparams * sizeof(double));

  for (k = 0; k < pb->nvis; ++k) {
    const double *A = jac + (size_t)k * jstride;
    const double *B = A + (size_t)mnp * cnp;
    const double *ek = e + (size_t)k * mnp;
    int cfree, pfree;
    j = pb->meas_cam[k];
    i = pb->meas_pt[k];
    cfree = cnp && j >= pb->mcon;
    pfree = pnp && i >= pb->ncon;
    if (cfree) {
      add_atb(ne->U + (size_t)j * ucnt, A, A, mnp, cnp, cnp, 1);
      add_ate(ga + (size_t)j * cnp, A, ek, mnp, cnp);
    }
    if (pfree) {
      add_atb(ne->V + (size_t)i * vcnt, B, B, mnp, pnp, pnp, 1);
      add_ate(gb + (size_t)i * pnp, B, ek, mnp, pnp);
    }
    if (cfree && pfree && ne->W) {
      double *Wk = ne->W + (size_t)k * wcnt;
      memset(Wk, 0, wcnt * sizeof(double));
      add_atb(Wk, A, B, mnp, cnp, pnp, 0);
    }
  }

  ne->diagmax = 0.0;
  for (j = pb->mcon; cnp && j < pb->m; ++j)
    if ((d = symmetrize(ne->U + (size_t)j * ucnt, cnp)) > ne->diagmax)
      ne->diagmax = d;
  for (i = pb->ncon; pnp && i < pb->n; ++i)
    if ((d = symmetrize(ne->V + (size_t)i * vcnt, pnp)) > ne->diagmax)
      ne->diagmax = d;
}
