/* SPDX-License-Identifier: BSD-2-Clause */
/*
 * test_euc_io: the demo's file readers and writers (models/euc_io.c).
 *
 *   test_euc_io            small hand-made files: parsing details, a table
 *                          of malformed inputs (each must fail with the file
 *                          name and the line number in its message), and
 *                          write/read round trips;
 *   test_euc_io --real DIR the sba demo files in DIR/sba-demo: counts and
 *                          known values; exits 77 (skipped) if absent.
 *
 * Temporary files are made in the current directory and removed.
 */
#include "sba_euc_io.h"
#include "text_file.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "check.h"

static int write_file(const char *path, const char *text, size_t len)
{
  FILE *f = fopen(path, "wb");
  if (f == NULL)
    return -1;
  if (fwrite(text, 1, len, f) != len) {
    fclose(f);
    return -1;
  }
  return fclose(f) == 0 ? 0 : -1;
}

static int put(const char *path, const char *text)
{
  int rc = write_file(path, text, strlen(text));
  if (rc != 0) {
    ++nfail;
    fprintf(stderr, "cannot write the temporary file %s\n", path);
  }
  return rc;
}

static int near(double a, double b, double tol)
{
  return fabs(a - b) <= tol * (1.0 + fabs(b));
}

/* ------------------------------------------------------------------------ */
/* Malformed inputs */

enum kind { CALIB, CAMS, PTS };

struct bad_case {
  const char *name;   /* also the temporary file's name */
  enum kind kind;
  int arg;            /* expect_nparams or ncams */
  const char *text;
  int line;           /* line number the message must give */
  const char *needle; /* and a piece of text it must contain */
};

static const struct bad_case bad_cases[] = {
  /* points files, 7 cameras unless said otherwise */
  { "bad_token.txt", PTS, 7,
    "# X Y Z  NFRAMES ...\n\n0 0 1  1  0 5 5\n0 0 1  2  0 1 2  1 abc 4\n",
    4, "found 'abc'" },
  { "bad_token_glued.txt", PTS, 7, "0 0 1 1 0 1.5x 2\n", 1, "'1.5x'" },
  { "bad_index_range.txt", PTS, 7, "0 0 1 1 0 1 2\n0 0 1  2  0 1 2  9 3 4\n",
    2, "camera index 9 out of range 0..6" },
  { "bad_index_negative.txt", PTS, 7, "0 0 1  1  -1 1 2\n", 1,
    "camera index -1 out of range" },
  { "bad_index_float.txt", PTS, 7, "0 0 1  1  1.5 1 2\n", 1, "'1.5'" },
  { "bad_nframes_count.txt", PTS, 7,
    "0 0 1  1  0 1 2\n\n0 0 1  4  0 1 2  1 3 4  2 5 6\n", 3,
    "NFRAMES is 4 but the line has 3 measurements" },
  { "bad_nframes_first.txt", PTS, 7, "0 0 1  4  0 1 2  1 3 4  2 5 6\n", 1,
    "NFRAMES is 4 but the line has 3 measurements" },
  { "bad_nframes_float.txt", PTS, 7, "0 0 1  2.0  0 1 2  1 3 4\n", 1,
    "NFRAMES" },
  { "bad_nframes_zero.txt", PTS, 7, "0 0 1  1  0 1 2\n0 0 1  0\n", 2,
    "seen by no camera" },
  { "bad_nframes_negative.txt", PTS, 7, "0 0 1  -2  0 1 2\n", 1,
    "NFRAMES >= 1" },
  { "bad_nan.txt", PTS, 7, "0 nan 1  1  0 1 2\n", 1, "'nan'" },
  { "bad_nan_meas.txt", PTS, 7, "0 0 1 1 0 1 2\n0 0 1  1  0 NaN 2\n", 2,
    "'NaN'" },
  { "bad_inf.txt", PTS, 7, "0 0 1  1  0 1 inf\n", 1, "'inf'" },
  { "bad_overflow.txt", PTS, 7, "1e999 0 1  1  0 1 2\n", 1, "'1e999'" },
  { "bad_truncated.txt", PTS, 7, "0 0 1  1  0 1 2\n0 0 1  2  0 1 2  1 3", 2,
    "truncated" },
  { "bad_truncated_xyz.txt", PTS, 7, "0 0 1  1  0 1 2\n0 0", 2,
    "found the end of the line" },
  { "bad_empty.txt", PTS, 7, "", 1, "no points" },
  { "bad_only_comments.txt", PTS, 7, "# nothing\n\n   # here\n", 3,
    "no points" },
  { "bad_mixed_cov.txt", PTS, 7,
    "0 0 1  1  0 1 2 1 0 1\n0 0 1  1  0 1 2 1 0 0 1\n", 2,
    "one covariance form" },
  { "bad_mixed_nocov.txt", PTS, 7,
    "0 0 1  1  0 1 2\n0 0 1  1  0 1 2 1 0 0 1\n", 2,
    "one covariance form" },
  { "bad_cov_not_pd.txt", PTS, 7, "0 0 1  1  0 1 2 1 2 1\n", 1,
    "positive definite" },
  { "bad_dup_camera.txt", PTS, 7,
    "0 0 1  1  0 1 2\n0 0 1  3  3 1 2  1 5 6  3 4 5\n", 2,
    "camera 3 appears twice" },
  /* camera files */
  { "bad_cam_count.txt", CAMS, 0, "1 0 0 0 0 0 0\n1 0 0 0 0 0\n", 2,
    "expected 7 numbers" },
  { "bad_cam_count_first.txt", CAMS, 0, "# q t\n1 0 0 0 0 0 0 0\n", 2,
    "expected 7, 12 or 17" },
  { "bad_cam_expect.txt", CAMS, 7,
    "800 320 240 1 0  1 0 0 0  0 0 0\n", 1, "found 12" },
  { "bad_cam_token.txt", CAMS, 0, "1 0 0 0 0 0 0\n1 0 0 0 x 0 0\n", 2,
    "found 'x'" },
  { "bad_cam_nan.txt", CAMS, 0, "1 0 0 0 0 nan 0\n", 1, "'nan'" },
  { "bad_cam_inf.txt", CAMS, 0, "1 0 0 0 -inf 0 0\n", 1, "'-inf'" },
  { "bad_cam_quat.txt", CAMS, 0, "1 0 0 0 0 0 0\n1 0.2 0 0 0 0 0\n", 2,
    "unit quaternion" },
  { "bad_cam_empty.txt", CAMS, 0, "", 1, "no cameras" },
  { "bad_cam_truncated.txt", CAMS, 0, "1 0 0 0 0 0 0\n1 0 0 0 0", 2,
    "expected 7 numbers" },
  /* calibration files */
  { "bad_calib_rows.txt", CALIB, 0, "800 0 320\n0 800 240\n", 2,
    "row 3" },
  { "bad_calib_count.txt", CALIB, 0, "800 0 320\n0 800\n0 0 1\n", 2,
    "expected 3 numbers" },
  { "bad_calib_token.txt", CALIB, 0, "800 0 320\n0 eight 240\n0 0 1\n", 2,
    "'eight'" },
  { "bad_calib_extra.txt", CALIB, 0, "800 0 320\n0 800 240\n0 0 1\n5\n", 4,
    "end of the file" },
  { "bad_calib_lower.txt", CALIB, 0, "800 0 320\n0 800 240\n1 0 1\n", 3,
    "upper triangular" },
  { "bad_calib_empty.txt", CALIB, 0, "", 1, "empty" },
};

static void test_bad_inputs(void)
{
  size_t i;
  char err[512], lineref[64];

  for (i = 0; i < sizeof bad_cases / sizeof bad_cases[0]; ++i) {
    const struct bad_case *c = &bad_cases[i];
    int rc;

    if (put(c->name, c->text) != 0)
      continue;
    strcpy(err, "(untouched)");
    if (c->kind == PTS) {
      struct sba_eucio_points p;
      rc = sba_eucio_read_points(c->name, c->arg, &p, err, sizeof err);
      CHECK(p.X == NULL && p.x == NULL && p.vmask == NULL && p.n == 0,
            "%s: output not left empty", c->name);
      sba_eucio_free_points(&p);
    } else if (c->kind == CAMS) {
      struct sba_eucio_cameras cm;
      rc = sba_eucio_read_cameras(c->name, c->arg, &cm, err, sizeof err);
      CHECK(cm.params == NULL && cm.m == 0, "%s: output not left empty",
            c->name);
      sba_eucio_free_cameras(&cm);
    } else {
      double K[9];
      rc = sba_eucio_read_calib(c->name, K, err, sizeof err);
    }
    snprintf(lineref, sizeof lineref, "%s:%d: ", c->name, c->line);
    CHECK(rc == -1, "%s: expected failure, got %d", c->name, rc);
    CHECK(strncmp(err, lineref, strlen(lineref)) == 0,
          "%s: message should start with '%s': %s", c->name, lineref, err);
    CHECK(strstr(err, c->needle) != NULL,
          "%s: message should contain '%s': %s", c->name, c->needle, err);
    if (rc == -1)
      printf("  ok: %s\n", err);
    remove(c->name);
  }
}

/* ------------------------------------------------------------------------ */
/* Details of the good path */

static void test_missing_file(void)
{
  char err[512];
  struct sba_eucio_points p;
  struct sba_eucio_cameras c;
  double K[9];

  CHECK(sba_eucio_read_points("no_such_file.txt", 3, &p, err, sizeof err) == -1,
        "missing points file accepted");
  CHECK(strstr(err, "no_such_file.txt") != NULL, "%s", err);
  CHECK(sba_eucio_read_cameras("no_such_file.txt", 0, &c, err, sizeof err) == -1,
        "missing camera file accepted");
  CHECK(sba_eucio_read_calib("no_such_file.txt", K, err, sizeof err) == -1,
        "missing calib file accepted");
  /* a tiny message buffer is truncated, not overrun */
  CHECK(sba_eucio_read_calib("no_such_file.txt", K, err, 5) == -1, "tiny err");
  CHECK(strlen(err) == 4, "err not truncated to its size: '%s'", err);
  CHECK(sba_eucio_read_calib("no_such_file.txt", K, NULL, 0) == -1, "NULL err");
  sba_eucio_free_points(NULL);
  sba_eucio_free_cameras(NULL);
}

static void test_points_details(void)
{
  const char *f = "pts_details.txt";
  char err[512];
  struct sba_eucio_points p;

  /* Unsorted cameras, trailing comments, CRLF, tabs, no final newline. */
  if (put(f, "# comment line\r\n"
             "1 2 3\t3  2 20 21  0 0.5 1.5  1 10 11   # trailing comment\r\n"
             "\r\n"
             "  -4 5e-1 +6  1  1 7 8") != 0)
    return;
  if (sba_eucio_read_points(f, 3, &p, err, sizeof err) != 0) {
    CHECK(0, "%s", err);
    remove(f);
    return;
  }
  CHECK(p.n == 2 && p.m == 3 && p.nvis == 4, "n %d m %d nvis %d", p.n, p.m,
        p.nvis);
  CHECK(p.X[0] == 1 && p.X[2] == 3 && p.X[3] == -4 && p.X[4] == 0.5 &&
        p.X[5] == 6, "points");
  CHECK(p.frame[0] == 0 && p.frame[1] == 1 && p.frame[2] == 2 &&
        p.frame[3] == 1, "frames not sorted: %d %d %d %d", p.frame[0],
        p.frame[1], p.frame[2], p.frame[3]);
  CHECK(p.x[0] == 0.5 && p.x[1] == 1.5 && p.x[2] == 10 && p.x[3] == 11 &&
        p.x[4] == 20 && p.x[5] == 21 && p.x[6] == 7 && p.x[7] == 8,
        "measurements not reordered with their cameras");
  CHECK(memcmp(p.vmask, "\1\1\1\0\1\0", 6) == 0, "vmask");
  CHECK(p.covx == NULL && p.covform == 0, "covariances");
  sba_eucio_free_points(&p);

  /* ncams = 0: the number of cameras is inferred. */
  if (sba_eucio_read_points(f, 0, &p, err, sizeof err) != 0)
    CHECK(0, "%s", err);
  else
    CHECK(p.m == 3, "inferred m %d", p.m);
  sba_eucio_free_points(&p);

  /* 3-number covariances are expanded, 4-number ones kept. */
  put(f, "0 0 1  2  1 5 6 2 0.5 4  0 1 2 3 1 2\n");
  if (sba_eucio_read_points(f, 2, &p, err, sizeof err) != 0) {
    CHECK(0, "%s", err);
  } else {
    static const double want[8] = { 3, 1, 1, 2, 2, 0.5, 0.5, 4 };
    CHECK(p.covform == 3 && p.covx != NULL, "form %d", p.covform);
    CHECK(p.covx && memcmp(p.covx, want, sizeof want) == 0,
          "3-form covariances: %g %g %g %g", p.covx ? p.covx[0] : 0,
          p.covx ? p.covx[1] : 0, p.covx ? p.covx[2] : 0,
          p.covx ? p.covx[3] : 0);
    CHECK(p.x[0] == 1 && p.x[1] == 2 && p.x[2] == 5 && p.x[3] == 6, "x");
  }
  sba_eucio_free_points(&p);
  put(f, "0 0 1  1  0 1 2 4 0.5 0.25 3\n");
  if (sba_eucio_read_points(f, 1, &p, err, sizeof err) != 0) {
    CHECK(0, "%s", err);
  } else {
    CHECK(p.covform == 4 && p.covx[0] == 4 && p.covx[1] == 0.5 &&
          p.covx[2] == 0.25 && p.covx[3] == 3, "4-form covariances");
  }
  sba_eucio_free_points(&p);
  remove(f);
}

/* A line far longer than any fixed buffer: one point in 5000 cameras. */
static void test_long_line(void)
{
  const int m = 5000;
  const char *f = "pts_long.txt";
  char *text = malloc((size_t)m * 40 + 100), *s, err[512];
  struct sba_eucio_points p;
  int j, ok = 1;

  if (text == NULL) {
    CHECK(0, "out of memory");
    return;
  }
  s = text + sprintf(text, "1 2 3 %d", m);
  for (j = m - 1; j >= 0; --j) /* in decreasing camera order */
    s += sprintf(s, " %d %d.25 %d.75", j, j, 2 * j);
  strcpy(s, "\n");
  if (put(f, text) != 0) {
    free(text);
    return;
  }
  free(text);
  if (sba_eucio_read_points(f, m, &p, err, sizeof err) != 0) {
    CHECK(0, "%s", err);
    remove(f);
    return;
  }
  CHECK(p.n == 1 && p.nvis == m, "n %d nvis %d", p.n, p.nvis);
  for (j = 0; j < m && ok; ++j)
    ok = p.frame[j] == j && p.x[2 * j] == j + 0.25 &&
         p.x[2 * j + 1] == 2 * j + 0.75 && p.vmask[j] == 1;
  CHECK(ok, "long line misread at camera %d", j - 1);
  sba_eucio_free_points(&p);
  remove(f);
}

static void test_cameras_details(void)
{
  const char *f = "cams_details.txt";
  char err[512];
  struct sba_eucio_cameras c;
  double qn;

  /* a quaternion 0.5% off unit length is scaled to unit length */
  put(f, "# fu u0 v0 ar s q t\n"
         "800 320 240 1 0  1.005 0 0 0  1 2 3 # cam 0\n"
         "801 321 241 1.01 0.5  0 0.6 0.8 0  -1 -2 -3\n");
  if (sba_eucio_read_cameras(f, 0, &c, err, sizeof err) != 0) {
    CHECK(0, "%s", err);
  } else {
    CHECK(c.m == 2 && c.nparams == 12, "m %d nparams %d", c.m, c.nparams);
    CHECK(c.params[0] == 800 && c.params[9] == 1 && c.params[11] == 3,
          "camera 0");
    CHECK(c.params[5] == 1.0, "quaternion not normalised: %.17g",
          c.params[5]);
    qn = c.params[18] * c.params[18] + c.params[19] * c.params[19];
    CHECK(c.params[12] == 801 && near(qn, 1.0, 1e-15) &&
          c.params[23] == -3, "camera 1");
  }
  sba_eucio_free_cameras(&c);
  CHECK(sba_eucio_read_cameras(f, 17, &c, err, sizeof err) == -1,
        "12 numbers accepted where 17 expected");
  CHECK(sba_eucio_read_cameras(f, 5, &c, err, sizeof err) == -1,
        "nonsense expect_nparams accepted");
  remove(f);
}

static void test_calib_details(void)
{
  const char *f = "calib_details.txt";
  char err[512];
  double K[9];

  put(f, "# K\n1600 2 640\n\n0 1602 480 # row 2\n0 0 2\n");
  if (sba_eucio_read_calib(f, K, err, sizeof err) != 0)
    CHECK(0, "%s", err);
  else
    CHECK(K[0] == 800 && K[1] == 1 && K[2] == 320 && K[4] == 801 &&
          K[5] == 240 && K[8] == 1 && K[3] == 0, "K scaled by K[2][2]");
  remove(f);
}

/* ------------------------------------------------------------------------ */
/* Round trips */

static double urand(unsigned long *state)
{
  *state = *state * 6364136223846793005UL + 1442695040888963407UL;
  return (double)((*state >> 11) & ((1UL << 53) - 1)) / 9007199254740992.0;
}

static void test_round_trip(void)
{
  const int m = 5, n = 40, np = 17;
  const char *fc = "rt_cams.txt", *fp = "rt_pts.txt", *fk = "rt_calib.txt";
  double cams[5 * 17], X[40 * 3], x[40 * 5 * 2], cov[40 * 5 * 4], K[9], K2[9];
  char vmask[40 * 5], err[512];
  unsigned long st = 12345;
  int i, j, k, nv = 0, kinds[3] = { 7, 12, 17 };
  struct sba_eucio_cameras c;
  struct sba_eucio_points p;

  for (j = 0; j < m; ++j) {
    double *q = cams + j * np + 10, nq = 0;
    for (k = 0; k < np; ++k)
      cams[j * np + k] = (urand(&st) - 0.5) * pow(10.0, (int)(urand(&st) * 12) - 6);
    for (k = 0; k < 4; ++k)
      nq += q[k] * q[k];
    nq = sqrt(nq);
    for (k = 0; k < 4; ++k)
      q[k] /= nq;
  }
  for (i = 0; i < n; ++i) {
    int seen = 0;
    for (k = 0; k < 3; ++k)
      X[3 * i + k] = (urand(&st) - 0.5) * 1e3;
    for (j = 0; j < m; ++j) {
      vmask[i * m + j] = urand(&st) < 0.6 || (j == m - 1 && !seen);
      if (vmask[i * m + j]) {
        double a = urand(&st) + 0.1, b = urand(&st) - 0.5,
               d = urand(&st) + 0.1;
        x[2 * nv] = urand(&st) * 640;
        x[2 * nv + 1] = -urand(&st) * 1e-7;
        cov[4 * nv] = a * a;
        cov[4 * nv + 1] = cov[4 * nv + 2] = a * b;
        cov[4 * nv + 3] = b * b + d * d;
        ++nv;
        ++seen;
      }
    }
  }

  /* cameras of each kind: the trailing 7 or 12 numbers of the 17 */
  for (k = 0; k < 3; ++k) {
    double sub[5 * 17];
    int kp = kinds[k];
    for (j = 0; j < m; ++j)
      memcpy(sub + j * kp, cams + j * np + (np - kp), kp * sizeof(double));
    if (sba_eucio_write_cameras(fc, sub, m, kp, 0, err, sizeof err) != 0) {
      CHECK(0, "%s", err);
      continue;
    }
    if (sba_eucio_read_cameras(fc, 0, &c, err, sizeof err) != 0) {
      CHECK(0, "%s", err);
      continue;
    }
    CHECK(c.m == m && c.nparams == kp, "m %d nparams %d", c.m, c.nparams);
    CHECK(c.m == m && c.nparams == kp &&
          memcmp(c.params, sub, (size_t)(m * kp) * sizeof(double)) == 0,
          "cameras (%d numbers) not read back bit-exactly", kp);
    sba_eucio_free_cameras(&c);
  }

  /* points with and without covariances */
  for (k = 0; k < 2; ++k) {
    const double *cv = k ? cov : NULL;
    if (sba_eucio_write_points(fp, n, m, X, vmask, x, cv, 0, err, sizeof err)) {
      CHECK(0, "%s", err);
      continue;
    }
    if (sba_eucio_read_points(fp, m, &p, err, sizeof err) != 0) {
      CHECK(0, "%s", err);
      continue;
    }
    CHECK(p.n == n && p.m == m && p.nvis == nv, "n %d m %d nvis %d", p.n,
          p.m, p.nvis);
    if (p.n == n && p.m == m && p.nvis == nv) {
      CHECK(memcmp(p.X, X, sizeof X) == 0, "points not bit-exact");
      CHECK(memcmp(p.vmask, vmask, sizeof vmask) == 0, "vmask differs");
      CHECK(memcmp(p.x, x, (size_t)nv * 2 * sizeof(double)) == 0,
            "measurements not bit-exact");
      if (k)
        CHECK(p.covx != NULL && p.covform == 4 &&
              memcmp(p.covx, cov, (size_t)nv * 4 * sizeof(double)) == 0,
              "covariances not bit-exact");
      else
        CHECK(p.covx == NULL, "covariances appeared");
    }
    sba_eucio_free_points(&p);
  }

  /* fewer digits: read back to that precision */
  if (sba_eucio_write_points(fp, n, m, X, vmask, x, NULL, 6, err, sizeof err) ||
      sba_eucio_read_points(fp, m, &p, err, sizeof err)) {
    CHECK(0, "%s", err);
  } else {
    CHECK(near(p.X[0], X[0], 1e-5) && p.X[0] != X[0], "6 digits: %.17g %.17g",
          p.X[0], X[0]);
    sba_eucio_free_points(&p);
  }

  /* calibration */
  K[0] = 851.57945; K[1] = 0.1; K[2] = 330.24755;
  K[3] = 0; K[4] = 853.01905; K[5] = 262.195;
  K[6] = 0; K[7] = 0; K[8] = 1;
  if (sba_eucio_write_calib(fk, K, 0, err, sizeof err) ||
      sba_eucio_read_calib(fk, K2, err, sizeof err))
    CHECK(0, "%s", err);
  else
    CHECK(memcmp(K, K2, sizeof K) == 0, "calibration not bit-exact");

  /* the writers refuse what the readers would reject */
  X[4] = NAN;
  CHECK(sba_eucio_write_points(fp, n, m, X, vmask, x, NULL, 0, err, sizeof err)
        == -1, "NaN point written");
  X[4] = 0;
  memset(vmask, 0, (size_t)m);
  CHECK(sba_eucio_write_points(fp, n, m, X, vmask, x, NULL, 0, err, sizeof err)
        == -1 && strstr(err, "no camera") != NULL,
        "point seen by no camera written: %s", err);
  cams[3] = INFINITY;
  CHECK(sba_eucio_write_cameras(fc, cams, m, 17, 0, err, sizeof err) == -1,
        "Inf camera written");
  CHECK(sba_eucio_write_cameras(fc, cams, m, 8, 0, err, sizeof err) == -1,
        "8 numbers per camera written");
  CHECK(sba_eucio_write_cameras("no_such_dir/x.txt", cams + 17, 1, 7, 0, err,
                            sizeof err) == -1 &&
        strstr(err, "no_such_dir/x.txt") != NULL, "unwritable path: %s", err);
  remove(fc);
  remove(fp);
  remove(fk);
}

/* ------------------------------------------------------------------------ */
/* The real sba demo files */

static int test_real(const char *dir)
{
  char cp[1024], pp[1024], kp[1024], err[512];
  struct sba_eucio_cameras c;
  struct sba_eucio_points p;
  double K[9];
  FILE *f;
  clock_t t0;
  int i, nv;

  snprintf(cp, sizeof cp, "%s/sba-demo/7cams.txt", dir);
  snprintf(pp, sizeof pp, "%s/sba-demo/7pts.txt", dir);
  snprintf(kp, sizeof kp, "%s/sba-demo/calib.txt", dir);
  f = fopen(pp, "r");
  if (f == NULL) {
    printf("SKIP: the sba demo files were not found (%s); set "
           "SBA_SHARED_DATA\n", pp);
    return 77;
  }
  fclose(f);

  if (sba_eucio_read_calib(kp, K, err, sizeof err) != 0) {
    CHECK(0, "%s", err);
  } else {
    CHECK(K[0] == 851.57945 && K[1] == 0 && K[2] == 330.24755 &&
          K[4] == 853.01905 && K[5] == 262.195 && K[8] == 1, "calib.txt");
  }
  if (sba_eucio_read_cameras(cp, 7, &c, err, sizeof err) != 0) {
    CHECK(0, "%s", err);
    return 1;
  }
  CHECK(c.m == 7 && c.nparams == 7, "7cams: m %d nparams %d", c.m,
        c.nparams);
  CHECK(c.params[0] == 1 && c.params[6] == 0, "7cams camera 0");
  /* camera 1: 0.999739 0.000005 -0.008636 -0.021136 0.001269 0.000208
   * 0.000099 (the quaternion, 6 digits in the file, scaled to unit) */
  CHECK(near(c.params[7], 0.999739, 2e-6) &&
        near(c.params[10], -0.021136, 2e-6) && c.params[11] == 0.001269 &&
        c.params[13] == 0.000099, "7cams camera 1");
  /* camera 6 translation: 0.011102 -0.000145 0.000869 */
  CHECK(c.params[46] == 0.011102 && c.params[47] == -0.000145 &&
        c.params[48] == 0.000869, "7cams camera 6");

  if (sba_eucio_read_points(pp, c.m, &p, err, sizeof err) != 0) {
    CHECK(0, "%s", err);
    sba_eucio_free_cameras(&c);
    return 1;
  }
  CHECK(p.n == 465 && p.m == 7 && p.nvis == 1916,
        "7pts: %d points, %d cameras, %d projections", p.n, p.m, p.nvis);
  /* first line: 0.000089 0.001490 0.010242  4  0 337.694336 386.123322
   * 1 432.500000 402.500000 2 506.975647 399.865906 3 623.673218 407.025269
   */
  CHECK(p.X[0] == 0.000089 && p.X[1] == 0.001490 && p.X[2] == 0.010242,
        "point 0");
  CHECK(memcmp(p.vmask, "\1\1\1\1\0\0\0", 7) == 0, "point 0 vmask");
  CHECK(p.x[0] == 337.694336 && p.x[1] == 386.123322 &&
        p.x[6] == 623.673218 && p.x[7] == 407.025269, "point 0 measurements");
  /* third line: 4 measurements in cameras 0 1 3 4 */
  CHECK(memcmp(p.vmask + 14, "\1\1\0\1\1\0\0", 7) == 0, "point 2 vmask");
  CHECK(p.frame[7 + 2] == 3 && p.x[2 * (7 + 2)] == 537.5, "point 2");
  for (i = nv = 0; i < p.n * p.m; ++i)
    nv += p.vmask[i];
  CHECK(nv == p.nvis, "vmask has %d, nvis %d", nv, p.nvis);
  CHECK(p.covx == NULL, "7pts: covariances");
  sba_eucio_free_points(&p);
  sba_eucio_free_cameras(&c);

  snprintf(cp, sizeof cp, "%s/sba-demo/7camsvarK.txt", dir);
  if (sba_eucio_read_cameras(cp, 0, &c, err, sizeof err) != 0) {
    CHECK(0, "%s", err);
  } else {
    CHECK(c.m == 7 && c.nparams == 12 && c.params[0] == 851.57945 &&
          c.params[3] == 1.00169, "7camsvarK");
    sba_eucio_free_cameras(&c);
  }
  CHECK(sba_eucio_read_cameras(cp, 7, &c, err, sizeof err) == -1 &&
        strstr(err, "7camsvarK.txt:2:") != NULL,
        "7camsvarK accepted as fixed intrinsics: %s", err);

  /* the big one, timed */
  snprintf(cp, sizeof cp, "%s/sba-demo/54camsvarKD.txt", dir);
  snprintf(pp, sizeof pp, "%s/sba-demo/54pts.txt", dir);
  t0 = clock();
  if (sba_eucio_read_cameras(cp, 0, &c, err, sizeof err) != 0) {
    CHECK(0, "%s", err);
    return 1;
  }
  if (sba_eucio_read_points(pp, c.m, &p, err, sizeof err) != 0) {
    CHECK(0, "%s", err);
    sba_eucio_free_cameras(&c);
    return 1;
  }
  printf("54camsvarKD + 54pts read in %.3f s\n",
         (double)(clock() - t0) / CLOCKS_PER_SEC);
  CHECK(c.m == 54 && c.nparams == 17, "54camsvarKD: m %d nparams %d", c.m,
        c.nparams);
  CHECK(p.n == 5207 && p.nvis == 24609, "54pts: %d points, %d projections",
        p.n, p.nvis);
  sba_eucio_free_points(&p);
  sba_eucio_free_cameras(&c);
  return nfail ? 1 : 0;
}

/* sbai_textfile_strtod gives strtod's value (bit for bit) and end, on the
   plain decimals of its fast path and on everything it hands over */
static void test_strtod(void)
{
  static const char *const fixed[] = {
    "0", "-0", "+0", "0.0", "-0.000", "1", "-1", "1.", ".5", "-.5", "00012",
    "489.143707", "0.001545", "-0.000006", "851.57945", "1e22", "1e23",
    "9007199254740992", "9007199254740993", "12345678901234567890",
    "1234567890123456789", "0.1", "0.3", "2.5e-3", "7E+2", "1e-22",
    "1e-23", "4.9e-324", "1.7976931348623157e308", "1e309", "1e", "1e+",
    ".", "-", "+", "", "inf", "-nan", "0x1p3", "1.5x", "2.5 ", "3\t",
    "12e1000000", "0e5000", "1..2", "5e-0", "123456789012345678.5"};
  unsigned long long r = 12345;
  size_t k;
  int bad = 0;
  for (k = 0; k < sizeof fixed / sizeof *fixed + 20000; ++k) {
    char buf[64], *e1, *e2;
    const char *t = buf;
    double v1, v2;
    if (k < sizeof fixed / sizeof *fixed) {
      t = fixed[k];
    } else { /* random decimals: up to 20 digits, a point, an exponent */
      int nd, i, pt, n = 0;
      r = r * 6364136223846793005ULL + 1442695040888963407ULL;
      nd = 1 + (int)(r >> 59) % 20;
      pt = (int)(r >> 40) % (nd + 1);
      if ((r >> 20) & 1) buf[n++] = '-';
      for (i = 0; i < nd; ++i) {
        if (i == pt) buf[n++] = '.';
        r = r * 6364136223846793005ULL + 1442695040888963407ULL;
        buf[n++] = (char)('0' + (int)(r >> 60) % 10);
      }
      if ((r >> 30) % 3 == 0)
        n += sprintf(buf + n, "e%d", (int)((r >> 33) % 61) - 30);
      buf[n] = '\0';
    }
    v1 = sbai_textfile_strtod(t, &e1);
    v2 = strtod(t, &e2);
    if (memcmp(&v1, &v2, sizeof v1) != 0 || e1 != e2) {
      if (++bad <= 5)
        fprintf(stderr, "sbai_textfile_strtod(\"%s\") = %.17g (end +%d), strtod "
                "%.17g (end +%d)\n", t, v1, (int)(e1 - t), v2,
                (int)(e2 - t));
    }
  }
  CHECK(bad == 0, "sbai_textfile_strtod differs from strtod on %d strings", bad);
}

int main(int argc, char **argv)
{
  if (argc == 3 && strcmp(argv[1], "--real") == 0) {
    int rc = test_real(argv[2]);
    if (rc != 77)
      printf("%s: %d failed checks\n", nfail ? "FAIL" : "PASS", nfail);
    return rc;
  }
  if (argc != 1) {
    fprintf(stderr, "usage: test_euc_io [--real SHARED_DATA_DIR]\n");
    return 2;
  }
  test_strtod();
  test_bad_inputs();
  test_missing_file();
  test_points_details();
  test_long_line();
  test_cameras_details();
  test_calib_details();
  test_round_trip();
  printf("%s: %d failed checks\n", nfail ? "FAIL" : "PASS", nfail);
  return nfail ? 1 : 0;
}
