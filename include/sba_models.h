/*
 * sba_models.h: libsba_models, the camera models of eucsbademo as a library
 * beside libsba, and a one-call adjustment of a problem of such cameras.
 *
 * The models (docs/camera-models.md) and their analytic Jacobians:
 *   SBA_MODEL_BAL          the "Bundle Adjustment in the Large" camera
 *                          (Snavely's): angle-axis, translation, f, k1, k2
 *                          (sba_bal_camera.h), 9 numbers a camera;
 *   SBA_MODEL_EUC_FIXED_K  unit quaternion (scalar first) and translation,
 *                          7 numbers, the intrinsics K shared and fixed;
 *   SBA_MODEL_EUC_VAR_K    fu u0 v0 ar s, quaternion, translation: 12;
 *   SBA_MODEL_EUC_VAR_KD   fu u0 v0 ar s, kc0..kc4, quaternion,
 *                          translation: 17 (sba_euc_camera.h).
 * Cameras are given and returned in these layouts (those of the files of
 * sba_bal_io.h and sba_euc_io.h); the optimizer's own parameters (a local
 * rotation for the quaternion cameras) stay inside the call.  Points are
 * X Y Z, measurements pixels (u v).
 *
 * The adjustment runs sba_ext_levmar (sba_ext.h) with the caller's struct
 * sba_options, so every option of the extended interface applies: fixed
 * cameras (cam_fixed) and points (pt_fixed), robust costs, damping,
 * solver, threads, the iteration callback, messages.  Its iteration
 * callback sees the optimizer's vector in it->p: for BAL cameras the
 * cameras then the points as given; for the quaternion cameras the
 * parameters of sba_euc_camera.h (local rotations).
 *
 * Copyright (c) 2026 The sba developers.  BSD-2-Clause, see LICENSE.
 */
#ifndef SBA_MODELS_H
#define SBA_MODELS_H

#include <stddef.h>

#include "sba.h"
#include "sba_ext.h"
#include "sba_bal_camera.h"
#include "sba_bal_io.h"
#include "sba_euc_camera.h"
#include "sba_euc_io.h"
#include "sba_similarity_gauge.h"

#ifdef __cplusplus
extern "C" {
#endif

enum sba_model {
  SBA_MODEL_BAL = 0,
  SBA_MODEL_EUC_FIXED_K = 1,
  SBA_MODEL_EUC_VAR_K = 2,
  SBA_MODEL_EUC_VAR_KD = 3
};

/* what is adjusted */
enum sba_model_mode {
  SBA_MODEL_MOTSTR = 0, /* cameras and points */
  SBA_MODEL_MOT = 1,    /* cameras only (quaternion cameras) */
  SBA_MODEL_STR = 2     /* points only (quaternion cameras) */
};

struct sba_model_problem {
  int model;  /* enum sba_model */
  int mode;   /* enum sba_model_mode; BAL cameras: SBA_MODEL_MOTSTR only */
  int m, n;   /* cameras, points */
  double *cams; /* m * sba_model_cam_params(model) numbers, refined in place */
  double *pts;  /* 3 n numbers, refined in place (for BAL cameras, pts ==
                   cams + 9 m, as sba_bal_read lays them out, adjusts in
                   place without a copy) */
  /* The observations as struct sba_problem takes them: the dense mask
     vmask (n*m, point-major), or point-major lists obs_ptr (n+1) and
     obs_cam (cameras strictly increasing within a point; sba_obs_order
     makes them from any order); sba_model_adjust takes the lists when
     both are given, sba_model_levmar the mask.  x: 2 numbers per observation in that
     order; covx NULL or a 2x2 covariance per observation. */
  const char *vmask;
  const int *obs_ptr, *obs_cam;
  const double *x, *covx;
  double K[5];  /* SBA_MODEL_EUC_FIXED_K: fu u0 v0 ar s of every camera */
  int nccalib;  /* VAR_K, VAR_KD: the last nccalib of fu u0 v0 ar s held
                   fixed (0..5; default 2: ar and s) */
  int ncdist;   /* VAR_KD: the last ncdist of kc0..kc4 held fixed (0..5;
                   default 3) */
  int numeric;  /* nonzero: finite-difference Jacobians (default 0:
                   analytic) */
};

/* Zeroes mp and sets the defaults above (nccalib 2, ncdist 3). */
extern void sba_model_problem_init(struct sba_model_problem *mp);

/* sba_model_problem_init, then mp takes the BAL problem bp as
   sba_bal_read gave it: its cameras and points (adjusted in place), its
   observations (the point-major lists, and the mask if read). */
extern void sba_model_problem_bal(struct sba_model_problem *mp,
                                  struct sba_bal_problem *bp);

/* Numbers per camera of a model as given to the adjustment (9, 7, 12,
   17), or -1 for an unknown model. */
extern int sba_model_cam_params(int model);

/* sba_options_default, then for BAL cameras what eucsbademo --bal uses
   (Marquardt's damping, tau 1e-4, eps4 5e-7: Ceres' defaults; rejected
   steps backtracked, sba_options.backtrack), and 150
   iterations at most for every model. */
extern void sba_model_options_default(int model, struct sba_options *o);

/* Adjusts mp->cams and mp->pts by sba_ext_levmar with the options opt
   (NULL: sba_model_options_default's); res may be NULL.  For
   SBA_MODEL_MOT the points (and pt_fixed), for SBA_MODEL_STR the cameras
   (and cam_fixed) are held and not passed on.  Returns sba_ext_levmar's
   value (iterations) or SBA_ERROR with a message (through opt->message,
   else a line on stderr) and mp->cams, mp->pts unchanged. */
extern int sba_model_adjust(struct sba_model_problem *mp,
                            const struct sba_options *opt,
                            struct sba_result *res);

/* What an adjustment leaves for the computations that follow it, such as
   sba_covariance (sba_covariance.h) with the gauge of
   sba_similarity_gauge.h: the problem as sba_ext_levmar took it and its
   adjusted parameter vector.  prob.adata points into the struct: it
   must not be copied or moved while in use. */
struct sba_model_state {
  struct sba_problem prob;   /* the problem given to sba_ext_levmar */
  double *p;                 /* its parameter vector, adjusted (points only
                                for SBA_MODEL_STR, cameras only for MOT) */
  double *params;            /* the optimizer's cameras then the points,
                                m*cnp + 3n (mp->cams itself for BAL cameras
                                adjusted in place) */
  int cnp;                   /* the optimizer's numbers per camera: 9 for
                                BAL cameras, 6, 11 or 16 for the quaternion
                                ones (sba_euc_camera.h) */
  struct sba_euc_globs euc;  /* quaternion cameras: prob.adata (what
                                sba_euc_similarity_gauge takes) */
  struct sba_bal_globs bal;  /* BAL cameras: prob.adata */
  /* internal */
  int fcnp, euc_kind;
  double *owned, *cam0;
};

/* sba_model_adjust, keeping *st filled (when it does not return
   SBA_ERROR) until sba_model_state_free(st); st NULL: sba_model_adjust. */
extern int sba_model_adjust_state(struct sba_model_problem *mp,
                                  const struct sba_options *opt,
                                  struct sba_result *res,
                                  struct sba_model_state *st);
/* Frees what *st holds and empties it; NULL or an empty state: nothing. */
extern void sba_model_state_free(struct sba_model_state *st);

/* The same problem through sba 1.6's compatible drivers (sba.h), as sba
   1.6's demo runs them: the expert drivers (sba_*_levmar_x) or with
   simple != 0 the simple ones (one measurement per callback), the first
   mcon cameras fixed, itmax, verbose, opts and info as those drivers take
   them (itmax 0: their Jacobian check).  Needs mp->vmask.  Returns the
   driver's value, or SBA_ERROR (a message on stderr). */
extern int sba_model_levmar(struct sba_model_problem *mp, int mcon,
                            int simple, int itmax, int verbose,
                            const double opts[SBA_OPTSSZ],
                            double info[SBA_INFOSZ]);

/* Observations in any order, nobs pairs (cam[k], pt[k]), to the point-
   major lists of struct sba_problem: obs_ptr (n+1), obs_cam (nobs) and
   order (nobs): the k-th observation in sba's order is the order[k]-th
   given.  Fails (returns -1, a message in err as the readers' of
   sba_bal_io.h) on an index out of range, a (camera, point) pair given
   twice, or out of memory; 0 on success. */
extern int sba_obs_order(int m, int n, long nobs, const int *cam,
                         const int *pt, int *obs_ptr, int *obs_cam,
                         long *order, char *err, size_t errsz);

#ifdef __cplusplus
}
#endif

#endif /* SBA_MODELS_H */
