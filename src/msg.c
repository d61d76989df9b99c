/*
 * msg.c: the library's messages.  Every line the library writes goes
 * through sbai_error (why a call failed) or sbai_say (verbose progress):
 * to the caller's sba_options.message callback when there is one, else to
 * stderr and stdout as sba 1.6 does.  A message longer than the buffer is
 * cut, never overrun.
 *
 * Copyright (c) 2026 The sba developers.  BSD-2-Clause, see LICENSE.
 */
#include <stdarg.h>
#include <stdio.h>
#include <string.h>

#include "sba_internal.h"

#define MSG_MAX 1024

void sbai_log_init(struct sbai_log *lg, const char *who,
                   const struct sba_options *o)
{
  lg->who = who;
  lg->fn = o ? o->message : NULL;
  lg->data = o ? o->msgdata : NULL;
  lg->verbose = o ? o->verbose : 0;
}

static void emit(const struct sbai_log *lg, int level, const char *prefix,
                 const char *fmt, va_list ap)
{
  char buf[MSG_MAX];
  size_t len = 0;
  if (prefix) {
    int r = snprintf(buf, sizeof buf, "%s: ", prefix);
    len = r < 0 ? 0 : (size_t)r < sizeof buf ? (size_t)r : sizeof buf - 1;
  }
  if (vsnprintf(buf + len, sizeof buf - len, fmt, ap) < 0) buf[len] = '\0';
  if (lg && lg->fn) {
    lg->fn(level, buf, lg->data);
  } else {
    FILE *f = level == SBA_MSG_ERROR ? stderr : stdout;
    fputs(buf, f);
    fputc('\n', f);
  }
}

void sbai_error(const struct sbai_log *lg, const char *fmt, ...)
{
  va_list ap;
  va_start(ap, fmt);
  emit(lg, SBA_MSG_ERROR, lg && lg->who ? lg->who : "sba", fmt, ap);
  va_end(ap);
}

void sbai_say(const struct sbai_log *lg, int level, const char *fmt, ...)
{
  va_list ap;
  if (level < 1 || !lg || level > lg->verbose) return;
  va_start(ap, fmt);
  emit(lg, level, NULL, fmt, ap);
  va_end(ap);
}

static const char *const stop_texts[] = {
    "unknown stop reason",
    "small gradient: ||J^T e||_inf <= eps1",
    "small step: ||dp|| <= eps2 ||p||",
    "itmax iterations reached",
    "small reduction of the cost: below eps4 or its rounding noise",
    "small error: ||e|| <= eps3",
    "no step lowers the error: the damping cannot grow further",
    "a prediction or Jacobian entry is not finite",
    "stopped by the iteration callback",
    "stagnation: cost down by less than stall_tol in stall_window steps",
    "stagnation along the null space of J: large steps, no gain (gauge)"};

SBA_PUBLIC const char *sba_stop_text(int r)
{
  if (r < 1 || r >= (int)(sizeof stop_texts / sizeof stop_texts[0]))
    r = 0;
  return stop_texts[r];
}
