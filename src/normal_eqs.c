/*
 * normal_eqs.c: the blocks of the normal equations, paper eqs. 11-14:
 *   U_j = sum_i A_ij^T A_ij,  V_i = sum_j B_ij^T B_ij,
 *   eps_a_j = sum_i A_ij^T e_ij,  eps_b_i = sum_j B_ij^T e_ij,
 * from Jacobian blocks and residuals already whitened by the measurement
 * covariances (weights.c), so that Sigma^-1 does not appear.  Only the
 * blocks of free cameras (j >= mcon) and points (i >= ncon) are formed.
 * The W_ij = A_ij^T B_ij of eq. 11 are not stored: the solvers compute
 * them from the Jacobian blocks where they use them (schur.c, pcg.c), which
 * saves nvis*cnp*pnp doubles, as much memory as the Jacobian itself.
 */
#include <stdlib.h>
#include <string.h>

#include "sba_internal.h"

int sbai_normal_alloc(const struct sbai_problem *pb, struct sbai_normal *ne)
{
  const size_t cnp = (size_t)pb->cnp, pnp = (size_t)pb->pnp;
  memset(ne, 0, sizeof *ne);
  if (cnp) ne->U = malloc((size_t)pb->m * cnp * cnp * sizeof(double));
  if (pnp) ne->V = malloc((size_t)pb->n * pnp * pnp * sizeof(double));
  ne->g = malloc((pb->nparams + 1) * sizeof(double));
  if ((cnp && !ne->U) || (pnp && !ne->V) || !ne->g) {
    sbai_normal_free(ne);
    return SBA_ERROR;
  }
  return 0;
}

void sbai_normal_free(struct sbai_normal *ne)
{
  free(ne->U);
  free(ne->V);
  free(ne->g);
  memset(ne, 0, sizeof *ne);
}

#define OMP_FOR SBAI_OMP(omp parallel for schedule(static) num_threads(pb->nthreads))

/* camera j: U_j = sum_i A_ij^T A_ij (upper triangle), eps_a_j = sum_i
   A_ij^T e_ij, over its measurements in increasing point order */
SBAI_INLINE void camera_pass(const struct sbai_problem *pb, const double *jac,
                         const double *e, struct sbai_normal *ne, int j,
                         const int cnp, const int pnp, const int mnp)
{
  const size_t jstride = (size_t)mnp * (cnp + pnp);
  double *U = ne->U + (size_t)j * cnp * cnp, *ga = ne->g + (size_t)j * cnp;
  int q, r, c, t;
  for (q = pb->cam_ptr[j]; q < pb->cam_ptr[j + 1]; ++q) {
    const int k = pb->cam_meas[q];
    const double *A = jac + (size_t)k * jstride, *ek = e + (size_t)k * mnp;
    for (r = 0; r < cnp; ++r) {
      double s = 0.0;
      for (t = 0; t < mnp; ++t) s += A[t * cnp + r] * ek[t];
      ga[r] += s;
      for (c = r; c < cnp; ++c) {
        double v = 0.0;
        for (t = 0; t < mnp; ++t) v += A[t * cnp + r] * A[t * cnp + c];
        U[r * cnp + c] += v;
      }
    }
  }
}

/* point i: V_i = sum_j B_ij^T B_ij (upper triangle), eps_b_i = sum_j
   B_ij^T e_ij */
SBAI_INLINE void point_pass(const struct sbai_problem *pb, const double *jac,
                        const double *e, struct sbai_normal *ne, int i,
                        const int cnp, const int pnp, const int mnp)
{
  const size_t jstride = (size_t)mnp * (cnp + pnp);
  double *V = ne->V + (size_t)i * pnp * pnp;
  double *gb = ne->g + (size_t)pb->m * cnp + (size_t)i * pnp;
  int k, r, c, t;
  for (k = pb->idx.rowptr[i]; k < pb->idx.rowptr[i + 1]; ++k) {
    const double *B = jac + (size_t)k * jstride + mnp * cnp;
    const double *ek = e + (size_t)k * mnp;
    for (r = 0; r < pnp; ++r) {
      double s = 0.0;
      for (t = 0; t < mnp; ++t) s += B[t * pnp + r] * ek[t];
      gb[r] += s;
      for (c = r; c < pnp; ++c) {
        double v = 0.0;
        for (t = 0; t < mnp; ++t) v += B[t * pnp + r] * B[t * pnp + c];
        V[r * pnp + c] += v;
      }
    }
  }
}

/* the two passes compiled with constant block sizes for the common models
   (so that the small products unroll), and once generic; each output is
   written by one thread in a fixed order */
#define DEFINE_PASSES(SUF, CNP, PNP, MNP)                                     \
  static void passes##SUF(const struct sbai_problem *pb, const double *jac,   \
                          const double *e, struct sbai_normal *ne)            \
  {                                                                           \
    int i, t;                                                                 \
    if (pb->cnp) {                                                            \
      OMP_FOR                                                                 \
      for (t = 0; t < pb->m; ++t) {                                           \
        const int j = pb->cam_order ? pb->cam_order[t] : t; /* locality */   \
        if (j >= pb->mcon) camera_pass(pb, jac, e, ne, j, CNP, PNP, MNP);     \
      }                                                                       \
    }                                                                         \
    if (pb->pnp) {                                                            \
      OMP_FOR                                                                 \
      for (i = pb->ncon; i < pb->n; ++i)                                      \
        point_pass(pb, jac, e, ne, i, CNP, PNP, MNP);                         \
    }                                                                         \
  }
#define PASSES_FOR(a, b, C, P, M) DEFINE_PASSES(_##C##_##P##_##M, C, P, M)
SBAI_BLOCK_SIZES(PASSES_FOR, ~, ~)
DEFINE_PASSES(_gen, pb->cnp, pb->pnp, pb->mnp)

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
  const size_t ucnt = (size_t)cnp * cnp, vcnt = (size_t)pnp * pnp;
  double d;
  int i, j;

  if (cnp) memset(ne->U, 0, (size_t)pb->m * ucnt * sizeof(double));
  if (pnp) memset(ne->V, 0, (size_t)pb->n * vcnt * sizeof(double));
  memset(ne->g, 0, pb->nparams * sizeof(double));

  ne->jac = jac;
#define PASSES_IF(a, b, C, P, M)                                              \
  if (cnp == C && pnp == P && mnp == M) passes_##C##_##P##_##M(pb, jac, e, ne); \
  else
  SBAI_BLOCK_SIZES(PASSES_IF, ~, ~)
  passes_gen(pb, jac, e, ne);

  ne->diagmax = 0.0;
  for (j = pb->mcon; cnp && j < pb->m; ++j)
    if ((d = symmetrize(ne->U + (size_t)j * ucnt, cnp)) > ne->diagmax)
      ne->diagmax = d;
  for (i = pb->ncon; pnp && i < pb->n; ++i)
    if ((d = symmetrize(ne->V + (size_t)i * vcnt, pnp)) > ne->diagmax)
      ne->diagmax = d;
}
