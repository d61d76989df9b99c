/*
 * shared.c: parameters shared by several cameras (sba_ext.h's ng blocks of
 * gnp parameters), eliminated last.
 *
 * With the shared parameters g after the cameras a and the points b, the
 * augmented normal equations are
 *
 *   [ U*   W    Y  ] [da]   [eps_a]     U*, V* as in the sba paper (eq. 12),
 *   [ W^T  V*   Z  ] [db] = [eps_b]     Y_j  = sum_i A_ij^T C_ij,
 *   [ Y^T  Z^T  G* ] [dg]   [eps_g]     Z_ih = sum_{j in h} B_ij^T C_ij,
 *                                       G*_h = sum_{ij in h} C^T C + mu I.
 *
 * Ordering the points first, the cameras next and the shared blocks last
 * (Triggs et al., "Bundle Adjustment - A Modern Synthesis", section 6.1:
 * the arrowhead ordering, the parameters that couple everything eliminated
 * last, as in nested dissection, section 6.3) leaves the reduced camera
 * system with a dense border:
 *
 *   [ S    E  ] [da]   [ra]    S  = U* - W V*^-1 W^T,  ra = eps_a - W V*^-1 eps_b,
 *   [ E^T  F0 ] [dg] = [rg]    E  = Y - W V*^-1 Z,     rg = eps_g - Z^T V*^-1 eps_b,
 *                              F0 = G* - Z^T V*^-1 Z.
 *
 * A Cholesky solver factors S once and solves it for ra and the ng*gnp
 * columns of E (X = S^-1 E, y = S^-1 ra); the border's own Schur
 * complement F = F0 - E^T X (small, dense) is factored, dg = F^-1 (rg -
 * E^T y), da = y - X dg, and the points follow from eq. 23 with eps_b
 * replaced by eps_b - Z dg.  This is the exact solution of the bordered
 * system (block elimination).  PCG runs on the bordered system itself,
 * with F0 as one more block of its block-Jacobi preconditioner
 * (solver_pcg.c).
 *
 * Copyright (c) 2026 The sba developers.  BSD-2-Clause, see LICENSE.
 */
#include <stdint.h>
#include <stdlib.h>
#include <string.h>

#include "schur.h"
#include "smallmat.h"

/* the shared block of measurement k (entry k of idx), or -1 */
static int meas_group(const struct sbai_problem *pb, int k)
{
  return pb->cam_group[pb->idx.colidx[k]];
}

void sbai_shared_normal(const struct sbai_problem *pb, const double *jac,
                        const double *e, struct sbai_normal *ne)
{
  const int mnp = pb->mnp, gnp = pb->gnp;
  const size_t gcnt = (size_t)gnp * gnp;
  double *gg = ne->g + pb->goff;
  int k, h, r, c, t;

  memset(ne->G, 0, (size_t)pb->ng * gcnt * sizeof(double));
  for (k = 0; k < pb->nvis; ++k) {
    const double *C = jac + pb->coff + (size_t)k * mnp * gnp;
    const double *ek = e + (size_t)k * mnp;
    double *G, *g;
    if ((h = meas_group(pb, k)) < 0) continue;
    G = ne->G + (size_t)h * gcnt, g = gg + (size_t)h * gnp;
    for (r = 0; r < gnp; ++r) {
      double s = 0.0;
      for (t = 0; t < mnp; ++t) s += C[t * gnp + r] * ek[t];
      g[r] += s;
      for (c = r; c < gnp; ++c) {
        double v = 0.0;
        for (t = 0; t < mnp; ++t) v += C[t * gnp + r] * C[t * gnp + c];
        G[r * gnp + c] += v;
      }
    }
  }
  for (h = 0; h < pb->ng; ++h) {
    double *G = ne->G + (size_t)h * gcnt;
    for (r = 0; r < gnp; ++r) {
      if (G[r * gnp + r] > ne->diagmax) ne->diagmax = G[r * gnp + r];
      for (c = 0; c < r; ++c) G[r * gnp + c] = G[c * gnp + r];
    }
  }
}

/* The border's share of one point i (its measurements k):
     Z_s = sum B_k^T C_k over its measurements of block hid[s] (nz blocks),
     T_s = V*_i^-1 Z_s,  rg_h -= T_s^T eps_b_i,  F0_hh' -= Z_s^T T_s',
     E_j[:, h'] += A_k^T ([h' = h_j] C_k - B_k T_s')   (camera j of k),
   the last being Y - W V*^-1 Z without W or Y formed.  Into the chunk's
   E, F0, rg.  Scratch: vi (pnp^2), z, tz (maxq pnp gnp each), d (mnp
   gnp), hid (maxq).  0, or 1 when V*_i is not positive definite. */
SBAI_INLINE int border_point(const struct sbai_problem *pb,
                             const struct sbai_normal *ne, double mu,
                             size_t nr, const int *rowof, const int *pos,
                             int i, double *E, double *F0, double *rg,
                             double *vi, double *z, double *tz, double *d,
                             int *hid, const int cnp, const int pnp,
                             const int mnp, const int gnp)
{
  const size_t ncols = (size_t)pb->ng * gnp, zcnt = (size_t)pnp * gnp;
  const size_t jstride = (size_t)mnp * (cnp + pnp);
  const double *jac = ne->jac;
  const double *gbi = ne->g + (size_t)pb->m * cnp + (size_t)i * pnp;
  const int k0 = pb->idx.rowptr[i], k1 = pb->idx.rowptr[i + 1];
  int k, s, u, a, c, t, nz = 0;

  for (k = k0; k < k1; ++k) { /* Z_s */
    const int h = meas_group(pb, k);
    const double *B = jac + (size_t)k * jstride + (size_t)mnp * cnp;
    const double *C = jac + pb->coff + (size_t)k * mnp * gnp;
    double *Z;
    if (h < 0 || !pnp) continue;
    for (s = 0; s < nz && hid[s] != h; ++s) continue;
    if (s == nz) {
      hid[nz++] = h;
      memset(z + (size_t)s * zcnt, 0, zcnt * sizeof(double));
    }
    Z = z + (size_t)s * zcnt;
    for (a = 0; a < pnp; ++a)
      for (c = 0; c < gnp; ++c) {
        double v = 0.0;
        for (t = 0; t < mnp; ++t) v += B[t * pnp + a] * C[t * gnp + c];
        Z[a * gnp + c] += v;
      }
  }
  if (nz) {
    if (sbai_vstar_inverse(ne, i, pnp, mu, vi)) return 1;
    for (s = 0; s < nz; ++s) { /* T_s = V*^-1 Z_s */
      const double *Z = z + (size_t)s * zcnt;
      double *T = tz + (size_t)s * zcnt;
      for (a = 0; a < pnp; ++a)
        for (c = 0; c < gnp; ++c) {
          double v = 0.0;
          for (t = 0; t < pnp; ++t) v += vi[a * pnp + t] * Z[t * gnp + c];
          T[a * gnp + c] = v;
        }
    }
    for (s = 0; s < nz; ++s) { /* rg, F0 */
      const size_t r0 = (size_t)hid[s] * gnp;
      const double *Z = z + (size_t)s * zcnt, *T = tz + (size_t)s * zcnt;
      for (a = 0; a < gnp; ++a) {
        double v = 0.0;
        for (t = 0; t < pnp; ++t) v += T[t * gnp + a] * gbi[t];
        rg[r0 + a] -= v;
      }
      for (u = 0; u < nz; ++u) {
        const size_t c0 = (size_t)hid[u] * gnp;
        const double *Tu = tz + (size_t)u * zcnt;
        for (a = 0; a < gnp; ++a)
          for (c = 0; c < gnp; ++c) {
            double v = 0.0;
            for (t = 0; t < pnp; ++t) v += Z[t * gnp + a] * Tu[t * gnp + c];
            F0[(r0 + a) * ncols + c0 + c] -= v;
          }
      }
    }
  }
  for (k = k0; k < k1; ++k) { /* E */
    const int j = pb->idx.colidx[k], h = meas_group(pb, k);
    const double *A = jac + (size_t)k * jstride, *B = A + (size_t)mnp * cnp;
    const double *C = jac + pb->coff + (size_t)k * mnp * gnp;
    int own = 0;
    if (rowof[j] < 0) continue;
    for (s = 0; s < nz || (s == nz && !own && h >= 0); ++s) {
      const int hs = s < nz ? hid[s] : h;
      const double *T = tz + (size_t)s * zcnt;
      double *Ej = E + (size_t)hs * gnp * nr + (size_t)rowof[j];
      for (t = 0; t < mnp; ++t) /* d = [hs = h] C - B T */
        for (c = 0; c < gnp; ++c) {
          double v = hs == h ? C[t * gnp + c] : 0.0;
          for (u = 0; s < nz && u < pnp; ++u) v -= B[t * pnp + u] * T[u * gnp + c];
          d[t * gnp + c] = v;
        }
      own |= hs == h;
      for (a = 0; a < cnp; ++a) {
        if (pos[a] < 0) continue;
        for (c = 0; c < gnp; ++c) {
          double v = 0.0;
          for (t = 0; t < mnp; ++t) v += A[t * cnp + a] * d[t * gnp + c];
          Ej[(size_t)c * nr + pos[a]] += v;
        }
      }
    }
  }
  return 0;
}

#define DEFINE_BORDER(SUF, CNP, PNP, MNP, GNP)                               \
  static int border_points##SUF(                                             \
      const struct sbai_problem *pb, const struct sbai_normal *ne,            \
      double mu, size_t nr, const int *rowof, const int *pos, int i0,        \
      int i1, double *E, double *F0, double *rg, double *vi, double *z,      \
      double *tz, double *d, int *hid)                                       \
  {                                                                          \
    int i;                                                                   \
    for (i = i0; i < i1; ++i)                                                \
      if (border_point(pb, ne, mu, nr, rowof, pos, i, E, F0, rg, vi, z, tz,  \
                       d, hid, CNP, PNP, MNP, GNP))                          \
        return 1;                                                            \
    return 0;                                                                \
  }
#define BORDER_FOR(a, b, C, P, M) DEFINE_BORDER(_##C##_##P##_##M, C, P, M, 3)
SBAI_BLOCK_SIZES(BORDER_FOR, ~, ~)
DEFINE_BORDER(_gen, pb->cnp, pb->pnp, pb->mnp, pb->gnp)

#define BORDER_NCHUNK 8 /* fixed point ranges, summed in order */

/* the points of chunk c of nchunk into its sums (constant block sizes
   where they are common) */
static int border_chunk(const struct sbai_problem *pb,
                        const struct sbai_normal *ne, double mu, size_t nr,
                        const int *rowof, const int *pos, int c, int nchunk,
                        double *E, double *F0, double *rg, double *wk,
                        int *hid, size_t maxq)
{
  const int cnp = pb->cnp, pnp = pb->pnp, mnp = pb->mnp, gnp = pb->gnp;
  const size_t zcnt = (size_t)(pnp > 0 ? pnp : 1) * gnp;
  const int i0 = (int)((long)pb->n * c / nchunk);
  const int i1 = (int)((long)pb->n * (c + 1) / nchunk);
  double *vi = wk, *z = vi + (size_t)pnp * pnp;
  double *tz = z + maxq * zcnt, *d = tz + maxq * zcnt;
#define BORDER_ARGS                                                           \
  (pb, ne, mu, nr, rowof, pos, i0, i1, E, F0, rg, vi, z, tz, d, hid)
#define BORDER_IF(a_, b_, C, P, M)                                            \
  if (cnp == C && pnp == P && mnp == M && gnp == 3)                           \
    return border_points_##C##_##P##_##M BORDER_ARGS;
  SBAI_BLOCK_SIZES(BORDER_IF, ~, ~)
  return border_points_gen BORDER_ARGS;
#undef BORDER_IF
#undef BORDER_ARGS
}

int sbai_border_form(const struct sbai_problem *pb,
                     const struct sbai_normal *ne, double mu, size_t nr,
                     const int *rowof, const int *pos, double *E,
                     double *F0, double *rg)
{
  const int pnp = pb->pnp, mnp = pb->mnp, gnp = pb->gnp;
  const size_t ncols = (size_t)pb->ng * gnp;
  const size_t zcnt = (size_t)(pnp > 0 ? pnp : 1) * gnp;
  const size_t esz = nr * ncols, fsz = ncols * ncols;
  const size_t csz = esz + fsz + ncols; /* a chunk's partial E, F0, rg */
  size_t maxq = 1, scr, q;
  int nchunk = BORDER_NCHUNK, c, i, h, a, bad = 0;
  double *part, *wk;
  int *hid;

  for (i = 0; i < pb->n; ++i)
    if ((size_t)(pb->idx.rowptr[i + 1] - pb->idx.rowptr[i]) > maxq)
      maxq = (size_t)(pb->idx.rowptr[i + 1] - pb->idx.rowptr[i]);
  /* as many chunks as fit 4M doubles of partial sums */
  while (nchunk > 1 && (double)nchunk * (double)csz > 4194304.0) nchunk /= 2;
  if (nchunk > pb->n) nchunk = pb->n;
  scr = (size_t)pnp * pnp + 2 * maxq * zcnt + (size_t)mnp * gnp;
  part = malloc(((size_t)(nchunk - 1) * csz + (size_t)nchunk * scr + 1) *
                sizeof(double));
  hid = malloc(((size_t)nchunk * maxq + 1) * sizeof(int));
  if (!part || !hid) {
    free(part);
    free(hid);
    return SBA_ERROR;
  }
  wk = part + (size_t)(nchunk - 1) * csz;

  /* chunk 0 sums into E, F0, rg themselves: F0 := G + mu I, rg := eps_g */
  memset(E, 0, esz * sizeof(double));
  memset(F0, 0, fsz * sizeof(double));
  for (h = 0; h < pb->ng; ++h)
    for (a = 0; a < gnp; ++a) {
      const size_t r = (size_t)h * gnp + a;
      for (c = 0; c < gnp; ++c)
        F0[r * ncols + (size_t)h * gnp + c] =
            ne->G[(size_t)h * gnp * gnp + (size_t)a * gnp + c];
      F0[r * ncols + r] += mu;
      rg[r] = ne->g[pb->goff + r];
    }
  SBAI_PARALLEL_FOR(sbai_team(pb, nchunk), schedule(static, 1)
                    reduction(| : bad), c, 0, nchunk,
    double *Ec = c ? part + (size_t)(c - 1) * csz : E;
    if (c) memset(Ec, 0, csz * sizeof(double));
    bad |= border_chunk(pb, ne, mu, nr, rowof, pos, c, nchunk, Ec,
                        c ? Ec + esz : F0, c ? Ec + esz + fsz : rg,
                        wk + (size_t)c * scr, hid + (size_t)c * maxq, maxq););
  for (c = 1; c < nchunk && !bad; ++c) { /* in chunk order */
    const double *Ec = part + (size_t)(c - 1) * csz;
    for (q = 0; q < esz; ++q) E[q] += Ec[q];
    for (q = 0; q < fsz; ++q) F0[q] += Ec[esz + q];
    for (q = 0; q < ncols; ++q) rg[q] += Ec[esz + fsz + q];
  }
  free(part);
  free(hid);
  return bad ? 1 : 0;
}

int sbai_border_finish(const struct sbai_problem *pb, size_t nr,
                       const double *E, const double *X, double *F0,
                       double *rg, double *y, double *dg)
{
  const size_t ncols = (size_t)pb->ng * pb->gnp;
  size_t a, b, q;
  for (a = 0; a < ncols; ++a) {
    const double *ea = E + a * nr;
    double v = 0.0;
    for (q = 0; q < nr; ++q) v += ea[q] * y[q];
    rg[a] -= v;
    for (b = 0; b <= a; ++b) {
      const double *xb = X + b * nr;
      double s = 0.0;
      for (q = 0; q < nr; ++q) s += ea[q] * xb[q];
      F0[a * ncols + b] -= s;
    }
  }
  if (ncols > (size_t)INT32_MAX || sbai_chol_lower(F0, (int)ncols)) return 1;
  sbai_chol_solve(F0, rg, dg, (int)ncols);
  for (a = 0; pb->gfix && a < ncols; ++a)
    if (pb->gfix[a / (size_t)pb->gnp]) dg[a] = 0.0;
  for (b = 0; b < ncols; ++b) {
    const double *xb = X + b * nr;
    for (q = 0; q < nr; ++q) y[q] -= xb[q] * dg[b];
  }
  return 0;
}

void sbai_shared_point_rhs(const struct sbai_problem *pb, const double *jac,
                           const double *dg, double *gb)
{
  const int cnp = pb->cnp, pnp = pb->pnp, mnp = pb->mnp, gnp = pb->gnp;
  const size_t jstride = (size_t)mnp * (cnp + pnp);
  double u[64];
  int i, k, h, r, c;
  for (i = pb->ncon; i < pb->n; ++i)
    for (k = pb->idx.rowptr[i]; k < pb->idx.rowptr[i + 1]; ++k) {
      const double *B = jac + (size_t)k * jstride + (size_t)mnp * cnp;
      const double *C = jac + pb->coff + (size_t)k * mnp * gnp;
      double *g = gb + (size_t)i * pnp;
      int t0;
      if ((h = meas_group(pb, k)) < 0) continue;
      for (t0 = 0; t0 < mnp; t0 += 64) { /* u = C dg_h, 64 rows at a time */
        const int t1 = mnp - t0 < 64 ? mnp : t0 + 64;
        for (r = t0; r < t1; ++r) {
          double v = 0.0;
          for (c = 0; c < gnp; ++c) v += C[r * gnp + c] * dg[(size_t)h * gnp + c];
          u[r - t0] = v;
        }
        for (c = 0; c < pnp; ++c) { /* g -= B^T u */
          double v = 0.0;
          for (r = t0; r < t1; ++r) v += B[r * pnp + c] * u[r - t0];
          g[c] -= v;
        }
      }
    }
}
