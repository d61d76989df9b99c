/*
 * smallmat.h: kernels for the small dense blocks of bundle adjustment
 * (the A_ij, B_ij, V_i, W_ij of the sba paper, eqs. 11-23), row-major, in
 * place, no allocation.  The inline ones are called with constant block
 * sizes where the callers are specialized (SBAI_BLOCK_SIZES in
 * sba_internal.h), so that their loops unroll.
 *
 * Copyright (c) 2026 The sba developers.  BSD-2-Clause, see LICENSE.
 */
#ifndef SBA_SMALLMAT_H
#define SBA_SMALLMAT_H

#include "sba_internal.h"

/* In-place lower Cholesky factor L of the SPD k x k matrix a (a = L L^T;
   the strict upper triangle is left as it was).  0, or -1 if a is not
   numerically positive definite (a pivot <= 0 or NaN). */
int sbai_chol_lower(double *a, int k);
/* In-place inverse of the SPD k x k matrix a (both triangles read and
   written).  0 or -1. */
int sbai_spd_inverse(double *a, int k);
/* x := (a + mu I)^-1 for the SPD 3 x 3 a (lower triangle read), by
   a + mu I = L D L^T (L unit lower), X = L^-1: (a + mu I)^-1 = X^T D^-1 X;
   x != a.  0, or -1 if a pivot is not > 0 (or NaN). */
SBAI_INLINE int sbai_shifted_inverse3(const double *a, double mu, double *x)
{
  const double a0 = a[0] + mu, a4 = a[4] + mu, a8 = a[8] + mu;
  double r0, r1, r2, l10, l20, l21, e21, d, x10, x20, x21;
  if (!((d = a0) > 0.0)) return -1;
  r0 = 1.0 / d;
  l10 = a[3] * r0;
  l20 = a[6] * r0;
  if (!((d = a4 - l10 * a[3]) > 0.0)) return -1;
  r1 = 1.0 / d;
  e21 = a[7] - l20 * a[3];
  l21 = e21 * r1;
  if (!((d = a8 - l20 * a[6] - l21 * e21) > 0.0)) return -1;
  r2 = 1.0 / d;
  x10 = -l10;
  x21 = -l21;
  x20 = l21 * l10 - l20;
  x[0] = r0 + x10 * x10 * r1 + x20 * x20 * r2;
  x[1] = x[3] = x10 * r1 + x20 * x21 * r2;
  x[2] = x[6] = x20 * r2;
  x[4] = r1 + x21 * x21 * r2;
  x[5] = x[7] = x21 * r2;
  x[8] = r2;
  return 0;
}

/* x := (L L^T)^-1 b for the factor L of sbai_chol_lower (x may be b) */
SBAI_INLINE void sbai_chol_solve(const double *L, const double *b, double *x,
                                 const int k)
{
  int a, t;
  for (a = 0; a < k; ++a) { /* L y = b */
    double s = b[a];
    for (t = 0; t < a; ++t) s -= L[a * k + t] * x[t];
    x[a] = s / L[a * k + a];
  }
  for (a = k - 1; a >= 0; --a) { /* L^T x = y */
    double s = x[a];
    for (t = a + 1; t < k; ++t) s -= L[t * k + a] * x[t];
    x[a] = s / L[a * k + a];
  }
}

/* y (p) = a x for a (p x q) */
SBAI_INLINE void sbai_matvec(double *y, const double *a, const double *x,
                             const int p, const int q)
{
  int r, c;
  for (r = 0; r < p; ++r) {
    double s = 0.0;
    for (c = 0; c < q; ++c) s += a[r * q + c] * x[c];
    y[r] = s;
  }
}

/* r (pnp) += B^T (A x), or -= when sub, through u = A x (mnp scratch), for
   A (mnp x cnp) and B (mnp x pnp): W^T x = B^T A x without forming W */
SBAI_INLINE void sbai_btax(double *r, const double *A, const double *B,
                           const double *x, double *u, const int cnp,
                           const int pnp, const int mnp, const int sub)
{
  int t, c;
  for (t = 0; t < mnp; ++t) {
    double v = 0.0;
    for (c = 0; c < cnp; ++c) v += A[t * cnp + c] * x[c];
    u[t] = v;
  }
  for (c = 0; c < pnp; ++c) {
    double v = 0.0;
    for (t = 0; t < mnp; ++t) v += B[t * pnp + c] * u[t];
    if (sub) r[c] -= v;
    else r[c] += v;
  }
}
#define sbai_sub_btax(r, A, B, x, u, cnp, pnp, mnp)                           \
  sbai_btax(r, A, B, x, u, cnp, pnp, mnp, 1)

/* y (cnp) -= A^T (B t), through u = B t (mnp scratch): W t */
SBAI_INLINE void sbai_sub_atbt(double *y, const double *A, const double *B,
                               const double *t, double *u, const int cnp,
                               const int pnp, const int mnp)
{
  int r, c;
  for (r = 0; r < mnp; ++r) {
    double v = 0.0;
    for (c = 0; c < pnp; ++c) v += B[r * pnp + c] * t[c];
    u[r] = v;
  }
  for (c = 0; c < cnp; ++c) {
    double v = 0.0;
    for (r = 0; r < mnp; ++r) v += A[r * cnp + c] * u[r];
    y[c] -= v;
  }
}

/* W = A^T B (cnp x pnp) of one measurement's Jacobian blocks A (mnp x
   cnp) and B = A + mnp cnp (mnp x pnp) at jac; returns w */
SBAI_INLINE double *sbai_w_block(const double *jac, const int cnp,
                                 const int pnp, const int mnp, double *w)
{
  const double *A = jac, *B = jac + (size_t)mnp * cnp;
  int r, c, t;
  if (mnp == 2) {
    for (r = 0; r < cnp; ++r) {
      const double a0 = A[r], a1 = A[cnp + r];
      for (c = 0; c < pnp; ++c) w[r * pnp + c] = a0 * B[c] + a1 * B[pnp + c];
    }
    return w;
  }
  for (r = 0; r < cnp; ++r)
    for (c = 0; c < pnp; ++c) {
      double v = 0.0;
      for (t = 0; t < mnp; ++t) v += A[t * cnp + r] * B[t * pnp + c];
      w[r * pnp + c] = v;
    }
  return w;
}

#endif /* SBA_SMALLMAT_H */
