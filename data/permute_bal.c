/* SPDX-License-Identifier: BSD-2-Clause */
/*
 * permute_bal - renumbers the cameras of a BAL ("Bundle Adjustment in the
 * Large") problem by a seeded random permutation (data/README.md).
 *
 *   permute_bal [--identity] IN OUT [SEED]
 *
 * Reads IN with the demo's BAL reader (models/bal_io.c: any observation
 * order, every malformed line reported as FILE:LINE), draws a random
 * permutation of the cameras from SEED (default 1; own splitmix64
 * generator, so the output depends on the arguments only), and writes OUT:
 * the same header, the observations with camera c renamed new[c], sorted
 * as published BAL files are (by point, then camera), the camera blocks in
 * the new order (block new[c] is the old camera c's 9 numbers) and the
 * points unchanged.  Every number is written with the fewest digits that
 * read back exactly, so the problem is the same at the same parameters:
 * only the numbering of the cameras changes, and an adjustment reaches the
 * same optimum.  --identity keeps the numbering (the file rewritten the
 * same way, e.g. to compare with a permuted one in the same formatting).
 * A summary line goes to stderr.
 *
 * Exit: 0, 1 on bad arguments, bad input, or an output error.
 *
 * Copyright (c) 2026 The sba developers.  BSD-2-Clause, see LICENSE.
 */
#include <errno.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "sba_bal_io.h"

/* splitmix64 (Steele, Lea, Flood 2014) */
static unsigned long long next64(unsigned long long *s)
{
  unsigned long long z = (*s += 0x9e3779b97f4a7c15ULL);
  z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ULL;
  z = (z ^ (z >> 27)) * 0x94d049bb133111ebULL;
  return z ^ (z >> 31);
}

/* uniform in 0 .. k-1 (k >= 1), without modulo bias */
static int below(unsigned long long *s, int k)
{
  const unsigned long long range = (unsigned long long)k;
  const unsigned long long lim = ~0ULL - (~0ULL % range + 1) % range;
  unsigned long long v;
  do v = next64(s);
  while (v > lim);
  return (int)(v % range);
}

/* one observation of a point: its new camera and its index in bp->x */
struct obs {
  int cam, k;
};

static int by_cam(const void *a, const void *b)
{
  const int x = ((const struct obs *)a)->cam, y = ((const struct obs *)b)->cam;
  return (x > y) - (x < y);
}

static int usage(const char *prog)
{
  fprintf(stderr,
          "usage: %s [--identity] IN OUT [SEED]\n"
          "  writes the BAL problem IN to OUT with its cameras renumbered\n"
          "  by a random permutation drawn from SEED (a non-negative\n"
          "  integer, default 1); --identity: numbering kept, the file\n"
          "  only rewritten\n",
          prog);
  return 1;
}

int main(int argc, char **argv)
{
  struct sba_bal_problem bp, nb;
  struct obs *o = NULL;
  unsigned long long seed = 1, rs;
  int *newid = NULL, j, i, k, q, rc = 1, maxq = 0, identity = 0;
  char err[512];
  const char *prog = "permute_bal";

  if (argc > 1 && strcmp(argv[1], "--identity") == 0) {
    identity = 1;
    --argc, ++argv;
  }
  if (argc < 3 || argc > 4 || (argc == 4 && identity)) return usage(prog);
  if (argc == 4) {
    char *end;
    errno = 0;
    if (argv[3][0] < '0' || argv[3][0] > '9' ||
        (seed = strtoull(argv[3], &end, 10), errno != 0) || *end != '\0') {
      fprintf(stderr, "%s: SEED: expected a non-negative integer, found '%s'\n",
              prog, argv[3]);
      return usage(prog);
    }
  }
  memset(&nb, 0, sizeof nb);
  if (sba_bal_read(argv[1], SBA_BAL_NO_VMASK, &bp, err, sizeof err) != 0) {
    fprintf(stderr, "%s: %s\n", prog, err);
    return 1;
  }

  /* the permutation: new[c] for old camera c (Fisher-Yates) */
  newid = malloc(sizeof(int) * (size_t)bp.m);
  for (i = 0; i < bp.n; ++i)
    if (bp.rowptr[i + 1] - bp.rowptr[i] > maxq)
      maxq = bp.rowptr[i + 1] - bp.rowptr[i];
  o = malloc(sizeof *o * ((size_t)maxq + 1));
  nb.m = bp.m, nb.n = bp.n, nb.nvis = bp.nvis;
  nb.p = malloc(sizeof(double) *
                (SBA_BAL_CAM_PARAMS * (size_t)bp.m + SBA_BAL_PT_PARAMS * (size_t)bp.n));
  nb.x = malloc(sizeof(double) * 2 * (size_t)bp.nvis);
  nb.colidx = malloc(sizeof(int) * (size_t)bp.nvis);
  nb.fileidx = malloc(sizeof(int) * (size_t)bp.nvis);
  nb.rowptr = bp.rowptr; /* the same points, the same counts */
  if (!newid || !o || !nb.p || !nb.x || !nb.colidx || !nb.fileidx) {
    fprintf(stderr, "%s: %s: out of memory\n", prog, argv[1]);
    goto done;
  }
  rs = seed;
  for (j = 0; j < bp.m; ++j) newid[j] = j;
  for (j = bp.m - 1; j > 0 && !identity; --j) {
    const int r = below(&rs, j + 1), t = newid[j];
    newid[j] = newid[r], newid[r] = t;
  }

  /* cameras in the new order, points as they were */
  nb.cams = nb.p;
  nb.pts = nb.p + SBA_BAL_CAM_PARAMS * (size_t)bp.m;
  for (j = 0; j < bp.m; ++j)
    memcpy(nb.cams + SBA_BAL_CAM_PARAMS * (size_t)newid[j],
           bp.cams + SBA_BAL_CAM_PARAMS * (size_t)j,
           SBA_BAL_CAM_PARAMS * sizeof(double));
  memcpy(nb.pts, bp.pts, SBA_BAL_PT_PARAMS * (size_t)bp.n * sizeof(double));
  /* observations by point, then new camera: sba's order, written as is */
  for (i = 0; i < bp.n; ++i) {
    const int k0 = bp.rowptr[i], cnt = bp.rowptr[i + 1] - k0;
    for (q = 0; q < cnt; ++q) {
      o[q].cam = newid[bp.colidx[k0 + q]];
      o[q].k = k0 + q;
    }
    qsort(o, (size_t)cnt, sizeof *o, by_cam);
    for (q = 0; q < cnt; ++q) {
      k = k0 + q;
      nb.colidx[k] = o[q].cam;
      nb.x[2 * (size_t)k] = bp.x[2 * (size_t)o[q].k];
      nb.x[2 * (size_t)k + 1] = bp.x[2 * (size_t)o[q].k + 1];
    }
  }
  for (k = 0; k < bp.nvis; ++k) nb.fileidx[k] = k;

  if (sba_bal_write(argv[2], &nb, NULL, 0, err, sizeof err) != 0) {
    fprintf(stderr, "%s: %s\n", prog, err);
    goto done;
  }
  if (identity)
    fprintf(stderr, "%s: numbering kept: ", prog);
  else
    fprintf(stderr, "%s: seed %llu: cameras renumbered (0 -> %d): ", prog,
            seed, newid[0]);
  fprintf(stderr, "%d cameras, %d points, %d observations written to %s\n",
          bp.m, bp.n, bp.nvis, argv[2]);
  rc = 0;

done:
  free(newid);
  free(o);
  free(nb.p);
  free(nb.x);
  free(nb.colidx);
  free(nb.fileidx);
  sba_bal_free(&bp);
  return rc;
}
