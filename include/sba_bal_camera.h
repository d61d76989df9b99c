/*
 * sba_bal_camera.h: the camera model of the "Bundle Adjustment in the Large"
 * problems and its callbacks for the sba drivers.
 *
 * Camera j has cnp = 9 parameters a = (w0 w1 w2  t0 t1 t2  f  k1 k2): an
 * angle-axis rotation w (R(w) turns by |w| about w/|w|), a translation t, a
 * focal length f and two radial distortion coefficients.  Point i has
 * pnp = 3 parameters X, a measurement mnp = 2 (pixels from the image
 * centre).  The projection:
 *     P = R(w) X + t,   p = -(P0, P1) / P2,
 *     r = 1 + k1 |p|^2 + k2 |p|^4,   pixel = f r p.
 * The camera looks down -z: points in front have P2 < 0.  Points behind it
 * are projected by the same formula (no special case); only P2 == 0 gives
 * infinities.
 *
 * The parameter vector of the motion-and-structure drivers is
 * p = (a_0 .. a_{m-1}, X_0 .. X_{n-1}), as sba_bal_read() returns it.
 * The Jacobian blocks are A_ij = d pixel / d a_j (2x9 row-major) and
 * B_ij = d pixel / d X_i (2x3 row-major), analytic.
 *
 * Copyright (c) 2026 The sba developers.  BSD-2-Clause, see LICENSE.
 */
#ifndef SBA_BAL_CAMERA_H
#define SBA_BAL_CAMERA_H

#include "sba.h"

#ifdef __cplusplus
extern "C" {
#endif

#define SBA_BAL_CNP 9
#define SBA_BAL_PNP 3
#define SBA_BAL_MNP 2

/* The adata of the callbacks.  The expert callbacks take the number of
 * cameras from idxij->nc; with work they first compute every camera's
 * rotation once (m records), else they compute it per measurement.  adata
 * may also be NULL for every callback (per-measurement rotations).  One
 * struct sba_bal_globs must not be used by two adjustments at the same time. */
struct sba_bal_globs {
  int m;        /* cameras: the size of work */
  double *work; /* SBA_BAL_CAMREC * m doubles of scratch, or NULL */
};

#define SBA_BAL_CAMREC 16 /* doubles of scratch per camera */

/* Sets up g for m cameras (allocates the scratch).  Returns 0, or -1 on
 * bad arguments or out of memory (then g->work is NULL). */
int sba_bal_globs_init(struct sba_bal_globs *g, int m);
void sba_bal_globs_free(struct sba_bal_globs *g);

/* ---- the model ---- */
/* RX = R(w) X (Rodrigues; series expansions for |w| < 1e-2). */
void sba_bal_rotate(const double w[3], const double X[3], double RX[3]);
/* The rotation matrix R(w), row-major. */
void sba_bal_rotmat(const double w[3], double R[9]);
/* The pixel of point X in camera a; with A and B non-NULL also the
 * Jacobians d pixel / d a (2x9) and d pixel / d X (2x3), row-major. */
void sba_bal_project(const double a[SBA_BAL_CNP], const double X[SBA_BAL_PNP],
                 double pix[SBA_BAL_MNP], double *A, double *B);

/* ---- callbacks of the simple driver sba_motstr_levmar ---- */
void sba_bal_proj(int j, int i, double *aj, double *bi, double *xij,
              void *adata);
void sba_bal_projac(int j, int i, double *aj, double *bi, double *Aij,
                double *Bij, void *adata);

/* ---- callbacks of the expert driver sba_motstr_levmar_x ---- */
/* hx gets the 2 numbers and jac the A_ij, B_ij blocks (18 + 6 numbers) of
 * each measurement at its index idxij->val[k]. */
void sba_bal_func(double *p, struct sba_crsm *idxij, int *rcidxs, int *rcsubs,
              double *hx, void *adata);
void sba_bal_fjac(double *p, struct sba_crsm *idxij, int *rcidxs, int *rcsubs,
              double *jac, void *adata);

/* ---- shared intrinsics (sba_ext.h's shared blocks, sba_ext_levmar) ----
 * Camera j has cnp = 6 parameters (w, t) and its intrinsics (f, k1, k2)
 * are those of shared block group[j] (gnp = 3), or its own, held, when
 * group[j] is -1: p = (m poses of 6, n points of 3, ng blocks of 3).  The
 * callbacks write the blocks in sba_ext.h's layout themselves, A_ij (2x6)
 * and B_ij (2x3) of each measurement, then its C_ij = d pixel / d(f, k1,
 * k2) (2x3) after all of them, with one rotation per camera: no pass of a
 * wrapper over the Jacobian.  adata: a struct sba_bal_shared (not shared
 * by two adjustments at once). */
struct sba_bal_shared {
  int m, ng;
  const int *group;  /* m entries in -1 .. ng-1 (the caller's) */
  const double *own; /* m*3: (f, k1, k2) of the cameras of group -1, or
                        NULL when there are none (the caller's) */
  double *work;      /* scratch of m (SBA_BAL_CAMREC + SBA_BAL_CNP) */
};
/* Sets up s (group and own are kept, not copied).  0, or -1 on bad
   arguments or out of memory (s->work NULL). */
int sba_bal_shared_init(struct sba_bal_shared *s, int m, int ng,
                        const int *group, const double *own);
void sba_bal_shared_free(struct sba_bal_shared *s);
void sba_bal_shared_func(double *p, struct sba_crsm *idxij, int *rcidxs,
                         int *rcsubs, double *hx, void *adata);
void sba_bal_shared_fjac(double *p, struct sba_crsm *idxij, int *rcidxs,
                         int *rcsubs, double *jac, void *adata);

#ifdef __cplusplus
}
#endif

#endif /* SBA_BAL_CAMERA_H */
