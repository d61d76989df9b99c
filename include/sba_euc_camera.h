/*
 * sba_euc_camera.h: the Euclidean camera models of the eucsbademo program and
 * their callbacks for the sba drivers.
 *
 * Model (docs: ../shared/docs/demo-spec.md).  Camera j maps a world point X
 * to Xc = R_j X + t_j, x' = Xc.x / Xc.z, y' = Xc.y / Xc.z, optionally
 * distorts (x', y') to (xd, yd) with Bouguet's five coefficients kc0..kc4,
 * and gives the pixel u = fu*xd + s*yd + u0, v = fu*ar*yd + v0.
 *
 * Rotations are refined locally: camera j keeps its initial unit quaternion
 * q0_j (scalar first) in struct sba_euc_globs; the optimizer sees the vector
 * part v = (qx, qy, qz) of a correcting rotation qs = (w, v) with
 * w = sqrt(max(0, 1 - |v|^2)), and R_j is the rotation of qs * q0_j.
 *
 * Camera parameter vectors a_j seen by the optimizer, by kind:
 *   SBA_EUC_FIXED_K  cnp =  6: qx qy qz tx ty tz           (K shared, in globs)
 *   SBA_EUC_VAR_K    cnp = 11: fu u0 v0 ar s  qx qy qz tx ty tz
 *   SBA_EUC_VAR_KD   cnp = 16: fu u0 v0 ar s  kc0..kc4  qx qy qz tx ty tz
 * Points: pnp = 3 (X Y Z); measurements: mnp = 2 (u v).
 * The last nccalib of (fu u0 v0 ar s) and the last ncdist of kc0..kc4 are
 * held fixed: their Jacobian columns are zero, and when globs.cam0 is set
 * the projections take their values from cam0 (so that finite-difference
 * Jacobians see them fixed too).
 *
 * Every callback takes a struct sba_euc_globs * as its adata.
 *
 * Copyright (c) 2026 The sba developers.  BSD-2-Clause, see LICENSE.
 */
#ifndef SBA_EUC_CAMERA_H
#define SBA_EUC_CAMERA_H

#include "sba.h"

#ifdef __cplusplus
extern "C" {
#endif

enum sba_euc_kind {
  SBA_EUC_FIXED_K = 0, /* intrinsics fixed and shared by all cameras */
  SBA_EUC_VAR_K = 1,   /* intrinsics per camera */
  SBA_EUC_VAR_KD = 2   /* intrinsics and distortion per camera */
};

#define SBA_EUC_PNP 3
#define SBA_EUC_MNP 2
#define SBA_EUC_MAXCNP 16

struct sba_euc_globs {
  int kind;          /* enum sba_euc_kind */
  int cnp, pnp, mnp; /* 6/11/16, 3, 2 */
  int m, n;          /* cameras, points */
  int nccalib;       /* last nccalib of fu u0 v0 ar s fixed (VAR_K, VAR_KD) */
  int ncdist;        /* last ncdist of kc0..kc4 fixed (VAR_KD) */
  double K[5];       /* fu u0 v0 ar s, for SBA_EUC_FIXED_K */
  double *q0;        /* 4*m initial unit quaternions, scalar first */
  const double *cam0; /* NULL, or m*cnp initial camera parameters: the
                         source of the fixed intrinsics and distortion */
  const double *p;   /* the full parameter vector, m*cnp + n*pnp: the
                        motion-only callbacks take the points from it, the
                        structure-only ones the cameras */
  void *work;        /* scratch of the expert callbacks (m per-camera
                        records); NULL makes them compute per measurement */
};

/* Number of camera parameters for the optimizer (6, 11, 16) and in a line
 * of the camera file (7, 12, 17) for a kind; -1 for an unknown kind. */
int sba_euc_cnp(int kind);
int sba_euc_file_cnp(int kind);

/* Sets up g for m cameras and n points of the given kind: sizes, nccalib
 * and ncdist (clamped to 0..5), K (5 numbers, used by SBA_EUC_FIXED_K; may be
 * NULL otherwise), allocates q0 (set to identity) and the scratch.  cam0
 * and p are left NULL for the caller.  Returns 0, or -1 on bad arguments
 * or out of memory (then nothing is left allocated). */
int sba_euc_globs_init(struct sba_euc_globs *g, int kind, int m, int n, int nccalib,
                   int ncdist, const double *K);
void sba_euc_globs_free(struct sba_euc_globs *g);

/* ---- quaternions (scalar first: w x y z) ---- */
/* ab = a * b (Hamilton product); ab may alias neither a nor b. */
void sba_euc_quat_mult(const double a[4], const double b[4], double ab[4]);
/* The rotation matrix (row-major) of the rotation X -> q (0,X) q^-1; q need
 * not be of unit length (it must be nonzero). */
void sba_euc_quat_to_rotmat(const double q[4], double R[9]);
/* The unit quaternion (scalar part >= 0) of the rotation matrix R (row-
 * major), inverse of sba_euc_quat_to_rotmat. */
void sba_euc_rotmat_to_quat(const double R[9], double q[4]);
/* The full rotation of a local parameter: q = qs * q0 with
 * qs = (sqrt(max(0, 1-|qv|^2)), qv), normalised to unit length, and with a
 * non-negative scalar part. */
void sba_euc_local_to_quat(const double qv[3], const double q0[4], double q[4]);

/* ---- conversion between the camera file and the optimizer ---- */
/* From one camera line of the file (sba_euc_file_cnp(kind) numbers: intrinsics,
 * distortion, quaternion, translation) to the optimizer's parameters a
 * (sba_euc_cnp(kind) numbers, the local rotation set to zero) and q0 (the file
 * quaternion normalised, scalar part made non-negative).  Returns 0, or -1
 * for a zero quaternion or an unknown kind. */
int sba_euc_cam_from_file(int kind, const double *filecam, double *a,
                      double q0[4]);
/* Back: the refined a and q0 to a file line (full unit quaternion with a
 * non-negative scalar part). */
void sba_euc_cam_to_file(int kind, const double *a, const double q0[4],
                     double *filecam);

/* ---- callbacks of the simple drivers (one measurement) ---- */
/* motion and structure: a_j and b_i from the driver */
void sba_euc_proj_motstr(int j, int i, double *aj, double *bi, double *xij,
                     void *adata);
void sba_euc_projac_motstr(int j, int i, double *aj, double *bi, double *Aij,
                       double *Bij, void *adata);
/* motion only: the point b_i from g->p + m*cnp + i*pnp */
void sba_euc_proj_mot(int j, int i, double *aj, double *xij, void *adata);
void sba_euc_projac_mot(int j, int i, double *aj, double *Aij, void *adata);
/* structure only: camera a_j from g->p + j*cnp */
void sba_euc_proj_str(int j, int i, double *bi, double *xij, void *adata);
void sba_euc_projac_str(int j, int i, double *bi, double *Bij, void *adata);

/* ---- callbacks of the expert drivers (all measurements) ---- */
/* p is the driver's vector: cameras and points (motstr), cameras only
 * (mot), points only (str).  hx gets mnp numbers and jac one block group
 * per measurement, at the measurement index idxij->val[k]. */
void sba_euc_func_motstr(double *p, struct sba_crsm *idxij, int *rcidxs,
                     int *rcsubs, double *hx, void *adata);
void sba_euc_fjac_motstr(double *p, struct sba_crsm *idxij, int *rcidxs,
                     int *rcsubs, double *jac, void *adata);
void sba_euc_func_mot(double *p, struct sba_crsm *idxij, int *rcidxs,
                  int *rcsubs, double *hx, void *adata);
void sba_euc_fjac_mot(double *p, struct sba_crsm *idxij, int *rcidxs,
                  int *rcsubs, double *jac, void *adata);
void sba_euc_func_str(double *p, struct sba_crsm *idxij, int *rcidxs,
                  int *rcsubs, double *hx, void *adata);
void sba_euc_fjac_str(double *p, struct sba_crsm *idxij, int *rcidxs,
                  int *rcsubs, double *jac, void *adata);

#ifdef __cplusplus
}
#endif

#endif /* SBA_EUC_CAMERA_H */
