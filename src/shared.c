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
  const int cnp = pb->cnp, pnp = pb->pnp, mnp = pb->mnp, gnp = pb->gnp;
  const size_t gcnt = (size_t)gnp * gnp, ycnt = (size_t)cnp * gnp;
  const size_t jstride = (size_t)mnp * (cnp + pnp);
  double *gg = ne->g + pb->goff;
  int k, h, r, c, t;

  memset(ne->G, 0, (size_t)pb->ng * gcnt * sizeof(double));
  if (cnp) memset(ne->Y, 0, (size_t)pb->m * ycnt * sizeof(double));
  for (k = 0; k < pb->nvis; ++k) {
    const int j = pb->idx.colidx[k];
    const double *C = jac + pb->coff + (size_t)k * mnp * gnp;
    const double *A = jac + (size_t)k * jstride, *ek = e + (size_t)k * mnp;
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
    if (cnp && j >= pb->mcon) {
      double *Y = ne->Y + (size_t)j * ycnt;
      for (r = 0; r < cnp; ++r)
        for (c = 0; c < gnp; ++c) {
          double v = 0.0;
          for (t = 0; t < mnp; ++t) v += A[t * cnp + r] * C[t * gnp + c];
          Y[r * gnp + c] += v;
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

/* The measurements of one point, by shared block: nz distinct blocks
   hid[0..nz-1], and Z_s = sum B^T C over the point's measurements in
   block hid[s] (pnp x gnp each, in z). */
static int point_groups(const struct sbai_problem *pb, const double *jac,
                        int i, int *hid, double *z)
{
  const int cnp = pb->cnp, pnp = pb->pnp, mnp = pb->mnp, gnp = pb->gnp;
  const size_t jstride = (size_t)mnp * (cnp + pnp), zcnt = (size_t)pnp * gnp;
  int k, s, nz = 0, r, c, t;
  for (k = pb->idx.rowptr[i]; k < pb->idx.rowptr[i + 1]; ++k) {
    const int h = meas_group(pb, k);
    const double *B = jac + (size_t)k * jstride + (size_t)mnp * cnp;
    const double *C = jac + pb->coff + (size_t)k * mnp * gnp;
    double *Z;
    if (h < 0) continue;
    for (s = 0; s < nz && hid[s] != h; ++s) continue;
    if (s == nz) {
      hid[nz++] = h;
      memset(z + (size_t)s * zcnt, 0, zcnt * sizeof(double));
    }
    Z = z + (size_t)s * zcnt;
    for (r = 0; r < pnp; ++r)
      for (c = 0; c < gnp; ++c) {
        double v = 0.0;
        for (t = 0; t < mnp; ++t) v += B[t * pnp + r] * C[t * gnp + c];
        Z[r * gnp + c] += v;
      }
  }
  return nz;
}

int sbai_border_form(const struct sbai_problem *pb,
                     const struct sbai_normal *ne, double mu, size_t nr,
                     const int *rowof, const int *pos, double *E,
                     double *F0, double *rg)
{
  const int cnp = pb->cnp, pnp = pb->pnp, mnp = pb->mnp, gnp = pb->gnp;
  const size_t ncols = (size_t)pb->ng * gnp, ycnt = (size_t)cnp * gnp;
  const size_t zcnt = (size_t)pnp * gnp, jstride = (size_t)mnp * (cnp + pnp);
  const double *jac = ne->jac, *gb = ne->g + (size_t)pb->m * cnp;
  int maxq = 0, i, j, k, h, a, c, s, u, t;
  double *vi, *z, *tz, *wb;
  int *hid;
  size_t q, r;

  memset(E, 0, nr * ncols * sizeof(double));
  memset(F0, 0, ncols * ncols * sizeof(double));
  for (h = 0; h < pb->ng; ++h) /* F0 := G + mu I, rg := eps_g */
    for (a = 0; a < gnp; ++a) {
      r = (size_t)h * gnp + a;
      for (c = 0; c < gnp; ++c)
        F0[r * ncols + (size_t)h * gnp + c] =
            ne->G[(size_t)h * gnp * gnp + (size_t)a * gnp + c];
      F0[r * ncols + r] += mu;
      rg[r] = ne->g[pb->goff + r];
    }
  for (j = pb->mcon; cnp && j < pb->m; ++j) /* E := Y */
    if (rowof[j] >= 0 && (h = pb->cam_group[j]) >= 0)
      for (a = 0; a < cnp; ++a)
        if (pos[a] >= 0)
          for (c = 0; c < gnp; ++c)
            E[((size_t)h * gnp + c) * nr + (size_t)rowof[j] + pos[a]] =
                ne->Y[(size_t)j * ycnt + (size_t)a * gnp + c];
  if (!pnp) return 0;

  for (i = pb->ncon; i < pb->n; ++i)
    if (pb->idx.rowptr[i + 1] - pb->idx.rowptr[i] > maxq)
      maxq = pb->idx.rowptr[i + 1] - pb->idx.rowptr[i];
  hid = malloc(((size_t)maxq + 1) * sizeof(int));
  /* V*^-1, Z_s, T_s = V*^-1 Z_s, W = A^T B */
  vi = malloc(((size_t)pnp * pnp + 2 * ((size_t)maxq + 1) * zcnt +
               (size_t)cnp * pnp + 1) * sizeof(double));
  if (!hid || !vi) {
    free(hid);
    free(vi);
    return SBA_ERROR;
  }
  z = vi + (size_t)pnp * pnp;
  tz = z + ((size_t)maxq + 1) * zcnt;
  wb = tz + ((size_t)maxq + 1) * zcnt;
  for (i = pb->ncon; i < pb->n; ++i) {
    const double *gbi = gb + (size_t)i * pnp;
    const int nz = point_groups(pb, jac, i, hid, z);
    if (nz == 0) continue;
    if (sbai_vstar_inverse(ne, i, pnp, mu, vi)) {
      free(hid);
      free(vi);
      return 1;
    }
    for (s = 0; s < nz; ++s) /* T_s = V*^-1 Z_s */
      for (a = 0; a < pnp; ++a)
        for (c = 0; c < gnp; ++c) {
          double v = 0.0;
          for (t = 0; t < pnp; ++t)
            v += vi[a * pnp + t] * z[s * zcnt + (size_t)t * gnp + c];
          tz[s * zcnt + (size_t)a * gnp + c] = v;
        }
    for (s = 0; s < nz; ++s) { /* rg -= Z^T V*^-1 eps_b, F0 -= Z^T T */
      const size_t r0 = (size_t)hid[s] * gnp;
      for (a = 0; a < gnp; ++a) {
        double v = 0.0;
        for (t = 0; t < pnp; ++t) v += tz[s * zcnt + (size_t)t * gnp + a] * gbi[t];
        rg[r0 + a] -= v;
      }
      for (u = 0; u < nz; ++u) {
        const size_t c0 = (size_t)hid[u] * gnp;
        for (a = 0; a < gnp; ++a)
          for (c = 0; c < gnp; ++c) {
            double v = 0.0;
            for (t = 0; t < pnp; ++t)
              v += z[s * zcnt + (size_t)t * gnp + a] *
                   tz[u * zcnt + (size_t)t * gnp + c];
            F0[(r0 + a) * ncols + c0 + c] -= v;
          }
      }
    }
    for (k = pb->idx.rowptr[i]; cnp && k < pb->idx.rowptr[i + 1]; ++k) {
      const int jj = pb->idx.colidx[k]; /* E_j -= W_ij T_s */
      if (jj < pb->mcon || rowof[jj] < 0) continue;
      sbai_w_block(jac + (size_t)k * jstride, cnp, pnp, mnp, wb);
      for (a = 0; a < cnp; ++a) {
        if (pos[a] < 0) continue;
        q = (size_t)rowof[jj] + pos[a];
        for (s = 0; s < nz; ++s)
          for (c = 0; c < gnp; ++c) {
            double v = 0.0;
            for (t = 0; t < pnp; ++t)
              v += wb[a * pnp + t] * tz[s * zcnt + (size_t)t * gnp + c];
            E[((size_t)hid[s] * gnp + c) * nr + q] -= v;
          }
      }
    }
  }
  free(hid);
  free(vi);
  return 0;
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
