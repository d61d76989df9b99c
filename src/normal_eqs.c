/*
 * normal_eqs.c: the blocks of the normal equations, paper eqs. 11-14:
 *   U_j = sum_i A_ij^T A_ij,  V_i = sum_j B_ij^T B_ij,
 *   eps_a_j = sum_i A_ij^T e_ij,  eps_b_i = sum_j B_ij^T e_ij,
 * from Jacobian blocks and residuals already whitened by the measurement
 * covariances (weights.c), so that Sigma^-1 does not appear.  Only the
 * blocks of free cameras (j >= mcon) and points (i >= ncon) are formed.
 * The W_ij = A_ij^T B_ij of eq. 11 are not stored: the solvers compute
 * them from the Jacobian blocks where they use them (schur.c, solver_pcg.c), which
 * saves nvis*cnp*pnp doubles, as much memory as the Jacobian itself.
 */
#include <stdlib.h>
#include <string.h>

#include "sba_internal.h"

#ifdef _OPENMP
#include <omp.h>
#define sbai_num_threads() omp_get_num_threads()
#define sbai_thread_num() omp_get_thread_num()
#else
#define sbai_num_threads() 1
#define sbai_thread_num() 0
#endif

int sbai_normal_alloc(const struct sbai_problem *pb, struct sbai_normal *ne)
{
  const size_t cnp = (size_t)pb->cnp, pnp = (size_t)pb->pnp;
  memset(ne, 0, sizeof *ne);
  if (cnp) ne->U = malloc((size_t)pb->m * cnp * cnp * sizeof(double));
  if (pnp) ne->V = malloc((size_t)pb->n * pnp * pnp * sizeof(double));
  ne->g = malloc((pb->nparams + 1) * sizeof(double));
  if (pb->ng) {
    const size_t gnp = (size_t)pb->gnp;
    ne->G = malloc(((size_t)pb->ng * gnp * gnp + 1) * sizeof(double));
  }
  if ((cnp && !ne->U) || (pnp && !ne->V) || !ne->g ||
      (pb->ng && !ne->G)) {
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
  free(ne->G);
  memset(ne, 0, sizeof *ne);
}


/* measurement k (point i, camera j): its share of U_j and eps_a_j (cam)
   and of V_i and eps_b_i (pt), upper triangles */
SBAI_INLINE void measurement(const double *jac, const double *e,
                             struct sbai_normal *ne, size_t gboff, int i,
                             int j, int k, int cam, int pt, const int cnp,
                             const int pnp, const int mnp)
{
  const double *A = jac + (size_t)k * mnp * (cnp + pnp), *B = A + mnp * cnp;
  const double *ek = e + (size_t)k * mnp;
  int r, c, t;
  if (cam) {
    double *U = ne->U + (size_t)j * cnp * cnp, *ga = ne->g + (size_t)j * cnp;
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
  if (pt) {
    double *V = ne->V + (size_t)i * pnp * pnp;
    double *gb = ne->g + gboff + (size_t)i * pnp;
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

/* the first of nt ranges of about equal counts in the prefix sums
   ptr[0..len] where range t starts */
static int range_start(const int *ptr, int len, int t, int nt)
{
  const double goal = (double)ptr[len] * t / nt;
  int lo = 0, hi = len;
  if (t <= 0) return 0;
  if (t >= nt) return len;
  while (lo < hi) { /* the first index with ptr >= goal */
    const int mid = lo + (hi - lo) / 2;
    if ((double)ptr[mid] < goal) lo = mid + 1;
    else hi = mid;
  }
  return lo;
}

/* One pass over the measurements in storage (point) order, so that the
   Jacobian is read once, forward, whatever the numbering of the cameras.
   With threads, each thread takes the cameras and the points of a range
   of about equal measurement counts and runs over all the points, doing
   only its own blocks: every U_j is summed over its measurements in
   increasing point order, and every V_i over its own in storage order,
   by one thread, whatever the number of threads.  Compiled with constant
   block sizes for the common models (so that the small products unroll),
   and once generic. */
#define DEFINE_PASSES(SUF, CNP, PNP, MNP)                                     \
  static void range##SUF(const struct sbai_problem *pb, const double *jac,    \
                         const double *e, struct sbai_normal *ne, int tid,    \
                         int nt)                                              \
  {                                                                           \
    const size_t gboff = (size_t)pb->m * pb->cnp;                             \
    int c0 = range_start(pb->cam_ptr, pb->m, tid, nt);                        \
    const int c1 = range_start(pb->cam_ptr, pb->m, tid + 1, nt);              \
    int p0 = range_start(pb->idx.rowptr, pb->n, tid, nt);                     \
    const int p1 = range_start(pb->idx.rowptr, pb->n, tid + 1, nt);           \
    int i, k;                                                                 \
    if (c0 < pb->mcon) c0 = pb->mcon;                                         \
    if (p0 < pb->ncon) p0 = pb->ncon;                                         \
    if (!pb->cnp) c0 = c1; /* no camera blocks */                             \
    if (!pb->pnp) p0 = p1; /* no point blocks */                              \
    for (i = 0; i < pb->n; ++i) {                                             \
      const int pt = i >= p0 && i < p1;                                       \
      for (k = pb->idx.rowptr[i]; k < pb->idx.rowptr[i + 1]; ++k) {          \
        const int j = pb->idx.colidx[k], cam = j >= c0 && j < c1;             \
        if (cam || pt)                                                        \
          measurement(jac, e, ne, gboff, i, j, k, cam, pt, CNP, PNP, MNP);    \
      }                                                                       \
    }                                                                         \
  }                                                                           \
  static void passes##SUF(const struct sbai_problem *pb, const double *jac,   \
                          const double *e, struct sbai_normal *ne)            \
  {                                                                           \
    if (pb->team > 1) { /* else no parallel region at all */                  \
      SBAI_OMP(omp parallel num_threads(pb->team))                            \
      range##SUF(pb, jac, e, ne, sbai_thread_num(), sbai_num_threads());      \
    } else {                                                                  \
      range##SUF(pb, jac, e, ne, 0, 1);                                       \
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
  if (pb->ng) sbai_shared_normal(pb, jac, e, ne);
}
