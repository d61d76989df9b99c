/*
 * test_crsm.c: struct sba_crsm and its functions against a dense table of
 * the same matrix: a small one written by hand (with empty rows and
 * columns) and random ones; lookups of absent elements, out-of-range rows
 * and columns, both directions of sba_crsm_elmidxp, alloc and free.
 */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "sba.h"

static int nchecks, nfail;

static void check(int ok, const char *what, int i, int j)
{
  nchecks++;
  if (ok) return;
  nfail++;
  printf("test_crsm: FAILED: %s (i = %d, j = %d)\n", what, i, j);
}

/* sm from the dense nr x nc table d (0 = absent; stored values are d's).
   Returns 0 if the allocation failed. */
static int from_dense(struct sba_crsm *sm, const int *d, int nr, int nc)
{
  int i, j, nnz = 0, k = 0;
  for (i = 0; i < nr * nc; i++) nnz += d[i] != 0;
  sba_crsm_alloc(sm, nr, nc, nnz);
  if (!sm->val || !sm->colidx || !sm->rowptr) return 0;
  for (i = 0; i < nr; i++) {
    sm->rowptr[i] = k;
    for (j = 0; j < nc; j++)
      if (d[i * nc + j]) {
        sm->val[k] = d[i * nc + j];
        sm->colidx[k++] = j;
      }
  }
  sm->rowptr[nr] = k;
  return 1;
}

/* every function on sm against the dense table d */
static void check_against(struct sba_crsm *sm, const int *d, int nr, int nc)
{
  int i, j, jp, k, n, cnt, *vidxs, *idxs;
  vidxs = malloc(sizeof(int) * (size_t)(nr + nc + 1));
  idxs = malloc(sizeof(int) * (size_t)(nr + nc + 1));
  for (i = 0; i < nr; i++)
    for (j = 0; j < nc; j++) {
      k = sba_crsm_elmidx(sm, i, j);
      if (d[i * nc + j])
        check(k >= sm->rowptr[i] && k < sm->rowptr[i + 1] &&
                  sm->val[k] == d[i * nc + j] && sm->colidx[k] == j,
              "elmidx finds a stored element", i, j);
      else
        check(k == -1, "elmidx returns -1 for an absent element", i, j);
    }
  /* elmidxp from every stored (i, jp), to every column on both sides */
  for (i = 0; i < nr; i++)
    for (jp = 0; jp < nc; jp++) {
      int jpidx = sba_crsm_elmidx(sm, i, jp);
      if (jpidx < 0) continue;
      for (j = -1; j <= nc; j++)
        check(sba_crsm_elmidxp(sm, i, j, jp, jpidx) ==
                  sba_crsm_elmidx(sm, i, j),
              "elmidxp agrees with elmidx", i, j);
    }
  /* rows */
  for (i = 0; i < nr; i++) {
    for (k = 0; k < nr + nc + 1; k++) vidxs[k] = idxs[k] = -7;
    n = sba_crsm_row_elmidxs(sm, i, vidxs, idxs);
    for (cnt = 0, j = 0; j < nc; j++) cnt += d[i * nc + j] != 0;
    check(n == cnt, "row_elmidxs counts the row", i, -1);
    for (k = 0; k < n && k < cnt; k++)
      check(idxs[k] >= 0 && idxs[k] < nc && (k == 0 || idxs[k] > idxs[k - 1]) &&
                d[i * nc + idxs[k]] != 0 && sm->val[vidxs[k]] == d[i * nc + idxs[k]] &&
                sm->colidx[vidxs[k]] == idxs[k],
            "row_elmidxs: val[vidxs[k]] is element (i, jidxs[k])", i, k);
    check(vidxs[n] == -7 && idxs[n] == -7, "row_elmidxs writes n entries",
          i, n);
    check(sba_crsm_row_elmidxs(sm, i, NULL, NULL) == cnt,
          "row_elmidxs counts with NULL arrays", i, -1);
  }
  /* columns */
  for (j = 0; j < nc; j++) {
    for (k = 0; k < nr + nc + 1; k++) vidxs[k] = idxs[k] = -7;
    n = sba_crsm_col_elmidxs(sm, j, vidxs, idxs);
    for (cnt = 0, i = 0; i < nr; i++) cnt += d[i * nc + j] != 0;
    check(n == cnt, "col_elmidxs counts the column", -1, j);
    for (k = 0; k < n && k < cnt; k++)
      check(idxs[k] >= 0 && idxs[k] < nr && (k == 0 || idxs[k] > idxs[k - 1]) &&
                d[idxs[k] * nc + j] != 0 && sm->val[vidxs[k]] == d[idxs[k] * nc + j] &&
                sm->colidx[vidxs[k]] == j,
            "col_elmidxs: val[vidxs[k]] is element (iidxs[k], j)", k, j);
    check(vidxs[n] == -7 && idxs[n] == -7, "col_elmidxs writes n entries",
          n, j);
    check(sba_crsm_col_elmidxs(sm, j, NULL, NULL) == cnt,
          "col_elmidxs counts with NULL arrays", -1, j);
  }
  /* out of range */
  for (k = -2; k <= 2; k++) {
    check(sba_crsm_elmidx(sm, -1, k) == -1, "elmidx row -1", -1, k);
    check(sba_crsm_elmidx(sm, nr, k) == -1, "elmidx row nr", nr, k);
    check(sba_crsm_elmidx(sm, 0, nc + k + 2) == -1, "elmidx col >= nc", 0,
          nc + k + 2);
    check(sba_crsm_elmidx(sm, 0, -1 - k - 2) == -1, "elmidx col < 0", 0,
          -1 - k - 2);
  }
  check(sba_crsm_row_elmidxs(sm, -1, vidxs, idxs) == 0, "row -1", -1, 0);
  check(sba_crsm_row_elmidxs(sm, nr, vidxs, idxs) == 0, "row nr", nr, 0);
  check(sba_crsm_col_elmidxs(sm, -1, vidxs, idxs) == 0, "col -1", 0, -1);
  check(sba_crsm_col_elmidxs(sm, nc, vidxs, idxs) == 0, "col nc", 0, nc);
  free(vidxs);
  free(idxs);
}

/* the hand-made 6 x 7 matrix: rows 1 and 5 empty, columns 2 and 6 empty */
static const int hand[6 * 7] = {
    0,  10, 0, 11, 12, 0,  0,   /* row 0 */
    0,  0,  0, 0,  0,  0,  0,   /* row 1: empty */
    20, 0,  0, 0,  0,  21, 0,   /* row 2 */
    0,  0,  0, 30, 0,  0,  0,   /* row 3 */
    40, 41, 0, 42, 43, 44, 0,   /* row 4 */
    0,  0,  0, 0,  0,  0,  0};  /* row 5: empty */

static void test_hand(void)
{
  struct sba_crsm sm;
  int v[8], c[8], n;
  if (!from_dense(&sm, hand, 6, 7)) {
    check(0, "sba_crsm_alloc of 6 x 7, nnz 11", 6, 7);
    return;
  }
  check(sm.nr == 6 && sm.nc == 7 && sm.nnz == 11 && sm.rowptr[6] == 11,
        "alloc sets nr, nc, nnz", 6, 7);
  check_against(&sm, hand, 6, 7);
  /* explicit answers, by position */
  check(sba_crsm_elmidx(&sm, 0, 1) == 0, "(0,1) at 0", 0, 1);
  check(sba_crsm_elmidx(&sm, 0, 4) == 2, "(0,4) at 2", 0, 4);
  check(sba_crsm_elmidx(&sm, 2, 5) == 4, "(2,5) at 4", 2, 5);
  check(sba_crsm_elmidx(&sm, 4, 5) == 10, "(4,5) at 10", 4, 5);
  check(sba_crsm_elmidx(&sm, 4, 2) == -1, "(4,2) absent", 4, 2);
  check(sba_crsm_elmidx(&sm, 1, 3) == -1, "(1,3) absent (empty row)", 1, 3);
  check(sba_crsm_elmidx(&sm, 5, 0) == -1, "(5,0) absent (last row empty)", 5,
        0);
  check(sba_crsm_elmidxp(&sm, 4, 5, 1, 7) == 10, "elmidxp forward", 4, 5);
  check(sba_crsm_elmidxp(&sm, 4, 0, 3, 8) == 6, "elmidxp backward", 4, 0);
  check(sba_crsm_elmidxp(&sm, 4, 2, 3, 8) == -1, "elmidxp absent before", 4,
        2);
  check(sba_crsm_elmidxp(&sm, 4, 6, 3, 8) == -1, "elmidxp absent after", 4, 6);
  check(sba_crsm_elmidxp(&sm, 4, 3, 3, 8) == 8, "elmidxp j == jp", 4, 3);
  check(sba_crsm_elmidxp(&sm, 4, 5, 3, 2) == 10, "elmidxp with a bad hint", 4,
        5);
  check(sba_crsm_elmidxp(&sm, 7, 5, 3, 8) == -1, "elmidxp row out of range",
        7, 5);
  n = sba_crsm_row_elmidxs(&sm, 4, v, c);
  check(n == 5 && v[0] == 6 && v[4] == 10 && c[0] == 0 && c[1] == 1 &&
            c[2] == 3 && c[3] == 4 && c[4] == 5,
        "row 4: positions 6..10, columns 0 1 3 4 5", 4, -1);
  check(sba_crsm_row_elmidxs(&sm, 1, v, c) == 0, "row 1 is empty", 1, -1);
  n = sba_crsm_col_elmidxs(&sm, 3, v, c);
  check(n == 3 && v[0] == 1 && v[1] == 5 && v[2] == 8 && c[0] == 0 &&
            c[1] == 3 && c[2] == 4,
        "column 3: positions 1 5 8, rows 0 3 4", -1, 3);
  check(sba_crsm_col_elmidxs(&sm, 6, v, c) == 0, "column 6 is empty", -1, 6);
  sba_crsm_free(&sm);
  check(!sm.val && !sm.colidx && !sm.rowptr && sm.nnz == 0, "free NULLs", 0,
        0);
  sba_crsm_free(&sm); /* twice is harmless */
  check(sba_crsm_elmidx(&sm, 0, 1) == -1, "freed matrix finds nothing", 0, 1);
}

static void test_random(void)
{
  unsigned s = 12345u;
  int t, i, nr, nc, *d;
  struct sba_crsm sm;
  for (t = 0; t < 20; t++) {
    s = s * 1103515245u + 12345u;
    nr = 1 + (int)((s >> 16) % 30);
    s = s * 1103515245u + 12345u;
    nc = 1 + (int)((s >> 16) % 40);
    d = malloc(sizeof(int) * (size_t)(nr * nc));
    for (i = 0; i < nr * nc; i++) {
      s = s * 1103515245u + 12345u;
      d[i] = ((s >> 16) % 4 == 0) ? 1 + i : 0; /* about a quarter stored */
    }
    if (t == 0) memset(d, 0, sizeof(int) * (size_t)(nr * nc)); /* nnz 0 */
    if (!from_dense(&sm, d, nr, nc))
      check(0, "sba_crsm_alloc", nr, nc);
    else
      check_against(&sm, d, nr, nc);
    sba_crsm_free(&sm);
    free(d);
  }
}

static void test_alloc(void)
{
  struct sba_crsm sm;
  memset(&sm, 0, sizeof sm);
  sba_crsm_free(&sm); /* a zeroed struct is safe to free */
  check(!sm.val && !sm.rowptr, "free of a zeroed struct", 0, 0);
  sba_crsm_alloc(&sm, 3, 4, 0); /* nnz 0 is fine */
  check(sm.val && sm.colidx && sm.rowptr && sm.nnz == 0 && sm.nr == 3 &&
            sm.nc == 4,
        "alloc with nnz 0", 3, 4);
  if (sm.rowptr)
    check(sm.rowptr[0] == 0 && sm.rowptr[3] == 0 &&
              sba_crsm_row_elmidxs(&sm, 2, NULL, NULL) == 0 &&
              sba_crsm_col_elmidxs(&sm, 1, NULL, NULL) == 0 &&
              sba_crsm_elmidx(&sm, 1, 1) == -1,
          "rowptr of a fresh alloc is zero: an empty matrix", 3, 4);
  sba_crsm_free(&sm);
  sba_crsm_alloc(&sm, 3, 4, -1); /* invalid: reported as failure */
  check(!sm.val && !sm.colidx && !sm.rowptr && sm.nnz == 0,
        "alloc with nnz < 0 fails cleanly", 3, 4);
  check(sba_crsm_elmidx(&sm, 0, 0) == -1 &&
            sba_crsm_row_elmidxs(&sm, 0, NULL, NULL) == 0 &&
            sba_crsm_col_elmidxs(&sm, 0, NULL, NULL) == 0,
        "a failed alloc is safe to query", 0, 0);
  sba_crsm_free(&sm);
  sba_crsm_alloc(&sm, -2, 4, 5);
  check(!sm.val && !sm.colidx && !sm.rowptr && sm.nnz == 0,
        "alloc with nr < 0 fails cleanly", -2, 4);
  sba_crsm_free(&sm);
}

int main(void)
{
  test_alloc();
  test_hand();
  test_random();
  if (nfail) {
    printf("test_crsm: %d of %d checks FAILED\n", nfail, nchecks);
    return 1;
  }
  printf("test_crsm: all %d checks passed\n", nchecks);
  return 0;
}
