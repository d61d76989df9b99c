/*
 * sba_covariance.h: the uncertainty of an adjustment, and its quality
 * control, for problems of the extended interface (sba_ext.h).
 *
 * sba_covariance() linearizes the problem at p (typically the adjusted
 * one) as sba_ext_levmar does (covariances whitened, robust weights,
 * fixed cameras and points) and gives the covariance of the free
 * parameters,
 *
 *   C = sigma^2 (J^T Sigma_x^-1 J)^-1,
 *
 * as the blocks asked for: cameras' (cnp x cnp), points' (pnp x pnp) and
 * camera-point cross blocks (cnp x pnp).  It works through the reduced
 * camera system S = U - W V^-1 W^T of the sba paper (eq. 21): camera
 * blocks are blocks of S^-1, points' blocks
 *   V_i^-1 + V_i^-1 W_i^T S^-1 W_i V_i^-1,
 * cross blocks -S^-1 W_i V_i^-1 (Triggs et al., "Bundle Adjustment - A
 * Modern Synthesis", section 6.1 and eq. 37); S^-1 is inverted in full
 * where S is small and only on the pattern of its sparse Cholesky factor
 * (a selected inverse, Takahashi's recurrences) where it is large.
 *
 * Shared blocks (sba_problem.ng > 0, version 6).  They border the reduced
 * system, K = [S E; E^T F0] (shared blocks ordered last: Triggs et al.
 * section 6.1's arrowhead; src/shared.c), and K^-1 is S^-1 plus a
 * correction of rank ng gnp (block elimination),
 *   K^-1 = [S^-1 0; 0 0] + [X; -I] F^-1 [X; -I]^T,
 *   X = S^-1 E,  F = F0 - E^T X,
 * so that camera blocks are (S^-1)_jj + X_j F^-1 X_j^T (the shared
 * parameters' uncertainty inflates them), shared blocks F^-1, a camera's
 * cross block with its own shared block -(X F^-1)_j, and points' blocks
 *   V_i^-1 + Y_i^T S^-1 Y_i + R_i^T F^-1 R_i,  R_i = X^T Y_i - Z_i^T V_i^-1
 * (Z_i = sum_j B_ij^T C_ij), with the selected S^-1 as before.  The gauge
 * below is that of K: null vectors have shared coordinates (after the
 * points', in p's layout), NUMERIC finds them as K's, and the cameras'
 * metric counts the shared parameters as the cameras'.  Held shared
 * blocks (shared_fixed) are constants, their blocks zero.  Motion only:
 * S = U, E = Y (sum of A_ij^T C_ij), F0 = G.
 *
 * Gauge (Triggs et al., section 9).  With enough cameras or points held
 * fixed the parameters are determined and C is the plain inverse
 * (SBA_GAUGE_FIXED).  Otherwise J has a null space N (for Euclidean
 * cameras without fixed ones, the 7 dimensions of a similarity of the
 * whole scene) and C is the covariance of the inner-constraint solution
 * N^T M dp = 0: with M = I (SBA_GAUGE_METRIC_ALL) the pseudo-inverse of
 * J^T J; with M the cameras' parameters only (SBA_GAUGE_METRIC_CAMERAS)
 * the solution whose cameras move least, which points at nearly infinite
 * depth (common in real data, their coordinates huge and uncertain) do
 * not drag.  It is computed as P G P^T, P = I - N (N^T M N)^-1 N^T M the
 * projector along N onto the constraints (orthogonal for M = I), and G =
 * (J^T J + E Lambda E^T)^-1, E selecting nullity camera parameters on
 * which N is well conditioned: G is a generalized inverse that fixes the
 * gauge on those parameters (section 9.2.2), and the projection moves it
 * to the inner constraints (section 9.3).  N is given by the caller
 * (SBA_GAUGE_NULLSPACE) or found numerically (SBA_GAUGE_NUMERIC: the
 * eigenvectors of the Jacobi-scaled S, whose diagonal is 1, with
 * eigenvalues below null_tol: by LAPACK's dsyev where S is inverted in
 * full, by subspace iteration with its factorization where it is
 * sparse).  A rank deficiency beyond the gauge is reported: when a camera
 * parameter's variance exceeds 1/rank_tol times the inverse of its
 * diagonal of J^T J (its variance inflation), the call fails naming it; a
 * point beyond it (seen along nearly one ray, its depth free) is listed as
 * deficient and its block set to NaN, never left as huge numbers.
 *
 * Quality control (Triggs et al., section 10): for each measurement, its
 * whitened residual e_ij normalized by its own covariance,
 *   sigma^2 (I - J_ij C J_ij^T / sigma^2),
 * J_ij = [A_ij B_ij C_ij] (C_ij with shared blocks: the leverage takes the
 * shared block, its cross blocks with the camera and the point),
 * the statistic t_ij = ||normalized||^2, distributed as chi^2 with mnp
 * degrees of freedom for a correct model (fewer where the residual's
 * covariance is singular, e.g. a point seen twice: the test is then made
 * in its range), and a flag where it exceeds the chi^2 quantile of
 * outlier_level; and a test of the whole adjustment: the
 * sum of squared whitened errors against the chi^2 distribution of the
 * redundancy (measurements' numbers minus the free parameters, the gauge
 * not counted), two-sided at outlier_level.
 *
 * Copyright (c) 2026 The sba developers.  BSD-2-Clause, see LICENSE.
 */
#ifndef SBA_COVARIANCE_H
#define SBA_COVARIANCE_H

#include <stddef.h>

#include "sba_ext.h"

#ifdef __cplusplus
extern "C" {
#endif

/* which blocks of a kind are wanted */
#define SBA_COV_NONE 0 /* none */
#define SBA_COV_ALL 1  /* every free camera (or point) */
#define SBA_COV_LIST 2 /* those of the list */

/* how the gauge is fixed */
#define SBA_GAUGE_FIXED 0     /* by the held cameras and points: J has full
                                 column rank, C = (J^T J)^-1 */
#define SBA_GAUGE_NULLSPACE 1 /* null space given (nullspace, nullity) */
#define SBA_GAUGE_NUMERIC 2   /* null space found numerically */

/* the inner constraints of a free gauge: N^T M dp = 0 */
#define SBA_GAUGE_METRIC_ALL 0     /* M = I: C is the pseudo-inverse */
#define SBA_GAUGE_METRIC_CAMERAS 1 /* M = I on the cameras' parameters, 0
                                      on the points': the cameras move
                                      least (points at near-infinite depth
                                      do not pin the gauge) */

/* how S^-1 is formed */
#define SBA_COV_AUTO 0   /* dense up to 1500 camera parameters, else sparse
                            (dense when built without CHOLMOD) */
#define SBA_COV_DENSE 1  /* all of S^-1 (LAPACK) */
#define SBA_COV_SPARSE 2 /* selected inverse on CHOLMOD's factor */

struct sba_cov_options {
  int cameras;            /* SBA_COV_*; default SBA_COV_ALL */
  const int *camera_list; /* SBA_COV_LIST: ncamera_list camera indices */
  int ncamera_list;
  int points;             /* SBA_COV_*; default SBA_COV_ALL */
  const int *point_list;  /* SBA_COV_LIST: npoint_list point indices */
  int npoint_list;
  /* camera-point cross blocks: camera cross_cam[k] with point
     cross_pt[k], k < ncross (default none) */
  const int *cross_cam, *cross_pt;
  int ncross;
  int variance_factor; /* 0 (default): sigma^2 = 1, the measurements'
                          covariances taken as they are; 1: sigma^2 = the
                          a posteriori variance factor, the sum of squared
                          whitened errors over the redundancy */
  int gauge;           /* SBA_GAUGE_*; default SBA_GAUGE_FIXED */
  const double *nullspace; /* SBA_GAUGE_NULLSPACE: nullity vectors of the
                              length of p, one after the other (p's
                              layout: m*cnp camera, n*pnp point, then
                              ng*gnp shared parameters): the null space
                              of J with nothing held fixed, e.g. a
                              similarity's 7 generators.  The
                              combinations of them that vanish on the
                              held cameras, points and shared blocks are
                              the gauge removed (none: the plain
                              inverse); each must satisfy J v = 0 */
  int nullity;
  int gauge_metric;  /* SBA_GAUGE_METRIC_*; default CAMERAS (ALL: the
                        pseudo-inverse); CAMERAS counts the shared
                        parameters too */
  int max_nullity;   /* SBA_GAUGE_NUMERIC: at most so many (default 16) */
  double null_tol;   /* SBA_GAUGE_NUMERIC: eigenvalues of the Jacobi-
                        scaled S (unit diagonal; K with shared blocks)
                        below null_tol span the null space; default
                        1e-10 */
  double rank_tol;   /* a variance inflation above 1/rank_tol is a rank
                        deficiency; default 1e-12 */
  double point_tol;  /* a point whose V_i = sum_j B_ij^T B_ij has an
                        eigenvalue below point_tol times its largest (seen
                        along nearly one ray) is not determined: that
                        direction is held, the point listed in deficient
                        and its block NaN; default 1e-8 (0: only exactly
                        singular V_i) */
  int method;        /* SBA_COV_AUTO, DENSE or SPARSE; default AUTO */
  double outlier_level; /* the quality control's level alpha, in (0, 1);
                           default 0.001.  0: no quality control */
  /* added in version 6: the shared blocks (sba_problem.ng > 0) wanted,
     SBA_COV_*; default SBA_COV_ALL (ignored when ng == 0) */
  int shared;
  const int *shared_list; /* SBA_COV_LIST: nshared_list block indices */
  int nshared_list;
};

/* Fills co with the defaults above. */
extern void sba_cov_options_default(struct sba_cov_options *co);

struct sba_covariance {
  int cnp, pnp, mnp;
  double sigma2;      /* the factor the blocks carry: 1, or sigma2_post */
  double sigma2_post; /* the a posteriori variance factor:
                         sqerror / redundancy (0 when redundancy <= 0) */
  double cost;        /* at p: sum of rho(s), s = squared whitened error */
  double sqerror;     /* at p: sum of s */
  long measurements;  /* image points */
  long parameters;    /* free parameters (held ones, and camera
                         parameters without effect on any measurement,
                         not counted) */
  long redundancy;    /* measurements * mnp - (parameters - nullity) */
  int nullity;        /* the dimension of the gauge removed (0: fixed) */
  double inflation;   /* the largest variance inflation C_kk (J^T J)_kk /
                         sigma^2 over the free parameters */
  int method;         /* SBA_COV_DENSE or SBA_COV_SPARSE (what was used) */
  double time;        /* wall-clock seconds */
  size_t bytes;       /* memory of the factor and of (selected) S^-1 (and
                         of the border: E, S^-1 E, F) */

  /* the blocks, row-major, in the order of the parameters in p; a block
     of a held camera or point is zero */
  int ncameras;
  int *camera;          /* ncameras indices */
  double *camera_block; /* ncameras blocks cnp x cnp */
  int npoints;
  int *point;
  double *point_block;  /* npoints blocks pnp x pnp */
  int ncross;
  int *cross_cam, *cross_pt;
  double *cross_block;  /* ncross blocks cnp x pnp */

  /* quality control (outlier_level > 0; else NULL and zero) */
  double *normalized;   /* measurements * mnp: each measurement's
                           residual in the eigenvectors of its own
                           covariance, each over its standard deviation
                           (point-major, as x; 0 along directions without
                           redundancy); NaN where it has none at all */
  double *statistic;    /* measurements: t = ||normalized||^2, or NaN */
  unsigned char *dof;   /* measurements: t's degrees of freedom, the
                           residual covariance's rank (mnp, fewer for a
                           point seen twice; 0: not tested) */
  char *outlier;        /* measurements: 1 where t exceeds the chi^2(dof)
                           quantile 1 - outlier_level */
  long noutliers;
  long nuntested;       /* measurements without redundancy: NaN tests */
  double threshold;     /* the chi^2(mnp) quantile 1 - outlier_level */
  double chi2;          /* sqerror: the test statistic for measurements
                           whose covariances are right (a priori sigma 1);
                           chi2 / redundancy = sigma2_post */
  double chi2_low, chi2_high; /* chi^2(redundancy) quantiles outlier_level
                                 / 2 and 1 - outlier_level / 2 */
  int chi2_pass;        /* chi2_low <= chi2 <= chi2_high */

  /* points not determined by their measurements (point_tol, or a
     variance inflation above 1/rank_tol): their blocks are NaN, and so
     are their measurements' statistics */
  int ndeficient;
  int *deficient;       /* ndeficient point indices, increasing */

  /* added in version 6: shared blocks (sba_problem.ng > 0; else 0 and
     NULL), zero where a block is held (shared_fixed) */
  int gnp;
  int nshared;
  int *shared;           /* nshared block indices */
  double *shared_block;  /* nshared blocks gnp x gnp */
  double *camera_shared; /* ncameras blocks cnp x gnp: the cross block of
                            camera camera[x] with its own shared block
                            (zero for a camera of none) */
};

/* The covariance of p for the problem and options (opt NULL: defaults;
   robust cost, covariances, fixed cameras and points, nthreads as for
   sba_ext_levmar) and covariance options co (NULL: defaults).  p is not
   changed (the callbacks get a copy).  Returns 0, or SBA_ERROR with a
   message (as sba_ext_levmar's: bad arguments, out of memory; and a
   normal matrix that is singular or rank deficient beyond the gauge,
   naming the camera or point), *cov then empty.  The result does not
   depend on the thread count. */
extern int sba_covariance(const struct sba_problem *prob, const double *p,
                          const struct sba_options *opt,
                          const struct sba_cov_options *co,
                          struct sba_covariance *cov);
/* Frees cov's arrays and empties it; NULL: nothing. */
extern void sba_covariance_free(struct sba_covariance *cov);

/* The quality control as text, in the manner of sba_report (snprintf's
   contract): sigma^2, redundancy, the chi^2 test and the outliers'
   count.  cov NULL: 0 and "". */
extern size_t sba_covariance_report(const struct sba_covariance *cov,
                                    char *buf, size_t size);

/* The chi^2 distribution with dof > 0 degrees of freedom: its quantile of
   probability q in (0, 1) (NaN outside). */
extern double sba_chi2_quantile(double q, double dof);

#ifdef __cplusplus
}
#endif

#endif /* SBA_COVARIANCE_H */
