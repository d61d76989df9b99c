/* SPDX-License-Identifier: BSD-2-Clause */
/*
 * sba_bal_io.h - reader and writer of "Bundle Adjustment in the Large" problems
 * (Agarwal, Snavely, Seitz, Szeliski 2010).
 *
 * The format, all numbers separated by white space:
 *
 *   ncams npoints nobs                    one line: three counts >= 1
 *   cam point x y                         nobs lines, one observation each
 *   9 numbers per camera                  ncams blocks: angle-axis rotation
 *                                         (3), translation (3), focal f,
 *                                         radial k1, k2
 *   3 numbers per point                   npoints blocks: X Y Z
 *
 * The header and every observation must each be on one line (as in every
 * published file); the parameter blocks may be laid out in any way (the
 * files put one number per line).  Indices are integers, camera in
 * 0..ncams-1, point in 0..npoints-1, and a (camera, point) pair may appear
 * once only.  Numbers must be finite (NaN, infinities and overflowing
 * values are rejected).  Nothing may follow the last point.
 *
 * The reader returns the problem laid out for the sba drivers: the
 * parameter vector p = (cameras, points) and the observations re-ordered
 * point-major with, within a point, the cameras in increasing order (sba's
 * order of x), as a visibility mask and as compressed rows (rowptr, colidx),
 * plus the way back to the file's order for the writer.
 *
 * All functions return 0 on success and -1 on failure.  On failure a message
 * "FILE:LINE: expected ..., found ..." (or "FILE: ..." when no line applies)
 * is written to err (if err is not NULL and errsz > 0; always
 * NUL-terminated, truncated to fit) and the output structure is left empty
 * (pointers NULL, counts 0), so sba_bal_free() on it is always safe.  Nothing
 * here prints, exits or keeps global state.
 */
#ifndef SBA_BAL_IO_H
#define SBA_BAL_IO_H

#include <stddef.h>

#ifdef __cplusplus
extern "C" {
#endif

#define SBA_BAL_CAM_PARAMS 9 /* w0 w1 w2 t0 t1 t2 f k1 k2 */
#define SBA_BAL_PT_PARAMS 3  /* X Y Z */

/* Flags of sba_bal_read(). */
#define SBA_BAL_NO_VMASK 1 /* do not build the n*m mask (vmask left NULL): for
                          problems whose mask would not fit in memory, with
                          a solver that takes the compressed rows */

struct sba_bal_problem {
  int m;          /* cameras */
  int n;          /* points */
  int nvis;       /* observations */
  double *p;      /* 9*m + 3*n: the cameras then the points, as the sba
                     motstr drivers take them */
  double *cams;   /* = p: 9 numbers per camera (not a separate allocation) */
  double *pts;    /* = p + 9*m: 3 numbers per point (idem) */
  double *x;      /* 2*nvis: the observed pixels in sba's order (point-major,
                     cameras increasing within a point) */
  char *vmask;    /* n*m, point-major: vmask[i*m+j] = 1 iff camera j sees
                     point i; NULL with SBA_BAL_NO_VMASK */
  int *rowptr;    /* n+1: the observations of point i are x[2k], x[2k+1]
                     for k = rowptr[i] .. rowptr[i+1]-1 */
  int *colidx;    /* nvis: the camera of each observation, increasing
                     within a point */
  int *fileidx;   /* nvis: fileidx[f] = sba index k of the f-th observation
                     line of the file */
};

/* Reads a BAL file into bp.  flags: 0 or SBA_BAL_NO_VMASK. */
int sba_bal_read(const char *path, int flags, struct sba_bal_problem *bp, char *err,
             size_t errsz);

/* Releases what sba_bal_read() allocated and zeroes bp; NULL is fine. */
void sba_bal_free(struct sba_bal_problem *bp);

/* Writes the problem bp in BAL format, with the observations in the order
 * they were read (those of bp->x, as measured) and the cameras and points of
 * p (9*m + 3*n numbers laid out as bp->p, e.g. refined by sba), or of bp->p
 * when p is NULL.  prec is the number of significant digits (%.*g); 0 or
 * less writes each number with as few digits (15 to 17) as read back
 * bit-exactly.  Non-finite parameters are refused before the file is
 * opened (the reader would reject them). */
int sba_bal_write(const char *path, const struct sba_bal_problem *bp, const double *p,
              int prec, char *err, size_t errsz);

#ifdef __cplusplus
}
#endif

#endif /* SBA_BAL_IO_H */
