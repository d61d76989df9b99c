/*
 * sba_internal.h: the engine's data model, shared by the files of src/.
 *
 * One problem description (struct sbai_problem) serves the three kinds of
 * adjustment of the sba paper: motion and structure (cnp > 0, pnp > 0),
 * motion only (pnp == 0: p holds the cameras, jac the A_ij) and structure
 * only (cnp == 0: p holds the points, jac the B_ij).  With these
 * conventions the layouts of p, x, hx and jac of sba 1.6 are the same in
 * all three cases, and one Levenberg-Marquardt loop (lm.c) serves them all.
 *
 * Nothing here is visible outside the library: internal symbols use the
 * prefix sbai_ and hidden visibility; public ones are marked SBA_PUBLIC.
 */
#ifndef SBA_INTERNAL_H
#define SBA_INTERNAL_H

#include <stddef.h>
#include "sba.h"

#if defined(__GNUC__)
#define SBA_PUBLIC __attribute__((visibility("default")))
#else
#define SBA_PUBLIC
#endif

/* callback types of the expert drivers */
typedef void (*sbai_func_t)(double *p, struct sba_crsm *idxij, int *rcidxs,
                            int *rcsubs, double *hx, void *adata);
typedef void (*sbai_fjac_t)(double *p, struct sba_crsm *idxij, int *rcidxs,
                            int *rcsubs, double *jac, void *adata);

struct sbai_problem {
  int n, m;          /* points, cameras */
  int ncon, mcon;    /* the first ncon points, mcon cameras are fixed */
  int cnp, pnp, mnp; /* cnp == 0: structure only; pnp == 0: motion only */
  int nvis;          /* measurements */
  size_t nparams;    /* m*cnp + n*pnp, the length of p */

  struct sba_crsm idx; /* point-major: row i = cameras seeing point i,
                          val = measurement index (0..nvis-1) */
  /* camera-major view of the same measurements: for camera j,
     cam_meas[cam_ptr[j]..cam_ptr[j+1]-1] are its measurement indices in
     increasing point order, cam_pt[] the matching points */
  int *cam_ptr, *cam_meas, *cam_pt;
  int *meas_cam, *meas_pt; /* camera and point of each measurement */

  const double *x;  /* nvis*mnp measurements */
  double *wfac;     /* NULL, or nvis upper-triangular mnp x mnp factors R_ij
                       with R^T R = Sigma_ij^-1 (row-major) */

  sbai_func_t func;
  sbai_fjac_t fjac; /* NULL: finite differences */
  void *adata;
  int *rcidxs, *rcsubs; /* scratch for the callbacks, max(n, m) each */
};

/* ---- index structure (index.c: built from vmask in one scan) ---- */
/* Fills idx, cam_ptr, cam_meas, cam_pt, meas_cam, meas_pt, rcidxs, rcsubs.
   Returns 0, or SBA_ERROR when out of memory (nothing left allocated). */
int sbai_index_from_mask(struct sbai_problem *pb, const char *vmask);
void sbai_index_free(struct sbai_problem *pb);

/* ---- measurement weights (weights.c) ---- */
/* From covx (nvis mnp x mnp covariances) compute wfac.  Returns 0, or
   SBA_ERROR (with a message on stderr) for a covariance that is not
   symmetric positive definite or when out of memory. */
int sbai_weights_from_cov(struct sbai_problem *pb, const double *covx);

/* ---- finite differences (fdjac.c) ---- */
/* Approximates every Jacobian block at p by forward differences of func,
   perturbing one parameter of every free camera (or point) at once.
   hx holds func(p); hxx is nvis*mnp scratch.  The blocks of fixed cameras
   and points are set to zero.  Returns the number of func calls. */
int sbai_fdjac(const struct sbai_problem *pb, double *p, const double *hx,
               double *hxx, double *jac);

/* ---- the Levenberg-Marquardt loop (lm.c) ---- */
/* Runs the LM iterations of the paper's Fig. 1 on pb from p.  opts and info
   as in sba.h (opts never NULL here).  Returns the iteration count or
   SBA_ERROR (out of memory). */
int sbai_levmar(struct sbai_problem *pb, double *p, int itmax, int verbose,
                const double opts[SBA_OPTSSZ], double info[SBA_INFOSZ]);

/* small dense helpers (normal_eqs.c) */
/* In-place inverse of the symmetric positive definite k x k matrix a
   (row-major, k <= 16 fast path).  Returns 0, or -1 if not positive
   definite. */
int sbai_spd_inverse(double *a, int k);
/* Upper-triangular R with R^T R = a^-1, for k x k SPD a; 0 or -1. */
int sbai_spd_inv_factor(const double *a, double *r, int k);

#endif /* SBA_INTERNAL_H */
