/* SPDX-License-Identifier: BSD-2-Clause */
/*
 * euc_io.c - readers and writers for the Euclidean demo's text files.
 *
 * A file is read whole into memory, then walked once, line by line: each
 * line is cut at its newline and at its first '#', and its numbers are
 * converted in place with sbai_textfile_strtod (strtod's results, faster on
 * plain decimals) and strtol.  Results go into growable arrays,
 * so no line length or count limits apply.  See sba_euc_io.h for the formats
 * and the error conventions.
 */
#include "sba_euc_io.h"
#include "text_file.h"

#include <errno.h>
#include <limits.h>
#include <math.h>
#include <stdarg.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

/* A quaternion farther than this from unit length is an error; one closer
 * is scaled to unit length (unless it is within QUAT_EXACT, i.e. unit up to
 * the rounding of its digits, in which case it is kept bit for bit so that
 * writing and reading back is exact). */
#define QUAT_TOL   1e-2
#define QUAT_EXACT 1e-14

/* ------------------------------------------------------------------------ */
/* Error messages */


static int is_sp(char c)
{
  return c == ' ' || c == '\t' || c == '\r' || c == '\v' || c == '\f';
}

static char *skip_sp(char *s)
{
  while (is_sp(*s))
    ++s;
  return s;
}

/* Copies the token at s (up to whitespace) into a short printable form. */
static const char *token_text(const char *s, char *buf, size_t bufsz)
{
  size_t n = 0, lim = bufsz - 4;

  while (s[n] != '\0' && !is_sp(s[n]) && n < lim)
    ++n;
  memcpy(buf, s, n);
  if (s[n] != '\0' && !is_sp(s[n]))
    memcpy(buf + n, "...", 4);
  else
    buf[n] = '\0';
  return buf;
}

/* ------------------------------------------------------------------------ */
/* Whole-file reading and the line walker */

struct reader {
  const char *path;
  char *buf;      /* the file's bytes plus a final NUL */
  char *p, *end;  /* next unread byte, end of the bytes */
  int line;       /* number of the line last returned */
  char *err;
  size_t errsz;
};

static int reader_open(struct reader *r, const char *path, char *err,
                       size_t errsz)
{
  char *buf;
  size_t len;

  r->path = path;
  r->buf = r->p = r->end = NULL;
  r->line = 0;
  r->err = err;
  r->errsz = errsz;

  if (sbai_textfile_read(path, 65536, &buf, &len, err, errsz))
    return -1;
  r->buf = r->p = buf;
  r->end = buf + len;
  return 0;
}

static void reader_close(struct reader *r)
{
  free(r->buf);
  r->buf = r->p = r->end = NULL;
}

/* Returns the next line that has something besides blanks and a comment,
 * NUL-terminated and cut at its '#', or NULL at the end of the file. */
static char *next_line(struct reader *r)
{
  while (r->p < r->end) {
    char *s = r->p, *nl, *hash;

    nl = memchr(s, '\n', (size_t)(r->end - s));
    if (nl != NULL) {
      *nl = '\0';
      r->p = nl + 1;
    } else {
      r->p = r->end; /* the buffer's final NUL ends this line */
    }
    ++r->line;
    hash = strchr(s, '#');
    if (hash != NULL)
      *hash = '\0';
    s = skip_sp(s);
    if (*s != '\0')
      return s;
  }
  return NULL;
}

static long count_tokens(const char *s)
{
  long n = 0;

  for (;;) {
    while (is_sp(*s))
      ++s;
    if (*s == '\0')
      return n;
    ++n;
    while (*s != '\0' && !is_sp(*s))
      ++s;
  }
}

/* Number scanning.  scan_double and scan_int convert the token at *s and
 * advance *s past it; on failure they leave *s at the token and return a
 * code for scan_fail, which builds the message (only then, so that the
 * description of each number costs nothing on the good path). */
enum { SCAN_OK = 0, SCAN_END, SCAN_BAD, SCAN_NONFINITE, SCAN_RANGE };

static int scan_double(char **s, double *v)
{
  char *p = skip_sp(*s), *e;

  *s = p;
  if (*p == '\0')
    return SCAN_END;
  *v = sbai_textfile_strtod(p, &e);
  if (e == p || (*e != '\0' && !is_sp(*e)))
    return SCAN_BAD;
  if (!isfinite(*v))
    return SCAN_NONFINITE;
  *s = e;
  return SCAN_OK;
}

static int scan_int(char **s, long *v)
{
  char *p = skip_sp(*s), *e;

  *s = p;
  if (*p == '\0')
    return SCAN_END;
  errno = 0;
  *v = strtol(p, &e, 10);
  if (e == p || (*e != '\0' && !is_sp(*e)))
    return SCAN_BAD;
  if (errno == ERANGE || *v > INT_MAX || *v < INT_MIN)
    return SCAN_RANGE;
  *s = e;
  return SCAN_OK;
}

/* Reports a failed scan of the token at tok; the rest describes the number
 * wanted (printf-style), e.g. "X of point 12". */
static int scan_fail(struct reader *r, int code, const char *tok, int isint,
                     const char *fmt, ...)
{
  char desc[128], t[48];
  const char *kind = isint ? "an integer" : "a number";
  va_list ap;

  va_start(ap, fmt);
  vsnprintf(desc, sizeof desc, fmt, ap);
  va_end(ap);
  if (code == SCAN_END)
    return sbai_textfile_fail(r->err, r->errsz, r->path, r->line,
                "expected %s (%s), found the end of the line", kind, desc);
  token_text(tok, t, sizeof t);
  if (code == SCAN_NONFINITE)
    return sbai_textfile_fail(r->err, r->errsz, r->path, r->line,
                "expected a finite number (%s), found '%s'", desc, t);
  if (code == SCAN_RANGE)
    return sbai_textfile_fail(r->err, r->errsz, r->path, r->line,
                "expected %s (%s), found '%s', which is out of range", kind,
                desc, t);
  return sbai_textfile_fail(r->err, r->errsz, r->path, r->line,
              "expected %s (%s), found '%s'", kind, desc, t);
}

/* Growable array of bytes holding elements of a fixed size. */
struct gvec {
  void *a;
  size_t n, cap, elsz; /* n and cap count elements */
};

/* Makes room for extra more elements; -1 when out of memory. */
static int gvec_reserve(struct gvec *v, size_t extra)
{
  size_t need, ncap;
  void *na;

  if (extra > SIZE_MAX / v->elsz - v->n)
    return -1;
  need = v->n + extra;
  if (need <= v->cap)
    return 0;
  ncap = v->cap ? v->cap : 256;
  while (ncap < need)
    ncap = ncap > SIZE_MAX / 2 / v->elsz ? need : ncap * 2;
  na = realloc(v->a, ncap * v->elsz);
  if (na == NULL)
    return -1;
  v->a = na;
  v->cap = ncap;
  return 0;
}

/* Shrinks to the used size and hands the array over (NULL if empty). */
static void *gvec_take(struct gvec *v)
{
  void *a = v->a;

  if (a != NULL && v->n < v->cap && v->n > 0) {
    void *na = realloc(a, v->n * v->elsz);
    if (na != NULL)
      a = na;
  }
  v->a = NULL;
  v->n = v->cap = 0;
  return a;
}

/* ------------------------------------------------------------------------ */
/* Calibration */

int sba_eucio_read_calib(const char *path, double K[9], char *err, size_t errsz)
{
  struct reader r;
  char *s;
  double k[9];
  long nt;
  int i, j, lastline = 0;
  static const char *const names[9] = {
    "K[0][0]", "K[0][1]", "K[0][2]", "K[1][0]", "K[1][1]", "K[1][2]",
    "K[2][0]", "K[2][1]", "K[2][2]"
  };

  if (K == NULL)
    return sbai_textfile_fail(err, errsz, path ? path : "(null)", 0, "no output matrix");
  if (reader_open(&r, path, err, errsz) != 0)
    return -1;
  for (i = 0; i < 3; ++i) {
    s = next_line(&r);
    if (s == NULL) {
      sbai_textfile_fail(err, errsz, path, r.line > 0 ? r.line : 1,
           "expected row %d of the 3x3 calibration matrix, found the end "
           "of the file%s", i + 1, i == 0 ? " (empty file)" : "");
      reader_close(&r);
      return -1;
    }
    lastline = r.line;
    nt = count_tokens(s);
    if (nt != 3) {
      sbai_textfile_fail(err, errsz, path, r.line,
           "expected 3 numbers (row %d of the 3x3 calibration matrix), "
           "found %ld", i + 1, nt);
      reader_close(&r);
      return -1;
    }
    for (j = 0; j < 3; ++j) {
      int sc = scan_double(&s, &k[3 * i + j]);
      if (sc != SCAN_OK) {
        scan_fail(&r, sc, s, 0, "%s", names[3 * i + j]);
        reader_close(&r);
        return -1;
      }
    }
  }
  if (next_line(&r) != NULL) {
    sbai_textfile_fail(err, errsz, path, r.line,
         "expected the end of the file after the 3x3 calibration matrix, "
         "found more data");
    reader_close(&r);
    return -1;
  }
  reader_close(&r);
  if (k[3] != 0.0 || k[6] != 0.0 || k[7] != 0.0)
    return sbai_textfile_fail(err, errsz, path, lastline,
                "expected an upper triangular calibration matrix, found "
                "K[1][0]=%g K[2][0]=%g K[2][1]=%g", k[3], k[6], k[7]);
  if (k[8] == 0.0 || k[0] == 0.0 || k[4] == 0.0)
    return sbai_textfile_fail(err, errsz, path, lastline,
                "expected nonzero K[0][0], K[1][1] and K[2][2], found "
                "%g, %g and %g", k[0], k[4], k[8]);
  if (k[8] != 1.0)
    for (i = 0; i < 9; ++i)
      k[i] /= k[8];
  memcpy(K, k, sizeof k);
  return 0;
}

/* ------------------------------------------------------------------------ */
/* Cameras */

void sba_eucio_free_cameras(struct sba_eucio_cameras *cams)
{
  if (cams == NULL)
    return;
  free(cams->params);
  cams->params = NULL;
  cams->m = 0;
  cams->nparams = 0;
}

static const char *cam_field(int nparams, int i)
{
  static const char *const f17[17] = {
    "fu", "u0", "v0", "ar", "s", "kc0", "kc1", "kc2", "kc3", "kc4",
    "qw", "qx", "qy", "qz", "tx", "ty", "tz"
  };
  if (nparams == SBA_EUCIO_CAM_FIXED)
    return f17[i + 10];
  if (nparams == SBA_EUCIO_CAM_VARK)
    return i < 5 ? f17[i] : f17[i + 5];
  return f17[i];
}

static const char *cam_kind(long n)
{
  switch (n) {
  case SBA_EUCIO_CAM_FIXED: return "fixed intrinsics";
  case SBA_EUCIO_CAM_VARK: return "varying intrinsics";
  case SBA_EUCIO_CAM_VARKD: return "varying intrinsics and distortion";
  default: return "no camera model";
  }
}

int sba_eucio_read_cameras(const char *path, int expect_nparams,
                       struct sba_eucio_cameras *cams, char *err, size_t errsz)
{
  struct reader r;
  struct gvec v = { NULL, 0, 0, sizeof(double) };
  char *s;
  int np = expect_nparams, i, m = 0, firstline = 0;
  long nt;

  if (cams == NULL)
    return sbai_textfile_fail(err, errsz, path ? path : "(null)", 0, "no output structure");
  cams->m = 0;
  cams->nparams = 0;
  cams->params = NULL;
  if (np != 0 && np != SBA_EUCIO_CAM_FIXED && np != SBA_EUCIO_CAM_VARK &&
      np != SBA_EUCIO_CAM_VARKD)
    return sbai_textfile_fail(err, errsz, path ? path : "(null)", 0,
                "expected 0, 7, 12 or 17 numbers per camera to be asked "
                "for, found %d", np);
  if (reader_open(&r, path, err, errsz) != 0)
    return -1;

  while ((s = next_line(&r)) != NULL) {
    double *c, qn;

    nt = count_tokens(s);
    if (np == 0) {
      if (nt != SBA_EUCIO_CAM_FIXED && nt != SBA_EUCIO_CAM_VARK &&
          nt != SBA_EUCIO_CAM_VARKD) {
        sbai_textfile_fail(err, errsz, path, r.line,
             "expected 7, 12 or 17 numbers for a camera (fixed intrinsics, "
             "varying intrinsics, varying intrinsics and distortion), "
             "found %ld", nt);
        goto bad;
      }
      np = (int)nt;
      firstline = r.line;
    } else if (nt != np) {
      if (firstline > 0)
        sbai_textfile_fail(err, errsz, path, r.line,
             "expected %d numbers for camera %d, like line %d (%s), "
             "found %ld", np, m, firstline, cam_kind(np), nt);
      else
        sbai_textfile_fail(err, errsz, path, r.line,
             "expected %d numbers for camera %d (%s), found %ld",
             np, m, cam_kind(np), nt);
      goto bad;
    } else if (firstline == 0) {
      firstline = r.line;
    }
    if (m == INT_MAX) {
      sbai_textfile_fail(err, errsz, path, r.line, "too many cameras");
      goto bad;
    }
    if (gvec_reserve(&v, (size_t)np) != 0) {
      sbai_textfile_fail(err, errsz, path, r.line, "out of memory");
      goto bad;
    }
    c = (double *)v.a + v.n;
    for (i = 0; i < np; ++i) {
      int sc = scan_double(&s, &c[i]);
      if (sc != SCAN_OK) {
        scan_fail(&r, sc, s, 0, "%s of camera %d", cam_field(np, i), m);
        goto bad;
      }
    }
    c += np - 7; /* the quaternion */
    qn = sqrt(c[0] * c[0] + c[1] * c[1] + c[2] * c[2] + c[3] * c[3]);
    if (!(fabs(qn - 1.0) <= QUAT_TOL)) {
      sbai_textfile_fail(err, errsz, path, r.line,
           "expected a unit quaternion for camera %d, found one of "
           "length %.6g", m, qn);
      goto bad;
    }
    if (fabs(qn - 1.0) > QUAT_EXACT)
      for (i = 0; i < 4; ++i)
        c[i] /= qn;
    v.n += (size_t)np;
    ++m;
  }
  if (m == 0) {
    sbai_textfile_fail(err, errsz, path, r.line > 0 ? r.line : 1,
         "expected camera lines, found none (empty file: no cameras)");
    goto bad;
  }
  reader_close(&r);
  cams->params = gvec_take(&v);
  cams->m = m;
  cams->nparams = np;
  return 0;

bad:
  reader_close(&r);
  free(v.a);
  return -1;
}

/* ------------------------------------------------------------------------ */
/* Points */

void sba_eucio_free_points(struct sba_eucio_points *pts)
{
  if (pts == NULL)
    return;
  free(pts->X);
  free(pts->vmask);
  free(pts->x);
  free(pts->frame);
  free(pts->covx);
  memset(pts, 0, sizeof *pts);
}

struct meas {
  int j;
  double x[2];
  double c[4];
};

static int meas_cmp(const void *a, const void *b)
{
  int ja = ((const struct meas *)a)->j, jb = ((const struct meas *)b)->j;
  return (ja > jb) - (ja < jb);
}

static const char *cov_name(int form)
{
  return form == 0 ? "no covariances"
       : form == 3 ? "3-number covariances (cxx cxy cyy)"
                   : "4-number covariances (row-major 2x2)";
}

int sba_eucio_read_points(const char *path, int ncams, struct sba_eucio_points *pts,
                      char *err, size_t errsz)
{
  struct reader r;
  struct gvec X = { NULL, 0, 0, sizeof(double) };
  struct gvec x = { NULL, 0, 0, sizeof(double) };
  struct gvec cv = { NULL, 0, 0, sizeof(double) };
  struct gvec fr = { NULL, 0, 0, sizeof(int) };
  struct gvec cnt = { NULL, 0, 0, sizeof(int) };
  struct gvec tmp = { NULL, 0, 0, sizeof(struct meas) };
  char *s;
  int covform = -1, covline = 0, n = 0, maxj = -1, m, i, k, sc;
  long nf, rest;
  size_t nm, q;
  char *vmask = NULL;

  if (pts == NULL)
    return sbai_textfile_fail(err, errsz, path ? path : "(null)", 0, "no output structure");
  memset(pts, 0, sizeof *pts);
  if (ncams < 0)
    return sbai_textfile_fail(err, errsz, path ? path : "(null)", 0,
                "expected a number of cameras >= 0, found %d", ncams);
  if (reader_open(&r, path, err, errsz) != 0)
    return -1;

  while ((s = next_line(&r)) != NULL) {
    double *P;
    struct meas *ms;
    int form, sorted = 1;

    if (n == INT_MAX) {
      sbai_textfile_fail(err, errsz, path, r.line, "too many points");
      goto bad;
    }
    if (gvec_reserve(&X, 3) != 0 || gvec_reserve(&cnt, 1) != 0) {
      sbai_textfile_fail(err, errsz, path, r.line, "out of memory");
      goto bad;
    }
    P = (double *)X.a + X.n;
    for (i = 0; i < 3; ++i)
      if ((sc = scan_double(&s, &P[i])) != SCAN_OK) {
        scan_fail(&r, sc, s, 0, "%c of point %d", "XYZ"[i], n);
        goto bad;
      }
    if ((sc = scan_int(&s, &nf)) != SCAN_OK) {
      scan_fail(&r, sc, s, 1, "NFRAMES of point %d", n);
      goto bad;
    }
    if (nf <= 0) {
      sbai_textfile_fail(err, errsz, path, r.line,
           "expected NFRAMES >= 1 for point %d, found %ld (a point seen "
           "by no camera)", n, nf);
      goto bad;
    }
    rest = count_tokens(s);

    /* Tell the covariance form by the count of numbers: 3, 6 or 7 per
     * measurement.  The first point line sets the form for the file. */
    form = -1;
    if (rest % nf == 0) {
      long per = rest / nf;
      form = per == 3 ? 0 : per == 6 ? 3 : per == 7 ? 4 : -1;
    }
    if (covform < 0 && form < 0) {
      if (rest % 3 == 0)
        sbai_textfile_fail(err, errsz, path, r.line,
             "NFRAMES is %ld but the line has %ld measurements (%ld numbers "
             "after NFRAMES; expected %lld, or 6 or 7 per measurement with "
             "covariances)", nf, rest / 3, rest, 3LL * nf);
      else
        sbai_textfile_fail(err, errsz, path, r.line,
             "NFRAMES is %ld but the line has %ld numbers after it, "
             "expected %lld (3 per measurement), or 6 or 7 per measurement "
             "with covariances (truncated line?)", nf, rest, 3LL * nf);
      goto bad;
    }
    if (covform >= 0 && form != covform) {
      if (form >= 0 && covform == 0)
        sbai_textfile_fail(err, errsz, path, r.line,
             "expected %s like line %d, found %s (or NFRAMES is %ld but the "
             "line has %ld measurements): all lines must use one "
             "covariance form", cov_name(covform), covline, cov_name(form),
             nf, rest / 3);
      else if (form >= 0)
        sbai_textfile_fail(err, errsz, path, r.line,
             "expected %s like line %d, found %s: all lines must use one "
             "covariance form", cov_name(covform), covline, cov_name(form));
      else if (covform == 0 && rest % 3 == 0)
        sbai_textfile_fail(err, errsz, path, r.line,
             "NFRAMES is %ld but the line has %ld measurements",
             nf, rest / 3);
      else
        sbai_textfile_fail(err, errsz, path, r.line,
             "NFRAMES is %ld but the line has %ld numbers after it, "
             "expected %lld (%d per measurement, with %s like line %d; "
             "truncated line?)", nf, rest, (long long)nf * (3 + covform),
             3 + covform, cov_name(covform), covline);
      goto bad;
    }
    if (covform < 0) {
      covform = form;
      covline = r.line;
    }

    /* Parse this point's measurements into tmp, then sort and append. */
    tmp.n = 0;
    if (gvec_reserve(&tmp, (size_t)nf) != 0) {
      sbai_textfile_fail(err, errsz, path, r.line, "out of memory");
      goto bad;
    }
    ms = tmp.a;
    for (k = 0; k < nf; ++k) {
      struct meas *me = &ms[k];
      long j;

      if ((sc = scan_int(&s, &j)) != SCAN_OK) {
        scan_fail(&r, sc, s, 1, "the camera of measurement %d of point %d",
                  k, n);
        goto bad;
      }
      /* without ncams the mask has maxj + 1 columns: j < INT_MAX keeps
         that an int */
      if (j < 0 || (ncams > 0 && j >= ncams) || j >= INT_MAX) {
        if (ncams > 0)
          sbai_textfile_fail(err, errsz, path, r.line,
               "camera index %ld out of range 0..%d (measurement %d of "
               "point %d)", j, ncams - 1, k, n);
        else
          sbai_textfile_fail(err, errsz, path, r.line,
               "camera index %ld out of range: expected 0..%d (measurement "
               "%d of point %d)", j, INT_MAX - 1, k, n);
        goto bad;
      }
      me->j = (int)j;
      if (me->j > maxj)
        maxj = me->j;
      if (k > 0 && me->j <= ms[k - 1].j)
        sorted = 0;
      for (i = 0; i < 2; ++i)
        if ((sc = scan_double(&s, &me->x[i])) != SCAN_OK) {
          scan_fail(&r, sc, s, 0, "%c of measurement %d of point %d",
                    "xy"[i], k, n);
          goto bad;
        }
      if (form > 0) {
        double c[4];
        for (i = 0; i < form; ++i)
          if ((sc = scan_double(&s, &c[i])) != SCAN_OK) {
            scan_fail(&r, sc, s, 0, "covariance entry %d of measurement %d "
                      "of point %d", i, k, n);
            goto bad;
          }
        if (form == 3) {
          me->c[0] = c[0];
          me->c[1] = me->c[2] = c[1];
          me->c[3] = c[2];
        } else {
          memcpy(me->c, c, sizeof c);
        }
        if (!(me->c[0] > 0.0 && me->c[3] > 0.0 &&
              me->c[0] * me->c[3] - me->c[1] * me->c[2] > 0.0)) {
          sbai_textfile_fail(err, errsz, path, r.line,
               "expected a positive definite covariance for measurement "
               "%d of point %d, found [%g %g; %g %g]", k, n,
               me->c[0], me->c[1], me->c[2], me->c[3]);
          goto bad;
        }
      }
    }
    if (!sorted) {
      qsort(ms, (size_t)nf, sizeof *ms, meas_cmp);
      for (k = 1; k < nf; ++k)
        if (ms[k].j == ms[k - 1].j) {
          sbai_textfile_fail(err, errsz, path, r.line,
               "camera %d appears twice in point %d: expected each camera "
               "at most once per point", ms[k].j, n);
          goto bad;
        }
    }
    if (gvec_reserve(&x, 2 * (size_t)nf) != 0 ||
        gvec_reserve(&fr, (size_t)nf) != 0 ||
        (form > 0 && gvec_reserve(&cv, 4 * (size_t)nf) != 0)) {
      sbai_textfile_fail(err, errsz, path, r.line, "out of memory");
      goto bad;
    }
    for (k = 0; k < nf; ++k) {
      double *xp = (double *)x.a + x.n;
      xp[0] = ms[k].x[0];
      xp[1] = ms[k].x[1];
      x.n += 2;
      ((int *)fr.a)[fr.n++] = ms[k].j;
      if (form > 0) {
        memcpy((double *)cv.a + cv.n, ms[k].c, 4 * sizeof(double));
        cv.n += 4;
      }
    }
    ((int *)cnt.a)[cnt.n++] = (int)nf;
    X.n += 3;
    ++n;
  }

  if (n == 0) {
    sbai_textfile_fail(err, errsz, path, r.line > 0 ? r.line : 1,
         "expected point lines, found none (empty file: no points)");
    goto bad;
  }
  if (fr.n > (size_t)INT_MAX) {
    sbai_textfile_fail(err, errsz, path, r.line, "too many measurements");
    goto bad;
  }
  m = ncams > 0 ? ncams : maxj + 1;
  if ((size_t)n > SIZE_MAX / (size_t)m) {
    sbai_textfile_fail(err, errsz, path, r.line, "too many points and cameras");
    goto bad;
  }
  nm = (size_t)n * (size_t)m;
  vmask = calloc(nm, 1);
  if (vmask == NULL) {
    sbai_textfile_fail(err, errsz, path, r.line, "out of memory");
    goto bad;
  }
  q = 0;
  for (i = 0; i < n; ++i) {
    int c = ((int *)cnt.a)[i];
    for (k = 0; k < c; ++k, ++q)
      vmask[(size_t)i * (size_t)m + (size_t)((int *)fr.a)[q]] = 1;
  }

  reader_close(&r);
  free(cnt.a);
  free(tmp.a);
  pts->n = n;
  pts->m = m;
  pts->nvis = (int)fr.n;
  pts->covform = covform > 0 ? covform : 0;
  pts->X = gvec_take(&X);
  pts->x = gvec_take(&x);
  pts->frame = gvec_take(&fr);
  pts->covx = covform > 0 ? gvec_take(&cv) : NULL;
  free(cv.a);
  pts->vmask = vmask;
  return 0;

bad:
  reader_close(&r);
  free(X.a);
  free(x.a);
  free(cv.a);
  free(fr.a);
  free(cnt.a);
  free(tmp.a);
  free(vmask);
  return -1;
}

/* ------------------------------------------------------------------------ */
/* Writers */

/* Prints v with prec significant digits, or, for prec <= 0, with the
 * fewest digits (15, 16 or 17) that read back as exactly v. */
static void put_num(FILE *f, const char *sep, double v, int prec)
{
  char buf[40];
  int d;

  if (prec > 0) {
    fprintf(f, "%s%.*g", sep, prec, v);
    return;
  }
  for (d = 15; d < 17; ++d) {
    snprintf(buf, sizeof buf, "%.*g", d, v);
    if (strtod(buf, NULL) == v)
      break;
  }
  if (d == 17)
    snprintf(buf, sizeof buf, "%.17g", v);
  fputs(sep, f);
  fputs(buf, f);
}

static FILE *open_out(const char *path, char *err, size_t errsz)
{
  FILE *f;

  if (path == NULL) {
    sbai_textfile_fail(err, errsz, "(null)", 0, "no file name given");
    return NULL;
  }
  f = fopen(path, "w");
  if (f == NULL)
    sbai_textfile_fail(err, errsz, path, 0, "cannot open for writing: %s",
         strerror(errno));
  return f;
}

static int close_out(FILE *f, const char *path, int failed, char *err,
                     size_t errsz)
{
  int e = ferror(f);

  if (fclose(f) != 0 && !failed && !e)
    return sbai_textfile_fail(err, errsz, path, 0, "write error: %s", strerror(errno));
  if (failed)
    return -1;
  if (e)
    return sbai_textfile_fail(err, errsz, path, 0, "write error");
  return 0;
}

int sba_eucio_write_calib(const char *path, const double K[9], int prec,
                      char *err, size_t errsz)
{
  FILE *f;
  int i;

  if (K == NULL)
    return sbai_textfile_fail(err, errsz, path ? path : "(null)", 0, "no matrix given");
  for (i = 0; i < 9; ++i)
    if (!isfinite(K[i]))
      return sbai_textfile_fail(err, errsz, path ? path : "(null)", 0,
                  "K[%d][%d] is not a finite number", i / 3, i % 3);
  f = open_out(path, err, errsz);
  if (f == NULL)
    return -1;
  for (i = 0; i < 9; ++i) {
    put_num(f, i % 3 ? " " : "", K[i], prec);
    if (i % 3 == 2)
      fputc('\n', f);
  }
  return close_out(f, path, 0, err, errsz);
}

int sba_eucio_write_cameras(const char *path, const double *params, int m,
                        int nparams, int prec, char *err, size_t errsz)
{
  FILE *f;
  int i, j;
  const char *p = path ? path : "(null)";

  if (nparams != SBA_EUCIO_CAM_FIXED && nparams != SBA_EUCIO_CAM_VARK &&
      nparams != SBA_EUCIO_CAM_VARKD)
    return sbai_textfile_fail(err, errsz, p, 0,
                "expected 7, 12 or 17 numbers per camera, found %d", nparams);
  if (m <= 0 || params == NULL)
    return sbai_textfile_fail(err, errsz, p, 0, "no cameras to write");
  for (i = 0; i < m; ++i)
    for (j = 0; j < nparams; ++j)
      if (!isfinite(params[(size_t)i * nparams + j]))
        return sbai_textfile_fail(err, errsz, p, 0, "%s of camera %d is not a finite "
                    "number", cam_field(nparams, j), i);
  f = open_out(path, err, errsz);
  if (f == NULL)
    return -1;
  fputs("#", f);
  for (j = 0; j < nparams; ++j)
    fprintf(f, " %s", cam_field(nparams, j));
  fputc('\n', f);
  for (i = 0; i < m; ++i) {
    const double *c = params + (size_t)i * nparams;
    for (j = 0; j < nparams; ++j)
      put_num(f, j ? " " : "", c[j], prec);
    fputc('\n', f);
  }
  return close_out(f, path, 0, err, errsz);
}

int sba_eucio_write_points(const char *path, int n, int m, const double *X,
                       const char *vmask, const double *x, const double *covx,
                       int prec, char *err, size_t errsz)
{
  FILE *f;
  int i, j, k, nf;
  size_t q;
  const char *p = path ? path : "(null)";

  if (n <= 0 || m <= 0 || X == NULL || vmask == NULL || x == NULL)
    return sbai_textfile_fail(err, errsz, p, 0, "no points to write");
  /* Check first, so that a bad input leaves no half-written file. */
  q = 0;
  for (i = 0; i < n; ++i) {
    const char *vm = vmask + (size_t)i * m;
    for (k = 0; k < 3; ++k)
      if (!isfinite(X[3 * (size_t)i + k]))
        return sbai_textfile_fail(err, errsz, p, 0, "coordinate %d of point %d is not a "
                    "finite number", k, i);
    for (j = nf = 0; j < m; ++j)
      if (vm[j]) {
        if (!isfinite(x[2 * q]) || !isfinite(x[2 * q + 1]))
          return sbai_textfile_fail(err, errsz, p, 0, "measurement of point %d in "
                      "camera %d is not a finite number", i, j);
        if (covx != NULL)
          for (k = 0; k < 4; ++k)
            if (!isfinite(covx[4 * q + k]))
              return sbai_textfile_fail(err, errsz, p, 0, "covariance of point %d in "
                          "camera %d is not finite", i, j);
        ++q;
        ++nf;
      }
    if (nf == 0)
      return sbai_textfile_fail(err, errsz, p, 0, "point %d is seen by no camera", i);
  }

  f = open_out(path, err, errsz);
  if (f == NULL)
    return -1;
  fprintf(f, "# X Y Z  NFRAMES  FRAME0 x0 y0%s  FRAME1 x1 y1%s ...\n",
          covx ? " c00 c01 c10 c11" : "", covx ? " ..." : "");
  q = 0;
  for (i = 0; i < n; ++i) {
    const char *vm = vmask + (size_t)i * m;
    const double *P = X + 3 * (size_t)i;
    for (j = nf = 0; j < m; ++j)
      nf += vm[j] != 0;
    put_num(f, "", P[0], prec);
    put_num(f, " ", P[1], prec);
    put_num(f, " ", P[2], prec);
    fprintf(f, "  %d", nf);
    for (j = 0; j < m; ++j) {
      if (!vm[j])
        continue;
      fprintf(f, "  %d", j);
      put_num(f, " ", x[2 * q], prec);
      put_num(f, " ", x[2 * q + 1], prec);
      if (covx != NULL)
        for (k = 0; k < 4; ++k)
          put_num(f, " ", covx[4 * q + k], prec);
      ++q;
    }
    fputc('\n', f);
  }
  return close_out(f, path, 0, err, errsz);
}
