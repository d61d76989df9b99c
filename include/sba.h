/*
 * sba.h: the public interface of this sparse bundle adjustment library.
 *
 * It mirrors, name for name and type for type, the interface of Lourakis'
 * sba 1.6, so that a program written against sba 1.6 compiles and links
 * against this library unchanged.  The algorithm is the sparse
 * Levenberg-Marquardt of Lourakis & Argyros, "Exploiting the Sparseness of
 * Bundle Adjustment for Efficient 3D Reconstruction" (sections 2 and 3):
 * the augmented normal equations (eq. 8) are reduced by the Schur complement
 * of the point blocks (eq. 21) to the camera parameters, solved by Cholesky,
 * and the points follow by back substitution (eq. 23).
 *
 * Notation: n points with pnp parameters each, m cameras with cnp parameters
 * each, measurements of mnp numbers.  p = (a_0..a_{m-1}, b_0..b_{n-1}).
 * vmask[i*m+j] != 0 iff point i is seen by camera j.  x holds the
 * measurements point-major, cameras increasing within a point.
 * See docs/api.md for the full reference.
 *
 * Copyright (c) 2026 The sba developers.  BSD-2-Clause, see LICENSE.
 */
#ifndef SBA_H
#define SBA_H

#ifdef __cplusplus
extern "C" {
#endif

#define SBA_VERSION "6.0.0 (sba 1.6 compatible)"

#define SBA_MIN_DELTA 1E-06   /* smallest finite-difference step */
#define SBA_DELTA_SCALE 1E-04 /* relative finite-difference step */

#define SBA_OPTSSZ 5
#define SBA_INFOSZ 10
#define SBA_ERROR -1
#define SBA_INIT_MU 1E-03
#define SBA_STOP_THRESH 1E-12

#define SBA_CG_NOPREC 0
#define SBA_CG_JACOBI 1
#define SBA_CG_SSOR 2

/* Compressed-row sparse matrix of ints.  The drivers hand the callbacks an
 * idxij with nr = n, nc = m: row i lists the cameras that see point i in
 * increasing order, and val[k] is the running index of measurement x_ij. */
struct sba_crsm {
  int nr, nc;   /* rows, columns */
  int nnz;      /* number of nonzeros */
  int *val;     /* nnz values */
  int *colidx;  /* nnz column indices */
  int *rowptr;  /* nr+1 row starts; rowptr[nr] == nnz */
};

/* ---- expert drivers: one callback for all predictions, one for all
 * Jacobian blocks ---- */
extern int sba_motstr_levmar_x(
    const int n, const int ncon, const int m, const int mcon, char *vmask,
    double *p, const int cnp, const int pnp, double *x, double *covx,
    const int mnp,
    void (*func)(double *p, struct sba_crsm *idxij, int *rcidxs, int *rcsubs,
                 double *hx, void *adata),
    void (*fjac)(double *p, struct sba_crsm *idxij, int *rcidxs, int *rcsubs,
                 double *jac, void *adata),
    void *adata, const int itmax, const int verbose,
    const double opts[SBA_OPTSSZ], double info[SBA_INFOSZ]);

extern int sba_mot_levmar_x(
    const int n, const int m, const int mcon, char *vmask, double *p,
    const int cnp, double *x, double *covx, const int mnp,
    void (*func)(double *p, struct sba_crsm *idxij, int *rcidxs, int *rcsubs,
                 double *hx, void *adata),
    void (*fjac)(double *p, struct sba_crsm *idxij, int *rcidxs, int *rcsubs,
                 double *jac, void *adata),
    void *adata, const int itmax, const int verbose,
    const double opts[SBA_OPTSSZ], double info[SBA_INFOSZ]);

extern int sba_str_levmar_x(
    const int n, const int ncon, const int m, char *vmask, double *p,
    const int pnp, double *x, double *covx, const int mnp,
    void (*func)(double *p, struct sba_crsm *idxij, int *rcidxs, int *rcsubs,
                 double *hx, void *adata),
    void (*fjac)(double *p, struct sba_crsm *idxij, int *rcidxs, int *rcsubs,
                 double *jac, void *adata),
    void *adata, const int itmax, const int verbose,
    const double opts[SBA_OPTSSZ], double info[SBA_INFOSZ]);

/* ---- simple drivers: callbacks for one measurement at a time ---- */
extern int sba_motstr_levmar(
    const int n, const int ncon, const int m, const int mcon, char *vmask,
    double *p, const int cnp, const int pnp, double *x, double *covx,
    const int mnp,
    void (*proj)(int j, int i, double *aj, double *bi, double *xij,
                 void *adata),
    void (*projac)(int j, int i, double *aj, double *bi, double *Aij,
                   double *Bij, void *adata),
    void *adata, const int itmax, const int verbose,
    const double opts[SBA_OPTSSZ], double info[SBA_INFOSZ]);

extern int sba_mot_levmar(
    const int n, const int m, const int mcon, char *vmask, double *p,
    const int cnp, double *x, double *covx, const int mnp,
    void (*proj)(int j, int i, double *aj, double *xij, void *adata),
    void (*projac)(int j, int i, double *aj, double *Aij, void *adata),
    void *adata, const int itmax, const int verbose,
    const double opts[SBA_OPTSSZ], double info[SBA_INFOSZ]);

extern int sba_str_levmar(
    const int n, const int ncon, const int m, char *vmask, double *p,
    const int pnp, double *x, double *covx, const int mnp,
    void (*proj)(int j, int i, double *bi, double *xij, void *adata),
    void (*projac)(int j, int i, double *bi, double *Bij, void *adata),
    void *adata, const int itmax, const int verbose,
    const double opts[SBA_OPTSSZ], double info[SBA_INFOSZ]);

/* ---- linear systems: 1 on success, 0 on failure.  A == NULL releases
 * memory kept between calls (none is kept here) and returns 1. ---- */
extern int sba_Axb_QR(double *A, double *B, double *x, int m, int iscolmaj);
extern int sba_Axb_QRnoQ(double *A, double *B, double *x, int m, int iscolmaj);
extern int sba_Axb_Chol(double *A, double *B, double *x, int m, int iscolmaj);
extern int sba_Axb_LDLt(double *A, double *B, double *x, int m, int iscolmaj);
extern int sba_Axb_LU(double *A, double *B, double *x, int m, int iscolmaj);
extern int sba_Axb_SVD(double *A, double *B, double *x, int m, int iscolmaj);
extern int sba_Axb_BK(double *A, double *B, double *x, int m, int iscolmaj);
extern int sba_Axb_CG(double *A, double *B, double *x, int m, int niter,
                      double eps, int prec, int iscolmaj);
extern int sba_symat_invert_LU(double *A, int m);
extern int sba_symat_invert_Chol(double *A, int m);
extern int sba_symat_invert_BK(double *A, int m);
extern int sba_mat_cholinv(double *A, double *B, int m);

/* ---- sparse index matrices ---- */
/* On allocation failure val, colidx and rowptr are NULL and nnz is 0. */
extern void sba_crsm_alloc(struct sba_crsm *sm, int nr, int nc, int nnz);
extern void sba_crsm_free(struct sba_crsm *sm);
extern int sba_crsm_elmidx(struct sba_crsm *sm, int i, int j);
extern int sba_crsm_elmidxp(struct sba_crsm *sm, int i, int j, int jp,
                            int jpidx);
extern int sba_crsm_row_elmidxs(struct sba_crsm *sm, int i, int *vidxs,
                                int *jidxs);
extern int sba_crsm_col_elmidxs(struct sba_crsm *sm, int j, int *vidxs,
                                int *iidxs);

/* ---- Jacobian checks: compare fjac with finite differences of func and
 * print, on stdout, the per-measurement agreement and the worst entry ---- */
extern void sba_motstr_chkjac_x(
    void (*func)(double *p, struct sba_crsm *idxij, int *rcidxs, int *rcsubs,
                 double *hx, void *adata),
    void (*fjac)(double *p, struct sba_crsm *idxij, int *rcidxs, int *rcsubs,
                 double *jac, void *adata),
    double *p, struct sba_crsm *idxij, int *rcidxs, int *rcsubs, int ncon,
    int mcon, int cnp, int pnp, int mnp, void *func_adata, void *jac_adata);

extern void sba_mot_chkjac_x(
    void (*func)(double *p, struct sba_crsm *idxij, int *rcidxs, int *rcsubs,
                 double *hx, void *adata),
    void (*fjac)(double *p, struct sba_crsm *idxij, int *rcidxs, int *rcsubs,
                 double *jac, void *adata),
    double *p, struct sba_crsm *idxij, int *rcidxs, int *rcsubs, int mcon,
    int cnp, int mnp, void *func_adata, void *jac_adata);

extern void sba_str_chkjac_x(
    void (*func)(double *p, struct sba_crsm *idxij, int *rcidxs, int *rcsubs,
                 double *hx, void *adata),
    void (*fjac)(double *p, struct sba_crsm *idxij, int *rcidxs, int *rcsubs,
                 double *jac, void *adata),
    double *p, struct sba_crsm *idxij, int *rcidxs, int *rcsubs, int ncon,
    int pnp, int mnp, void *func_adata, void *jac_adata);

#ifdef __cplusplus
}
#endif

#endif /* SBA_H */
