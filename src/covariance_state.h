/*
 * covariance_state.h: what the covariance's files share (covariance.c,
 * covariance_border.c): the state of one sba_covariance() call, the
 * Jacobian blocks of a measurement, and the functions of the border of
 * shared blocks (sba_covariance.h gives the mathematics).  Internal.
 *
 * Copyright (c) 2026 The sba developers.  BSD-2-Clause, see LICENSE.
 */
#ifndef SBA_COVARIANCE_STATE_H
#define SBA_COVARIANCE_STATE_H

#include "schur.h"
#include "selinv.h"
#include "solver.h"
#include "sba_covariance.h"

struct cov {
  double tphase;          /* the start of the phase now timed */
  struct sbai_problem pb;
  const struct sba_options *o;
  const struct sba_cov_options *co;
  struct sbai_linear lin;
  struct sbai_schur sc;
  struct sbai_store st;   /* S */
  struct sbai_store zst;  /* sparse: S^-1 on S's pattern */
  struct sbai_selinv si;
  int *kptr, *rows;       /* S's block pattern (sparse) */
  int have_sc, have_st, have_zst, have_si;
  size_t np, mc;          /* parameters, camera parameters */
  char *freep;            /* np: free parameter */
  char *held;             /* n: point not determined (hold_weak) */
  double thr[17];         /* chi^2(d) quantiles 1 - outlier_level */
  int need_points;        /* point rows of G Q wanted (blocks of points,
                             cross blocks, quality control, the metric) */
  long weak;              /* directions of points held by hold_weak */
  double *hdiag;          /* np: diagonal of J^T J (free parameters) */
  int k;                  /* nullity */
  double *Q, *X, *M;      /* np x k, np x k, k x k */
  double *cblk;           /* m blocks cnp x cnp: the cameras' C (sigma 1) */
  double *pblk;           /* n blocks pnp x pnp: the points' C */
  /* shared blocks (ns = ng gnp > 0, else NULL): the border of S, K =
     [S E; E^T F0] (shared.c), E and Xs = S^-1 E mc x ns column by
     column, XF = Xs F^-1 likewise, F = F0 - E^T Xs by its Cholesky
     factor Fl and its inverse Fi (ns x ns) */
  size_t ns, goff;
  double *E, *F0, *Xs, *XF, *Fl, *Fi;
  double *sblk;           /* ng blocks gnp x gnp: the shared blocks' C */
  double *csblk;          /* m blocks cnp x gnp: C(camera, its block) */
};

/* the Jacobian blocks A_k, B_k of measurement k (whitened, weighted) */
#define JA(c, k)                                                              \
  ((c)->lin.jac + (size_t)(k) * (c)->pb.mnp * ((c)->pb.cnp + (c)->pb.pnp))
#define JB(c, k) (JA(c, k) + (size_t)(c)->pb.mnp * (c)->pb.cnp)
/* its C_k (mnp x gnp; zero for a held block), when sbai_cov_group(c, k)
   >= 0 */
#define JC(c, k)                                                              \
  ((c)->lin.jac + (c)->pb.coff + (size_t)(k) * (c)->pb.mnp * (c)->pb.gnp)

/* the shared block of measurement k, or -1 */
static inline int sbai_cov_group(const struct cov *c, int k)
{
  return c->pb.ng ? c->pb.cam_group[c->pb.idx.colidx[k]] : -1;
}

/* covariance.c: blk (nx x ny, row-major) of G at parameters x0.., y0..
   := that of C, the projection on the complement of the null space, zero
   at the parameters that are not free */
void sbai_cov_project(const struct cov *c, size_t x0, int nx, size_t y0,
                      int ny, double *blk);

/* ---- covariance_border.c: the border of shared blocks ---- */
/* out (ns) += sign Z_i^T y; out (pnp) += sign Z_i g */
void sbai_cov_add_zt(const struct cov *c, int i, const double *y,
                     double *out, double sign);
void sbai_cov_add_z(const struct cov *c, int i, const double *g, double *out,
                    double sign);
/* K [ya; yg] = [ya; yg] by block elimination (nrhs vectors); SBAI_OK or
   SBAI_FATAL */
int sbai_cov_border_solve(const struct sbai_selinv *si, size_t mc,
                          size_t ns, const double *E, const double *X,
                          const double *Fl, double *ya, double *yg,
                          int nrhs);
/* R_i (ns x pnp) from point i's Y_a of cameras cam[a]; FR = F^-1 R */
void sbai_cov_border_r(const struct cov *c, int i, const double *Yall,
                       const int *cam, double *R);
void sbai_cov_border_fr(const struct cov *c, const double *R, double *FR);
/* E, F0 formed and decoupled; then (S factored) Xs, F, Fl, Fi, XF.  0,
   SBA_ERROR or SBAI_NOT_PD with the message */
int sbai_cov_form_border(struct cov *c);
int sbai_cov_factor_border(struct cov *c);
/* Cj += (Xs F^-1 Xs^T)_jj */
void sbai_cov_border_camera(const struct cov *c, int j, double *Cj);
/* sblk and csblk, projected.  0 or SBA_ERROR */
int sbai_cov_shared_blocks(struct cov *c);
/* motion only: the border of S = U (cblk its inverse).  0, SBA_ERROR or
   SBAI_NOT_PD */
int sbai_cov_motion_border(struct cov *c);

#endif /* SBA_COVARIANCE_STATE_H */
