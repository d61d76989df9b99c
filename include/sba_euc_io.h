/* SPDX-License-Identifier: BSD-2-Clause */
/*
 * sba_euc_io.h - readers and writers for the Euclidean demo's text files.
 *
 * The formats are described in docs/demo-spec.md (calibration file, camera
 * file, points file).  In short:
 *
 *   calibration: a 3x3 matrix K, three lines of three numbers;
 *   cameras:     one line per camera, 7 numbers (qw qx qy qz tx ty tz),
 *                12 (fu u0 v0 ar s, quaternion, translation) or 17 (fu u0 v0
 *                ar s, kc0..kc4, quaternion, translation); all lines alike;
 *   points:      one line per point, X Y Z NFRAMES then NFRAMES groups of
 *                "camera x y", each optionally followed by its 2x2
 *                covariance (4 numbers row-major, or 3 numbers cxx cxy cyy);
 *                all lines of a file use one covariance form.
 *
 * '#' starts a comment that runs to the end of the line; blank lines are
 * skipped; lines may be of any length.  Numbers must be finite (NaN and
 * infinities are rejected).
 *
 * All functions return 0 on success and -1 on failure.  On failure a message
 * of the form "FILE:LINE: what was expected, what was found" is written to
 * err (if err is not NULL and errsz > 0; always NUL-terminated, truncated to
 * fit) and the output structure is left empty (all pointers NULL, counts 0),
 * so calling the matching free function on it is always safe.  Nothing here
 * prints, exits or keeps global state.
 */
#ifndef SBA_EUC_IO_H
#define SBA_EUC_IO_H

#include <stddef.h>

#ifdef __cplusplus
extern "C" {
#endif

/* Numbers per camera line for each camera model. */
#define SBA_EUCIO_CAM_FIXED   7   /* quaternion (4) + translation (3)           */
#define SBA_EUCIO_CAM_VARK   12   /* fu u0 v0 ar s + quaternion + translation    */
#define SBA_EUCIO_CAM_VARKD  17   /* fu u0 v0 ar s + kc0..kc4 + quat + transl.   */

/* Cameras as read from a camera file. */
struct sba_eucio_cameras {
  int m;           /* number of cameras (lines), >= 1 after a successful read */
  int nparams;     /* numbers per camera: 7, 12 or 17 */
  double *params;  /* m*nparams numbers, camera-major, in file order; the
                      quaternion (at offset nparams-7) is scaled to unit
                      length (it must be within 1e-2 of unit length in the
                      file, else the read fails); its sign is kept */
};

/* Points and their image measurements as read from a points file, laid out
 * as sba_motstr_levmar() and friends want them. */
struct sba_eucio_points {
  int n;           /* number of 3D points (lines) */
  int m;           /* number of cameras (the ncams given, or inferred) */
  int nvis;        /* number of measurements (image projections) */
  double *X;       /* 3*n: X Y Z of each point */
  char *vmask;     /* n*m, point-major: vmask[i*m+j] = 1 iff point i is
                      measured in camera j */
  double *x;       /* 2*nvis: measured pixels, point-major and, within a
                      point, by increasing camera index (sba's order) */
  int *frame;      /* nvis: the camera index of each measurement of x */
  double *covx;    /* 4*nvis: 2x2 covariance of each measurement, row-major
                      (the 3-number form is expanded); NULL if the file has
                      none */
  int covform;     /* what the file had: 0 none, 3 (cxx cxy cyy) or 4 */
};

/* Reads a 3x3 calibration matrix into K (row-major).  K must be upper
 * triangular with K[0][0] and K[1][1] nonzero and K[2][2] nonzero; if
 * K[2][2] is not 1, K is divided by it. */
int sba_eucio_read_calib(const char *path, double K[9], char *err, size_t errsz);

/* Reads a camera file.  expect_nparams is 7, 12 or 17 to require that many
 * numbers on every line (e.g. 7 when a calibration file is given), or 0 to
 * tell the kind from the first line (7, 12 or 17; all lines must agree). */
int sba_eucio_read_cameras(const char *path, int expect_nparams,
                       struct sba_eucio_cameras *cams, char *err, size_t errsz);

/* Reads a points file.  ncams is the number of cameras (camera indices must
 * be in 0..ncams-1), or 0 to take max index + 1.  A point with NFRAMES 0 and
 * a camera appearing twice in one point are errors. */
int sba_eucio_read_points(const char *path, int ncams,
                      struct sba_eucio_points *pts, char *err, size_t errsz);

/* Release what a reader allocated and zero the structure; NULL is fine. */
void sba_eucio_free_cameras(struct sba_eucio_cameras *cams);
void sba_eucio_free_points(struct sba_eucio_points *pts);

/* Writers.  prec is the number of significant digits written (%.*g); 0 or
 * less means as many as needed (15 to 17) for every number to read back
 * bit-exactly, so 851.57945 stays 851.57945.  Non-finite input is refused
 * before the file is opened (the readers would reject it).  Files
 * are written whole or the call fails (with err filled); a partly written
 * file may be left behind on a write error. */

/* Writes K (row-major 3x3) as three lines of three numbers. */
int sba_eucio_write_calib(const char *path, const double K[9], int prec,
                      char *err, size_t errsz);

/* Writes m cameras of nparams (7, 12 or 17) numbers each, one per line, in
 * the same layout the reader takes (full quaternions, written as given).
 * A '#' comment line naming the fields comes first. */
int sba_eucio_write_cameras(const char *path, const double *params, int m,
                        int nparams, int prec, char *err, size_t errsz);

/* Writes n points: X (3*n, contiguous), their visibility vmask (n*m,
 * point-major), measurements x (2 per vmask entry set, in sba's order) and
 * optionally covx (4 per measurement, row-major, or NULL), as lines
 * "X Y Z NFRAMES  j x y [c00 c01 c10 c11]  ...".  Fails on a point seen by
 * no camera (the reader would reject the file). */
int sba_eucio_write_points(const char *path, int n, int m, const double *X,
                       const char *vmask, const double *x, const double *covx,
                       int prec, char *err, size_t errsz);

#ifdef __cplusplus
}
#endif

#endif /* SBA_EUC_IO_H */
