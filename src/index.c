/*
 * index.c: the sparsity structure of the measurements.
 *
 * The compatible interface describes which point is seen by which camera
 * with a dense n x m mask.  It is scanned exactly once, into the
 * point-major compressed-row structure idxij that sba hands its callbacks
 * (row i: the cameras seeing point i, val: the running measurement index),
 * and a camera-major view of the same measurements, used to accumulate the
 * U_j and the Schur complement (paper eqs. 11, 21).  The extended interface
 * may give the point-major lists directly, with no mask at all.
 * Everything allocated here is linear in n + m + nvis.
 */
#include <stdlib.h>
#include <string.h>

#include "sba_internal.h"

void sbai_index_free(struct sbai_problem *pb)
{
  free(pb->idx.val);
  free(pb->idx.colidx);
  free(pb->idx.rowptr);
  free(pb->cam_ptr);
  free(pb->cam_meas);
  free(pb->rcidxs);
  free(pb->rcsubs);
  pb->idx.val = pb->idx.colidx = pb->idx.rowptr = NULL;
  pb->cam_ptr = pb->cam_meas = NULL;
  pb->rcidxs = pb->rcsubs = NULL;
}

/* From idx.rowptr, idx.colidx and the per-camera counts in cam_ptr[j+1]:
   the measurement indices and the camera-major view.  0 or SBA_ERROR (the
   caller frees). */
static int finish(struct sbai_problem *pb)
{
  const int n = pb->n, m = pb->m, nvis = pb->nvis;
  const int *colidx = pb->idx.colidx;
  int i, j, k = nvis > 0 ? nvis : 1;

  pb->idx.val = malloc((size_t)k * sizeof(int));
  pb->cam_meas = malloc((size_t)k * sizeof(int));
  if (!pb->idx.val || !pb->cam_meas)
    return SBA_ERROR;

  for (j = 0; j < m; ++j) pb->cam_ptr[j + 1] += pb->cam_ptr[j];
  /* camera-major fill, points increasing within a camera; rcidxs is the
     per-camera cursor (reused as scratch by the callbacks later) */
  for (j = 0; j < m; ++j) pb->rcidxs[j] = pb->cam_ptr[j];
  for (i = 0; i < n; ++i)
    for (k = pb->idx.rowptr[i]; k < pb->idx.rowptr[i + 1]; ++k) {
      j = colidx[k];
      pb->idx.val[k] = k; /* x is point-major: measurement k is entry k */
      pb->cam_meas[pb->rcidxs[j]++] = k;
    }
  return 0;
}

/* the arrays every index needs, whatever its source */
static int alloc_common(struct sbai_problem *pb)
{
  const int n = pb->n, m = pb->m, nrc = n > m ? n : m;
  memset(&pb->idx, 0, sizeof pb->idx);
  pb->idx.nr = n;
  pb->idx.nc = m;
  pb->idx.rowptr = malloc(((size_t)n + 1) * sizeof(int));
  pb->cam_ptr = calloc((size_t)m + 1, sizeof(int));
  pb->rcidxs = malloc((size_t)nrc * sizeof(int));
  pb->rcsubs = malloc((size_t)nrc * sizeof(int));
  return pb->idx.rowptr && pb->cam_ptr && pb->rcidxs && pb->rcsubs
             ? 0
             : SBA_ERROR;
}

int sbai_index_from_lists(struct sbai_problem *pb, const int *obs_ptr,
                          const int *obs_cam)
{
  const int n = pb->n, m = pb->m;
  int i, k, nvis;

  if (obs_ptr[0] != 0) {
    sbai_error(&pb->log, "obs_ptr[0] = %d, must be 0", obs_ptr[0]);
    return SBA_ERROR;
  }
  for (i = 0; i < n; ++i)
    if (obs_ptr[i + 1] < obs_ptr[i]) {
      sbai_error(&pb->log, "obs_ptr decreases at point %d (%d < %d)", i,
                 obs_ptr[i + 1], obs_ptr[i]);
      return SBA_ERROR;
    }
  nvis = obs_ptr[n];
  for (i = 0; i < n; ++i)
    for (k = obs_ptr[i]; k < obs_ptr[i + 1]; ++k) {
      if (obs_cam[k] < 0 || obs_cam[k] >= m) {
        sbai_error(&pb->log,
                   "observation %d of point %d names camera %d, outside "
                   "0..%d",
                   k, i, obs_cam[k], m - 1);
        return SBA_ERROR;
      }
      if (k > obs_ptr[i] && obs_cam[k] <= obs_cam[k - 1]) {
        sbai_error(&pb->log,
                   "the cameras of point %d are not strictly increasing "
                   "(%d after %d)",
                   i, obs_cam[k], obs_cam[k - 1]);
        return SBA_ERROR;
      }
    }
  if (alloc_common(pb)) goto fail;
  pb->idx.colidx = malloc(((size_t)nvis + 1) * sizeof(int));
  if (!pb->idx.colidx) goto fail;
  memcpy(pb->idx.rowptr, obs_ptr, ((size_t)n + 1) * sizeof(int));
  memcpy(pb->idx.colidx, obs_cam, (size_t)nvis * sizeof(int));
  for (k = 0; k < nvis; ++k) ++pb->cam_ptr[obs_cam[k] + 1];
  pb->idx.nnz = pb->nvis = nvis;
  if (finish(pb) == 0) return 0;
fail:
  sbai_error(&pb->log, "out of memory");
  sbai_index_free(pb);
  return SBA_ERROR;
}

int sbai_index_from_mask(struct sbai_problem *pb, const char *vmask)
{
  const int n = pb->n, m = pb->m;
  size_t cap = (size_t)n * 4 + 16, nvis = 0;
  int *colidx, *tmp, i, j;
  const char *row;

  if (alloc_common(pb)) goto fail;
  colidx = malloc(cap * sizeof(int));
  pb->idx.colidx = colidx;
  if (!colidx) goto fail;

  /* the one scan of the mask: row i's set columns, in increasing order */
  for (i = 0, row = vmask; i < n; ++i, row += m) {
    pb->idx.rowptr[i] = (int)nvis;
    for (j = 0; j < m; ++j) {
      if (!row[j]) continue;
      if (nvis == cap) {
        if (cap > (size_t)0x3fffffff) goto fail; /* nvis must fit an int */
        cap *= 2;
        tmp = realloc(colidx, cap * sizeof(int));
        if (!tmp) goto fail;
        pb->idx.colidx = colidx = tmp;
      }
      colidx[nvis++] = j;
      ++pb->cam_ptr[j + 1];
    }
  }
  pb->idx.rowptr[n] = (int)nvis;
  pb->idx.nnz = pb->nvis = (int)nvis;

  /* shrink to fit; a failure here keeps the larger block */
  if (nvis > 0 && (tmp = realloc(colidx, nvis * sizeof(int))) != NULL)
    pb->idx.colidx = tmp;
  if (finish(pb) == 0) return 0;

fail:
  sbai_index_free(pb);
  return SBA_ERROR;
}
