/*
 * test_report.c: sba_report() writes a result as text like snprintf does
 * (the whole length returned, at most size bytes written, always
 * terminated), and the text carries the result's figures: a made-up
 * result, each figure looked for as printf prints it.
 *
 * Copyright (c) 2026 The sba developers.  BSD-2-Clause, see LICENSE.
 */
#include <stdio.h>
#include <string.h>

#include "check.h"
#include "sba_ext.h"

static int has(const char *text, const char *what)
{
  return strstr(text, what) != NULL;
}

int main(void)
{
  struct sba_result r;
  char big[8192], small[16];
  size_t n, nb, k;
  int full;

  memset(&r, 0, sizeof r);
  r.cameras = 54, r.points = 5207, r.measurements = 24609;
  r.parameters = 15945, r.iterations = 19, r.accepted = 19, r.rejected = 9;
  r.info[7] = 28, r.info[8] = 19, r.info[9] = 28;
  r.initial_error = 52837.6, r.final_error = 4342.8;
  r.initial_sqerror = 60000.5, r.final_sqerror = 5000.25; /* robust */
  r.stop_reason = SBA_STOP_SMALL_DP, r.linear_solver = SBA_SOLVER_PCG;
  r.cg_iterations = 1234, r.threads = 2;
  r.time_total = 1.5, r.time_func = 0.25, r.time_jac = 0.125;
  r.time_normal = 0.0625, r.time_solve = 0.5;

  for (full = 0; full <= 1; ++full) {
    n = sba_report(&r, full, big, sizeof big);
    CHECK(n > 0 && n < sizeof big && strlen(big) == n && big[n - 1] == '\n',
          "full %d: length %zu, strlen %zu", full, n, strlen(big));
    CHECK(sba_report(&r, full, NULL, 0) == n, "full %d: NULL buffer", full);
    /* every truncation: the same length returned, terminated, a prefix */
    for (k = 1; k <= sizeof small; ++k) {
      memset(small, 'x', sizeof small);
      nb = sba_report(&r, full, small, k);
      CHECK(nb == n && strlen(small) == k - 1 &&
                strncmp(small, big, k - 1) == 0,
            "full %d: truncated to %zu bytes", full, k);
    }
    CHECK(has(big, "54") && has(big, "5207") && has(big, "24609") &&
              has(big, sba_stop_text(SBA_STOP_SMALL_DP)) &&
              has(big, "52837.6") && has(big, "4342.8") && has(big, "1.500"),
          "full %d: a figure is missing:\n%s", full, big);
    if (full) {
      CHECK(has(big, "15945") && has(big, "1234") && has(big, "0.250") &&
                has(big, "0.125") && has(big, "0.062") && has(big, "0.500") &&
                has(big, "0.562") /* other: 1.5 - 0.9375 */ &&
                has(big, "60000.5") && has(big, "5000.25") &&
                has(big, "2.14708") /* 52837.6 / 24609 */ &&
                has(big, "0.176472") && has(big, "conjugate gradients"),
            "full report: a figure is missing:\n%s", big);
    }
  }
  r.linear_solver = SBA_SOLVER_SPARSE;
  r.initial_sqerror = r.initial_error, r.final_sqerror = r.final_error;
  sba_report(&r, 1, big, sizeof big);
  CHECK(!has(big, "CG iterations") && !has(big, "Squared error") &&
            has(big, "envelope Cholesky"),
        "no CG or squared-error rows without PCG or a robust cost:\n%s", big);
  CHECK(sba_report(NULL, 1, big, sizeof big) == 0 && big[0] == '\0',
        "NULL result");
  if (nfail) return 1;
  printf("test_report: all %d checks passed\n", nchecks);
  return 0;
}
