/* SPDX-License-Identifier: BSD-2-Clause */
/*
 * bal_io.c - reader and writer of "Bundle Adjustment in the Large" problems
 * (format and conventions in sba_bal_io.h).
 *
 * The file is read whole into memory and scanned once: integers by hand,
 * real numbers with sbai_textfile_strtod (strtod's results) in place, white space skipped while counting the
 * newlines (for the messages).  The observations are then put in sba's order
 * by two stable counting sorts (by camera, then by point), which also brings
 * a repeated (camera, point) pair next to its first occurrence.  No array
 * sized by the header is allocated before the file is known to hold that
 * much: the observation and parameter arrays are bounded by what the rest of
 * the file could hold, and those of size m or n (the sorts, rowptr) wait
 * until the parameters are read; so a lying header fails at the line where
 * the data runs out rather than with a huge allocation.
 *
 * Copyright (c) 2026 The sba developers.  BSD-2-Clause, see LICENSE.
 */
#include "sba_bal_io.h"
#include "text_file.h"

#include <errno.h>
#include <limits.h>
#include <math.h>
#include <stdarg.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

/* ------------------------------------------------------------------------ */
/* Messages */


static int is_hspace(char c)
{
  return c == ' ' || c == '\t' || c == '\r' || c == '\v' || c == '\f';
}

static int is_space(char c)
{
  return c == '\n' || is_hspace(c);
}

/* ------------------------------------------------------------------------ */
/* The scanner */

struct scan {
  const char *path;
  char *buf;  /* the whole file plus a final NUL */
  char *s;    /* next unread byte */
  char *end;  /* the final NUL */
  int line;   /* line of s */
  char *err;
  size_t errsz;
};

static int read_whole(struct scan *sc, const char *path, char *err,
                      size_t errsz)
{
  char *buf;
  size_t len;

  sc->path = path;
  sc->buf = sc->s = sc->end = NULL;
  sc->line = 1;
  sc->err = err;
  sc->errsz = errsz;
  if (sbai_textfile_read(path, (size_t)1 << 21, &buf, &len, err, errsz))
    return -1;
  sc->buf = sc->s = buf;
  sc->end = buf + len;
  return 0;
}

/* Skips white space, newlines included (counted; not the file's final
 * newline, so that the end of the file is reported on its last line). */
static void skip_space(struct scan *sc)
{
  char *s = sc->s;
  for (;;) {
    char c = *s;
    if (c == '\n') {
      if (s[1] != '\0')
        ++sc->line;
    } else if (!is_hspace(c))
      break;
    ++s;
  }
  sc->s = s;
}

/* Skips white space within the line. */
static void skip_hspace(struct scan *sc)
{
  while (is_hspace(*sc->s))
    ++sc->s;
}

static int at_line_end(const struct scan *sc)
{
  return *sc->s == '\n' || *sc->s == '\0';
}

/* What is at the scanner, for a message: 'token', or the end of the line or
 * of the file. */
static const char *found(const struct scan *sc, char *buf, size_t bufsz)
{
  const char *s = sc->s;
  size_t n = 0, lim = bufsz - 6;

  if (*s == '\0')
    return "the end of the file";
  if (*s == '\n')
    return "the end of the line";
  buf[n++] = '\'';
  while (s[n - 1] != '\0' && !is_space(s[n - 1]) && n - 1 < lim) {
    buf[n] = s[n - 1];
    ++n;
  }
  if (s[n - 1] != '\0' && !is_space(s[n - 1])) {
    memcpy(buf + n, "...'", 5);
  } else {
    buf[n] = '\'';
    buf[n + 1] = '\0';
  }
  return buf;
}

/* Reads a decimal integer token (optional sign, digits, then white space or
 * the end) at sc->s.  Returns 0 and advances, or -1 leaving sc->s at the
 * token.  Values beyond long are clamped (they are out of every range). */
static int scan_long(struct scan *sc, long *v)
{
  char *s = sc->s;
  int neg = 0;
  long r = 0;

  if (*s == '-' || *s == '+')
    neg = *s++ == '-';
  if (*s < '0' || *s > '9')
    return -1;
  while (*s >= '0' && *s <= '9') {
    int d = *s++ - '0';
    if (r > (LONG_MAX - d) / 10)
      r = LONG_MAX; /* clamp, keep scanning */
    else
      r = 10 * r + d;
  }
  if (*s != '\0' && !is_space(*s))
    return -1;
  *v = neg ? -r : r;
  sc->s = s;
  return 0;
}

/* Reads a real number token at sc->s.  Returns 0 and advances; -1 if the
 * token is not a number; -2 if it is not finite (NaN, infinity, overflow).
 * On failure sc->s stays at the token. */
static int scan_double(struct scan *sc, double *v)
{
  char *e;
  double d = sbai_textfile_strtod(sc->s, &e);

  if (e == sc->s || (*e != '\0' && !is_space(*e)))
    return -1;
  if (!isfinite(d))
    return -2;
  *v = d;
  sc->s = e;
  return 0;
}

/* ------------------------------------------------------------------------ */
/* Reading */

void sba_bal_free(struct sba_bal_problem *bp)
{
  if (bp == NULL)
    return;
  free(bp->p);
  free(bp->x);
  free(bp->vmask);
  free(bp->rowptr);
  free(bp->colidx);
  free(bp->fileidx);
  memset(bp, 0, sizeof *bp);
}

/* Header: the three counts, on one line. */
static int read_header(struct scan *sc, long cnt[3])
{
  static const char *what[3] = {"the number of cameras",
                                "the number of points",
                                "the number of observations"};
  char tb[64];
  int q;

  skip_space(sc);
  for (q = 0; q < 3; ++q) {
    char *tok;
    if (q > 0) {
      skip_hspace(sc);
      if (at_line_end(sc))
        return sbai_textfile_fail(sc->err, sc->errsz, sc->path, sc->line,
                    "expected the header 'ncams npoints nobs' on one line, "
                    "found %s after %d number%s",
                    found(sc, tb, sizeof tb), q, q > 1 ? "s" : "");
    }
    if (*sc->s == '\0')
      return sbai_textfile_fail(sc->err, sc->errsz, sc->path, sc->line,
                  "expected the header 'ncams npoints nobs', found the end "
                  "of the file");
    tok = sc->s;
    if (scan_long(sc, &cnt[q]) != 0)
      return sbai_textfile_fail(sc->err, sc->errsz, sc->path, sc->line,
                  "expected %s (an integer >= 1) in the header, found %s",
                  what[q], found(sc, tb, sizeof tb));
    if (cnt[q] <= 0) {
      sc->s = tok;
      return sbai_textfile_fail(sc->err, sc->errsz, sc->path, sc->line,
                  "expected %s >= 1 in the header, found %s", what[q],
                  found(sc, tb, sizeof tb));
    }
  }
  skip_hspace(sc);
  if (!at_line_end(sc))
    return sbai_textfile_fail(sc->err, sc->errsz, sc->path, sc->line,
                "expected the end of the header line 'ncams npoints nobs', "
                "found %s", found(sc, tb, sizeof tb));
  if (cnt[1] > INT_MAX / 3 || cnt[0] > (INT_MAX - 3 * cnt[1]) / 9)
    return sbai_textfile_fail(sc->err, sc->errsz, sc->path, sc->line,
                "expected 9*ncams + 3*npoints below 2^31 parameters, found "
                "%ld cameras and %ld points", cnt[0], cnt[1]);
  if (cnt[2] > INT_MAX / 2)
    return sbai_textfile_fail(sc->err, sc->errsz, sc->path, sc->line,
                "expected fewer than 2^30 observations, found %ld", cnt[2]);
  if ((double)cnt[2] > (double)cnt[0] * (double)cnt[1])
    return sbai_textfile_fail(sc->err, sc->errsz, sc->path, sc->line,
                "expected at most ncams*npoints = %.0f observations (a "
                "camera sees a point once), found %ld",
                (double)cnt[0] * (double)cnt[1], cnt[2]);
  return 0;
}

/* The observation lines, in file order, into cam, pt, xy, line. */
static int read_observations(struct scan *sc, int m, int n, int nobs,
                             size_t cap, int *cam, int *pt, double *xy,
                             int *line)
{
  static const char *what[4] = {"the camera index", "the point index",
                                "the x coordinate", "the y coordinate"};
  char tb[64];
  int k, q;

  for (k = 0; k < nobs; ++k) {
    long idx[2];
    double v[2];
    skip_space(sc);
    if ((size_t)k >= cap && *sc->s != '\0') /* cannot be: see sba_bal_read() */
      return sbai_textfile_fail(sc->err, sc->errsz, sc->path, sc->line,
                  "expected the end of the file, found more data than it "
                  "can hold");
    line[k] = sc->line;
    for (q = 0; q < 4; ++q) {
      int rc;
      if (q > 0) {
        skip_hspace(sc);
        if (at_line_end(sc))
          return sbai_textfile_fail(sc->err, sc->errsz, sc->path, sc->line,
                      "expected observation %d of %d as 'camera point x y' "
                      "on one line, found %s after %d number%s%s",
                      k + 1, nobs, found(sc, tb, sizeof tb), q,
                      q > 1 ? "s" : "",
                      q == 1 ? " (fewer observation lines than the "
                               "header's count?)" : "");
      } else if (*sc->s == '\0') {
        return sbai_textfile_fail(sc->err, sc->errsz, sc->path, sc->line,
                    "expected observation %d of %d ('camera point x y'), "
                    "found the end of the file", k + 1, nobs);
      }
      if (q < 2) {
        long lim = q == 0 ? m : n;
        char *tok = sc->s;
        if (scan_long(sc, &idx[q]) != 0) {
          double dummy;
          char *s0 = sc->s;
          int isnum = scan_double(sc, &dummy) == 0;
          sc->s = s0;
          return sbai_textfile_fail(sc->err, sc->errsz, sc->path, sc->line,
                      "expected %s of observation %d of %d (an integer "
                      "0..%ld), found %s%s", what[q], k + 1, nobs, lim - 1,
                      found(sc, tb, sizeof tb),
                      isnum && q == 0 ? " (fewer observation lines than the "
                                        "header's count?)" : "");
        }
        if (idx[q] < 0 || idx[q] >= lim) {
          sc->s = tok;
          return sbai_textfile_fail(sc->err, sc->errsz, sc->path, sc->line,
                      "expected %s of observation %d in 0..%ld, found %s "
                      "(out of range)", what[q], k + 1, lim - 1,
                      found(sc, tb, sizeof tb));
        }
        continue;
      }
      rc = scan_double(sc, &v[q - 2]);
      if (rc != 0)
        return sbai_textfile_fail(sc->err, sc->errsz, sc->path, sc->line,
                    "expected %s%s of observation %d, found %s",
                    rc == -2 ? "a finite number for " : "", what[q], k + 1,
                    found(sc, tb, sizeof tb));
    }
    skip_hspace(sc);
    if (!at_line_end(sc))
      return sbai_textfile_fail(sc->err, sc->errsz, sc->path, sc->line,
                  "expected the end of observation line %d ('camera point "
                  "x y'), found %s", k + 1, found(sc, tb, sizeof tb));
    cam[k] = (int)idx[0];
    pt[k] = (int)idx[1];
    xy[2 * (size_t)k] = v[0];
    xy[2 * (size_t)k + 1] = v[1];
  }
  return 0;
}

/* The parameter blocks: 9 per camera, then 3 per point, into p. */
static int read_params(struct scan *sc, int m, int n, double *p, size_t cap)
{
  static const char *cname[9] = {"w0", "w1", "w2", "t0", "t1",
                                 "t2", "f",  "k1", "k2"};
  static const char *pname[3] = {"X", "Y", "Z"};
  char tb[64], what[96];
  size_t total = 9 * (size_t)m + 3 * (size_t)n, k;

  for (k = 0; k < total; ++k) {
    int rc;
    skip_space(sc);
    if (k >= cap && *sc->s != '\0') /* cannot be: see sba_bal_read() */
      return sbai_textfile_fail(sc->err, sc->errsz, sc->path, sc->line,
                  "expected the end of the file, found more data than it "
                  "can hold");
    rc = scan_double(sc, &p[k]);
    if (rc == 0)
      continue;
    if (k < 9 * (size_t)m)
      snprintf(what, sizeof what,
               "parameter %d of 9 (%s) of camera %d (cameras 0..%d)",
               (int)(k % 9) + 1, cname[k % 9], (int)(k / 9), m - 1);
    else
      snprintf(what, sizeof what, "coordinate %s of point %d (points 0..%d)",
               pname[(k - 9 * (size_t)m) % 3],
               (int)((k - 9 * (size_t)m) / 3), n - 1);
    return sbai_textfile_fail(sc->err, sc->errsz, sc->path, sc->line,
                "expected %s%s, found %s%s",
                rc == -2 ? "a finite number for " : "", what,
                found(sc, tb, sizeof tb),
                *sc->s == '\0' ? " (truncated parameter blocks?)" : "");
  }
  skip_space(sc);
  if (*sc->s != '\0')
    return sbai_textfile_fail(sc->err, sc->errsz, sc->path, sc->line,
                "expected the end of the file after the last point (%d), "
                "found %s (more data than the header's counts?)",
                n - 1, found(sc, tb, sizeof tb));
  return 0;
}

/* sba's order: stable counting sort by camera, then by point.  Fills
 * rowptr, colidx, x, fileidx of bp; fails on a repeated pair. */
static int reorder(struct scan *sc, struct sba_bal_problem *bp, const int *cam,
                   const int *pt, const double *xy, const int *line)
{
  int m = bp->m, n = bp->n, nvis = bp->nvis, f, k, i;
  int *next = malloc(sizeof(int) * ((size_t)(m > n ? m : n) + 1));
  int *bycam = malloc(sizeof(int) * (size_t)nvis);
  int *perm = malloc(sizeof(int) * (size_t)nvis);
  int *rowptr = bp->rowptr;

  if (next == NULL || bycam == NULL || perm == NULL) {
    free(next);
    free(bycam);
    free(perm);
    return sbai_textfile_fail(sc->err, sc->errsz, sc->path, 0, "out of memory");
  }
  /* by camera: next[j] = where the next observation of camera j goes */
  memset(next, 0, sizeof(int) * ((size_t)m + 1));
  for (f = 0; f < nvis; ++f)
    ++next[cam[f] + 1];
  for (k = 0; k < m; ++k)
    next[k + 1] += next[k];
  for (f = 0; f < nvis; ++f)
    bycam[next[cam[f]]++] = f;
  /* then by point, taking them in camera order */
  memset(rowptr, 0, sizeof(int) * ((size_t)n + 1));
  for (f = 0; f < nvis; ++f)
    ++rowptr[pt[f] + 1];
  for (i = 0; i < n; ++i)
    rowptr[i + 1] += rowptr[i];
  memcpy(next, rowptr, sizeof(int) * (size_t)n);
  for (k = 0; k < nvis; ++k) {
    f = bycam[k];
    perm[next[pt[f]]++] = f;
  }
  free(next);
  free(bycam);

  for (i = 0; i < n; ++i) {
    for (k = rowptr[i]; k < rowptr[i + 1]; ++k) {
      f = perm[k];
      if (k > rowptr[i] && cam[f] == bp->colidx[k - 1]) {
        int f0 = perm[k - 1]; /* earlier in the file: the sorts are stable */
        int ln = line[f], ln0 = line[f0];
        free(perm);
        return sbai_textfile_fail(sc->err, sc->errsz, sc->path, ln,
                    "expected each (camera, point) pair once, found camera "
                    "%d point %d again (observation %d; first as observation "
                    "%d on line %d)", cam[f], i, f + 1, f0 + 1, ln0);
      }
      bp->colidx[k] = cam[f];
      bp->x[2 * (size_t)k] = xy[2 * (size_t)f];
      bp->x[2 * (size_t)k + 1] = xy[2 * (size_t)f + 1];
      bp->fileidx[f] = k;
    }
  }
  free(perm);
  return 0;
}

static size_t min_size(size_t a, size_t b)
{
  return a < b ? a : b;
}

int sba_bal_read(const char *path, int flags, struct sba_bal_problem *bp, char *err,
             size_t errsz)
{
  struct scan sc;
  long cnt[3];
  int m, n, nobs, rc = -1;
  int *cam = NULL, *pt = NULL, *line = NULL;
  double *xy = NULL;
  size_t cap, rem, total;

  if (bp == NULL)
    return sbai_textfile_fail(err, errsz, path ? path : "(null)", 0,
                "no problem structure given");
  memset(bp, 0, sizeof *bp);
  if (read_whole(&sc, path, err, errsz) != 0)
    return -1;
  if (read_header(&sc, cnt) != 0)
    goto done;
  m = (int)cnt[0];
  n = (int)cnt[1];
  nobs = (int)cnt[2];

  /* An observation line takes at least 8 bytes with its newline, a number
   * of a parameter block 2 with its separator: k of them need at least
   * 8k-1 (2k-1) bytes, so no array needs more room than the rest of the
   * file could fill; a header promising more fails at the end of the file,
   * where the data runs out, before the arrays are full. */
  rem = (size_t)(sc.end - sc.s);
  cap = min_size((size_t)nobs, (rem + 1) / 8 + 1);
  cam = malloc(sizeof(int) * cap);
  pt = malloc(sizeof(int) * cap);
  line = malloc(sizeof(int) * cap);
  xy = malloc(2 * sizeof(double) * cap);
  if (!cam || !pt || !line || !xy) {
    sbai_textfile_fail(err, errsz, path, 0, "out of memory for %d observations", nobs);
    goto done;
  }
  if (read_observations(&sc, m, n, nobs, cap, cam, pt, xy, line) != 0)
    goto done;
  /* the parameters before anything of size m or n: only once they are
   * read are m and n known to be bounded by the file's size */
  total = 9 * (size_t)m + 3 * (size_t)n;
  rem = (size_t)(sc.end - sc.s);
  cap = min_size(total, (rem + 1) / 2 + 1);
  bp->p = malloc(sizeof(double) * cap);
  if (bp->p == NULL) {
    sbai_textfile_fail(err, errsz, path, 0, "out of memory for %lu parameters",
         (unsigned long)total);
    goto done;
  }
  if (read_params(&sc, m, n, bp->p, cap) != 0)
    goto done;
  bp->cams = bp->p;
  bp->pts = bp->p + 9 * (size_t)m;

  bp->m = m;
  bp->n = n;
  bp->nvis = nobs;
  bp->rowptr = malloc(sizeof(int) * ((size_t)n + 1));
  bp->colidx = malloc(sizeof(int) * (size_t)nobs);
  bp->fileidx = malloc(sizeof(int) * (size_t)nobs);
  bp->x = malloc(2 * sizeof(double) * (size_t)nobs);
  if (!bp->rowptr || !bp->colidx || !bp->fileidx || !bp->x) {
    sbai_textfile_fail(err, errsz, path, 0, "out of memory for %d observations", nobs);
    goto done;
  }
  if (reorder(&sc, bp, cam, pt, xy, line) != 0)
    goto done;

  if (!(flags & SBA_BAL_NO_VMASK)) {
    int i, k;
    if ((size_t)n > SIZE_MAX / (size_t)m) {
      sbai_textfile_fail(err, errsz, path, 0, "the %d x %d visibility mask is too large "
           "(read with SBA_BAL_NO_VMASK)", n, m);
      goto done;
    }
    bp->vmask = calloc((size_t)n * (size_t)m, 1);
    if (bp->vmask == NULL) {
      sbai_textfile_fail(err, errsz, path, 0, "out of memory for the %d x %d visibility "
           "mask (read with SBA_BAL_NO_VMASK)", n, m);
      goto done;
    }
    for (i = 0; i < n; ++i)
      for (k = bp->rowptr[i]; k < bp->rowptr[i + 1]; ++k)
        bp->vmask[(size_t)i * (size_t)m + (size_t)bp->colidx[k]] = 1;
  }
  rc = 0;

done:
  free(cam);
  free(pt);
  free(line);
  free(xy);
  free(sc.buf);
  if (rc != 0)
    sba_bal_free(bp);
  return rc;
}

/* ------------------------------------------------------------------------ */
/* Writing */

int sba_bal_write(const char *path, const struct sba_bal_problem *bp, const double *p,
              int prec, char *err, size_t errsz)
{
  FILE *f;
  int *ptof = NULL; /* point of each sba index */
  size_t total, k;
  int i, q, bad = 0;
  char b1[40], b2[40];

  if (path == NULL)
    return sbai_textfile_fail(err, errsz, "(null)", 0, "no file name given");
  if (bp == NULL || bp->m <= 0 || bp->n <= 0 || bp->nvis <= 0 ||
      bp->x == NULL || bp->rowptr == NULL || bp->colidx == NULL ||
      bp->fileidx == NULL || (p == NULL && bp->p == NULL))
    return sbai_textfile_fail(err, errsz, path, 0, "nothing to write (empty problem)");
  if (p == NULL)
    p = bp->p;
  total = 9 * (size_t)bp->m + 3 * (size_t)bp->n;
  for (k = 0; k < total; ++k)
    if (!isfinite(p[k]))
      return sbai_textfile_fail(err, errsz, path, 0,
                  "refusing to write the non-finite parameter %lu (%s %d)",
                  (unsigned long)k, k < 9 * (size_t)bp->m ? "camera" : "point",
                  k < 9 * (size_t)bp->m ? (int)(k / 9)
                                        : (int)((k - 9 * (size_t)bp->m) / 3));
  for (k = 0; k < 2 * (size_t)bp->nvis; ++k)
    if (!isfinite(bp->x[k]))
      return sbai_textfile_fail(err, errsz, path, 0,
                  "refusing to write the non-finite observation %lu",
                  (unsigned long)(k / 2));
  ptof = malloc(sizeof(int) * (size_t)bp->nvis);
  if (ptof == NULL)
    return sbai_textfile_fail(err, errsz, path, 0, "out of memory");
  for (i = 0; i < bp->n; ++i)
    for (q = bp->rowptr[i]; q < bp->rowptr[i + 1]; ++q)
      ptof[q] = i;

  f = fopen(path, "w");
  if (f == NULL) {
    free(ptof);
    return sbai_textfile_fail(err, errsz, path, 0, "cannot open for writing: %s",
                strerror(errno));
  }
  if (fprintf(f, "%d %d %d\n", bp->m, bp->n, bp->nvis) < 0)
    bad = 1;
  for (q = 0; q < bp->nvis && !bad; ++q) {
    int s = bp->fileidx[q];
    sbai_textfile_format_num(b1, sizeof b1, bp->x[2 * (size_t)s], prec);
    sbai_textfile_format_num(b2, sizeof b2, bp->x[2 * (size_t)s + 1], prec);
    if (fprintf(f, "%d %d %s %s\n", bp->colidx[s], ptof[s], b1, b2) < 0)
      bad = 1;
  }
  for (k = 0; k < total && !bad; ++k) {
    sbai_textfile_format_num(b1, sizeof b1, p[k], prec);
    if (fputs(b1, f) < 0 || fputc('\n', f) == EOF)
      bad = 1;
  }
  free(ptof);
  if (ferror(f))
    bad = 1;
  if (fclose(f) != 0)
    bad = 1;
  if (bad)
    return sbai_textfile_fail(err, errsz, path, 0, "write error: %s", strerror(errno));
  return 0;
}
