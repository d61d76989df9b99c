/*
 * text_file.h: what the demo's file readers (euc_io.c, bal_io.c) share:
 * a whole text file read into memory, and error messages of the form
 * "FILE:LINE: what was expected, what was found".
 *
 * Copyright (c) 2026 The sba developers.  BSD-2-Clause, see LICENSE.
 */
#ifndef TEXT_FILE_H
#define TEXT_FILE_H

#include <stddef.h>

/* Formats "path:line: message" (or "path: message" for line <= 0) into
 * err (errsz bytes, always NUL-terminated; err may be NULL).  Returns -1,
 * so that readers can write `return sbai_textfile_fail(...)`. */
int sbai_textfile_fail(char *err, size_t errsz, const char *path, int line,
                  const char *fmt, ...)
#if defined(__GNUC__)
    __attribute__((format(printf, 5, 6)))
#endif
    ;

/* Reads the whole file into *buf (malloc'ed, NUL-terminated, *len bytes
 * before the NUL; first allocation of initial bytes, doubled as needed).
 * Refuses a file holding a NUL byte.  0, or -1 with err filled and *buf
 * NULL. */
int sbai_textfile_read(const char *path, size_t initial, char **buf, size_t *len,
                  char *err, size_t errsz);

/* strtod for the readers: a plain decimal (optional sign, digits with an
 * optional point, optional exponent) of at most 19 significant digits and
 * a value m 10^e with m <= 2^53, |e| <= 22, followed by white space or the
 * end of the string, is converted by one correctly rounded product or
 * quotient of two exact doubles (Clinger's fast path), which is strtod's
 * correctly rounded result; anything else is handed to strtod itself.  So
 * the value and *end are always strtod's (in the C locale). */
double sbai_textfile_strtod(const char *s, char **end);

/* v with prec significant digits, or (prec <= 0) the fewest of 15..17
 * that read back exactly, into buf (the writers' numbers) */
void sbai_textfile_format_num(char *buf, size_t sz, double v, int prec);

#endif /* TEXT_FILE_H */
