/*
 * fdjac.c: the Jacobian blocks A_ij, B_ij by central differences,
 *   dx_ij/dp_k ~ (f(p + d e_k) - f(p - d e_k)) / 2d,
 * accurate to O(d^2) where forward differences are only O(d).
 *
 * x_ij depends on camera j and point i only (paper eq. 9), so shifting
 * parameter c of every free camera at once changes each x_ij through its
 * own camera alone: the two evaluations at p +- d give column c of every
 * A_ij.  The same holds for the points, so 2 (cnp + pnp) evaluations give
 * the whole Jacobian instead of 2 (m*cnp + n*pnp).  A measurement's camera
 * uses one shared block at most, so shifting parameter c of every free
 * shared block at once gives column c of every C_ij: 2 gnp evaluations
 * more.  The step for parameter
 * p_k is d = max(SBA_DELTA_SCALE*|p_k|, SBA_MIN_DELTA).
 */
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "sba_internal.h"

/* Shifts parameter c of each free block (nblk blocks of size bsz starting
   at p0, the first nfix fixed), evaluates func, restores, and writes column
   c of the matching Jacobian blocks: those of the cameras (is_cam) or of
   the points, at offset jofs (0 for A, mnp*cnp for B) and width ncol in
   each measurement's group (measurement idx.val[q] of entry q). */
static void fd_column(const struct sbai_problem *pb, double *p, double *p0,
                      int nblk, int nfix, int bsz, int c, int is_cam,
                      size_t jofs, int ncol, double *hp, double *hm,
                      double *jac, double *delta, double *orig)
{
  const int mnp = pb->mnp;
  const size_t jstride = (size_t)mnp * (pb->cnp + pb->pnp);
  struct sba_crsm *idx = (struct sba_crsm *)&pb->idx;
  int b, i, q, r;

  for (b = nfix; b < nblk; ++b) {
    double *v = p0 + (size_t)b * bsz + c, d;
    orig[b] = *v;
    d = SBA_DELTA_SCALE * fabs(*v);
    if (d < SBA_MIN_DELTA) d = SBA_MIN_DELTA;
    delta[b] = d;
    *v = orig[b] + d;
  }
  pb->func(p, idx, pb->rcidxs, pb->rcsubs, hp, pb->adata);
  for (b = nfix; b < nblk; ++b) p0[(size_t)b * bsz + c] = orig[b] - delta[b];
  pb->func(p, idx, pb->rcidxs, pb->rcsubs, hm, pb->adata);
  /* restore the saved values: (v + d) - 2d + d need not be v */
  for (b = nfix; b < nblk; ++b) p0[(size_t)b * bsz + c] = orig[b];

  for (i = 0; i < pb->idx.nr; ++i)
    for (q = pb->idx.rowptr[i]; q < pb->idx.rowptr[i + 1]; ++q) {
      const size_t k = (size_t)pb->idx.val[q]; /* the measurement */
      double *J = jac + k * jstride + jofs;
      b = is_cam ? pb->idx.colidx[q] : i;
      for (r = 0; r < mnp; ++r)
        J[r * ncol + c] = b < nfix ? 0.0
                                   : (hp[k * mnp + r] - hm[k * mnp + r]) /
                                         (2.0 * delta[b]);
    }
}

/* column c of every C_ij (the shared blocks, sba_ext.h), fixed blocks'
   zero */
static void fd_shared(const struct sbai_problem *pb, double *p, int c,
                      double *hp, double *hm, double *jac, double *delta,
                      double *orig)
{
  const int mnp = pb->mnp, gnp = pb->gnp;
  struct sba_crsm *idx = (struct sba_crsm *)&pb->idx;
  double *g0 = p + pb->goff;
  int h, k, r;
#define FREE_BLOCK(h) (!pb->gfix || !pb->gfix[h])
  for (h = 0; h < pb->ng; ++h) {
    double *v = g0 + (size_t)h * gnp + c, d;
    if (!FREE_BLOCK(h)) continue;
    orig[h] = *v;
    d = SBA_DELTA_SCALE * fabs(*v);
    if (d < SBA_MIN_DELTA) d = SBA_MIN_DELTA;
    delta[h] = d;
    *v = orig[h] + d;
  }
  pb->func(p, idx, pb->rcidxs, pb->rcsubs, hp, pb->adata);
  for (h = 0; h < pb->ng; ++h)
    if (FREE_BLOCK(h)) g0[(size_t)h * gnp + c] = orig[h] - delta[h];
  pb->func(p, idx, pb->rcidxs, pb->rcsubs, hm, pb->adata);
  for (h = 0; h < pb->ng; ++h)
    if (FREE_BLOCK(h)) g0[(size_t)h * gnp + c] = orig[h];
  for (k = 0; k < pb->nvis; ++k) {
    double *C = jac + pb->coff + (size_t)k * mnp * gnp;
    h = pb->cam_group[pb->idx.colidx[k]];
    for (r = 0; r < mnp; ++r)
      C[r * gnp + c] = h < 0 || !FREE_BLOCK(h)
                           ? 0.0
                           : (hp[(size_t)k * mnp + r] -
                              hm[(size_t)k * mnp + r]) /
                                 (2.0 * delta[h]);
  }
#undef FREE_BLOCK
}

int sbai_fdjac(const struct sbai_problem *pb, double *p, double *hp,
               double *hm, double *jac)
{
  const int cnp = pb->cnp, pnp = pb->pnp, mnp = pb->mnp;
  const int nmax0 = pb->n > pb->m ? pb->n : pb->m;
  const int nmax = nmax0 > pb->ng ? nmax0 : pb->ng;
  double *delta = malloc(2 * (size_t)nmax * sizeof(double));
  double *orig = delta + nmax;
  double *pts = p + (size_t)pb->m * cnp;
  int c, calls = 0;

  if (!delta) return SBA_ERROR;
  for (c = 0; c < cnp; ++c, calls += 2)
    fd_column(pb, p, p, pb->m, pb->mcon, cnp, c, 1, 0, cnp, hp,
              hm, jac, delta, orig);
  for (c = 0; c < pnp; ++c, calls += 2)
    fd_column(pb, p, pts, pb->n, pb->ncon, pnp, c, 0,
              (size_t)mnp * cnp, pnp, hp, hm, jac, delta, orig);
  for (c = 0; pb->ng && c < pb->gnp; ++c, calls += 2)
    fd_shared(pb, p, c, hp, hm, jac, delta, orig);
  free(delta);
  return calls;
}
