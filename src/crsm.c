/*
 * crsm.c: compressed-row sparse matrices of ints (struct sba_crsm).
 * Row i holds the nonzeros at positions rowptr[i] .. rowptr[i+1]-1 of val
 * and colidx, with colidx increasing within a row.  Every "index" returned
 * here is such a position k, so that sm->val[k] is the element's value and
 * sm->colidx[k] its column.  Out-of-range rows or columns are answered
 * (-1 or a count of 0), never read.
 */
#include <stdlib.h>

#include "sba_internal.h"

/* allocate sm for nr x nc with nnz nonzeros; rowptr (nr+1) is zeroed.  On
   failure or negative sizes sm is an empty 0 x 0 matrix with NULL arrays */
SBA_PUBLIC void sba_crsm_alloc(struct sba_crsm *sm, int nr, int nc, int nnz)
{
  if (!sm) return;
  sm->nr = nr;
  sm->nc = nc;
  sm->nnz = nnz;
  sm->val = sm->colidx = sm->rowptr = NULL;
  if (nr >= 0 && nc >= 0 && nnz >= 0) {
    size_t nz = nnz > 0 ? (size_t)nnz : 1; /* never malloc(0) */
    sm->val = malloc(nz * sizeof(int));
    sm->colidx = malloc(nz * sizeof(int));
    sm->rowptr = calloc((size_t)nr + 1, sizeof(int));
    if (sm->val && sm->colidx && sm->rowptr) return;
  }
  sba_crsm_free(sm);
}

/* free sm's arrays; sm is then an empty 0 x 0 matrix (safe to repeat) */
SBA_PUBLIC void sba_crsm_free(struct sba_crsm *sm)
{
  if (!sm) return;
  free(sm->val);
  free(sm->colidx);
  free(sm->rowptr);
  sm->val = sm->colidx = sm->rowptr = NULL;
  sm->nr = sm->nc = sm->nnz = 0;
}

/* position k in [lo, hi) with colidx[k] == j, or -1; colidx sorted there */
static int bsearch_col(const int *colidx, int lo, int hi, int j)
{
  while (lo < hi) { /* j, if present, is in [lo, hi) */
    int mid = lo + (hi - lo) / 2;
    if (colidx[mid] < j)
      lo = mid + 1;
    else if (colidx[mid] > j)
      hi = mid;
    else
      return mid;
  }
  return -1;
}

/* 1 if (i, j) lies inside sm and sm has its arrays */
static int inside(const struct sba_crsm *sm, int i, int j)
{
  return sm && sm->rowptr && i >= 0 && i < sm->nr && j >= 0 && j < sm->nc;
}

/* position of element (i, j), or -1 if it is not stored or out of range */
SBA_PUBLIC int sba_crsm_elmidx(struct sba_crsm *sm, int i, int j)
{
  if (!inside(sm, i, j)) return -1;
  return bsearch_col(sm->colidx, sm->rowptr[i], sm->rowptr[i + 1], j);
}

/* as sba_crsm_elmidx, knowing that (i, jp) is at position jpidx: only the
   part of row i after jpidx (j > jp) or before it (j < jp) is searched.  A
   hint that does not hold (jpidx outside row i, or colidx[jpidx] != jp) is
   ignored and the whole row searched. */
SBA_PUBLIC int sba_crsm_elmidxp(struct sba_crsm *sm, int i, int j, int jp,
                                int jpidx)
{
  int lo, hi;
  if (!inside(sm, i, j)) return -1;
  lo = sm->rowptr[i];
  hi = sm->rowptr[i + 1];
  if (jpidx < lo || jpidx >= hi || sm->colidx[jpidx] != jp)
    return bsearch_col(sm->colidx, lo, hi, j);
  if (j > jp) return bsearch_col(sm->colidx, jpidx + 1, hi, j);
  if (j < jp) return bsearch_col(sm->colidx, lo, jpidx, j);
  return jpidx;
}

/* number of nonzeros of row i (0 if out of range); vidxs[k] = their
   positions, jidxs[k] = their columns, increasing.  Either array may be
   NULL; each must otherwise hold nc ints. */
SBA_PUBLIC int sba_crsm_row_elmidxs(struct sba_crsm *sm, int i, int *vidxs,
                                    int *jidxs)
{
  int k, lo, cnt;
  if (!inside(sm, i, 0)) return 0;
  lo = sm->rowptr[i];
  cnt = sm->rowptr[i + 1] - lo;
  for (k = 0; k < cnt; k++) {
    if (vidxs) vidxs[k] = lo + k;
    if (jidxs) jidxs[k] = sm->colidx[lo + k];
  }
  return cnt;
}

/* number of nonzeros of column j (0 if out of range); vidxs[k] = their
   positions, iidxs[k] = their rows, increasing.  Either array may be NULL;
   each must otherwise hold nr ints.  O(nr log(nnz/nr)). */
SBA_PUBLIC int sba_crsm_col_elmidxs(struct sba_crsm *sm, int j, int *vidxs,
                                    int *iidxs)
{
  int i, k, cnt = 0;
  if (!inside(sm, 0, j)) return 0;
  for (i = 0; i < sm->nr; i++) {
    k = bsearch_col(sm->colidx, sm->rowptr[i], sm->rowptr[i + 1], j);
    if (k < 0) continue;
    if (vidxs) vidxs[cnt] = k;
    if (iidxs) iidxs[cnt] = i;
    cnt++; /* cnt elements of column j found in rows 0..i */
  }
  return cnt;
}
