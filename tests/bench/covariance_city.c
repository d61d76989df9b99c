/*
 * covariance_city.c: the camera blocks of the covariance of a BAL problem
 * (typically data/gen_city's Venice-size one) by sba_covariance(), timed,
 * with the peak memory of the process (tests/bench/covariance.sh).
 *
 *   covariance_city FILE [--points] [--method dense|sparse]
 *
 * Every camera block (and with --points every point block), the gauge the
 * similarity's 7 generators (demo/similarity_gauge.h), no quality control;
 * at the parameters of the file.
 *
 * Copyright (c) 2026 The sba developers.  BSD-2-Clause, see LICENSE.
 */
#define _POSIX_C_SOURCE 200809L
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/resource.h>
#include <time.h>

#include "sba_bal_camera.h"
#include "sba_bal_io.h"
#include "sba_covariance.h"
#include "sba_similarity_gauge.h"

static double cpu(void)
{
  struct rusage r;
  memset(&r, 0, sizeof r);
  getrusage(RUSAGE_SELF, &r);
  return (double)r.ru_utime.tv_sec + 1e-6 * (double)r.ru_utime.tv_usec +
         (double)r.ru_stime.tv_sec + 1e-6 * (double)r.ru_stime.tv_usec;
}

static double now(void)
{
  struct timespec ts;
  clock_gettime(CLOCK_MONOTONIC, &ts);
  return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

int main(int argc, char **argv)
{
  struct sba_bal_problem bp;
  struct sba_bal_globs g;
  struct sba_problem pr;
  struct sba_options o;
  struct sba_cov_options co;
  struct sba_covariance cov;
  struct rusage ru;
  char err[512];
  double *N, t0, t1, c0, c1, cread;
  int a, points = 0, method = SBA_COV_AUTO;
  if (argc < 2) {
    fprintf(stderr, "usage: covariance_city FILE [--points] "
                    "[--method dense|sparse]\n");
    return 1;
  }
  for (a = 2; a < argc; ++a) {
    if (!strcmp(argv[a], "--points")) points = 1;
    else if (!strcmp(argv[a], "--method") && a + 1 < argc)
      method = !strcmp(argv[++a], "dense") ? SBA_COV_DENSE : SBA_COV_SPARSE;
    else {
      fprintf(stderr, "covariance_city: unknown option '%s'\n", argv[a]);
      return 1;
    }
  }
  t0 = now();
  c0 = cpu();
  if (sba_bal_read(argv[1], SBA_BAL_NO_VMASK, &bp, err, sizeof err) != 0) {
    fprintf(stderr, "covariance_city: %s\n", err);
    return 1;
  }
  if (sba_bal_globs_init(&g, bp.m) != 0) return 1;
  t1 = now();
  cread = cpu() - c0;
  printf("read %d cameras, %d points, %d observations in %.2f s (CPU "
         "%.2f s)\n", bp.m, bp.n, bp.nvis, t1 - t0, cread);
  N = malloc(SBA_SIMILARITY_DOF * sizeof(double) *
             ((size_t)bp.m * SBA_BAL_CNP + (size_t)bp.n * SBA_BAL_PNP));
  if (!N) return 1;
  sba_bal_similarity_gauge(bp.p, bp.m, bp.n, N);
  memset(&pr, 0, sizeof pr);
  pr.n = bp.n, pr.m = bp.m, pr.cnp = SBA_BAL_CNP, pr.pnp = SBA_BAL_PNP;
  pr.mnp = SBA_BAL_MNP;
  pr.obs_ptr = bp.rowptr, pr.obs_cam = bp.colidx, pr.x = bp.x;
  pr.func = sba_bal_func, pr.fjac = sba_bal_fjac, pr.adata = &g;
  sba_options_default(&o);
  o.verbose = getenv("SBA_COV_VERBOSE") ? 2 : 0; /* the phases' times */
  sba_cov_options_default(&co);
  co.points = points ? SBA_COV_ALL : SBA_COV_NONE;
  co.outlier_level = 0.0;
  co.gauge = SBA_GAUGE_NULLSPACE;
  co.nullspace = N;
  co.nullity = SBA_SIMILARITY_DOF;
  co.method = method;
  t0 = now();
  c0 = cpu();
  if (sba_covariance(&pr, bp.p, &o, &co, &cov) != 0) return 1;
  t1 = now();
  c1 = cpu();
  memset(&ru, 0, sizeof ru);
  getrusage(RUSAGE_SELF, &ru);
  printf("covariance: %d camera blocks%s, %s inverse, %.3f s (library "
         "%.3f s, CPU %.3f s), factor and inverse %.1f MiB, peak memory "
         "%ld KiB, nullity %d, largest variance inflation %.3g\n",
         cov.ncameras, points ? " and point blocks" : "",
         cov.method == SBA_COV_SPARSE ? "selected" : "dense", t1 - t0,
         cov.time, c1 - c0, (double)cov.bytes / 1048576.0, ru.ru_maxrss, cov.nullity,
         cov.inflation);
  sba_covariance_free(&cov);
  free(N);
  sba_bal_globs_free(&g);
  sba_bal_free(&bp);
  return 0;
}
