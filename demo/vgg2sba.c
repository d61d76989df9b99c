/* SPDX-License-Identifier: BSD-2-Clause */
/*
 * vgg2sba - converts an Oxford VGG multi-view data set (such as "Model
 * House") into the Euclidean demo's files.
 *
 *   vgg2sba DIR OUTPREFIX [NAME]
 *
 * reads, for NAME (default "house"),
 *   DIR/3D/NAME.000.P ...      3x4 camera matrices, one file per image;
 *   DIR/3D/NAME.p3d            3D points, "X Y Z" per line;
 *   DIR/2D/NAME.000.corners    image corners, "x y" per line, per image;
 *   DIR/2D/NAME.nview-corners  one line per 3D point, with its corner index
 *                              in each image, or '*' (or -1) where unseen;
 * and writes
 *   OUTPREFIX-camsvarK.txt  12 numbers per camera: fu u0 v0 ar s  q  t;
 *   OUTPREFIX-cams.txt      7 numbers per camera: q  t (for the mean K);
 *   OUTPREFIX-calib.txt     the mean K;
 *   OUTPREFIX-pts.txt       the points and their measured corners.
 * The number of images is the number of columns of the nview file.
 *
 * Each P is split as P = lambda K [R | t] by an RQ decomposition of its
 * left 3x3 block M (Givens rotations), with K upper triangular with a
 * positive diagonal, R a rotation (det +1), and lambda making K[2][2] = 1.
 *
 * Conventions found in Model House (checked by this program, which prints
 * the figures on stderr):
 *  - Pixel coordinates: the corners are what the P matrices give, with no
 *    offset: reprojecting house.p3d with P lands on the corners with a mean
 *    residual below 1e-3 px in x and y and a mean squared error of 0.390
 *    px^2 (rms 0.62 px) over the 2846 measurements, so corners and P share
 *    one pixel frame; the corners span x 7..760, y 78..568, i.e. a 768x576
 *    image, taken as having its origin at the top left, x right, y down,
 *    as the demo wants (the data alone cannot tell y down from y up: with
 *    y up the handedness note below would flip).  They are written
 *    unchanged.  The intrinsics differ from image
 *    to image (fu 594..666, u0 388..480, skew up to -26 px), so the
 *    per-camera K file reproduces the P matrices exactly (the same 0.390
 *    px^2) while the mean-K files start at about 651 px^2.
 *  - Handedness: the P matrices, scaled so that the points they see lie in
 *    front (positive third coordinate), have det M < 0: the reconstruction
 *    is left-handed relative to a camera frame with x right, y down, z
 *    forward.  A rotation cannot express that, so the world is replaced by
 *    its point reflection X -> -X (M -> -M), which makes every det M > 0;
 *    the points file holds the reflected points.  Projections are
 *    unchanged.  (The first camera then comes out close to R = I.)
 * The program checks these rather than assuming them: it picks the sign of
 * each P from the depths of the points the camera sees, and reflects the
 * world only if all cameras need it (it fails if they disagree).
 *
 * Copyright (c) 2026 The sba developers.  BSD-2-Clause, see LICENSE.
 */
#include "sba_euc_camera.h"
#include "sba_euc_io.h"
#include "text_file.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#define ERRSZ 512

/* ------------------------------------------------------------------------ */
/* Small text-file helpers (these inputs are tiny; clarity over speed). */

/* Reads a whole file into a NUL-terminated buffer (text_file.c: binary
   data refused at its first NUL, with its line); NULL on failure, with a
   message. */
static char *slurp(const char *path)
{
  char *buf = NULL, err[512];
  size_t len = 0;
  if (sbai_textfile_read(path, 16384, &buf, &len, err, sizeof err)) {
    fprintf(stderr, "vgg2sba: %s\n", err);
    return NULL;
  }
  return buf;
}

/* Splits buf into lines in place; returns the next non-blank line (cut at
 * its newline) or NULL; *line counts lines. */
static char *next_line(char **pos, int *line)
{
  char *s, *nl;

  while (**pos != '\0') {
    s = *pos;
    nl = strchr(s, '\n');
    if (nl != NULL) {
      *nl = '\0';
      *pos = nl + 1;
    } else {
      *pos = s + strlen(s);
    }
    ++*line;
    while (*s == ' ' || *s == '\t' || *s == '\r')
      ++s;
    if (*s != '\0' && *s != '#')
      return s;
  }
  return NULL;
}

/* Reads exactly k finite numbers from line s; -1 (with a message) if not. */
static int get_numbers(const char *path, int line, char *s, double *v, int k)
{
  int i;
  char *e;

  for (i = 0; i < k; ++i) {
    v[i] = strtod(s, &e);
    if (e == s || !isfinite(v[i])) {
      fprintf(stderr, "vgg2sba: %s:%d: expected %d numbers, found %d\n",
              path, line, k, i);
      return -1;
    }
    s = e;
  }
  while (*s == ' ' || *s == '\t' || *s == '\r')
    ++s;
  if (*s != '\0') {
    fprintf(stderr, "vgg2sba: %s:%d: expected %d numbers, found more: '%s'\n",
            path, line, k, s);
    return -1;
  }
  return 0;
}

/* Reads a file of lines of k numbers each into a new array; *count lines. */
static double *read_rows(const char *path, int k, int *count)
{
  char *buf = slurp(path), *pos, *s;
  double *a = NULL, *na;
  int n = 0, cap = 0, line = 0;

  *count = 0;
  if (buf == NULL)
    return NULL;
  pos = buf;
  while ((s = next_line(&pos, &line)) != NULL) {
    if (n == cap) {
      cap = cap ? 2 * cap : 256;
      na = realloc(a, (size_t)cap * (size_t)k * sizeof *a);
      if (na == NULL) {
        fprintf(stderr, "vgg2sba: %s: out of memory\n", path);
        goto bad;
      }
      a = na;
    }
    if (get_numbers(path, line, s, a + (size_t)n * (size_t)k, k) != 0)
      goto bad;
    ++n;
  }
  if (n == 0) {
    fprintf(stderr, "vgg2sba: %s: empty file\n", path);
    goto bad;
  }
  free(buf);
  *count = n;
  return a;

bad:
  free(buf);
  free(a);
  return NULL;
}

/* Reads the nview file: one line per point, m columns of corner indices or
 * '*' (or a negative number) for unseen.  Returns n*m ints, -1 = unseen. */
static int *read_nview(const char *path, int *n_out, int *m_out)
{
  char *buf = slurp(path), *pos, *s, *e;
  int *a = NULL, *na;
  int n = 0, cap = 0, m = -1, line = 0, k;
  long v;

  *n_out = *m_out = 0;
  if (buf == NULL)
    return NULL;
  pos = buf;
  while ((s = next_line(&pos, &line)) != NULL) {
    int cols = 0;
    /* count the columns */
    for (e = s; *e != '\0';) {
      while (*e == ' ' || *e == '\t' || *e == '\r')
        ++e;
      if (*e == '\0')
        break;
      ++cols;
      while (*e != '\0' && *e != ' ' && *e != '\t' && *e != '\r')
        ++e;
    }
    if (m < 0)
      m = cols;
    if (cols != m || m == 0) {
      fprintf(stderr, "vgg2sba: %s:%d: expected %d columns, found %d\n",
              path, line, m, cols);
      goto bad;
    }
    if (n == cap) {
      cap = cap ? 2 * cap : 256;
      na = realloc(a, (size_t)cap * (size_t)m * sizeof *a);
      if (na == NULL) {
        fprintf(stderr, "vgg2sba: %s: out of memory\n", path);
        goto bad;
      }
      a = na;
    }
    for (k = 0; k < m; ++k) {
      while (*s == ' ' || *s == '\t' || *s == '\r')
        ++s;
      if (*s == '*') { /* alone: "*0" is no index, nor two columns */
        if (s[1] != '\0' && s[1] != ' ' && s[1] != '\t' && s[1] != '\r') {
          fprintf(stderr, "vgg2sba: %s:%d: column %d: '*' followed by "
                  "'%c': expected a corner index or '*' alone\n", path, line,
                  k + 1, s[1]);
          goto bad;
        }
        a[(size_t)n * m + k] = -1;
        ++s;
      } else {
        v = strtol(s, &e, 10);
        if (e == s || (*e != '\0' && *e != ' ' && *e != '\t' && *e != '\r')
            || v > 100000000L) {
          fprintf(stderr, "vgg2sba: %s:%d: column %d: expected a corner "
                  "index or '*'\n", path, line, k + 1);
          goto bad;
        }
        a[(size_t)n * m + k] = v < 0 ? -1 : (int)v;
        s = e;
      }
    }
    ++n;
  }
  if (n == 0) {
    fprintf(stderr, "vgg2sba: %s: empty file\n", path);
    goto bad;
  }
  free(buf);
  *n_out = n;
  *m_out = m;
  return a;

bad:
  free(buf);
  free(a);
  return NULL;
}

/* ------------------------------------------------------------------------ */
/* 3x3 linear algebra */

static void mat3_mul(const double A[9], const double B[9], double C[9])
{
  int i, j;
  for (i = 0; i < 3; ++i)
    for (j = 0; j < 3; ++j)
      C[3 * i + j] = A[3 * i] * B[j] + A[3 * i + 1] * B[3 + j] +
                     A[3 * i + 2] * B[6 + j];
}

static double mat3_det(const double A[9])
{
  return A[0] * (A[4] * A[8] - A[5] * A[7]) -
         A[1] * (A[3] * A[8] - A[5] * A[6]) +
         A[2] * (A[3] * A[7] - A[4] * A[6]);
}

/* Right-multiplies A by the Givens rotation G acting on columns p and q,
 * G[p][p] = c, G[p][q] = -s, G[q][p] = s, G[q][q] = c; also accumulates
 * Q = Q G. */
static void rot_cols(double A[9], double Q[9], int p, int q, double c,
                     double s)
{
  int i;
  for (i = 0; i < 3; ++i) {
    double ap = A[3 * i + p], aq = A[3 * i + q];
    double qp = Q[3 * i + p], qq = Q[3 * i + q];
    A[3 * i + p] = ap * c + aq * s;
    A[3 * i + q] = -ap * s + aq * c;
    Q[3 * i + p] = qp * c + qq * s;
    Q[3 * i + q] = -qp * s + qq * c;
  }
}

/* Zeroes A[r][z] by a rotation of columns z and k (k the column that keeps
 * the mass): picks c, s with A[r][z] c + A[r][k] s = 0. */
static void zero_entry(double A[9], double Q[9], int r, int z, int k)
{
  double a = A[3 * r + z], b = A[3 * r + k], h = hypot(a, b), c, s;

  if (h == 0.0)
    return;
  /* new A[r][z] = a c + b s = 0 with c = b/h, s = -a/h; new A[r][k] =
   * -a s + b c = h (positive). */
  c = b / h;
  s = -a / h;
  if (z < k)
    rot_cols(A, Q, z, k, c, s);
  else
    rot_cols(A, Q, k, z, c, -s);
}

/* RQ decomposition M = K R with K upper triangular, positive diagonal, and
 * R orthogonal; R is a rotation iff det M > 0.  Returns 0, or -1 if M is
 * singular. */
static int rq3(const double M[9], double K[9], double R[9])
{
  double A[9], Q[9] = { 1, 0, 0, 0, 1, 0, 0, 0, 1 }, D[9], T[9];
  int i;

  memcpy(A, M, sizeof A);
  /* A Q becomes upper triangular: clear row 2 left of the diagonal, then
   * row 1.  Each step is a rotation of two columns (det +1). */
  zero_entry(A, Q, 2, 1, 2); /* A[2][1] -> 0, mixing columns 1 and 2 */
  zero_entry(A, Q, 2, 0, 2); /* A[2][0] -> 0, mixing columns 0 and 2 */
  zero_entry(A, Q, 1, 0, 1); /* A[1][0] -> 0, mixing columns 0 and 1 */
  A[7] = A[6] = A[3] = 0.0;  /* exact zeros where rounding left dust */
  /* M Q = A, so M = A Q^T: K = A, R = Q^T.  Make diag(K) positive with
   * D = diag(+-1): M = (A D)(D Q^T). */
  memset(D, 0, sizeof D);
  for (i = 0; i < 3; ++i) {
    if (A[4 * i] == 0.0)
      return -1;
    D[4 * i] = A[4 * i] < 0.0 ? -1.0 : 1.0;
  }
  mat3_mul(A, D, K);
  for (i = 0; i < 9; ++i)
    T[i] = Q[3 * (i % 3) + i / 3]; /* Q^T */
  mat3_mul(D, T, R);
  return 0;
}


/* The demo's camera model (no distortion): cam = fu u0 v0 ar s q(4) t(3). */
static void project(const double cam[12], const double X[3], double uv[2],
                    double *depth)
{
  double R[9], Xc[3], xp, yp;
  int r;

  sba_euc_quat_to_rotmat(cam + 5, R);
  for (r = 0; r < 3; ++r)
    Xc[r] = R[3 * r] * X[0] + R[3 * r + 1] * X[1] + R[3 * r + 2] * X[2] +
            cam[9 + r];
  xp = Xc[0] / Xc[2];
  yp = Xc[1] / Xc[2];
  uv[0] = cam[0] * xp + cam[4] * yp + cam[1];
  uv[1] = cam[0] * cam[3] * yp + cam[2];
  *depth = Xc[2];
}

/* ------------------------------------------------------------------------ */

struct image {
  double P[12];
  double *corners; /* 2 per corner */
  int ncorners;
};

static int write_or_report(int rc, const char *err)
{
  if (rc != 0)
    fprintf(stderr, "vgg2sba: %s\n", err);
  return rc;
}

int main(int argc, char **argv)
{
  const char *dir, *prefix, *name = "house";
  char path[4096], err[ERRSZ];
  struct image *img = NULL;
  double *p3d = NULL, *camsK = NULL, *cams7 = NULL, *X = NULL, *x = NULL;
  double Kmean[9] = { 0, 0, 0, 0, 0, 0, 0, 0, 1 }, fsum[5] = { 0, 0, 0, 0, 0 };
  int *nview = NULL, n = 0, m = 0, np3d = 0, i, j, k, rc = 1, nvis = 0;
  int reflect = -1, behind = 0;
  char *vmask = NULL;
  double se = 0.0, mres[2] = { 0.0, 0.0 }, seK = 0.0, seMean = 0.0;

  if (argc < 3 || argc > 4) {
    fprintf(stderr, "usage: vgg2sba DIR OUTPREFIX [NAME]\n"
            "  converts DIR/3D/NAME.NNN.P, DIR/3D/NAME.p3d, "
            "DIR/2D/NAME.NNN.corners\n"
            "  and DIR/2D/NAME.nview-corners (NAME defaults to house) into\n"
            "  OUTPREFIX-cams.txt, OUTPREFIX-camsvarK.txt, "
            "OUTPREFIX-calib.txt, OUTPREFIX-pts.txt\n");
    return 2;
  }
  dir = argv[1];
  prefix = argv[2];
  if (argc == 4)
    name = argv[3];

  snprintf(path, sizeof path, "%s/2D/%s.nview-corners", dir, name);
  nview = read_nview(path, &n, &m);
  if (nview == NULL)
    goto done;
  snprintf(path, sizeof path, "%s/3D/%s.p3d", dir, name);
  p3d = read_rows(path, 3, &np3d);
  if (p3d == NULL)
    goto done;
  if (np3d != n) {
    fprintf(stderr, "vgg2sba: %s has %d points but the nview file has %d "
            "lines\n", path, np3d, n);
    goto done;
  }
  img = calloc((size_t)m, sizeof *img);
  camsK = malloc((size_t)m * 12 * sizeof *camsK);
  cams7 = malloc((size_t)m * 7 * sizeof *cams7);
  if (img == NULL || camsK == NULL || cams7 == NULL) {
    fprintf(stderr, "vgg2sba: out of memory\n");
    goto done;
  }
  for (j = 0; j < m; ++j) {
    double *P;
    int rows;
    snprintf(path, sizeof path, "%s/3D/%s.%03d.P", dir, name, j);
    P = read_rows(path, 4, &rows);
    if (P == NULL)
      goto done;
    if (rows != 3) {
      fprintf(stderr, "vgg2sba: %s: expected 3 rows, found %d\n", path,
              rows);
      free(P);
      goto done;
    }
    memcpy(img[j].P, P, sizeof img[j].P);
    free(P);
    snprintf(path, sizeof path, "%s/2D/%s.%03d.corners", dir, name, j);
    img[j].corners = read_rows(path, 2, &img[j].ncorners);
    if (img[j].corners == NULL)
      goto done;
  }

  /* Check the indices; reproject with P as given; choose the sign of each P
   * that puts its points in front. */
  for (j = 0; j < m; ++j) {
    int pos = 0, neg = 0;
    for (i = 0; i < n; ++i) {
      int c = nview[(size_t)i * m + j];
      const double *P = img[j].P, *Xi = p3d + 3 * i;
      double w, u, v, du, dv;
      if (c < 0)
        continue;
      if (c >= img[j].ncorners) {
        fprintf(stderr, "vgg2sba: point %d: corner %d of image %d out of "
                "range 0..%d\n", i, c, j, img[j].ncorners - 1);
        goto done;
      }
      w = P[8] * Xi[0] + P[9] * Xi[1] + P[10] * Xi[2] + P[11];
      u = (P[0] * Xi[0] + P[1] * Xi[1] + P[2] * Xi[2] + P[3]) / w;
      v = (P[4] * Xi[0] + P[5] * Xi[1] + P[6] * Xi[2] + P[7]) / w;
      du = u - img[j].corners[2 * c];
      dv = v - img[j].corners[2 * c + 1];
      se += du * du + dv * dv;
      mres[0] += du;
      mres[1] += dv;
      ++nvis;
      if (w > 0.0)
        ++pos;
      else
        ++neg;
    }
    if (neg > pos)
      for (k = 0; k < 12; ++k)
        img[j].P[k] = -img[j].P[k];
    behind += neg < pos ? neg : pos;
  }
  if (nvis == 0) {
    fprintf(stderr, "vgg2sba: no measurements\n");
    goto done;
  }
  fprintf(stderr, "vgg2sba: %d images, %d points, %d measurements\n", m, n,
          nvis);
  fprintf(stderr, "vgg2sba: reprojection with the P matrices: mean squared "
          "error %.6g px^2 (rms %.4g px), mean residual (%.4g, %.4g) px\n",
          se / nvis, sqrt(se / nvis), mres[0] / nvis, mres[1] / nvis);
  if (behind > 0)
    fprintf(stderr, "vgg2sba: warning: %d measurements of points behind "
            "their camera\n", behind);

  /* Handedness: all cameras must agree on the sign of det M. */
  for (j = 0; j < m; ++j) {
    const double *P = img[j].P;
    double M[9] = { P[0], P[1], P[2], P[4], P[5], P[6], P[8], P[9], P[10] };
    int r = mat3_det(M) < 0.0;
    if (reflect < 0)
      reflect = r;
    else if (reflect != r) {
      fprintf(stderr, "vgg2sba: cameras 0 and %d disagree on the handedness "
              "of the world (sign of det M): cannot make both rotations\n",
              j);
      goto done;
    }
  }
  if (reflect)
    fprintf(stderr, "vgg2sba: the reconstruction is left-handed (det M < 0 "
            "with points in front): writing the world reflected, X -> -X\n");

  /* Decompose each P. */
  for (j = 0; j < m; ++j) {
    const double *P = img[j].P;
    double M[9] = { P[0], P[1], P[2], P[4], P[5], P[6], P[8], P[9], P[10] };
    double K[9], R[9], t[3], lam, *c = camsK + 12 * j;
    if (reflect)
      for (k = 0; k < 9; ++k)
        M[k] = -M[k];
    if (rq3(M, K, R) != 0) {
      fprintf(stderr, "vgg2sba: camera %d: singular 3x3 block\n", j);
      goto done;
    }
    /* t = K^-1 p4 by back substitution (K upper triangular). */
    t[2] = P[11] / K[8];
    t[1] = (P[7] - K[5] * t[2]) / K[4];
    t[0] = (P[3] - K[1] * t[1] - K[2] * t[2]) / K[0];
    lam = K[8];
    for (k = 0; k < 9; ++k)
      K[k] /= lam;
    c[0] = K[0];
    c[1] = K[2];
    c[2] = K[5];
    c[3] = K[4] / K[0];
    c[4] = K[1];
    sba_euc_rotmat_to_quat(R, c + 5);
    c[9] = t[0];
    c[10] = t[1];
    c[11] = t[2];
    for (k = 0; k < 5; ++k)
      fsum[k] += c[k];
    memcpy(cams7 + 7 * j, c + 5, 7 * sizeof *c);
    fprintf(stderr, "vgg2sba: camera %d: fu %.6g u0 %.6g v0 %.6g ar %.6g "
            "s %.4g, q (%.5f %.5f %.5f %.5f)\n", j, c[0], c[1], c[2], c[3],
            c[4], c[5], c[6], c[7], c[8]);
  }
  for (k = 0; k < 5; ++k)
    fsum[k] /= m;
  Kmean[0] = fsum[0];
  Kmean[1] = fsum[4];
  Kmean[2] = fsum[1];
  Kmean[4] = fsum[0] * fsum[3];
  Kmean[5] = fsum[2];

  /* The points and measurements, in sba's order. */
  X = malloc((size_t)n * 3 * sizeof *X);
  x = malloc((size_t)nvis * 2 * sizeof *x);
  vmask = calloc((size_t)n * (size_t)m, 1);
  if (X == NULL || x == NULL || vmask == NULL) {
    fprintf(stderr, "vgg2sba: out of memory\n");
    goto done;
  }
  k = 0;
  behind = 0;
  for (i = 0; i < n; ++i) {
    int seen = 0;
    for (j = 0; j < 3; ++j)
      X[3 * i + j] = reflect ? -p3d[3 * i + j] : p3d[3 * i + j];
    for (j = 0; j < m; ++j) {
      int c = nview[(size_t)i * m + j];
      double uv[2], d, du, dv, cm[12];
      if (c < 0)
        continue;
      vmask[(size_t)i * m + j] = 1;
      x[2 * k] = img[j].corners[2 * c];
      x[2 * k + 1] = img[j].corners[2 * c + 1];
      /* Check the decomposition with the demo's model, for both outputs. */
      project(camsK + 12 * j, X + 3 * i, uv, &d);
      du = uv[0] - x[2 * k];
      dv = uv[1] - x[2 * k + 1];
      seK += du * du + dv * dv;
      if (d <= 0.0)
        ++behind;
      cm[0] = fsum[0];
      cm[1] = fsum[1];
      cm[2] = fsum[2];
      cm[3] = fsum[3];
      cm[4] = fsum[4];
      memcpy(cm + 5, cams7 + 7 * j, 7 * sizeof *cm);
      project(cm, X + 3 * i, uv, &d);
      du = uv[0] - x[2 * k];
      dv = uv[1] - x[2 * k + 1];
      seMean += du * du + dv * dv;
      ++k;
      ++seen;
    }
    if (seen == 0) {
      fprintf(stderr, "vgg2sba: point %d is seen in no image\n", i);
      goto done;
    }
  }
  fprintf(stderr, "vgg2sba: reprojection with the decomposed cameras: mean "
          "squared error %.6g px^2 (per-camera K), %.6g px^2 (mean K)%s\n",
          seK / nvis, seMean / nvis,
          behind ? "; some points are behind their camera!" : "");

  snprintf(path, sizeof path, "%s-camsvarK.txt", prefix);
  if (write_or_report(sba_eucio_write_cameras(path, camsK, m, SBA_EUCIO_CAM_VARK, 0,
                                          err, sizeof err), err) != 0)
    goto done;
  snprintf(path, sizeof path, "%s-cams.txt", prefix);
  if (write_or_report(sba_eucio_write_cameras(path, cams7, m, SBA_EUCIO_CAM_FIXED, 0,
                                          err, sizeof err), err) != 0)
    goto done;
  snprintf(path, sizeof path, "%s-calib.txt", prefix);
  if (write_or_report(sba_eucio_write_calib(path, Kmean, 0, err, sizeof err),
                      err) != 0)
    goto done;
  snprintf(path, sizeof path, "%s-pts.txt", prefix);
  if (write_or_report(sba_eucio_write_points(path, n, m, X, vmask, x, NULL, 0,
                                         err, sizeof err), err) != 0)
    goto done;
  rc = 0;

done:
  if (img != NULL)
    for (j = 0; j < m; ++j)
      free(img[j].corners);
  free(img);
  free(nview);
  free(p3d);
  free(camsK);
  free(cams7);
  free(X);
  free(x);
  free(vmask);
  return rc;
}
