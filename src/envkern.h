/*
 * envkern.h: the two vector kernels of envchol.c, written once for any
 * vector width and included by envchol.c once per instruction set, with
 *
 *   KN(name)         the kernel's name in this set
 *   KATTR            function attributes (the target)
 *   VT, VW           the vector type and its width in doubles
 *   VLOAD(p), VSTORE(p, v), VSET1(x), VZERO()
 *   VFMA(acc, s, b)  acc + s * b,   VFNMA(acc, s, b)  acc - s * b
 *   VSUB(a, b)       a - b
 *   KRB(cw)          rows of c kept in registers for a stretch of cw
 *                    columns (cw = 4, 8, 12 or 16)
 *
 * Both compute c -= a^T b for a, b of l rows with row stride w (the rows
 * of the envelope storage), vectorized over the columns of c: every
 * element of c is the same sum, in the same order, in every kernel of a
 * set (results do not depend on how the work is cut).
 *
 * Copyright (c) 2026 The sba developers.  BSD-2-Clause, see LICENSE.
 */

/* rows i0 .. i0+RB-1 and the cw = NV*VW columns from b's column 0 of
   c -= a^T b; RB and NV compile-time constants after inlining */
KATTR KINLINE void KN(tile)(double *c, int ldc, const double *a,
                                  const double *b, int w, int l, int i0,
                                  const int RB, const int NV)
{
  VT acc[4][16 / VW > 4 ? 16 / VW : 4], bv[16 / VW > 4 ? 16 / VW : 4];
  int r, i, v;
  for (i = 0; i < RB; ++i)
    for (v = 0; v < NV; ++v) acc[i][v] = VZERO();
  for (r = 0; r < l; ++r) {
    const double *ar = a + (size_t)r * w + i0, *br = b + (size_t)r * w;
    for (v = 0; v < NV; ++v) bv[v] = VLOAD(br + v * VW);
    for (i = 0; i < RB; ++i) {
      const VT s = VSET1(ar[i]);
      for (v = 0; v < NV; ++v) acc[i][v] = VFMA(acc[i][v], s, bv[v]);
    }
  }
  for (i = 0; i < RB; ++i)
    for (v = 0; v < NV; ++v) {
      double *cp = c + (size_t)(i0 + i) * ldc + v * VW;
      VSTORE(cp, VSUB(VLOAD(cp), acc[i][v]));
    }
}

/* rows 0 .. nr-1 for one stretch of CW columns */
KATTR KINLINE void KN(stretch)(double *c, int ldc, const double *a,
                                     const double *b, int w, int l, int nr,
                                     const int CW)
{
  const int RB = KRB(CW), NV = CW / VW;
  int i0 = 0;
  for (; i0 + RB <= nr; i0 += RB) KN(tile)(c, ldc, a, b, w, l, i0, RB, NV);
  switch (RB > 1 ? nr - i0 : 0) {
  case 3:
    KN(tile)(c, ldc, a, b, w, l, i0, RB > 3 ? 3 : 1, NV);
    break;
  case 2:
    KN(tile)(c, ldc, a, b, w, l, i0, RB > 2 ? 2 : 1, NV);
    break;
  case 1:
    KN(tile)(c, ldc, a, b, w, l, i0, 1, NV);
    break;
  default:
    break;
  }
}

/* c (nr x w, row stride ldc) -= a^T b; a, b: l rows of stride w; w a
   multiple of 4 (the factorization's kernel, l long) */
KATTR static void KN(gemm_tn)(double *c, int ldc, const double *a,
                              const double *b, int l, int nr, int w)
{
  int j0;
  for (j0 = 0; j0 < w; j0 += 16) {
    switch (w - j0 >= 16 ? 16 : w - j0) {
    case 16:
      KN(stretch)(c + j0, ldc, a, b + j0, w, l, nr, 16);
      break;
    case 12:
      KN(stretch)(c + j0, ldc, a, b + j0, w, l, nr, 12);
      break;
    case 8:
      KN(stretch)(c + j0, ldc, a, b + j0, w, l, nr, 8);
      break;
    default:
      KN(stretch)(c + j0, ldc, a, b + j0, w, l, nr, 4);
      break;
    }
  }
}

/* rows 0 .. nr-1 of c -= a^T b for l = 3, the NV vectors of each of the
   three rows of b in b0, b1, b2; UP: a diagonal block (upper triangle) */
KATTR KINLINE void KN(rank3)(double *c, int ldc, const double *a, int w,
                             int nr, const VT *b0, const VT *b1,
                             const VT *b2, const int NV, const int UP)
{
  int i, v;
  for (i = 0; i < nr; ++i) {
    const VT s0 = VSET1(a[i]), s1 = VSET1(a[w + i]), s2 = VSET1(a[2 * w + i]);
    double *ci = c + (size_t)i * ldc;
    for (v = 0; v < NV; ++v)
      if (!UP || (v + 1) * VW > i) {
        VT x = VLOAD(ci + v * VW);
        x = VFNMA(x, s0, b0[v]);
        x = VFNMA(x, s1, b1[v]);
        x = VFNMA(x, s2, b2[v]);
        VSTORE(ci + v * VW, x);
      }
  }
}

/* the same as rank3 for ncol = nv VW + rem, 0 < rem < VW (a block whose
   rows are not padded: the dense storage), nv <= 16 / VW: rank3 on the
   nv vectors, then the last rem columns one by one, from b's rows (bt:
   their start) */
KATTR KINLINE void KN(rank3t)(double *c, int ldc, const double *a, int w,
                              int nr, const VT *b0, const VT *b1,
                              const VT *b2, const double *bt, int nv,
                              int rem, int up)
{
  int i, r;
  KN(rank3)(c, ldc, a, w, nr, b0, b1, b2, nv, up);
  for (i = 0; i < nr; ++i) {
    double *ct = c + (size_t)i * ldc + nv * VW;
    for (r = 0; r < rem; ++r) {
      double x = ct[r];
      x -= a[i] * bt[r];
      x -= a[w + i] * bt[w + r];
      x -= a[2 * w + i] * bt[2 * w + r];
      ct[r] = x;
    }
  }
}

/* c (nr x ncol, row stride ldc) -= a^T b, a, b: l rows of stride w, for
   a small l (generic: any l, ncol); upper: c is a diagonal block, only the
   vectors of row i that reach column i or beyond are updated */
KATTR static void KN(rank)(double *c, int ldc, const double *a,
                           const double *b, int l, int nr, int ncol, int w,
                           int upper)
{
  const int nv = ncol / VW;
  int i, v, t, j;
  for (i = 0; i < nr; ++i) {
    double *ci = c + (size_t)i * ldc;
    for (v = upper ? i / VW : 0; v < nv; ++v) {
      VT x = VLOAD(ci + v * VW);
      for (t = 0; t < l; ++t)
        x = VFNMA(x, VSET1(a[(size_t)t * w + i]),
                  VLOAD(b + (size_t)t * w + v * VW));
      VSTORE(ci + v * VW, x);
    }
    for (j = nv * VW > i || !upper ? nv * VW : i; j < ncol; ++j) {
      double x = ci[j];
      for (t = 0; t < l; ++t) x -= a[(size_t)t * w + i] * b[(size_t)t * w + j];
      ci[j] = x;
    }
  }
}

/* One block column's share of a point: for q = 0 .. nq-1, block c[q]
   (row stride ldc[q]) -= a_q^T b with a_q = a + q * astride; the last
   block (q = nq-1) is the diagonal one (upper triangle only).  a_q, b: l
   rows of stride w; c[q]: nr x ncol. */
KATTR static void KN(rankcol)(double *const *c, const int *ldc, int nq,
                              const double *a, size_t astride,
                              const double *b, int l, int nr, int ncol,
                              int w)
{
  const int nv = ncol / VW;
  int q, v;
#define KN_RANKCOL(NV)                                                     \
  {                                                                        \
    VT b0[NV], b1[NV], b2[NV];                                             \
    for (v = 0; v < NV; ++v) {                                             \
      b0[v] = VLOAD(b + v * VW);                                           \
      b1[v] = VLOAD(b + w + v * VW);                                       \
      b2[v] = VLOAD(b + 2 * w + v * VW);                                   \
    }                                                                      \
    for (q = 0; q < nq - 1; ++q)                                           \
      KN(rank3)(c[q], ldc[q], a + q * astride, w, nr, b0, b1, b2, NV, 0);  \
    KN(rank3)(c[q], ldc[q], a + q * astride, w, nr, b0, b1, b2, NV, 1);    \
    return;                                                                \
  }
  if (nq <= 0) return;
  if (l == 3 && nv * VW < ncol && ncol <= 16) {
    VT b0[16 / VW], b1[16 / VW], b2[16 / VW];
    for (v = 0; v < nv; ++v) {
      b0[v] = VLOAD(b + v * VW);
      b1[v] = VLOAD(b + w + v * VW);
      b2[v] = VLOAD(b + 2 * w + v * VW);
    }
    for (q = 0; q < nq; ++q)
      KN(rank3t)(c[q], ldc[q], a + q * astride, w, nr, b0, b1, b2,
                 b + nv * VW, nv, ncol - nv * VW, q == nq - 1);
    return;
  }
  if (l == 3 && nv * VW == ncol) switch (nv) {
    case 16 / VW:
      KN_RANKCOL(16 / VW)
    case 12 / VW:
      KN_RANKCOL(12 / VW)
    case 8 / VW:
      KN_RANKCOL(8 / VW)
    case 4 / VW:
      KN_RANKCOL(4 / VW)
    default:
      break;
    }
#undef KN_RANKCOL
  for (q = 0; q < nq; ++q)
    KN(rank)(c[q], ldc[q], a + q * astride, b, l, nr, ncol, w, q == nq - 1);
}

/* One measurement's W_ij^T and Y_ij^T = V*_i^-1 W_ij^T (schur.c) for
   pnp = 3, mnp = 2 and the active parameters 0 .. bs-1: A (2 x cnp), then
   B (2 x 3) at A + 2 cnp; vi = V*_i^-1 (3 x 3); wt, y: 3 rows of stride
   w, columns 0 .. bs-1 written (the padding is left alone); rhs != NULL:
   rhs[a] -= (Y_ij eps_b_i)_a with eps_b_i at g.  Vectorized over a with
   separate products and sums (no FMA), in the order of the scalar
   loop, so every number is the same as the scalar code's. */
KATTR static void KN(yw32)(const double *A, int cnp, int bs,
                           const double *vi, const double *g, double *rhs,
                           double *wt, double *y, int w)
{
  const double *A1 = A + cnp, *B = A + 2 * cnp;
  int a = 0;
  {
    const VT b0 = VSET1(B[0]), b1 = VSET1(B[1]), b2 = VSET1(B[2]);
    const VT b3 = VSET1(B[3]), b4 = VSET1(B[4]), b5 = VSET1(B[5]);
    const VT v0 = VSET1(vi[0]), v1 = VSET1(vi[1]), v2 = VSET1(vi[2]);
    const VT v3 = VSET1(vi[3]), v4 = VSET1(vi[4]), v5 = VSET1(vi[5]);
    const VT v6 = VSET1(vi[6]), v7 = VSET1(vi[7]), v8 = VSET1(vi[8]);
    for (; a + VW <= bs; a += VW) {
      const VT a0 = VLOAD(A + a), a1 = VLOAD(A1 + a);
      const VT w0 = VADD(VMUL(a0, b0), VMUL(a1, b3));
      const VT w1 = VADD(VMUL(a0, b1), VMUL(a1, b4));
      const VT w2 = VADD(VMUL(a0, b2), VMUL(a1, b5));
      const VT u0 = VADD(VADD(VMUL(v0, w0), VMUL(v1, w1)), VMUL(v2, w2));
      const VT u1 = VADD(VADD(VMUL(v3, w0), VMUL(v4, w1)), VMUL(v5, w2));
      const VT u2 = VADD(VADD(VMUL(v6, w0), VMUL(v7, w1)), VMUL(v8, w2));
      VSTORE(wt + a, w0);
      VSTORE(wt + w + a, w1);
      VSTORE(wt + 2 * w + a, w2);
      VSTORE(y + a, u0);
      VSTORE(y + w + a, u1);
      VSTORE(y + 2 * w + a, u2);
      if (rhs) {
        const VT r = VADD(VADD(VMUL(u0, VSET1(g[0])), VMUL(u1, VSET1(g[1]))),
                          VMUL(u2, VSET1(g[2])));
        VSTORE(rhs + a, VSUB(VLOAD(rhs + a), r));
      }
    }
  }
  for (; a < bs; ++a) { /* the same, one at a time */
    const double a0 = A[a], a1 = A1[a];
    const double w0 = a0 * B[0] + a1 * B[3], w1 = a0 * B[1] + a1 * B[4];
    const double w2 = a0 * B[2] + a1 * B[5];
    const double u0 = vi[0] * w0 + vi[1] * w1 + vi[2] * w2;
    const double u1 = vi[3] * w0 + vi[4] * w1 + vi[5] * w2;
    const double u2 = vi[6] * w0 + vi[7] * w1 + vi[8] * w2;
    wt[a] = w0;
    wt[w + a] = w1;
    wt[2 * w + a] = w2;
    y[a] = u0;
    y[w + a] = u1;
    y[2 * w + a] = u2;
    if (rhs) rhs[a] -= u0 * g[0] + u1 * g[1] + u2 * g[2];
  }
}
