/*
 * fuzz_bal.c: libFuzzer harness of the BAL reader (include/sba_bal_io.h).
 *
 * The input is the file's content; an odd-sized input is read with
 * SBA_BAL_NO_VMASK.  Besides not crashing, leaking or tripping the sanitizers,
 * the reader must keep the promises of sba_bal_io.h, or the harness aborts:
 * on failure -1, a NUL-terminated message that fits err and an empty
 * problem; on success consistent counts, finite numbers, observations in
 * sba's order (point-major, cameras strictly increasing, as vmask says),
 * fileidx a permutation, and a round trip through sba_bal_write() (all digits)
 * that reads back the same problem.
 *
 * Copyright (c) 2026 The sba developers.  BSD-2-Clause, see LICENSE.
 */
#include "fuzz_common.h"

#include <math.h>

#include "sba_bal_io.h"

static void die(const char *what) { fuzz_die("fuzz_bal", what); }

static int all_finite(const double *v, size_t n)
{
  size_t q;
  for (q = 0; q < n; ++q)
    if (!isfinite(v[q])) return 0;
  return 1;
}

static int is_empty(const struct sba_bal_problem *bp)
{
  return bp->m == 0 && bp->n == 0 && bp->nvis == 0 && bp->p == NULL &&
         bp->cams == NULL && bp->pts == NULL && bp->x == NULL &&
         bp->vmask == NULL && bp->rowptr == NULL && bp->colidx == NULL &&
         bp->fileidx == NULL;
}

static void check_problem(const struct sba_bal_problem *bp, int flags)
{
  const size_t np = (size_t)SBA_BAL_CAM_PARAMS * bp->m + (size_t)SBA_BAL_PT_PARAMS * bp->n;
  char *seen;
  int i, k;
  if (bp->m < 1 || bp->n < 1 || bp->nvis < 1) die("bad counts after a success");
  if (bp->cams != bp->p || bp->pts != bp->p + (size_t)SBA_BAL_CAM_PARAMS * bp->m)
    die("cams/pts do not point into p");
  if (!all_finite(bp->p, np) || !all_finite(bp->x, 2 * (size_t)bp->nvis))
    die("non-finite number after a success");
  if ((flags & SBA_BAL_NO_VMASK) ? bp->vmask != NULL : bp->vmask == NULL)
    die("vmask present/absent against the flags");
  if (bp->rowptr[0] != 0 || bp->rowptr[bp->n] != bp->nvis) die("rowptr ends");
  for (i = 0; i < bp->n; ++i) {
    if (bp->rowptr[i + 1] < bp->rowptr[i]) die("rowptr decreasing");
    for (k = bp->rowptr[i]; k < bp->rowptr[i + 1]; ++k) {
      if (bp->colidx[k] < 0 || bp->colidx[k] >= bp->m) die("colidx out of range");
      if (k > bp->rowptr[i] && bp->colidx[k] <= bp->colidx[k - 1])
        die("cameras not strictly increasing within a point");
      if (bp->vmask && !bp->vmask[(size_t)i * bp->m + bp->colidx[k]])
        die("vmask misses an observation");
    }
  }
  if (bp->vmask) {
    size_t q, cnt = 0;
    for (q = 0; q < (size_t)bp->n * bp->m; ++q) cnt += bp->vmask[q] != 0;
    if (cnt != (size_t)bp->nvis) die("vmask and nvis disagree");
  }
  seen = calloc((size_t)bp->nvis, 1);
  if (!seen) die("out of memory");
  for (k = 0; k < bp->nvis; ++k) {
    int f = bp->fileidx[k];
    if (f < 0 || f >= bp->nvis || seen[f]) die("fileidx not a permutation");
    seen[f] = 1;
  }
  free(seen);
}


int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size);

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
  const char *path;
  const int flags = (size & 1) ? SBA_BAL_NO_VMASK : 0;
  struct sba_bal_problem bp, bp2;
  char err[256];
  size_t errsz = size % 7 == 3 ? 1 + size % 11 : sizeof err, len;
  int rc;

  path = fuzz_file_path(data, size);

  memset(err, 'X', sizeof err);
  memset(&bp, 0x5a, sizeof bp);
  rc = sba_bal_read(path, flags, &bp, err, errsz);
  if (rc == -1) {
    len = strnlen(err, errsz);
    if (len >= errsz) die("error message not NUL-terminated within errsz");
    if (len == 0 && errsz > 1) die("failure without a message");
    if (!is_empty(&bp)) die("problem not empty after a failure");
  } else if (rc == 0) {
    const size_t np =
        (size_t)SBA_BAL_CAM_PARAMS * bp.m + (size_t)SBA_BAL_PT_PARAMS * bp.n;
    check_problem(&bp, flags);
    if (sba_bal_write(fuzz_out_path(), &bp, NULL, 0, err, sizeof err) != 0)
      die("the writer refused what the reader gave");
    if (sba_bal_read(fuzz_out_file.path, flags, &bp2, err, sizeof err) != 0)
      die("the written file does not read back");
    if (bp2.m != bp.m || bp2.n != bp.n || bp2.nvis != bp.nvis ||
        memcmp(bp2.p, bp.p, np * sizeof(double)) != 0 ||
        memcmp(bp2.x, bp.x, 2 * (size_t)bp.nvis * sizeof(double)) != 0 ||
        memcmp(bp2.rowptr, bp.rowptr, ((size_t)bp.n + 1) * sizeof(int)) != 0 ||
        memcmp(bp2.colidx, bp.colidx, (size_t)bp.nvis * sizeof(int)) != 0 ||
        memcmp(bp2.fileidx, bp.fileidx, (size_t)bp.nvis * sizeof(int)) != 0)
      die("round trip changed the problem");
    sba_bal_free(&bp2);
  } else {
    die("return value not 0 or -1");
  }
  sba_bal_free(&bp);
  if (!is_empty(&bp)) die("sba_bal_free did not zero the problem");
  return 0;
}
