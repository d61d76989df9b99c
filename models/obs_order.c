/*
 * obs_order.c: observations given in any order, as (camera, point) pairs,
 * to the point-major lists that sba_ext_levmar takes (sba_models.h).
 *
 * Two stable counting sorts, by camera then by point, so that within a
 * point the cameras increase; a pair given twice is then adjacent.
 * O(nobs + m + n) time.
 *
 * Copyright (c) 2026 The sba developers.  BSD-2-Clause, see LICENSE.
 */
#include <limits.h>
#include <stdarg.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "sba_models.h"

static int fail(char *err, size_t errsz, const char *fmt, ...)
{
  va_list ap;
  if (err && errsz > 0) {
    va_start(ap, fmt);
    vsnprintf(err, errsz, fmt, ap);
    va_end(ap);
  }
  return -1;
}

int sba_obs_order(int m, int n, long nobs, const int *cam, const int *pt,
                  int *obs_ptr, int *obs_cam, long *order, char *err,
                  size_t errsz)
{
  const size_t big = (size_t)(m > n ? m : n) + 1;
  size_t *next;
  long *bycam, k;
  int i;

  if (m < 1 || n < 1 || nobs < 1 || nobs > INT_MAX || !cam || !pt ||
      !obs_ptr || !obs_cam || !order)
    return fail(err, errsz, "observations: %d cameras, %d points, %ld "
                "observations (each at least 1, at most %d observations)",
                m, n, nobs, INT_MAX);
  for (k = 0; k < nobs; ++k) {
    if (cam[k] < 0 || cam[k] >= m)
      return fail(err, errsz, "observation %ld: camera %d out of range "
                  "0..%d", k, cam[k], m - 1);
    if (pt[k] < 0 || pt[k] >= n)
      return fail(err, errsz, "observation %ld: point %d out of range "
                  "0..%d", k, pt[k], n - 1);
  }
  next = malloc(big * sizeof *next);
  bycam = (size_t)nobs <= SIZE_MAX / sizeof *bycam
              ? malloc((size_t)nobs * sizeof *bycam)
              : NULL;
  if (!next || !bycam) {
    free(next);
    free(bycam);
    return fail(err, errsz, "out of memory for %ld observations", nobs);
  }
  memset(next, 0, ((size_t)m + 1) * sizeof *next);
  for (k = 0; k < nobs; ++k) ++next[cam[k] + 1];
  for (i = 0; i < m; ++i) next[i + 1] += next[i];
  for (k = 0; k < nobs; ++k) bycam[next[cam[k]]++] = k;

  memset(obs_ptr, 0, ((size_t)n + 1) * sizeof *obs_ptr);
  for (k = 0; k < nobs; ++k) ++obs_ptr[pt[k] + 1];
  for (i = 0; i < n; ++i) obs_ptr[i + 1] += obs_ptr[i];
  for (i = 0; i < n; ++i) next[i] = (size_t)obs_ptr[i];
  for (k = 0; k < nobs; ++k) {
    const long f = bycam[k];
    const size_t q = next[pt[f]]++;
    order[q] = f;
    obs_cam[q] = cam[f];
  }
  free(next);
  free(bycam);
  for (i = 0; i < n; ++i)
    for (k = obs_ptr[i] + 1; k < obs_ptr[i + 1]; ++k)
      if (obs_cam[k] == obs_cam[k - 1])
        return fail(err, errsz, "observations %ld and %ld: camera %d sees "
                    "point %d twice", order[k - 1], order[k], obs_cam[k], i);
  return 0;
}
