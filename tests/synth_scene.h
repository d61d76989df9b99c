/*
 * synth_scene.h: synthetic bundle adjustment scenes and callbacks for the
 * library tests.
 *
 * The camera model is self-contained and belongs to the tests only (it is
 * not the demo's model): a camera has cnp = 6 parameters, an angle-axis
 * rotation w (3, Rodrigues) and a translation t (3); a point has pnp = 3
 * Euclidean coordinates X; a measurement has mnp = 2 pixel coordinates
 *   Xc = R(w) X + t,   x = (f Xc0/Xc2 + cx, f Xc1/Xc2 + cy)
 * with the fixed intrinsics SYNTH_F, SYNTH_CX, SYNTH_CY.  The Jacobians
 * A = dx/d(w,t) (2x6) and B = dx/dX (2x3) are analytic (derived in
 * synth_scene.c) and synth_selftest() verifies them by central differences.
 *
 * Everything here uses only the public interface of the library.
 *
 * Copyright (c) 2026 The sba developers.  BSD-2-Clause, see LICENSE.
 */
#ifndef SYNTH_SCENE_H
#define SYNTH_SCENE_H

#include <stddef.h>
#include "sba.h"

#define SYNTH_CNP 6
#define SYNTH_PNP 3
#define SYNTH_MNP 2
#define SYNTH_F 800.0
#define SYNTH_CX 320.0
#define SYNTH_CY 240.0

/* the three kinds of adjustment */
enum { SYNTH_MOTSTR = 0, SYNTH_MOT = 1, SYNTH_STR = 2 };

/* ---- check bookkeeping shared by the test programs ---- */
extern int synth_nchecks, synth_nfails;
void synth_check(int ok, const char *file, int line, const char *fmt, ...);
#define CHECK(cond, ...) synth_check(!!(cond), __FILE__, __LINE__, __VA_ARGS__)
/* call first: registers an exit guard, so that a process that ends before
   synth_finish (e.g. LAPACK's xerbla stopping the program, with status 0)
   reports the failure and exits with status 1 */
void synth_begin(const char *name);
/* prints "NAME: all N checks passed" (returns 0) or the failure count
   (returns 1) */
int synth_finish(const char *name);
/* runs fn(arg) in a child process (fork) so that a crash or an exit inside
   the library is caught; the child's failed checks are printed by the
   child.  Returns 0 if the child completed with all its checks passing,
   1 if some failed, 2 if it crashed or exited prematurely.  Counts as one
   check of the caller. */
int synth_isolated(const char *what, void (*fn)(void *), void *arg);

/* ---- deterministic random numbers (splitmix64) ---- */
typedef struct { unsigned long long s; } synth_rng;
void synth_rng_seed(synth_rng *r, unsigned long long seed);
unsigned long long synth_rng_next(synth_rng *r);
double synth_uniform(synth_rng *r); /* [0, 1) */
double synth_sym(synth_rng *r);     /* [-1, 1) */

/* ---- camera model ---- */
void synth_rodrigues(const double w[3], double R[9]);
void synth_proj(const double a[6], const double b[3], double x[2]);
/* A: 2x6 row-major dx/da, B: 2x3 row-major dx/db (either may be NULL) */
void synth_projac(const double a[6], const double b[3], double A[12],
                  double B[6]);
/* finite differences with the library's documented step
   d = max(SBA_DELTA_SCALE*|p_k|, SBA_MIN_DELTA): forward (f(p+d)-f(p))/d
   when central == 0, else central (f(p+d)-f(p-d))/(2d) */
void synth_projac_fd(const double a[6], const double b[3], double A[12],
                     double B[6], int central);
/* verifies the analytic Jacobians against central differences, prints any
   disagreement; returns the number of failures */
int synth_selftest(void);

/* ---- scenes ---- */
typedef struct {
  int n, m;
  unsigned long long seed;
  double arc;          /* angular extent of the camera arc (radians) */
  double dist;         /* distance of the cameras from the origin */
  double box;          /* points uniform in [-box, box]^3 */
  double vis_prob;     /* probability that a camera sees a point */
  int min_views;       /* every point seen by at least this many cameras */
  int min_pts;         /* every camera sees at least this many points */
  int cam0_all;        /* camera 0 sees every point */
  int npts_all;        /* the first npts_all points are seen by all cameras */
  double rot_pert;     /* start: w += rot_pert * U(-1,1) */
  double tr_pert;      /* start: t += tr_pert * U(-1,1) */
  double pt_pert;      /* start: X += pt_pert * U(-1,1) */
  double noise;        /* x += noise * U(-1,1) (pixels) */
  int with_cov;        /* generate random SPD 2x2 covariances */
  int one_centre;      /* every camera's centre at (0, 0, -dist), turned
                          by up to arc/2: the points' depths along their
                          rays are unobservable (a degenerate scene) */
} synth_params;

void synth_default_params(synth_params *sp, int n, int m,
                          unsigned long long seed);

typedef struct {
  int n, m, nvis;
  char *vmask;    /* n*m */
  double *ptrue;  /* m*6 + n*3, the true cameras then the true points */
  double *pstart; /* perturbed start, same layout */
  double *x;      /* nvis*2 measurements (point-major) */
  double *covx;   /* nvis*4 covariances or NULL */
  int *meas_i, *meas_j; /* point and camera of each measurement */
} synth_scene;

/* 0 on success, -1 on failure (allocation, or a point behind a camera) */
int synth_make_scene(synth_scene *sc, const synth_params *sp);
void synth_free_scene(synth_scene *sc);

/* length of the parameter vector a driver of kind `mode` takes */
size_t synth_plen(const synth_scene *sc, int mode);
/* extracts the driver's p from a full (cameras then points) vector */
void synth_pvec(const synth_scene *sc, int mode, const double *full,
                double *out);
/* the start vector of a driver: pstart, with the fixed cameras (first mcon)
   and points (first ncon) reset to the truth when reset_fixed is set */
void synth_start(const synth_scene *sc, int mode, int mcon, int ncon,
                 int reset_fixed, double *out);

/* ---- callback data ---- */
typedef struct {
  const synth_scene *sc;
  const double *cams; /* cameras for structure-only adjustment (m*6) */
  const double *pts;  /* points for motion-only adjustment (n*3) */
  int mode;
  /* NaN injection: 0 none; 1 every prediction is NaN; 2 NaN unless the
     parameters equal one of good[0..ngood-1] (exactly) */
  int nan_mode;
  const double *good[4];
  int ngood;
  int use_inf;    /* inject +Inf instead of NaN */
  /* 1: flip the sign of B[0][0] (motstr/str) or A[0][1] (mot) everywhere;
     2: only in the blocks of point 0 (motstr/str) or camera 0 (mot) */
  int wrong_jac;
  int check_idx;  /* verify the idxij handed by the driver against vmask */
  int idx_errors; /* number of idxij discrepancies seen */
  long nfunc, njac;
} synth_adata;

void synth_adata_init(synth_adata *ad, const synth_scene *sc, int mode);

/* expert callbacks (iterate over idxij) */
void synth_func_motstr(double *p, struct sba_crsm *idxij, int *rcidxs,
                       int *rcsubs, double *hx, void *adata);
void synth_fjac_motstr(double *p, struct sba_crsm *idxij, int *rcidxs,
                       int *rcsubs, double *jac, void *adata);
void synth_func_mot(double *p, struct sba_crsm *idxij, int *rcidxs,
                    int *rcsubs, double *hx, void *adata);
void synth_fjac_mot(double *p, struct sba_crsm *idxij, int *rcidxs,
                    int *rcsubs, double *jac, void *adata);
void synth_func_str(double *p, struct sba_crsm *idxij, int *rcidxs,
                    int *rcsubs, double *hx, void *adata);
void synth_fjac_str(double *p, struct sba_crsm *idxij, int *rcidxs,
                    int *rcsubs, double *jac, void *adata);

/* simple callbacks (one measurement) */
void synth_proj_motstr(int j, int i, double *aj, double *bi, double *xij,
                       void *adata);
void synth_projac_motstr(int j, int i, double *aj, double *bi, double *Aij,
                         double *Bij, void *adata);
void synth_proj_mot(int j, int i, double *aj, double *xij, void *adata);
void synth_projac_mot(int j, int i, double *aj, double *Aij, void *adata);
void synth_proj_str(int j, int i, double *bi, double *xij, void *adata);
void synth_projac_str(int j, int i, double *bi, double *Bij, void *adata);

/* Runs the driver of kind `mode`: expert (`expert` != 0) or simple, with
   the analytic Jacobian (`analytic` != 0) or finite differences; covx is
   passed as given.  Returns what the driver returns. */
int synth_run(int mode, int expert, int analytic, const synth_scene *sc,
              int mcon, int ncon, double *p, double *covx, synth_adata *ad,
              int itmax, int verbose, const double *opts, double *info);

/* info[9] of one linear solve of a compatible driver of kind `mode`, as
   sba 1.6 counts: 1 for motion and structure; one per free camera (point)
   block for motion (structure) only */
double synth_systems_per_solve(const synth_scene *sc, int mode, int mcon,
                               int ncon);

/* ---- independent dense computations ---- */
/* e^T W e at p (W = Sigma^-1 per measurement when covx != NULL) */
double synth_weighted_error(const synth_scene *sc, int mode, const double *p,
                            const double *covx, const synth_adata *ad);
/* One Levenberg-Marquardt step computed densely in long double: builds J
   over the free parameters (analytic blocks, or forward differences when
   fd != 0), e = x - f(p0), H = J^T W J, g = J^T W e, mu = tau * max diag H,
   solves (H + mu I) dp = g by Cholesky and stores p1 = p0 + dp (fixed
   parameters copied).  fd: 0 analytic, 1 forward, 2 central differences
   (synth_projac_fd).  err0 = e^T W e, dp2 = ||dp||^2, mu as used.
   Returns 0, or -1 if the system is not positive definite / no memory. */
int synth_dense_lm_step(const synth_scene *sc, int mode, int mcon, int ncon,
                        const double *covx, const synth_adata *ad,
                        const double *p0, double tau, int fd, double *p1,
                        double *err0, double *dp2, double *mu);

/* ||J^T W e||_inf over the free parameters at p (analytic J) */
double synth_grad_inf(const synth_scene *sc, int mode, int mcon, int ncon,
                      const double *covx, const synth_adata *ad,
                      const double *p);

/* ||a - b||_2 and ||a||_2 over len entries */
double synth_dist(const double *a, const double *b, size_t len);
double synth_norm(const double *a, size_t len);

/* builds the point-major idxij of the scene (as the drivers do);
   0 or -1 */
int synth_build_idxij(const synth_scene *sc, struct sba_crsm *idx);

#endif /* SYNTH_SCENE_H */
