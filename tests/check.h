/*
 * check.h: the check macro of the single-file test programs (the library
 * tests on synthetic scenes have theirs in synth_scene.h).  A failed
 * check prints "FILE:LINE: check failed: COND: message" on stderr and is
 * counted in nfail; nchecks counts them all.
 *
 * Copyright (c) 2026 The sba developers.  BSD-2-Clause, see LICENSE.
 */
#ifndef SBA_TEST_CHECK_H
#define SBA_TEST_CHECK_H

#include <stdio.h>

static int nfail = 0, nchecks = 0;

#define CHECK(cond, ...)                                                      \
  do {                                                                        \
    ++nchecks;                                                                \
    if (!(cond)) {                                                            \
      ++nfail;                                                                \
      fprintf(stderr, "%s:%d: check failed: %s: ", __FILE__, __LINE__,       \
              #cond);                                                         \
      fprintf(stderr, __VA_ARGS__);                                           \
      fputc('\n', stderr);                                                    \
    }                                                                         \
  } while (0)

#endif /* SBA_TEST_CHECK_H */
