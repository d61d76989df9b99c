/* SPDX-License-Identifier: BSD-2-Clause */
/*
 * test_bal_io: the reader and writer of BAL problems (models/bal_io.c).
 *
 *   test_bal_io             hand-made files: sba's order of the
 *                           observations (mask, compressed rows, the way
 *                           back to the file's order), a table of malformed
 *                           inputs (each must fail with "FILE:LINE:" and a
 *                           telling piece of text), write/read round trips;
 *   test_bal_io --real FILE a real BAL file: read, write, read back, compare
 *                           bit for bit; exits 77 (skipped) if absent.
 *
 * Temporary files are made in the current directory and removed.
 */
#define _POSIX_C_SOURCE 200112L /* clock_gettime */

#include "sba_bal_io.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "check.h"

static double now_seconds(void)
{
  struct timespec ts;
  if (clock_gettime(CLOCK_MONOTONIC, &ts) != 0)
    return (double)clock() / CLOCKS_PER_SEC;
  return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

static int put(const char *path, const char *text, size_t len)
{
  FILE *f = fopen(path, "wb");
  if (f == NULL || fwrite(text, 1, len, f) != len) {
    if (f)
      fclose(f);
    ++nfail;
    fprintf(stderr, "cannot write the temporary file %s\n", path);
    return -1;
  }
  if (fclose(f) != 0) {
    ++nfail;
    fprintf(stderr, "cannot write the temporary file %s\n", path);
    return -1;
  }
  return 0;
}

/* A valid problem: 2 cameras, 3 points, 5 observations, given out of sba's
 * order (point 2 first, cameras decreasing within point 0). */
#define GOOD_OBS                                                             \
  "2 3 5\n"                                                                  \
  "1 2     -3.326500e+02 2.620900e+02\n"                                     \
  "1 0 10.5 -20.25\n"                                                        \
  "0 0 1 2\n"                                                                \
  "0 1 3 4\n"                                                                \
  "0 2 5.0e-1 6\n"
#define GOOD_CAMS                                                            \
  "1.5741515942940262e-02\n-1.2790936163850642e-02\n-4.4e-03\n"              \
  "-3.4093839577186584e-02\n-1.0751387104921525e-01\n1.1202240291236032\n"   \
  "3.9975152639358436e+02\n-3.1770643852803579e-07\n5.8820490534594022e-13\n" \
  "0.01 0.02 0.03\n0.1 0.2 0.3 400 -1e-7 2e-13\n"
#define GOOD_PTS "1 2 3\n-0.5\n0.25\n-7\n4e-1 5 6\n"

/* ------------------------------------------------------------------------ */
/* Reading a good file */

static void test_good(void)
{
  static const char text[] = GOOD_OBS GOOD_CAMS GOOD_PTS;
  struct sba_bal_problem bp;
  char err[512];
  int k;

  if (put("bal_good.txt", text, sizeof text - 1) != 0)
    return;
  if (sba_bal_read("bal_good.txt", 0, &bp, err, sizeof err) != 0) {
    CHECK(0, "reading the good file: %s", err);
    remove("bal_good.txt");
    return;
  }
  CHECK(bp.m == 2 && bp.n == 3 && bp.nvis == 5, "counts %d %d %d", bp.m,
        bp.n, bp.nvis);
  CHECK(bp.cams == bp.p && bp.pts == bp.p + 18, "cams/pts pointers");
  CHECK(bp.cams[0] == 1.5741515942940262e-02 && bp.cams[8] ==
        5.8820490534594022e-13 && bp.cams[9] == 0.01 && bp.cams[17] == 2e-13,
        "camera parameters");
  CHECK(bp.pts[0] == 1 && bp.pts[3] == -0.5 && bp.pts[5] == -7 &&
        bp.pts[8] == 6, "points");
  /* sba's order: point 0 (cameras 0, 1), point 1 (0), point 2 (0, 1) */
  {
    static const int rowptr[4] = {0, 2, 3, 5}, colidx[5] = {0, 1, 0, 0, 1};
    static const double x[10] = {1, 2, 10.5, -20.25, 3, 4, 0.5, 6,
                                 -332.65, 262.09};
    static const int fileidx[5] = {4, 1, 0, 2, 3};
    static const char vmask[6] = {1, 1, 1, 0, 1, 1};
    for (k = 0; k < 4; ++k)
      CHECK(bp.rowptr[k] == rowptr[k], "rowptr[%d] = %d", k, bp.rowptr[k]);
    for (k = 0; k < 5; ++k) {
      CHECK(bp.colidx[k] == colidx[k], "colidx[%d] = %d", k, bp.colidx[k]);
      CHECK(bp.fileidx[k] == fileidx[k], "fileidx[%d] = %d", k,
            bp.fileidx[k]);
    }
    for (k = 0; k < 10; ++k)
      CHECK(bp.x[k] == x[k], "x[%d] = %.17g, expected %.17g", k, bp.x[k],
            x[k]);
    CHECK(bp.vmask != NULL && memcmp(bp.vmask, vmask, 6) == 0, "vmask");
  }
  sba_bal_free(&bp);
  CHECK(bp.p == NULL && bp.x == NULL && bp.m == 0, "sba_bal_free zeroes");
  sba_bal_free(&bp); /* twice is fine */
  sba_bal_free(NULL);

  /* without the mask */
  CHECK(sba_bal_read("bal_good.txt", SBA_BAL_NO_VMASK, &bp, err, sizeof err) == 0,
        "SBA_BAL_NO_VMASK: %s", err);
  CHECK(bp.vmask == NULL && bp.nvis == 5 && bp.rowptr[3] == 5,
        "SBA_BAL_NO_VMASK result");
  sba_bal_free(&bp);

  /* other white space: CRLF, tabs, blank lines between observations, no
   * final newline, the parameters several to a line */
  {
    static const char t2[] =
        "1 2 2\r\n\r\n0 1\t1.5 2.5\r\n\n 0 0 -1 -2 \r\n"
        "0 0 0 0 0 1 1 0 0\n\t1 2 3 4 5\n6";
    if (put("bal_space.txt", t2, sizeof t2 - 1) == 0) {
      CHECK(sba_bal_read("bal_space.txt", 0, &bp, err, sizeof err) == 0,
            "white space variants: %s", err);
      CHECK(bp.nvis == 2 && bp.x[0] == -1 && bp.x[2] == 1.5 &&
                bp.pts[5] == 6 && bp.cams[5] == 1,
            "white space variants: values");
      sba_bal_free(&bp);
      remove("bal_space.txt");
    }
  }
  remove("bal_good.txt");
}

/* ------------------------------------------------------------------------ */
/* Malformed files */

struct bad_case {
  const char *name; /* the temporary file's name, expected in the message */
  const char *text;
  int line;         /* 0: no line number expected */
  const char *needle;
};

#define CAM9 "0 0 0 0 0 -5 500 0 0\n"
#define PT3 "0 0 1\n"

static const struct bad_case bad_cases[] = {
  {"bal_bad_empty.txt", "", 1, "found the end of the file"},
  {"bal_bad_blank.txt", "\n\n  \n", 3, "found the end of the file"},
  {"bal_bad_header_word.txt", "1 x 1\n0 0 1 2\n" CAM9 PT3, 1, "found 'x'"},
  {"bal_bad_header_float.txt", "1 1.0 1\n0 0 1 2\n" CAM9 PT3, 1,
   "found '1.0'"},
  {"bal_bad_header_negative.txt", "1 -1 1\n0 0 1 2\n" CAM9 PT3, 1,
   "the number of points >= 1 in the header, found '-1'"},
  {"bal_bad_header_zero_cams.txt", "0 1 1\n0 0 1 2\n" CAM9 PT3, 1,
   "the number of cameras >= 1"},
  {"bal_bad_header_zero_obs.txt", "1 1 0\n" CAM9 PT3, 1,
   "the number of observations >= 1"},
  {"bal_bad_header_short.txt", "1 1\n1\n0 0 1 2\n" CAM9 PT3, 1,
   "on one line, found the end of the line after 2 numbers"},
  {"bal_bad_header_long.txt", "1 1 1 7\n0 0 1 2\n" CAM9 PT3, 1,
   "end of the header line"},
  {"bal_bad_header_toomany.txt", "1 2 3\n0 0 1 2\n0 1 1 2\n0 0 3 4\n" CAM9
   PT3 PT3, 1, "at most ncams*npoints = 2 observations"},
  {"bal_bad_header_huge.txt", "1000000000 1000000000 1\n0 0 1 2\n", 1,
   "below 2^31 parameters"},
  /* the header promises 3 observations, there are 2 lines: the first camera
   * parameter line is taken for the third */
  {"bal_bad_fewer_obs.txt",
   "2 2 3\n0 0 1 2\n0 1 3 4\n1.5e-2\n0\n0\n0\n0\n-5\n500\n0\n0\n" CAM9 PT3 PT3,
   4,
   "fewer observation lines"},
  {"bal_bad_fewer_obs_int.txt",
   "2 2 3\n0 0 1 2\n0 1 3 4\n0\n0\n0\n0\n0\n-5\n500\n0\n0\n" CAM9 PT3 PT3,
   4,
   "after 1 number (fewer observation lines"},
  /* 2 observation lines for a header of 1: 4 numbers too many at the end */
  {"bal_bad_more_obs.txt",
   "1 1 1\n0 0 1 2\n0 0 3 4\n0\n0\n0\n0\n0\n-5\n500\n0\n0\n0\n0\n1\n", 12,
   "more data than the header's counts"},
  {"bal_bad_trailing.txt", "1 1 1\n0 0 1 2\n" CAM9 PT3 "\n\nend\n", 7,
   "found 'end'"},
  {"bal_bad_cam_range.txt", "2 1 2\n0 0 1 2\n2 0 3 4\n" CAM9 CAM9 PT3, 3,
   "camera index of observation 2 in 0..1, found '2' (out of range)"},
  {"bal_bad_cam_negative.txt", "2 1 1\n-1 0 1 2\n" CAM9 CAM9 PT3, 2,
   "found '-1' (out of range)"},
  {"bal_bad_pt_range.txt", "1 2 2\n0 0 1 2\n0 7 3 4\n" CAM9 PT3 PT3, 3,
   "point index of observation 2 in 0..1, found '7'"},
  {"bal_bad_cam_float.txt", "2 1 1\n1.0 0 1 2\n" CAM9 CAM9 PT3, 2,
   "found '1.0'"},
  {"bal_bad_cam_huge.txt", "2 1 1\n99999999999999999999999 0 1 2\n" CAM9
   CAM9 PT3, 2, "found '99999999999999999999999' (out of range)"},
  {"bal_bad_obs_word.txt", "1 1 1\n0 0 1 two\n" CAM9 PT3, 2,
   "the y coordinate of observation 1, found 'two'"},
  {"bal_bad_obs_glued.txt", "1 1 1\n0 0 1.5x 2\n" CAM9 PT3, 2,
   "found '1.5x'"},
  {"bal_bad_obs_nan.txt", "1 1 1\n0 0 nan 2\n" CAM9 PT3, 2,
   "a finite number for the x coordinate of observation 1, found 'nan'"},
  {"bal_bad_obs_inf.txt", "1 1 1\n0 0 1 -Inf\n" CAM9 PT3, 2, "'-Inf'"},
  {"bal_bad_obs_short.txt", "1 1 1\n0 0 1\n2\n" CAM9 PT3, 2,
   "after 3 numbers"},
  {"bal_bad_obs_long.txt", "1 1 1\n0 0 1 2 3\n" CAM9 PT3, 2,
   "end of observation line 1"},
  {"bal_bad_duplicate.txt",
   "2 2 4\n0 0 1 2\n1 1 1 2\n1 0 1 2\n0 0 3 4\n" CAM9 CAM9 PT3 PT3, 5,
   "camera 0 point 0 again (observation 4; first as observation 1 on line "
   "2)"},
  {"bal_bad_cam_word.txt", "1 1 1\n0 0 1 2\n0 0 0 0 0 -5 abc 0 0\n" PT3, 3,
   "parameter 7 of 9 (f) of camera 0"},
  {"bal_bad_cam_nan.txt", "1 1 1\n0 0 1 2\n0\n0\n0\n0\n0\nNAN\n500\n0\n0\n"
   PT3, 8, "a finite number for parameter 6 of 9 (t2) of camera 0"},
  {"bal_bad_pt_overflow.txt", "1 1 1\n0 0 1 2\n" CAM9 "0 1e999 1\n", 4,
   "a finite number for coordinate Y of point 0 (points 0..0), found "
   "'1e999'"},
  {"bal_bad_truncated_cams.txt",
   "2 1 1\n0 0 1 2\n" CAM9 "0\n0\n0\n0\n0\n", 8,
   "parameter 6 of 9 (t2) of camera 1 (cameras 0..1), found the end of the "
   "file"},
  {"bal_bad_truncated_pts.txt", "1 2 1\n0 0 1 2\n" CAM9 PT3 "0 0", 5,
   "coordinate Z of point 1 (points 0..1), found the end of the file"},
  {"bal_bad_truncated_obs.txt", "1 3 3\n0 0 1 2\n0 1 3 4\n", 3,
   "observation 3 of 3 ('camera point x y'), found the end of the file"},
  /* a header promising far more than the file holds fails where the data
   * runs out, not in a huge allocation */
  {"bal_bad_lying_header.txt", "20000 40000 200000000\n0 0 1 2\n0 1 3 4\n", 3,
   "observation 3 of 200000000"},
  /* fuzz finding F1: 636 million points promised in 26 bytes; fails at
   * the end of the file without first allocating n-sized arrays */
  {"bal_bad_lying_points.txt", "\n52 636666333 1\n0 0  2 2.6\n", 3,
   "parameter 1 of 9 (w0) of camera 0 (cameras 0..51), found the end of "
   "the file"},
  {"bal_bad_nofile.txt", NULL, 0, "cannot open"},
};

static void test_bad_files(void)
{
  const int nc = (int)(sizeof bad_cases / sizeof bad_cases[0]);
  int c;

  for (c = 0; c < nc; ++c) {
    const struct bad_case *bc = &bad_cases[c];
    struct sba_bal_problem bp;
    char err[512], prefix[128];
    int rc;

    if (bc->text != NULL &&
        put(bc->name, bc->text, strlen(bc->text)) != 0)
      continue;
    memset(err, 0, sizeof err);
    rc = sba_bal_read(bc->name, 0, &bp, err, sizeof err);
    CHECK(rc == -1, "%s: read succeeded", bc->name);
    CHECK(bp.p == NULL && bp.x == NULL && bp.vmask == NULL &&
              bp.rowptr == NULL && bp.m == 0 && bp.nvis == 0,
          "%s: the structure is not left empty", bc->name);
    if (bc->line > 0)
      snprintf(prefix, sizeof prefix, "%s:%d: ", bc->name, bc->line);
    else
      snprintf(prefix, sizeof prefix, "%s: ", bc->name);
    CHECK(strncmp(err, prefix, strlen(prefix)) == 0,
          "%s: message '%s' does not start with '%s'", bc->name, err, prefix);
    CHECK(strstr(err, bc->needle) != NULL,
          "%s: message '%s' lacks '%s'", bc->name, err, bc->needle);
    CHECK(strstr(err, "expected") != NULL || bc->line == 0,
          "%s: message '%s' does not say what was expected", bc->name, err);
    sba_bal_free(&bp);
    if (bc->text != NULL)
      remove(bc->name);
  }
  /* a NUL byte */
  {
    static const char t[] = "1 1 1\n0 0 1 2\n\0" CAM9 PT3;
    struct sba_bal_problem bp;
    char err[256];
    if (put("bal_bad_nul.txt", t, sizeof t - 1) == 0) {
      CHECK(sba_bal_read("bal_bad_nul.txt", 0, &bp, err, sizeof err) == -1 &&
                strstr(err, "bal_bad_nul.txt:3: ") == err &&
                strstr(err, "NUL") != NULL,
            "NUL byte (named with its line, 3): '%s'", err);
      remove("bal_bad_nul.txt");
    }
  }
  /* a device that never ends: refused at its first bytes (issue 11) */
  {
    struct sba_bal_problem bp;
    char err[256];
    FILE *z = fopen("/dev/zero", "rb");
    if (z != NULL) {
      fclose(z);
      CHECK(sba_bal_read("/dev/zero", 0, &bp, err, sizeof err) == -1 &&
                strstr(err, "/dev/zero:1: ") == err && strstr(err, "NUL"),
            "/dev/zero: '%s'", err);
    }
  }
  /* err may be NULL or tiny */
  {
    struct sba_bal_problem bp;
    char tiny[8];
    CHECK(sba_bal_read("bal_bad_nofile.txt", 0, &bp, NULL, 0) == -1, "NULL err");
    CHECK(sba_bal_read("bal_bad_nofile.txt", 0, &bp, tiny, sizeof tiny) == -1 &&
              strlen(tiny) == sizeof tiny - 1,
          "tiny err buffer: '%s'", tiny);
    CHECK(sba_bal_read(NULL, 0, &bp, tiny, sizeof tiny) == -1, "NULL path");
  }
  printf("%d malformed files rejected with FILE:LINE messages\n", nc + 1);
}

/* ------------------------------------------------------------------------ */
/* Round trips */

static int same_problem(const struct sba_bal_problem *a,
                        const struct sba_bal_problem *b)
{
  size_t np = 9 * (size_t)a->m + 3 * (size_t)a->n;
  if (a->m != b->m || a->n != b->n || a->nvis != b->nvis)
    return 0;
  return memcmp(a->p, b->p, sizeof(double) * np) == 0 &&
         memcmp(a->x, b->x, sizeof(double) * 2 * (size_t)a->nvis) == 0 &&
         memcmp(a->rowptr, b->rowptr, sizeof(int) * ((size_t)a->n + 1)) ==
             0 &&
         memcmp(a->colidx, b->colidx, sizeof(int) * (size_t)a->nvis) == 0 &&
         memcmp(a->fileidx, b->fileidx, sizeof(int) * (size_t)a->nvis) == 0 &&
         (a->vmask == NULL || b->vmask == NULL ||
          memcmp(a->vmask, b->vmask, (size_t)a->n * (size_t)a->m) == 0);
}

/* The observation lines of two files are the same, text for text. */
static int same_obs_lines(const char *f1, const char *f2, int nobs)
{
  FILE *a = fopen(f1, "r"), *b = fopen(f2, "r");
  char la[256], lb[256];
  int k, ok = a && b;
  for (k = 0; ok && k <= nobs; ++k)
    ok = fgets(la, sizeof la, a) && fgets(lb, sizeof lb, b) &&
         strcmp(la, lb) == 0;
  if (a)
    fclose(a);
  if (b)
    fclose(b);
  return ok;
}

static void test_round_trip(void)
{
  static const char text[] = GOOD_OBS GOOD_CAMS GOOD_PTS;
  struct sba_bal_problem bp, bq;
  char err[512];
  double *p2;
  size_t np, k;

  if (put("bal_rt_in.txt", text, sizeof text - 1) != 0)
    return;
  if (sba_bal_read("bal_rt_in.txt", 0, &bp, err, sizeof err) != 0) {
    CHECK(0, "%s", err);
    return;
  }
  /* as read: bit-exact, and the observation lines in the same order with
   * the shortest digits (-332.65 stays -332.65) */
  CHECK(sba_bal_write("bal_rt_out.txt", &bp, NULL, 0, err, sizeof err) == 0,
        "write: %s", err);
  CHECK(sba_bal_read("bal_rt_out.txt", 0, &bq, err, sizeof err) == 0,
        "read back: %s", err);
  CHECK(same_problem(&bp, &bq), "round trip differs");
  sba_bal_free(&bq);
  {
    static const char expect[] =
        "2 3 5\n1 2 -332.65 262.09\n1 0 10.5 -20.25\n0 0 1 2\n0 1 3 4\n"
        "0 2 0.5 6\n";
    if (put("bal_rt_expect.txt", expect, sizeof expect - 1) == 0) {
      CHECK(same_obs_lines("bal_rt_out.txt", "bal_rt_expect.txt", 5),
            "the observation lines are not as expected");
      remove("bal_rt_expect.txt");
    }
  }

  /* refined parameters: awkward values, written and read back exactly */
  np = 9 * (size_t)bp.m + 3 * (size_t)bp.n;
  p2 = malloc(sizeof(double) * np);
  if (p2 == NULL) {
    CHECK(0, "out of memory");
    sba_bal_free(&bp);
    return;
  }
  for (k = 0; k < np; ++k)
    p2[k] = bp.p[k] * (1.0 + 1.0 / 3.0) + (k % 3 == 0 ? 1e-300 : 0.0) -
            (k == 5 ? 1e300 : 0.0) + (k == 7 ? 0.1 : 0.0);
  p2[1] = -0.0;
  p2[2] = 4.9406564584124654e-324; /* the smallest subnormal */
  p2[3] = nextafter(1.0, 2.0);
  CHECK(sba_bal_write("bal_rt_out.txt", &bp, p2, 0, err, sizeof err) == 0,
        "write p2: %s", err);
  CHECK(sba_bal_read("bal_rt_out.txt", 0, &bq, err, sizeof err) == 0,
        "read back p2: %s", err);
  if (bq.p != NULL) {
    CHECK(memcmp(bq.p, p2, sizeof(double) * np) == 0,
          "refined parameters not read back bit-exactly");
    CHECK(signbit(bq.p[1]), "-0 lost its sign");
    CHECK(memcmp(bq.x, bp.x, sizeof(double) * 2 * (size_t)bp.nvis) == 0 &&
              memcmp(bq.fileidx, bp.fileidx, sizeof(int) * (size_t)bp.nvis) ==
                  0,
          "observations changed");
  }
  sba_bal_free(&bq);

  /* fixed precision: close, not exact */
  CHECK(sba_bal_write("bal_rt_out.txt", &bp, p2, 6, err, sizeof err) == 0,
        "write %%.6g: %s", err);
  CHECK(sba_bal_read("bal_rt_out.txt", 0, &bq, err, sizeof err) == 0,
        "read back %%.6g: %s", err);
  if (bq.p != NULL)
    for (k = 0; k < np; ++k)
      CHECK(fabs(bq.p[k] - p2[k]) <= 5e-6 * fabs(p2[k]),
            "%%.6g: parameter %lu %.17g vs %.17g", (unsigned long)k, bq.p[k],
            p2[k]);
  sba_bal_free(&bq);

  /* non-finite parameters are refused, the file is not touched */
  remove("bal_rt_out.txt");
  p2[4] = NAN;
  CHECK(sba_bal_write("bal_rt_out.txt", &bp, p2, 0, err, sizeof err) == -1 &&
            strstr(err, "bal_rt_out.txt: ") == err &&
            strstr(err, "non-finite") != NULL,
        "NaN written: '%s'", err);
  {
    FILE *f = fopen("bal_rt_out.txt", "r");
    CHECK(f == NULL, "the file was created despite the NaN");
    if (f)
      fclose(f);
  }
  CHECK(sba_bal_write("no_such_dir/x/bal.txt", &bp, NULL, 0, err, sizeof err) ==
                -1 && strstr(err, "no_such_dir/x/bal.txt: ") == err,
        "unwritable path: '%s'", err);
  free(p2);
  sba_bal_free(&bp);
  CHECK(sba_bal_write("bal_rt_out.txt", &bp, NULL, 0, err, sizeof err) == -1,
        "an empty problem was written");
  remove("bal_rt_in.txt");
  remove("bal_rt_out.txt");
}

/* ------------------------------------------------------------------------ */
/* A real file */

static int test_real(const char *path)
{
  struct sba_bal_problem bp, bq;
  char err[512];
  double t0, t1, t2, t3;
  FILE *f = fopen(path, "rb");

  if (f == NULL) {
    printf("SKIP: %s not found\n", path);
    return 77;
  }
  fclose(f);
  t0 = now_seconds();
  if (sba_bal_read(path, 0, &bp, err, sizeof err) != 0) {
    CHECK(0, "%s", err);
    return 1;
  }
  t1 = now_seconds();
  CHECK(sba_bal_write("bal_real_rt.txt", &bp, NULL, 0, err, sizeof err) == 0,
        "write: %s", err);
  t2 = now_seconds();
  CHECK(sba_bal_read("bal_real_rt.txt", 0, &bq, err, sizeof err) == 0,
        "read back: %s", err);
  t3 = now_seconds();
  CHECK(same_problem(&bp, &bq), "round trip of %s differs", path);
  printf("%s: %d cameras, %d points, %d observations; read %.1f ms, write "
         "%.1f ms, read back %.1f ms, bit-exact\n",
         path, bp.m, bp.n, bp.nvis, 1e3 * (t1 - t0), 1e3 * (t2 - t1),
         1e3 * (t3 - t2));
  sba_bal_free(&bp);
  sba_bal_free(&bq);
  remove("bal_real_rt.txt");
  return 0;
}

int main(int argc, char **argv)
{
  if (argc == 3 && strcmp(argv[1], "--real") == 0) {
    int rc = test_real(argv[2]);
    if (rc == 77)
      return 77;
    return nfail ? 1 : rc;
  }
  if (argc != 1) {
    fprintf(stderr, "usage: %s [--real FILE]\n", argv[0]);
    return 2;
  }
  test_good();
  test_bad_files();
  test_round_trip();
  if (nfail) {
    fprintf(stderr, "test_bal_io: %d check(s) failed\n", nfail);
    return 1;
  }
  printf("test_bal_io: all checks passed\n");
  return 0;
}
