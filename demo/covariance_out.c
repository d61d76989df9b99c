/*
 * covariance_out.c: eucsbademo's --covariance and --outliers files
 * (covariance_out.h).
 *
 * Copyright (c) 2026 The sba developers.  BSD-2-Clause, see LICENSE.
 */
#include <errno.h>
#include <stdio.h>
#include <string.h>

#include "covariance_out.h"

static int write_blocks(FILE *f, const struct sba_covariance *cov,
                        const char *cam_fixed, const int *group)
{
  const int c2 = cov->cnp * cov->cnp, p2 = cov->pnp * cov->pnp;
  int k, t, bad = 0;
  for (k = 0; k < cov->ncameras; ++k) {
    const int j = cov->camera[k];
    if (cam_fixed && cam_fixed[j]) continue;
    bad |= fprintf(f, "c %d", j) < 0;
    for (t = 0; t < c2; ++t)
      bad |= fprintf(f, " %.10e", cov->camera_block[(size_t)k * c2 + t]) < 0;
    bad |= fputc('\n', f) == EOF;
  }
  for (k = 0; k < cov->npoints; ++k) {
    bad |= fprintf(f, "p %d", cov->point[k]) < 0;
    for (t = 0; t < p2; ++t)
      bad |= fprintf(f, " %.10e", cov->point_block[(size_t)k * p2 + t]) < 0;
    bad |= fputc('\n', f) == EOF;
  }
  for (k = 0; k < cov->nshared; ++k) { /* shared blocks */
    const int g2 = cov->gnp * cov->gnp;
    bad |= fprintf(f, "s %d", cov->shared[k]) < 0;
    for (t = 0; t < g2; ++t)
      bad |= fprintf(f, " %.10e", cov->shared_block[(size_t)k * g2 + t]) < 0;
    bad |= fputc('\n', f) == EOF;
  }
  for (k = 0; cov->nshared && k < cov->ncameras; ++k) { /* and cameras' */
    const int j = cov->camera[k], cg = cov->cnp * cov->gnp;
    if ((cam_fixed && cam_fixed[j]) || !group || group[j] < 0) continue;
    bad |= fprintf(f, "x %d %d", j, group[j]) < 0;
    for (t = 0; t < cg; ++t)
      bad |= fprintf(f, " %.10e", cov->camera_shared[(size_t)k * cg + t]) < 0;
    bad |= fputc('\n', f) == EOF;
  }
  return bad;
}

static int write_outliers(FILE *f, const struct sba_problem *pr,
                          const struct sba_covariance *cov)
{
  int i, k, kk = 0, bad = 0;
  for (i = 0; i < pr->n; ++i) {
    const int lo = pr->obs_ptr ? pr->obs_ptr[i] : 0;
    const int hi = pr->obs_ptr ? pr->obs_ptr[i + 1] : pr->m;
    for (k = lo; k < hi; ++k) {
      const int j = pr->obs_ptr ? pr->obs_cam[k] : k;
      if (!pr->obs_ptr && !pr->vmask[(size_t)i * pr->m + j]) continue;
      if (cov->outlier[kk])
        bad |= fprintf(f, "%d %d %.6g\n", i, j, cov->statistic[kk]) < 0;
      ++kk;
    }
  }
  return bad;
}

static int to_file(const char *prog, const char *path, const char *what,
                   int blocks, const struct sba_problem *pr,
                   const struct sba_covariance *cov, const char *cam_fixed)
{
  FILE *f = fopen(path, "w");
  int bad;
  if (!f) {
    fprintf(stderr, "%s: %s %s: %s\n", prog, what, path, strerror(errno));
    return 1;
  }
  bad = blocks ? write_blocks(f, cov, cam_fixed, pr->ng ? pr->cam_group : NULL)
               : write_outliers(f, pr, cov);
  if (fclose(f) != 0 || bad) {
    fprintf(stderr, "%s: %s %s: write error\n", prog, what, path);
    return 1;
  }
  return 0;
}

int covariance_write(const char *prog, const struct sba_problem *pr,
                     const double *p, const struct sba_options *so,
                     const double *N, int nullity, int variance_factor,
                     const char *covfile, const char *outfile)
{
  struct sba_cov_options co;
  struct sba_covariance cov;
  char text[1024];
  int status = 0;
  sba_cov_options_default(&co);
  co.points = covfile ? SBA_COV_ALL : SBA_COV_NONE;
  co.variance_factor = variance_factor;
  if (N) {
    co.gauge = SBA_GAUGE_NULLSPACE;
    co.nullspace = N;
    co.nullity = nullity;
  }
  if (sba_covariance(pr, p, so, &co, &cov) != 0) {
    fprintf(stderr, "%s: the covariance failed\n", prog);
    return 1;
  }
  sba_covariance_report(&cov, text, sizeof text);
  fputs(text, stdout);
  if (covfile)
    status |= to_file(prog, covfile, "--covariance", 1, pr, &cov,
                      so->cam_fixed);
  if (outfile)
    status |= to_file(prog, outfile, "--outliers", 0, pr, &cov, NULL);
  sba_covariance_free(&cov);
  return status;
}
