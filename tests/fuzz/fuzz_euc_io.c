/*
 * fuzz_euc_io.c: libFuzzer harnesses of the demo's file readers
 * (include/sba_euc_io.h), one per reader, chosen at compile time:
 *   FUZZ_READER=1  sba_eucio_read_calib     (fuzz_euc_calib)
 *   FUZZ_READER=2  sba_eucio_read_cameras   (fuzz_euc_cameras)
 *   FUZZ_READER=3  sba_eucio_read_points    (fuzz_euc_points)
 *
 * The input is the file's content.  Besides not crashing, leaking or
 * tripping the sanitizers, the reader must keep its promises (sba_euc_io.h),
 * or the harness aborts:
 *   - on failure: -1, a NUL-terminated message that fits err, and an
 *     empty output structure;
 *   - on success: what the header says of the result (finite numbers,
 *     unit quaternions, a K with K[2][2] = 1, measurements in sba's order
 *     and consistent with vmask), and a round trip through the matching
 *     writer (all digits) reads back the same numbers.
 *
 * Copyright (c) 2026 The sba developers.  BSD-2-Clause, see LICENSE.
 */
#include "fuzz_common.h"

#include <math.h>

#include "sba_euc_io.h"

#ifndef FUZZ_READER
#error "define FUZZ_READER to 1 (calib), 2 (cameras) or 3 (points)"
#endif

static void die(const char *what) { fuzz_die("fuzz_euc_io", what); }

/* After a failure err must hold a NUL-terminated message that fits errsz
   (err is left alone on success). */
static void check_err(const char *err, size_t errsz, int failed)
{
  size_t len;
  if (!failed) return;
  len = strnlen(err, errsz);
  if (len >= errsz) die("error message not NUL-terminated within errsz");
  if (len == 0 && errsz > 1) die("failure without a message");
}

static int all_finite(const double *v, size_t n)
{
  size_t q;
  for (q = 0; q < n; ++q)
    if (!isfinite(v[q])) return 0;
  return 1;
}

#if FUZZ_READER == 3
static int bits_equal(const double *a, const double *b, size_t n)
{
  return n == 0 || memcmp(a, b, n * sizeof *a) == 0;
}
#endif

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size);

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
  const char *path;
  char err[256];
  /* now and then a tiny buffer, for the truncation of messages */
  size_t errsz = size % 7 == 3 ? 1 + size % 11 : sizeof err;
  int rc;

  path = fuzz_file_path(data, size);
  memset(err, 'X', sizeof err);
#if FUZZ_READER == 1
  {
    double K[9], K2[9];
    int q;
    rc = sba_eucio_read_calib(path, K, err, errsz);
    check_err(err, errsz, rc != 0);
    if (rc != 0 && rc != -1) die("return value not 0 or -1");
    if (rc == 0) {
      if (!all_finite(K, 9)) die("calib: non-finite K");
      if (K[8] != 1.0) die("calib: K[2][2] != 1");
      if (K[3] != 0.0 || K[6] != 0.0 || K[7] != 0.0)
        die("calib: K not upper triangular");
      if (K[0] == 0.0 || K[4] == 0.0) die("calib: zero focal length");
      if (sba_eucio_write_calib(fuzz_out_path(), K, 0, err, sizeof err) != 0)
        die("calib: the writer refused what the reader gave");
      if (sba_eucio_read_calib(fuzz_out_file.path, K2, err, sizeof err) != 0)
        die("calib: the written file does not read back");
      for (q = 0; q < 9; ++q)
        if (K[q] != K2[q]) die("calib: round trip changed K");
    }
  }
#elif FUZZ_READER == 2
  {
    struct sba_eucio_cameras cams, cams2;
    int j, l;
    memset(&cams, 0x5a, sizeof cams);
    rc = sba_eucio_read_cameras(path, 0, &cams, err, errsz);
    check_err(err, errsz, rc != 0);
    if (rc == -1) {
      if (cams.m != 0 || cams.nparams != 0 || cams.params != NULL)
        die("cameras: output not empty after a failure");
    } else if (rc == 0) {
      const int np = cams.nparams;
      if (cams.m < 1) die("cameras: no camera after a success");
      if (np != 7 && np != 12 && np != 17) die("cameras: bad nparams");
      if (!all_finite(cams.params, (size_t)cams.m * np))
        die("cameras: non-finite parameter");
      for (j = 0; j < cams.m; ++j) {
        const double *qt = cams.params + (size_t)j * np + np - 7;
        double nq = sqrt(qt[0] * qt[0] + qt[1] * qt[1] + qt[2] * qt[2] +
                         qt[3] * qt[3]);
        if (fabs(nq - 1.0) > 1e-12) die("cameras: quaternion not unit");
      }
      if (sba_eucio_write_cameras(fuzz_out_path(), cams.params, cams.m, np, 0, err,
                              sizeof err) != 0)
        die("cameras: the writer refused what the reader gave");
      if (sba_eucio_read_cameras(fuzz_out_file.path, np, &cams2, err, sizeof err))
        die("cameras: the written file does not read back");
      if (cams2.m != cams.m || cams2.nparams != np)
        die("cameras: round trip changed the sizes");
      for (j = 0; j < cams.m; ++j)
        for (l = 0; l < np; ++l) {
          double a = cams.params[(size_t)j * np + l];
          double b = cams2.params[(size_t)j * np + l];
          /* the quaternion is scaled to unit length again: an ulp or so */
          double tol = l >= np - 7 && l < np - 3 ? 4e-16 : 0.0;
          if (fabs(a - b) > tol) die("cameras: round trip changed a number");
        }
      sba_eucio_free_cameras(&cams2);
    } else {
      die("return value not 0 or -1");
    }
    sba_eucio_free_cameras(&cams);
    if (cams.params != NULL || cams.m != 0) die("cameras: free did not zero");
  }
#elif FUZZ_READER == 3
  {
    struct sba_eucio_points pts, pts2;
    int i, j, k, cnt;
    memset(&pts, 0x5a, sizeof pts);
    rc = sba_eucio_read_points(path, 0, &pts, err, errsz);
    check_err(err, errsz, rc != 0);
    if (rc == -1) {
      if (pts.n || pts.m || pts.nvis || pts.X || pts.vmask || pts.x ||
          pts.frame || pts.covx || pts.covform)
        die("points: output not empty after a failure");
    } else if (rc == 0) {
      if (pts.n < 1 || pts.m < 1 || pts.nvis < pts.n)
        die("points: bad counts after a success");
      if (!all_finite(pts.X, 3 * (size_t)pts.n) ||
          !all_finite(pts.x, 2 * (size_t)pts.nvis))
        die("points: non-finite number");
      if (pts.covform != 0 && pts.covform != 3 && pts.covform != 4)
        die("points: bad covform");
      if ((pts.covform == 0) != (pts.covx == NULL))
        die("points: covx and covform disagree");
      if (pts.covx && !all_finite(pts.covx, 4 * (size_t)pts.nvis))
        die("points: non-finite covariance");
      /* frame[] walks vmask point-major, cameras increasing */
      for (i = 0, k = 0; i < pts.n; ++i) {
        cnt = 0;
        for (j = 0; j < pts.m; ++j) {
          if (pts.vmask[(size_t)i * pts.m + j] == 0) continue;
          if (pts.vmask[(size_t)i * pts.m + j] != 1) die("points: vmask not 0/1");
          if (k >= pts.nvis || pts.frame[k] != j)
            die("points: frame[] not in sba's order");
          ++k, ++cnt;
        }
        if (cnt == 0) die("points: a point seen by no camera");
      }
      if (k != pts.nvis) die("points: vmask and nvis disagree");
      /* the writer walks the n*m mask: no round trip for a huge one */
      if ((size_t)pts.n * (size_t)pts.m > ((size_t)1 << 22)) {
        sba_eucio_free_points(&pts);
        return 0;
      }
      if (sba_eucio_write_points(fuzz_out_path(), pts.n, pts.m, pts.X, pts.vmask,
                             pts.x, pts.covx, 0, err, sizeof err) != 0)
        die("points: the writer refused what the reader gave");
      if (sba_eucio_read_points(fuzz_out_file.path, pts.m, &pts2, err, sizeof err))
        die("points: the written file does not read back");
      if (pts2.n != pts.n || pts2.m != pts.m || pts2.nvis != pts.nvis ||
          memcmp(pts2.vmask, pts.vmask, (size_t)pts.n * pts.m) != 0 ||
          !bits_equal(pts2.X, pts.X, 3 * (size_t)pts.n) ||
          !bits_equal(pts2.x, pts.x, 2 * (size_t)pts.nvis) ||
          (pts.covx != NULL) != (pts2.covx != NULL) ||
          (pts.covx && !bits_equal(pts2.covx, pts.covx, 4 * (size_t)pts.nvis)))
        die("points: round trip changed the points");
      sba_eucio_free_points(&pts2);
    } else {
      die("return value not 0 or -1");
    }
    sba_eucio_free_points(&pts);
    if (pts.X != NULL || pts.n != 0) die("points: free did not zero");
  }
#else
#error "FUZZ_READER must be 1, 2 or 3"
#endif
  return 0;
}
