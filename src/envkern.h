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

/* c (nr x ncol, row stride ldc) -= a^T b, a, b: l rows of stride w, for
   a small l (forming S, l = pnp): row by row of c, the rows of b held in
   registers when l == 3.  upper: only the vectors of row i that reach
   column i or beyond (a diagonal block: its upper triangle) */
KATTR static void KN(rank)(double *c, int ldc, const double *a,
                           const double *b, int l, int nr, int ncol, int w,
                           int upper)
{
  const int nv = ncol / VW;
  int i, v, t, j;
#define KN_RANK3(NV, UP)                                                  \
  {                                                                        \
    VT b0[NV], b1[NV], b2[NV];                                             \
    for (v = 0; v < NV; ++v) {                                             \
      b0[v] = VLOAD(b + v * VW);                                           \
      b1[v] = VLOAD(b + w + v * VW);                                       \
      b2[v] = VLOAD(b + 2 * w + v * VW);                                   \
    }                                                                      \
    for (i = 0; i < nr; ++i) {                                             \
      const VT s0 = VSET1(a[i]), s1 = VSET1(a[w + i]);                     \
      const VT s2 = VSET1(a[2 * w + i]);                                   \
      double *ci = c + (size_t)i * ldc;                                    \
      for (v = 0; v < NV; ++v)                                             \
        if (!(UP) || (v + 1) * VW > i) {                                   \
          VT x = VLOAD(ci + v * VW);                                       \
          x = VFNMA(x, s0, b0[v]);                                         \
          x = VFNMA(x, s1, b1[v]);                                         \
          x = VFNMA(x, s2, b2[v]);                                         \
          VSTORE(ci + v * VW, x);                                          \
        }                                                                  \
    }                                                                      \
    return;                                                                \
  }
  if (l == 3 && nv * VW == ncol && !upper) switch (nv) {
    case 16 / VW:
      KN_RANK3(16 / VW, 0)
    case 12 / VW:
      KN_RANK3(12 / VW, 0)
    case 8 / VW:
      KN_RANK3(8 / VW, 0)
    case 4 / VW:
      KN_RANK3(4 / VW, 0)
    default:
      break;
    }
  if (l == 3 && nv * VW == ncol && upper) switch (nv) {
    case 16 / VW:
      KN_RANK3(16 / VW, 1)
    case 12 / VW:
      KN_RANK3(12 / VW, 1)
    case 8 / VW:
      KN_RANK3(8 / VW, 1)
    case 4 / VW:
      KN_RANK3(4 / VW, 1)
    default:
      break;
    }
#undef KN_RANK3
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
