/*
 * weights.c: measurement covariances as whitening factors.
 *
 * With covariances Sigma_ij the cost is the Mahalanobis norm
 * sum e_ij^T Sigma_ij^-1 e_ij (paper eq. 8, 10).  Writing Sigma = L L^T
 * (Cholesky) and R = L^-1, R^T R = Sigma^-1, so the weighted problem is the
 * plain least-squares problem in the whitened residuals R e_ij and Jacobian
 * blocks R A_ij, R B_ij; the LM loop then never sees a covariance.
 */
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "smallmat.h"

/* the point of measurement k (for messages): the row of idx holding k */
static int point_of(const struct sbai_problem *pb, int k)
{
  int lo = 0, hi = pb->n; /* rowptr[lo] <= k < rowptr[hi] */
  while (hi - lo > 1) {
    const int mid = lo + (hi - lo) / 2;
    if (pb->idx.rowptr[mid] <= k) lo = mid;
    else hi = mid;
  }
  return lo;
}

int sbai_weights_from_cov(struct sbai_problem *pb, const double *covx)
{
  const int mnp = pb->mnp, sz = mnp * mnp;
  double *w, *L, tol;
  int k, r, c, t;
  double s;

  pb->wfac = NULL;
  if (!covx) return 0;
  w = malloc(((size_t)pb->nvis * sz + 1) * sizeof(double));
  L = malloc((size_t)sz * sizeof(double));
  if (!w || !L) {
    sbai_error(&pb->log, "out of memory for the measurement weights");
    free(w);
    free(L);
    return SBA_ERROR;
  }
  for (k = 0; k < pb->nvis; ++k) {
    const double *cv = covx + (size_t)k * sz;
    double *R = w + (size_t)k * sz;
    int bad = 0;
    for (r = 0; r < sz; ++r)
      if (!isfinite(cv[r])) bad = 1;
    for (r = 0; r < mnp && !bad; ++r)
      for (c = 0; c < r; ++c) {
        tol = 1e-6 * sqrt(fabs(cv[r * mnp + r] * cv[c * mnp + c]));
        if (fabs(cv[r * mnp + c] - cv[c * mnp + r]) > tol) bad = 1;
      }
    memcpy(L, cv, (size_t)sz * sizeof(double));
    if (bad || sbai_chol_lower(L, mnp)) {
      sbai_error(&pb->log,
                 "the covariance of measurement %d (point %d, camera %d) "
                 "is not symmetric positive definite",
                 k, point_of(pb, k), pb->idx.colidx[k]);
      free(w);
      free(L);
      return SBA_ERROR;
    }
    /* R = L^-1 by forward substitution, column c of the identity at a time */
    for (c = 0; c < mnp; ++c)
      for (r = 0; r < mnp; ++r) {
        if (r < c) {
          R[r * mnp + c] = 0.0;
          continue;
        }
        s = (r == c) ? 1.0 : 0.0;
        for (t = c; t < r; ++t) s -= L[r * mnp + t] * R[t * mnp + c];
        R[r * mnp + c] = s / L[r * mnp + r];
      }
  }
  free(L);
  pb->wfac = w;
  return 0;
}
