/*
 * linsolve.c: the dense linear-algebra helpers of sba.h, on LAPACK/BLAS.
 * sba_Axb_*: x = A^-1 B for an m x m A; sba_symat_invert_*: A = A^-1 in
 * place for symmetric A; sba_mat_cholinv: upper B with B^T B = A^-1.
 *
 * Common rules:
 *  - 1 means success, 0 failure (bad argument, out of memory, a matrix the
 *    method cannot factor, no convergence); sba_Axb_CG returns instead the
 *    iteration count, 0 on failure.
 *  - A is row-major unless iscolmaj.  The sba_Axb_* functions factor a
 *    private copy: A and B are never modified (x may alias B).
 *  - Nothing is kept between calls (the functions are reentrant), so
 *    A == NULL has nothing to release and returns 1.  Workspace comes from
 *    the stack when small, else from malloc, and is freed on every path.
 */
#include <float.h>
#include <math.h>
#include <limits.h>
#include <stdint.h>
#include <stdlib.h>
#include <string.h>

#include "lapack.h"
#include "sba_internal.h"

/* ---- workspace ---- */

#define WS_ND 512 /* doubles, and ints, that small calls take from the stack */
#define WS_NI 64

typedef struct {
  double *d; /* the double workspace */
  int *i;    /* the int workspace (pivots) */
  double dstack[WS_ND];
  int istack[WS_NI];
} sbai_ws;

/* w->d = nsq*m*m + nlin*m + extra doubles, w->i = ni ints; 1, or 0 (w empty) */
static int ws_get(sbai_ws *w, int m, size_t nsq, size_t nlin, size_t extra,
                  size_t ni)
{
  size_t mm = (size_t)m, cap = SIZE_MAX / sizeof(double), nd;
  w->d = NULL;
  w->i = NULL;
  if (mm > cap / mm / (nsq + nlin + 1)) return 0; /* nsq*m*m + nlin*m fits */
  nd = nsq * mm * mm + nlin * mm;
  if (extra > cap - nd || ni > SIZE_MAX / sizeof(int)) return 0;
  nd += extra;
  w->d = nd <= WS_ND ? w->dstack : malloc(nd * sizeof(double));
  w->i = ni <= WS_NI ? w->istack : malloc(ni * sizeof(int));
  if (w->d && w->i) return 1;
  if (w->d != w->dstack) free(w->d);
  if (w->i != w->istack) free(w->i);
  w->d = NULL;
  w->i = NULL;
  return 0;
}

/* release w and return ret */
static int ws_done(sbai_ws *w, int ret)
{
  if (w->d != w->dstack) free(w->d);
  if (w->i != w->istack) free(w->i);
  w->d = NULL;
  w->i = NULL;
  return ret;
}

/* lwork from a LAPACK workspace query result q, at least lo (a double:
   5 m may not fit an int), at most INT_MAX */
static int lwork_of(double q, double lo)
{
  if (!(q >= lo)) q = lo;
  return q < (double)INT_MAX ? (int)q : INT_MAX;
}

/* ---- small dense helpers ---- */

/* a = A in column-major order (A row-major unless colmaj) */
static void load_colmaj(double *a, const double *A, int m, int colmaj)
{
  size_t i, j, n = (size_t)m;
  if (colmaj) {
    memcpy(a, A, n * n * sizeof(double));
    return;
  }
  for (j = 0; j < n; j++)
    for (i = 0; i < n; i++) a[j * n + i] = A[i * n + j];
}

/* the strict lower triangle of column-major a is now a copy of its upper */
static void mirror_upper(double *a, int m)
{
  size_t r, c, n = (size_t)m;
  for (c = 0; c < n; c++)
    for (r = 0; r < c; r++) a[r * n + c] = a[c * n + r];
}

static double dot(const double *u, const double *v, int m)
{
  double s = 0.0;
  int i;
  for (i = 0; i < m; i++) s += u[i] * v[i];
  return s;
}

/* every entry of v[0 .. n-1] finite: LAPACK may loop for ever on a NaN
   (dgesvd) or return NaNs as a success */
static int finite_all(const double *v, size_t n)
{
  size_t k;
  for (k = 0; k < n; k++)
    if (!isfinite(v[k])) return 0;
  return 1;
}

/* m >= 1, an m x m matrix addressable (so a huge m is refused before A
   is read), and A finite */
static int mat_ok(const double *A, int m)
{
  return m >= 1 && (size_t)m <= SIZE_MAX / sizeof(double) / (size_t)m &&
         finite_all(A, (size_t)m * (size_t)m);
}

/* the same for the triangle of A that is read: tri 'U' (upper) or 'L', in
   A's own layout (row-major unless colmaj) */
static int tri_ok(const double *A, int m, int colmaj, char tri)
{
  size_t i, j, n = (size_t)m;
  if (m < 1 || n > SIZE_MAX / sizeof(double) / n) return 0;
  for (i = 0; i < n; i++)
    for (j = 0; j < n; j++) /* element (i, j) of the matrix */
      if ((tri == 'U' ? i <= j : i >= j) &&
          !isfinite(colmaj ? A[j * n + i] : A[i * n + j]))
        return 0;
  return 1;
}

/* the argument checks common to the sba_Axb_*: 1 if usable (A not NULL,
   A and B finite; tri: only that triangle of A is read, 0: all of it) */
static int args_ok(const double *A, const double *B, const double *x, int m,
                   int colmaj, char tri)
{
  return B != NULL && x != NULL &&
         (tri ? tri_ok(A, m, colmaj, tri) : mat_ok(A, m)) &&
         finite_all(B, (size_t)m);
}

/* ---- solvers ---- */

/* x = A^-1 B by Householder QR, A = QR: x = R^-1 Q^T B.  A row-major is
   factored as A^T = QR instead, and x = Q R^-T B. */
SBA_PUBLIC int sba_Axb_QR(double *A, double *B, double *x, int m,
                          int iscolmaj)
{
  sbai_ws w;
  double *a, *tau, *work, q1 = 0.0, q2 = 0.0, dummy = 0.0;
  int info, one = 1, lw = -1, lwork;
  const char *tr = iscolmaj ? "T" : "N";
  if (!A) return 1;
  if (!args_ok(A, B, x, m, iscolmaj, 0)) return 0;
  dgeqrf_(&m, &m, &dummy, &m, &dummy, &q1, &lw, &info);
  dormqr_("L", tr, &m, &one, &m, &dummy, &m, &dummy, &dummy, &m, &q2, &lw,
          &info, 1, 1);
  lwork = lwork_of(q1 > q2 ? q1 : q2, m);
  if (!ws_get(&w, m, 1, 1, (size_t)lwork, 0)) return 0;
  a = w.d;
  tau = a + (size_t)m * m;
  work = tau + m;
  memcpy(a, A, (size_t)m * m * sizeof(double)); /* a = A, column-major A */
  dgeqrf_(&m, &m, a, &m, tau, work, &lwork, &info); /* a = R and reflectors */
  if (info != 0) return ws_done(&w, 0);
  memmove(x, B, (size_t)m * sizeof(double));
  if (iscolmaj) {
    dormqr_("L", "T", &m, &one, &m, a, &m, tau, x, &m, work, &lwork, &info,
            1, 1); /* x = Q^T B */
    if (info == 0)
      dtrtrs_("U", "N", "N", &m, &one, a, &m, x, &m, &info, 1, 1, 1);
  } else {
    dtrtrs_("U", "T", "N", &m, &one, a, &m, x, &m, &info, 1, 1,
            1); /* x = R^-T B */
    if (info == 0)
      dormqr_("L", "N", &m, &one, &m, a, &m, tau, x, &m, work, &lwork, &info,
              1, 1); /* x = Q R^-T B */
  }
  return ws_done(&w, info == 0); /* info > 0: R singular */
}

/* x = A^-1 B from the normal equations A^T A x = A^T B, with A^T A = R^T R
   for the R of A = QR; Q is never applied. */
SBA_PUBLIC int sba_Axb_QRnoQ(double *A, double *B, double *x, int m,
                             int iscolmaj)
{
  sbai_ws w;
  double *a, *tau, *t, *work, q1 = 0.0, dummy = 0.0, d1 = 1.0, d0 = 0.0;
  int info, one = 1, lw = -1, lwork;
  if (!A) return 1;
  if (!args_ok(A, B, x, m, iscolmaj, 0)) return 0;
  dgeqrf_(&m, &m, &dummy, &m, &dummy, &q1, &lw, &info);
  lwork = lwork_of(q1, m);
  if (!ws_get(&w, m, 1, 2, (size_t)lwork, 0)) return 0;
  a = w.d;
  tau = a + (size_t)m * m;
  t = tau + m;
  work = t + m;
  load_colmaj(a, A, m, iscolmaj);
  memcpy(t, B, (size_t)m * sizeof(double));
  dgemv_("T", &m, &m, &d1, a, &m, t, &one, &d0, x, &one, 1); /* x = A^T B */
  dgeqrf_(&m, &m, a, &m, tau, work, &lwork, &info);
  if (info == 0) /* x = R^-T A^T B, then R^-1 R^-T A^T B */
    dtrtrs_("U", "T", "N", &m, &one, a, &m, x, &m, &info, 1, 1, 1);
  if (info == 0)
    dtrtrs_("U", "N", "N", &m, &one, a, &m, x, &m, &info, 1, 1, 1);
  return ws_done(&w, info == 0);
}

/* x = A^-1 B by Cholesky A = R^T R, A symmetric positive definite; only the
   upper triangle of A (in its own layout) is read. */
SBA_PUBLIC int sba_Axb_Chol(double *A, double *B, double *x, int m,
                            int iscolmaj)
{
  sbai_ws w;
  int info, one = 1;
  const char *uplo = iscolmaj ? "U" : "L"; /* row-major upper = col. lower */
  if (!A) return 1;
  if (!args_ok(A, B, x, m, iscolmaj, 'U')) return 0;
  if (!ws_get(&w, m, 1, 0, 0, 0)) return 0;
  memcpy(w.d, A, (size_t)m * m * sizeof(double));
  dpotrf_(uplo, &m, w.d, &m, &info, 1);
  if (info != 0) return ws_done(&w, 0); /* info > 0: not positive definite */
  memmove(x, B, (size_t)m * sizeof(double));
  dpotrs_(uplo, &m, &one, w.d, &m, x, &m, &info, 1);
  return ws_done(&w, info == 0);
}

/* x = A^-1 B for symmetric (possibly indefinite) A by the pivoted
   factorization P A P^T = T D T^T of Bunch and Kaufman; tri ('U' or 'L')
   is the triangle of A, in A's own layout, that is read. */
static int sym_indef(const double *A, const double *B, double *x, int m,
                     int iscolmaj, char tri)
{
  sbai_ws w;
  double q = 0.0, dummy = 0.0;
  int info, one = 1, lw = -1, idummy = 0, lwork;
  const char *uplo = (tri == 'U') == (iscolmaj != 0) ? "U" : "L";
  dsytrf_(uplo, &m, &dummy, &m, &idummy, &q, &lw, &info, 1);
  lwork = lwork_of(q, 1);
  if (!ws_get(&w, m, 1, 0, (size_t)lwork, (size_t)m)) return 0;
  memcpy(w.d, A, (size_t)m * m * sizeof(double));
  dsytrf_(uplo, &m, w.d, &m, w.i, w.d + (size_t)m * m, &lwork, &info, 1);
  if (info != 0) return ws_done(&w, 0); /* info > 0: D singular */
  memmove(x, B, (size_t)m * sizeof(double));
  dsytrs_(uplo, &m, &one, w.d, &m, w.i, x, &m, &info, 1);
  return ws_done(&w, info == 0);
}

/* x = A^-1 B for symmetric A, A = L D L^T (pivoted, D 1x1 and 2x2 blocks);
   only the lower triangle of A is read. */
SBA_PUBLIC int sba_Axb_LDLt(double *A, double *B, double *x, int m,
                            int iscolmaj)
{
  if (!A) return 1;
  if (!args_ok(A, B, x, m, iscolmaj, 'L')) return 0;
  return sym_indef(A, B, x, m, iscolmaj, 'L');
}

/* x = A^-1 B for symmetric A, A = U D U^T (Bunch-Kaufman pivoting); only
   the upper triangle of A is read. */
SBA_PUBLIC int sba_Axb_BK(double *A, double *B, double *x, int m,
                          int iscolmaj)
{
  if (!A) return 1;
  if (!args_ok(A, B, x, m, iscolmaj, 'U')) return 0;
  return sym_indef(A, B, x, m, iscolmaj, 'U');
}

/* x = A^-1 B by LU with partial pivoting, A = P L U.  A row-major is, seen
   column-major, A^T: it is factored as is and solved transposed. */
SBA_PUBLIC int sba_Axb_LU(double *A, double *B, double *x, int m,
                          int iscolmaj)
{
  sbai_ws w;
  int info, one = 1;
  if (!A) return 1;
  if (!args_ok(A, B, x, m, iscolmaj, 0)) return 0;
  if (!ws_get(&w, m, 1, 0, 0, (size_t)m)) return 0;
  memcpy(w.d, A, (size_t)m * m * sizeof(double));
  dgetrf_(&m, &m, w.d, &m, w.i, &info);
  if (info != 0) return ws_done(&w, 0); /* info > 0: U singular */
  memmove(x, B, (size_t)m * sizeof(double));
  dgetrs_(iscolmaj ? "N" : "T", &m, &one, w.d, &m, w.i, x, &m, &info, 1);
  return ws_done(&w, info == 0);
}

/* x = A^+ B, the minimum-norm least-squares solution, with the SVD
   A = U S V^T; singular values <= m * DBL_EPSILON * s_max count as zero.
   A row-major is decomposed as A^T = U S V^T, so that A^+ = U S^+ V^T. */
SBA_PUBLIC int sba_Axb_SVD(double *A, double *B, double *x, int m,
                           int iscolmaj)
{
  sbai_ws w;
  double *a, *vt, *s, *y, *work, q = 0.0, dummy = 0.0, d1 = 1.0, d0 = 0.0;
  double tol;
  int info, one = 1, lw = -1, lwork, k;
  if (!A) return 1;
  if (!args_ok(A, B, x, m, iscolmaj, 0)) return 0;
  dgesvd_("O", "A", &m, &m, &dummy, &m, &dummy, &dummy, &m, &dummy, &m, &q,
          &lw, &info, 1, 1);
  lwork = lwork_of(q, 5.0 * m);
  if (!ws_get(&w, m, 2, 2, (size_t)lwork, 0)) return 0;
  a = w.d;
  vt = a + (size_t)m * m;
  s = vt + (size_t)m * m;
  y = s + m;
  work = y + m;
  memcpy(a, A, (size_t)m * m * sizeof(double));
  dgesvd_("O", "A", &m, &m, a, &m, s, &dummy, &m, vt, &m, work, &lwork, &info,
          1, 1); /* a = U, s descending */
  if (info != 0) return ws_done(&w, 0);
  /* column-major: y = U^T B, x = V S^+ y; row-major: y = V^T B, x = U S^+ y */
  if (iscolmaj)
    dgemv_("T", &m, &m, &d1, a, &m, B, &one, &d0, y, &one, 1);
  else
    dgemv_("N", &m, &m, &d1, vt, &m, B, &one, &d0, y, &one, 1);
  tol = (double)m * DBL_EPSILON * s[0];
  for (k = 0; k < m; k++) y[k] = s[k] > tol ? y[k] / s[k] : 0.0;
  if (iscolmaj)
    dgemv_("T", &m, &m, &d1, vt, &m, y, &one, &d0, x, &one, 1);
  else
    dgemv_("N", &m, &m, &d1, a, &m, y, &one, &d0, x, &one, 1);
  return ws_done(&w, 1);
}

/* z = M^-1 r for the CG preconditioner M: the identity, D = diag(A)
   (Jacobi), or (D + L) D^-1 (D + U) with A = L + D + U (symmetric
   Gauss-Seidel, i.e. SSOR with omega = 1).  d holds diag(A). */
static void cg_prec(const double *A, int m, int iscolmaj, int prec,
                    const double *d, const double *r, double *z)
{
  int i, one = 1;
  if (prec == SBA_CG_JACOBI) {
    for (i = 0; i < m; i++) z[i] = r[i] / d[i];
    return;
  }
  memcpy(z, r, (size_t)m * sizeof(double));
  if (prec != SBA_CG_SSOR) return;
  /* row-major A is A^T column-major: its lower part is then an upper one */
  if (iscolmaj)
    dtrsv_("L", "N", "N", &m, A, &m, z, &one, 1, 1, 1);
  else
    dtrsv_("U", "T", "N", &m, A, &m, z, &one, 1, 1, 1);
  for (i = 0; i < m; i++) z[i] *= d[i]; /* z = D (D + L)^-1 r */
  if (iscolmaj)
    dtrsv_("U", "N", "N", &m, A, &m, z, &one, 1, 1, 1);
  else
    dtrsv_("L", "T", "N", &m, A, &m, z, &one, 1, 1, 1);
}

/* x ~ A^-1 B by preconditioned conjugate gradients for symmetric positive
   definite A, from x = 0 (x's entries on entry are ignored).  Stops when
   ||B - A x|| <= eps ||B||, returning the iteration count (>= 1), or returns
   0 after niter iterations (x then holds the last iterate), on bad
   arguments, or when A (or M) shows it is not positive definite. */
SBA_PUBLIC int sba_Axb_CG(double *A, double *B, double *x, int m, int niter,
                          double eps, int prec, int iscolmaj)
{
  sbai_ws w;
  double *r, *z, *p, *q, *d, rz, rznew, pq, alpha, beta, bnorm, d1 = 1.0;
  double d0 = 0.0;
  int i, k, one = 1;
  if (!A) return 1;
  if (!args_ok(A, B, x, m, iscolmaj, 0) || niter < 1) return 0;
  if (prec != SBA_CG_NOPREC && prec != SBA_CG_JACOBI && prec != SBA_CG_SSOR)
    return 0;
  if (!ws_get(&w, m, 0, 5, 0, 0)) return 0;
  r = w.d;
  z = r + m;
  p = z + m;
  q = p + m;
  d = q + m;
  for (i = 0; i < m; i++) {
    d[i] = A[(size_t)i * m + i];
    if (prec != SBA_CG_NOPREC && !(d[i] > 0.0)) return ws_done(&w, 0);
  }
  memcpy(r, B, (size_t)m * sizeof(double)); /* r = B - A x for x = 0 */
  memset(x, 0, (size_t)m * sizeof(double));
  bnorm = sqrt(dot(r, r, m));
  if (bnorm == 0.0) return ws_done(&w, 1); /* B = 0: x = 0 is exact */
  cg_prec(A, m, iscolmaj, prec, d, r, z);
  rz = dot(r, z, m);
  memcpy(p, z, (size_t)m * sizeof(double));
  for (k = 1; k <= niter; k++) {
    if (!(rz > 0.0)) break; /* M not positive definite */
    dgemv_(iscolmaj ? "N" : "T", &m, &m, &d1, A, &m, p, &one, &d0, q, &one,
           1); /* q = A p */
    pq = dot(p, q, m);
    if (!(pq > 0.0)) break; /* A not positive definite */
    alpha = rz / pq;
    for (i = 0; i < m; i++) {
      x[i] += alpha * p[i];
      r[i] -= alpha * q[i];
    }
    if (sqrt(dot(r, r, m)) <= eps * bnorm) return ws_done(&w, k);
    cg_prec(A, m, iscolmaj, prec, d, r, z);
    rznew = dot(r, z, m);
    beta = rznew / rz;
    rz = rznew;
    for (i = 0; i < m; i++) p[i] = z[i] + beta * p[i]; /* p A-conjugate */
  }
  return ws_done(&w, 0);
}

/* ---- inverses ---- */

/* A = A^-1 in place for symmetric nonsingular A, by LU; the result is
   symmetrized.  On failure A's contents are unspecified. */
SBA_PUBLIC int sba_symat_invert_LU(double *A, int m)
{
  sbai_ws w;
  double q = 0.0, dummy = 0.0, v;
  int info, lw = -1, idummy = 0, lwork;
  size_t i, j, n = (size_t)m;
  if (!A) return 1;
  if (!mat_ok(A, m)) return 0;
  dgetri_(&m, &dummy, &m, &idummy, &q, &lw, &info);
  lwork = lwork_of(q, m);
  if (!ws_get(&w, m, 0, 0, (size_t)lwork, (size_t)m)) return 0;
  dgetrf_(&m, &m, A, &m, w.i, &info);
  if (info == 0) dgetri_(&m, A, &m, w.i, w.d, &lwork, &info);
  if (info != 0) return ws_done(&w, 0); /* info > 0: singular */
  for (j = 0; j < n; j++)
    for (i = 0; i < j; i++) {
      v = 0.5 * (A[i * n + j] + A[j * n + i]);
      A[i * n + j] = A[j * n + i] = v;
    }
  return ws_done(&w, 1);
}

/* A = A^-1 in place for symmetric positive definite A, by Cholesky.  On
   failure A's contents are unspecified. */
SBA_PUBLIC int sba_symat_invert_Chol(double *A, int m)
{
  int info;
  if (!A) return 1;
  if (!tri_ok(A, m, 0, 'L')) return 0; /* what is read */
  dpotrf_("U", &m, A, &m, &info, 1);
  if (info == 0) dpotri_("U", &m, A, &m, &info, 1);
  if (info != 0) return 0; /* info > 0: not positive definite */
  mirror_upper(A, m);
  return 1;
}

/* A = A^-1 in place for symmetric nonsingular A, by Bunch-Kaufman
   A = U D U^T.  On failure A's contents are unspecified. */
SBA_PUBLIC int sba_symat_invert_BK(double *A, int m)
{
  sbai_ws w;
  double q = 0.0, dummy = 0.0;
  int info, lw = -1, idummy = 0, lwork;
  if (!A) return 1;
  if (!tri_ok(A, m, 0, 'L')) return 0; /* what is read */
  dsytrf_("U", &m, &dummy, &m, &idummy, &q, &lw, &info, 1);
  lwork = lwork_of(q, m); /* dsytri needs m */
  if (!ws_get(&w, m, 0, 0, (size_t)lwork, (size_t)m)) return 0;
  dsytrf_("U", &m, A, &m, w.i, w.d, &lwork, &info, 1);
  if (info == 0) dsytri_("U", &m, A, &m, w.i, w.d, &info, 1);
  if (info != 0) return ws_done(&w, 0); /* info > 0: singular */
  mirror_upper(A, m);
  return ws_done(&w, 1);
}

/* reverse the n entries of v */
static void reverse(double *v, size_t n)
{
  size_t i;
  double t;
  for (i = 0; i < n / 2; i++) {
    t = v[i];
    v[i] = v[n - 1 - i];
    v[n - 1 - i] = t;
  }
}

/* B = U^-1, upper triangular (row-major, zeros below the diagonal), where
   A = U U^T for symmetric positive definite A; then B^T B = A^-1.  With J
   the order-reversing permutation, J A J = L L^T (Cholesky) gives
   U = J L J.  A is left intact unless B == A; needs no workspace. */
SBA_PUBLIC int sba_mat_cholinv(double *A, double *B, int m)
{
  size_t i, j, n = (size_t)m;
  int info;
  if (!A) return 1;
  if (!B || !tri_ok(A, m, 0, 'L')) return 0; /* what is read */
  if (B != A) memcpy(B, A, n * n * sizeof(double));
  reverse(B, n * n); /* B = J A J (A symmetric: either layout) */
  dpotrf_("L", &m, B, &m, &info, 1); /* lower(B) = L, column-major */
  if (info != 0) return 0;           /* info > 0: not positive definite */
  dtrtri_("L", "N", &m, B, &m, &info, 1, 1); /* lower(B) = L^-1 */
  if (info != 0) return 0;
  reverse(B, n * n); /* upper(B) = J L^-1 J = U^-1, column-major */
  for (i = 0; i < n; i++)
    for (j = 0; j < i; j++) { /* to row-major, zeros below the diagonal */
      B[j * n + i] = B[i * n + j];
      B[i * n + j] = 0.0;
    }
  return 1;
}
