/*
 * covariance_border.c: the border of shared blocks in sba_covariance()
 * (sba_covariance.h, "Shared blocks"; Triggs et al., section 6.1).  With
 * the shared parameters last, eliminating the points leaves K = [S E;
 * E^T F0] (src/shared.c forms E and F0 as for a step), and
 *   K^-1 = [S^-1 0; 0 0] + [Xs; -I] F^-1 [Xs; -I]^T,
 *   Xs = S^-1 E,  F = F0 - E^T Xs:
 * covariance.c takes S^-1's blocks, this file the correction: Xs by
 * solves with S's factor, F factored and inverted densely, the cameras'
 * and the shared blocks' corrections, and a point's R_i = Xs^T Y_i - Z_i^T
 * V_i^-1 (its blocks gain R_i^T F^-1 R_i).  Motion only: S = U.
 *
 * Copyright (c) 2026 The sba developers.  BSD-2-Clause, see LICENSE.
 */
#include <stdlib.h>
#include <string.h>

#include "covariance_state.h"
#include "smallmat.h"

/* out (ns) += sign Z_i^T y, Z_i = sum over point i's measurements of
   B_k^T C_k in the columns of their shared blocks */
void sbai_cov_add_zt(const struct cov *c, int i, const double *y,
                     double *out, double sign)
{
  const struct sbai_problem *pb = &c->pb;
  const int pnp = pb->pnp, mnp = pb->mnp, gnp = pb->gnp;
  int k, r, t, u;
  for (k = pb->idx.rowptr[i]; k < pb->idx.rowptr[i + 1]; ++k) {
    const int h = sbai_cov_group(c, k);
    const double *B = JB(c, k), *C = JC(c, k);
    double *o = out + (size_t)(h < 0 ? 0 : h) * gnp;
    if (h < 0) continue;
    for (r = 0; r < mnp; ++r) {
      double d = 0.0;
      for (u = 0; u < pnp; ++u) d += B[r * pnp + u] * y[u];
      for (t = 0; t < gnp; ++t) o[t] += sign * C[r * gnp + t] * d;
    }
  }
}

/* out (pnp) += sign Z_i g for the shared parameters g (ns) */
void sbai_cov_add_z(const struct cov *c, int i, const double *g, double *out,
                    double sign)
{
  const struct sbai_problem *pb = &c->pb;
  const int pnp = pb->pnp, mnp = pb->mnp, gnp = pb->gnp;
  int k, r, t, u;
  for (k = pb->idx.rowptr[i]; k < pb->idx.rowptr[i + 1]; ++k) {
    const int h = sbai_cov_group(c, k);
    const double *B = JB(c, k), *C = JC(c, k);
    const double *gh = g + (size_t)(h < 0 ? 0 : h) * gnp;
    if (h < 0) continue;
    for (r = 0; r < mnp; ++r) {
      double d = 0.0;
      for (t = 0; t < gnp; ++t) d += C[r * gnp + t] * gh[t];
      for (u = 0; u < pnp; ++u) out[u] += sign * B[r * pnp + u] * d;
    }
  }
}

/* The bordered solve K [ya; yg] = [ya; yg] with K = [S E; E^T F0], S
   factored in si, X = S^-1 E and Fl the Cholesky factor of F0 - E^T X
   (block elimination, as shared.c's): ya := S^-1 ya, yg := F^-1 (yg -
   E^T ya), ya -= X yg; nrhs vectors, ya of length mc, yg of ns.  SBAI_OK
   or SBAI_FATAL. */
int sbai_cov_border_solve(const struct sbai_selinv *si, size_t mc,
                          size_t ns, const double *E, const double *X,
                          const double *Fl, double *ya, double *yg, int nrhs)
{
  size_t a, q;
  int v;
  if (sbai_selinv_solve(si, ya, nrhs) != SBAI_OK) return SBAI_FATAL;
  for (v = 0; v < nrhs && ns; ++v) {
    double *x = ya + (size_t)v * mc, *g = yg + (size_t)v * ns;
    for (a = 0; a < ns; ++a) {
      const double *ea = E + a * mc;
      double d = 0.0;
      for (q = 0; q < mc; ++q) d += ea[q] * x[q];
      g[a] -= d;
    }
    sbai_chol_solve(Fl, g, g, (int)ns);
    for (a = 0; a < ns; ++a) {
      const double *xa = X + a * mc;
      for (q = 0; q < mc; ++q) x[q] -= xa[q] * g[a];
    }
  }
  return SBAI_OK;
}

/* R = sum_a Xs_a^T Y_a - Z_i^T V_i^-1 (ns x pnp, row-major) for point i,
   Y_a (cnp x pnp) of camera cam[a] for its q measurements: with FR = F^-1
   R, the border's share of the point's blocks (see through_schur) */
void sbai_cov_border_r(const struct cov *c, int i, const double *Yall,
                       const int *cam, double *R)
{
  const struct sbai_problem *pb = &c->pb;
  const int cnp = pb->cnp, pnp = pb->pnp, mnp = pb->mnp, gnp = pb->gnp;
  const int k0 = pb->idx.rowptr[i], q = pb->idx.rowptr[i + 1] - k0;
  const size_t ns = c->ns, mc = c->mc, cp = (size_t)cnp * pnp;
  const double *Vi = c->sc.Vinv + (size_t)i * pnp * pnp;
  size_t s;
  int a, t, u, r;
  memset(R, 0, ns * pnp * sizeof(double));
  for (a = 0; a < q; ++a) {
    const double *Y = Yall + a * cp, *B = JB(c, k0 + a), *C = JC(c, k0 + a);
    const int h = sbai_cov_group(c, k0 + a);
    double BV[16 * 16];
    for (s = 0; s < ns; ++s) {
      const double *x = c->Xs + s * mc + (size_t)cam[a] * cnp;
      for (u = 0; u < pnp; ++u) {
        double d = 0.0;
        for (t = 0; t < cnp; ++t) d += x[t] * Y[t * pnp + u];
        R[s * pnp + u] += d;
      }
    }
    if (h < 0) continue;
    for (r = 0; r < mnp; ++r) /* BV = B V_i^-1; R_h -= C^T BV */
      for (u = 0; u < pnp; ++u) {
        double d = 0.0;
        for (t = 0; t < pnp; ++t) d += B[r * pnp + t] * Vi[t * pnp + u];
        BV[r * pnp + u] = d;
      }
    for (t = 0; t < gnp; ++t)
      for (u = 0; u < pnp; ++u) {
        double d = 0.0;
        for (r = 0; r < mnp; ++r) d += C[r * gnp + t] * BV[r * pnp + u];
        R[((size_t)h * gnp + t) * pnp + u] -= d;
      }
  }
}

/* FR = F^-1 R (ns x pnp) */
void sbai_cov_border_fr(const struct cov *c, const double *R, double *FR)
{
  const size_t ns = c->ns;
  const int pnp = c->pb.pnp;
  size_t s, t;
  int u;
  for (s = 0; s < ns; ++s)
    for (u = 0; u < pnp; ++u) {
      double d = 0.0;
      for (t = 0; t < ns; ++t) d += c->Fi[s * ns + t] * R[t * pnp + u];
      FR[s * pnp + u] = d;
    }
}

/* The border of S (shared blocks): E, F0 from the points' elimination
   (shared.c), the shared parameters that are not free (held, or seen by
   no measurement) decoupled: E's column zero, F0's row and column the
   identity's.  0, SBA_ERROR or SBAI_NOT_PD (with the message). */
int sbai_cov_form_border(struct cov *c)
{
  const struct sbai_problem *pb = &c->pb;
  const size_t ns = c->ns, mc = c->mc;
  int *rowof = malloc(((size_t)pb->m + 1) * sizeof(int));
  int *pos = malloc(((size_t)pb->cnp + 1) * sizeof(int));
  double *rg = malloc((ns + 1) * sizeof(double));
  int j, st = SBA_ERROR;
  size_t a, q;
  c->E = malloc((mc * ns + 1) * sizeof(double));
  c->F0 = malloc((ns * ns + 1) * sizeof(double));
  if (!rowof || !pos || !rg || !c->E || !c->F0) goto done;
  for (j = 0; j < pb->m; ++j) rowof[j] = j * pb->cnp;
  for (j = 0; j < pb->cnp; ++j) pos[j] = j;
  st = sbai_border_form(pb, &c->lin.ne, 0.0, mc, rowof, pos, c->E, c->F0, rg);
  if (st == 1) {
    sbai_error(&pb->log, "a point's block V_i of J^T J is not positive "
               "definite");
    st = SBAI_NOT_PD;
    goto done;
  }
  if (st) goto done;
  for (a = 0; a < ns; ++a)
    if (!c->freep[c->goff + a]) {
      memset(c->E + a * mc, 0, mc * sizeof(double));
      for (q = 0; q < ns; ++q) c->F0[a * ns + q] = c->F0[q * ns + a] = 0.0;
      c->F0[a * ns + a] = 1.0;
    }
done:
  free(rowof);
  free(pos);
  free(rg);
  return st;
}

/* With S factored: Xs = S^-1 E, F = F0 - E^T Xs, its factor Fl and
   inverse Fi, XF = Xs Fi.  0, SBA_ERROR or SBAI_NOT_PD (with the
   message: the shared blocks make the normal matrix singular). */
int sbai_cov_factor_border(struct cov *c)
{
  const size_t ns = c->ns, mc = c->mc;
  size_t a, b, q;
  c->Xs = malloc((mc * ns + 1) * sizeof(double));
  c->XF = malloc((mc * ns + 1) * sizeof(double));
  c->Fl = malloc((ns * ns + 1) * sizeof(double));
  c->Fi = malloc((ns * ns + 1) * sizeof(double));
  if (!c->Xs || !c->XF || !c->Fl || !c->Fi) return SBA_ERROR;
  if (c->pb.pnp == 0) { /* motion only: S = U, its inverse cblk's */
    const int cnp = c->pb.cnp;
    int j, r, t;
    for (a = 0; a < ns; ++a)
      for (j = 0; j < c->pb.m; ++j)
        for (r = 0; r < cnp; ++r) {
          const double *U = c->cblk + ((size_t)j * cnp + r) * cnp;
          double d = 0.0;
          for (t = 0; t < cnp; ++t)
            d += U[t] * c->E[a * mc + (size_t)j * cnp + t];
          c->Xs[a * mc + (size_t)j * cnp + r] = d;
        }
  } else {
    memcpy(c->Xs, c->E, mc * ns * sizeof(double));
    if (sbai_selinv_solve(&c->si, c->Xs, (int)ns) != SBAI_OK)
      return SBA_ERROR;
  }
  for (a = 0; a < ns; ++a)
    for (b = 0; b <= a; ++b) {
      double d = c->F0[a * ns + b];
      for (q = 0; q < mc; ++q) d -= c->E[a * mc + q] * c->Xs[b * mc + q];
      c->Fl[a * ns + b] = c->Fl[b * ns + a] = d;
    }
  memcpy(c->Fi, c->Fl, ns * ns * sizeof(double));
  if (sbai_chol_lower(c->Fl, (int)ns) || sbai_spd_inverse(c->Fi, (int)ns)) {
    sbai_error(&c->pb.log, "the normal matrix is singular at the shared "
               "blocks (F0 - E^T S^-1 E is not positive definite): hold "
               "a shared block fixed, or give the gauge's null space");
    return SBAI_NOT_PD;
  }
  for (a = 0; a < ns; ++a)
    for (q = 0; q < mc; ++q) {
      double d = 0.0;
      for (b = 0; b < ns; ++b) d += c->Xs[b * mc + q] * c->Fi[b * ns + a];
      c->XF[a * mc + q] = d;
    }
  return 0;
}

/* Cj += (Xs F^-1 Xs^T)_jj: the border's share of camera j's block */
void sbai_cov_border_camera(const struct cov *c, int j, double *Cj)
{
  const int cnp = c->pb.cnp;
  size_t x;
  int a, b;
  for (x = 0; x < c->ns; ++x)
    for (a = 0; a < cnp; ++a)
      for (b = 0; b < cnp; ++b)
        Cj[a * cnp + b] += c->XF[x * c->mc + (size_t)j * cnp + a] *
                           c->Xs[x * c->mc + (size_t)j * cnp + b];
}

/* the shared blocks C(h, h) = F^-1's and each camera's cross block with
   its own, C(j, h) = -(Xs F^-1)_jh, projected */
int sbai_cov_shared_blocks(struct cov *c)
{
  const struct sbai_problem *pb = &c->pb;
  const int cnp = pb->cnp, gnp = pb->gnp;
  const size_t g2 = (size_t)gnp * gnp, cg = (size_t)cnp * gnp, ns = c->ns;
  int h, j, a, b;
  c->sblk = malloc(((size_t)pb->ng * g2 + 1) * sizeof(double));
  c->csblk = calloc((size_t)pb->m * cg + 1, sizeof(double));
  if (!c->sblk || !c->csblk) return SBA_ERROR;
  for (h = 0; h < pb->ng; ++h) {
    const size_t g0 = (size_t)h * gnp;
    for (a = 0; a < gnp; ++a)
      for (b = 0; b < gnp; ++b)
        c->sblk[h * g2 + a * gnp + b] = c->Fi[(g0 + a) * ns + g0 + b];
    sbai_cov_project(c, c->goff + g0, gnp, c->goff + g0, gnp,
                     c->sblk + h * g2);
  }
  for (j = 0; j < pb->m; ++j) {
    const int hj = pb->cam_group[j];
    double *X = c->csblk + j * cg;
    if (hj < 0) continue;
    for (a = 0; a < cnp; ++a)
      for (b = 0; b < gnp; ++b)
        X[a * gnp + b] =
            -c->XF[((size_t)hj * gnp + b) * c->mc + (size_t)j * cnp + a];
    sbai_cov_project(c, (size_t)j * cnp, cnp, c->goff + (size_t)hj * gnp,
                     gnp, X);
  }
  return 0;
}

/* motion only with shared blocks: S = U is block diagonal (its inverse
   in cblk, from blockdiag), the border E = Y, F0 = G; the cameras'
   blocks corrected, the shared ones added */
int sbai_cov_motion_border(struct cov *c)
{
  const int cnp = c->pb.cnp;
  const size_t c2 = (size_t)cnp * cnp;
  int j, st;
  if ((st = sbai_cov_form_border(c)) != 0 ||
      (st = sbai_cov_factor_border(c)) != 0)
    return st;
  for (j = 0; j < c->pb.m; ++j) {
    sbai_cov_border_camera(c, j, c->cblk + j * c2);
    sbai_cov_project(c, (size_t)j * cnp, cnp, (size_t)j * cnp, cnp,
                     c->cblk + j * c2);
  }
  return sbai_cov_shared_blocks(c);
}

