/*
 * text_file.c: whole-file reading and error messages for the demo's
 * readers (text_file.h).
 *
 * Copyright (c) 2026 The sba developers.  BSD-2-Clause, see LICENSE.
 */
#include "text_file.h"

#include <errno.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

int sbai_textfile_fail(char *err, size_t errsz, const char *path, int line,
                  const char *fmt, ...)
{
  va_list ap;
  int k;

  if (err == NULL || errsz == 0)
    return -1;
  if (line > 0)
    k = snprintf(err, errsz, "%s:%d: ", path, line);
  else
    k = snprintf(err, errsz, "%s: ", path);
  if (k < 0)
    k = 0;
  if ((size_t)k < errsz) {
    va_start(ap, fmt);
    vsnprintf(err + k, errsz - (size_t)k, fmt, ap);
    va_end(ap);
  }
  err[errsz - 1] = '\0';
  return -1;
}

int sbai_textfile_read(const char *path, size_t initial, char **bufp, size_t *lenp,
                  char *err, size_t errsz)
{
  FILE *f;
  char *buf = NULL, *nb;
  size_t len = 0, cap = 0, got;
  int e;

  *bufp = NULL;
  *lenp = 0;
  if (path == NULL)
    return sbai_textfile_fail(err, errsz, "(null)", 0, "no file name given");
  f = fopen(path, "rb");
  if (f == NULL)
    return sbai_textfile_fail(err, errsz, path, 0, "cannot open: %s",
                         strerror(errno));
  for (;;) {
    if (cap - len < 2) {
      size_t ncap = cap ? 2 * cap : (initial > 2 ? initial : 2);
      if (ncap < cap) {
        free(buf);
        fclose(f);
        return sbai_textfile_fail(err, errsz, path, 0, "file too large");
      }
      nb = realloc(buf, ncap);
      if (nb == NULL) {
        free(buf);
        fclose(f);
        return sbai_textfile_fail(err, errsz, path, 0,
                             "out of memory reading the file");
      }
      buf = nb;
      cap = ncap;
    }
    got = fread(buf + len, 1, cap - len - 1, f);
    { /* binary data is refused at its first NUL, not after the whole file
         (a device such as /dev/zero never ends) */
      const char *z = memchr(buf + len, '\0', got);
      if (z != NULL) {
        int line = 1;
        const char *c;
        for (c = buf; c < z; ++c)
          line += *c == '\n';
        free(buf);
        fclose(f);
        return sbai_textfile_fail(err, errsz, path, line,
                             "expected a text file, found a NUL byte "
                             "(binary data?)");
      }
    }
    len += got;
    if (got == 0)
      break;
  }
  e = ferror(f);
  fclose(f);
  if (e) {
    free(buf);
    return sbai_textfile_fail(err, errsz, path, 0, "read error");
  }
  buf[len] = '\0';
  *bufp = buf;
  *lenp = len;
  return 0;
}

double sbai_textfile_strtod(const char *s, char **end)
{
  static const double p10[23] = {1e0,  1e1,  1e2,  1e3,  1e4,  1e5,
                                 1e6,  1e7,  1e8,  1e9,  1e10, 1e11,
                                 1e12, 1e13, 1e14, 1e15, 1e16, 1e17,
                                 1e18, 1e19, 1e20, 1e21, 1e22};
  const char *p = s;
  unsigned long long m = 0;
  int neg = 0, nd = 0, digits = 0, e10 = 0;
  double v;

  if (*p == '-' || *p == '+')
    neg = *p++ == '-';
  for (; *p >= '0' && *p <= '9'; ++p, ++digits)
    if (m || *p != '0') {
      if (++nd > 19)
        return strtod(s, end);
      m = 10 * m + (unsigned)(*p - '0');
    }
  if (*p == '.')
    for (++p; *p >= '0' && *p <= '9'; ++p, ++digits, --e10)
      if (m || *p != '0') {
        if (++nd > 19)
          return strtod(s, end);
        m = 10 * m + (unsigned)(*p - '0');
      }
  if (digits == 0)
    return strtod(s, end);
  if (*p == 'e' || *p == 'E') {
    int eneg = 0, x = 0;
    ++p;
    if (*p == '-' || *p == '+')
      eneg = *p++ == '-';
    if (*p < '0' || *p > '9')
      return strtod(s, end);
    for (; *p >= '0' && *p <= '9'; ++p)
      if ((x = 10 * x + (*p - '0')) > 1000)
        return strtod(s, end);
    e10 += eneg ? -x : x;
  }
  if (*p != '\0' && *p != ' ' && *p != '\t' && *p != '\n' && *p != '\r' &&
      *p != '\v' && *p != '\f')
    return strtod(s, end); /* more follows: strtod decides where it ends */
  if (m == 0)
    v = 0.0;
  else if (m > (1ULL << 53) || e10 < -22 || e10 > 22)
    return strtod(s, end);
  else
    v = e10 < 0 ? (double)m / p10[-e10] : (double)m * p10[e10];
  if (end)
    *end = (char *)p;
  return neg ? -v : v;
}

/* v with prec significant digits, or (prec <= 0) the fewest of 15..17 that
 * read back exactly. */
void sbai_textfile_format_num(char *buf, size_t sz, double v, int prec)
{
  int d;

  if (prec > 0) {
    snprintf(buf, sz, "%.*g", prec, v);
    return;
  }
  for (d = 15; d < 17; ++d) {
    snprintf(buf, sz, "%.*g", d, v);
    if (strtod(buf, NULL) == v)
      return;
  }
  snprintf(buf, sz, "%.17g", v);
}
