/*
 * smallmat.c: kernels for the small dense blocks of bundle adjustment:
 * the Cholesky factor and the inverse of a symmetric positive definite
 * k x k block (the V*_i of paper eq. 23, the measurement covariances of
 * eq. 10).  Row-major, in place, no allocation.  The inline kernels are
 * in smallmat.h.
 */
#include <math.h>

#include "smallmat.h"

int sbai_chol_lower(double *a, int k)
{
  int i, j, t;
  double d, s;

  for (j = 0; j < k; ++j) {
    d = a[j * k + j];
    for (t = 0; t < j; ++t) d -= a[j * k + t] * a[j * k + t];
    if (!(d > 0.0)) return -1; /* also rejects NaN */
    d = sqrt(d);
    a[j * k + j] = d; /* L(j,j) */
    for (i = j + 1; i < k; ++i) {
      s = a[i * k + j];
      for (t = 0; t < j; ++t) s -= a[i * k + t] * a[j * k + t];
      a[i * k + j] = s / d; /* L(i,j), column j of L done below row j */
    }
  }
  return 0;
}

int sbai_spd_inverse(double *a, int k)
{
  int i, j, r, c, t;
  double s;

  if (k == 1) {
    if (!(a[0] > 0.0)) return -1;
    a[0] = 1.0 / a[0];
    return 0;
  }
  if (sbai_chol_lower(a, k)) return -1;
  /* lower triangle := X = L^-1, column by column */
  for (j = 0; j < k; ++j) {
    a[j * k + j] = 1.0 / a[j * k + j];
    for (i = j + 1; i < k; ++i) {
      s = 0.0;
      for (t = j; t < i; ++t) s += a[i * k + t] * a[t * k + j];
      a[i * k + j] = -s / a[i * k + i]; /* X(i,j); L(i,i) not yet inverted */
    }
  }
  /* a^-1 = X^T X; column c's entries (r <= c) need X(t, r), X(t, c) for
     t >= c only, so writing them above the diagonal, the diagonal X(c,c)
     last, leaves every X entry still needed intact */
  for (c = 0; c < k; ++c)
    for (r = 0; r <= c; ++r) {
      s = 0.0;
      for (t = c; t < k; ++t) s += a[t * k + r] * a[t * k + c];
      a[r * k + c] = s;
    }
  for (r = 1; r < k; ++r)
    for (c = 0; c < r; ++c) a[r * k + c] = a[c * k + r];
  return 0;
}

