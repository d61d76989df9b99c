/*
 * lapack.h: prototypes of the Fortran LAPACK and BLAS routines the library
 * calls.  All arguments are passed by reference; character arguments are
 * followed, at the end of the list, by their hidden lengths (gfortran's
 * convention, harmless for implementations that ignore them).
 * Matrices are column-major, as Fortran stores them.
 */
#ifndef SBA_LAPACK_H
#define SBA_LAPACK_H

#include <stddef.h>

typedef size_t sbai_flen; /* hidden Fortran string length */

/* Cholesky */
void dpotrf_(const char *uplo, const int *n, double *a, const int *lda,
             int *info, sbai_flen);
void dpotrs_(const char *uplo, const int *n, const int *nrhs, const double *a,
             const int *lda, double *b, const int *ldb, int *info, sbai_flen);
void dpotri_(const char *uplo, const int *n, double *a, const int *lda,
             int *info, sbai_flen);
void dlauum_(const char *uplo, const int *n, double *a, const int *lda,
             int *info, sbai_flen);
/* LU */
void dgetrf_(const int *m, const int *n, double *a, const int *lda, int *ipiv,
             int *info);
void dgetrs_(const char *trans, const int *n, const int *nrhs, const double *a,
             const int *lda, const int *ipiv, double *b, const int *ldb,
             int *info, sbai_flen);
void dgetri_(const int *n, double *a, const int *lda, const int *ipiv,
             double *work, const int *lwork, int *info);
/* Bunch-Kaufman (symmetric indefinite) */
void dsytrf_(const char *uplo, const int *n, double *a, const int *lda,
             int *ipiv, double *work, const int *lwork, int *info, sbai_flen);
void dsytrs_(const char *uplo, const int *n, const int *nrhs, const double *a,
             const int *lda, const int *ipiv, double *b, const int *ldb,
             int *info, sbai_flen);
void dsytri_(const char *uplo, const int *n, double *a, const int *lda,
             const int *ipiv, double *work, int *info, sbai_flen);
/* QR */
void dgeqrf_(const int *m, const int *n, double *a, const int *lda,
             double *tau, double *work, const int *lwork, int *info);
void dorgqr_(const int *m, const int *n, const int *k, double *a,
             const int *lda, const double *tau, double *work,
             const int *lwork, int *info);
void dormqr_(const char *side, const char *trans, const int *m, const int *n,
             const int *k, const double *a, const int *lda, const double *tau,
             double *c, const int *ldc, double *work, const int *lwork,
             int *info, sbai_flen, sbai_flen);
void dtrtrs_(const char *uplo, const char *trans, const char *diag,
             const int *n, const int *nrhs, const double *a, const int *lda,
             double *b, const int *ldb, int *info, sbai_flen, sbai_flen,
             sbai_flen);
void dtrtri_(const char *uplo, const char *diag, const int *n, double *a,
             const int *lda, int *info, sbai_flen, sbai_flen);
void dgeqp3_(const int *m, const int *n, double *a, const int *lda, int *jpvt,
             double *tau, double *work, const int *lwork, int *info);
/* symmetric eigenproblem */
void dsyev_(const char *jobz, const char *uplo, const int *n, double *a,
            const int *lda, double *w, double *work, const int *lwork,
            int *info, sbai_flen, sbai_flen);
/* SVD */
void dgesvd_(const char *jobu, const char *jobvt, const int *m, const int *n,
             double *a, const int *lda, double *s, double *u, const int *ldu,
             double *vt, const int *ldvt, double *work, const int *lwork,
             int *info, sbai_flen, sbai_flen);

/* BLAS */
void dgemm_(const char *transa, const char *transb, const int *m, const int *n,
            const int *k, const double *alpha, const double *a, const int *lda,
            const double *b, const int *ldb, const double *beta, double *c,
            const int *ldc, sbai_flen, sbai_flen);
void dsyrk_(const char *uplo, const char *trans, const int *n, const int *k,
            const double *alpha, const double *a, const int *lda,
            const double *beta, double *c, const int *ldc, sbai_flen,
            sbai_flen);
void dsymm_(const char *side, const char *uplo, const int *m, const int *n,
            const double *alpha, const double *a, const int *lda,
            const double *b, const int *ldb, const double *beta, double *c,
            const int *ldc, sbai_flen, sbai_flen);
void dtrsm_(const char *side, const char *uplo, const char *transa,
            const char *diag, const int *m, const int *n, const double *alpha,
            const double *a, const int *lda, double *b, const int *ldb,
            sbai_flen, sbai_flen, sbai_flen, sbai_flen);
void dgemv_(const char *trans, const int *m, const int *n, const double *alpha,
            const double *a, const int *lda, const double *x, const int *incx,
            const double *beta, double *y, const int *incy, sbai_flen);
void dtrsv_(const char *uplo, const char *trans, const char *diag,
            const int *n, const double *a, const int *lda, double *x,
            const int *incx, sbai_flen, sbai_flen, sbai_flen);

#endif /* SBA_LAPACK_H */
