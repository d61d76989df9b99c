/*
 * chkjac.c: checks a user's analytic Jacobian against central differences
 * of the projection function,
 *   dx_ij/dp_k ~ (f(p + d e_k) - f(p - d e_k)) / (2 d),
 * with the parameter shifted for every free camera (or point) at once, as
 * in fdjac.c.  It prints, on stdout, the worst relative disagreement per
 * parameter and overall, and "MISMATCH" where it exceeds what the
 * differences' own truncation error explains.
 */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>

#include "sba_internal.h"

#define CHK_RELTOL 1e-3 /* beyond this, the analytic Jacobian is wrong */

struct worst {
  double rel, ana, fd;
  int meas, par; /* par < cnp: camera parameter, else point parameter */
};

/* One block type (cameras: pofs 0, or points): for each of its bsz
   parameters, shift it in every free block, difference, and compare with
   the analytic columns stored at offset jofs (width bsz) of each
   measurement's Jacobian group. */
static int check_blocks(const char *who, sbai_func_t func, double *p,
                        struct sba_crsm *idx, int *rcidxs, int *rcsubs,
                        void *adata, size_t pofs, int nblk, int nfix, int bsz,
                        int mnp, size_t jstride, size_t jofs, int is_cam,
                        const double *jac, double *hp, double *hm,
                        double *delta, struct worst *w, int cnp)
{
  int c, b, i, k, r, j;
  for (c = 0; c < bsz; ++c) {
    struct worst wc = {0.0, 0.0, 0.0, -1, 0};
    for (b = nfix; b < nblk; ++b) {
      double *v = p + pofs + (size_t)b * bsz + c;
      double d = SBA_DELTA_SCALE * fabs(*v);
      if (d < SBA_MIN_DELTA) d = SBA_MIN_DELTA;
      delta[b] = d;
      *v += d;
    }
    func(p, idx, rcidxs, rcsubs, hp, adata);
    for (b = nfix; b < nblk; ++b) p[pofs + (size_t)b * bsz + c] -= 2 * delta[b];
    func(p, idx, rcidxs, rcsubs, hm, adata);
    for (b = nfix; b < nblk; ++b) p[pofs + (size_t)b * bsz + c] += delta[b];

    for (i = 0; i < idx->nr; ++i)
      for (k = idx->rowptr[i]; k < idx->rowptr[i + 1]; ++k) {
        const size_t mi = (size_t)idx->val[k];
        j = idx->colidx[k];
        b = is_cam ? j : i;
        if (b < nfix) continue;
        for (r = 0; r < mnp; ++r) {
          const double fd = (hp[mi * mnp + r] - hm[mi * mnp + r]) /
                            (2 * delta[b]);
          const double ana = jac[mi * jstride + jofs + (size_t)r * bsz + c];
          const double scale = fmax(fmax(fabs(fd), fabs(ana)), 1e-6);
          const double rel = isfinite(ana) ? fabs(fd - ana) / scale : HUGE_VAL;
          if (rel > wc.rel || wc.meas < 0) {
            wc.rel = rel, wc.ana = ana, wc.fd = fd, wc.meas = (int)mi;
            wc.par = is_cam ? c : cnp + c;
          }
        }
      }
    if (wc.meas >= 0) {
      printf("%s: %s parameter %d: worst relative error %.3g at measurement "
             "%d (analytic %.9g, differences %.9g)%s\n",
             who, is_cam ? "camera" : "point", c, wc.rel, wc.meas, wc.ana,
             wc.fd, wc.rel > CHK_RELTOL ? " MISMATCH" : "");
      if (wc.rel > w->rel || w->meas < 0) *w = wc;
    }
  }
  return 0;
}

static void chkjac(const char *who, sbai_func_t func, sbai_fjac_t fjac,
                   double *p, struct sba_crsm *idx, int *rcidxs, int *rcsubs,
                   int ncon, int mcon, int cnp, int pnp, int mnp,
                   void *func_adata, void *jac_adata)
{
  const int n = idx->nr, m = idx->nc, nvis = idx->nnz;
  const size_t jstride = (size_t)mnp * (cnp + pnp);
  const size_t nx = (size_t)nvis * mnp + 1;
  double *jac = NULL, *hp = NULL, *hm = NULL, *delta = NULL;
  struct worst w = {0.0, 0.0, 0.0, -1, 0};

  if (!func || !fjac || !p || !idx || nvis < 0 || mnp < 1 || cnp < 0 ||
      pnp < 0) {
    printf("%s: invalid arguments, nothing checked\n", who);
    return;
  }
  jac = malloc(((size_t)nvis * jstride + 1) * sizeof(double));
  hp = malloc(nx * sizeof(double));
  hm = malloc(nx * sizeof(double));
  delta = malloc(((size_t)(n > m ? n : m) + 1) * sizeof(double));
  if (!jac || !hp || !hm || !delta) {
    printf("%s: out of memory, nothing checked\n", who);
    goto out;
  }
  fjac(p, idx, rcidxs, rcsubs, jac, jac_adata);
  if (cnp)
    check_blocks(who, func, p, idx, rcidxs, rcsubs, func_adata, 0, m, mcon,
                 cnp, mnp, jstride, 0, 1, jac, hp, hm, delta, &w, cnp);
  if (pnp)
    check_blocks(who, func, p, idx, rcidxs, rcsubs, func_adata,
                 (size_t)m * cnp, n, ncon, pnp, mnp, jstride,
                 (size_t)mnp * cnp, 0, jac, hp, hm, delta, &w, cnp);
  if (w.meas < 0)
    printf("%s: no free parameter is observed, nothing checked\n", who);
  else
    printf("%s: worst relative error %.3g, %s parameter %d of measurement %d"
           ": %s\n",
           who, w.rel, w.par < cnp ? "camera" : "point",
           w.par < cnp ? w.par : w.par - cnp, w.meas,
           w.rel > CHK_RELTOL ? "MISMATCH, the Jacobian looks wrong"
                              : "the Jacobian agrees");
out:
  free(jac);
  free(hp);
  free(hm);
  free(delta);
}

SBA_PUBLIC void sba_motstr_chkjac_x(sbai_func_t func, sbai_fjac_t fjac,
                                    double *p, struct sba_crsm *idxij,
                                    int *rcidxs, int *rcsubs, int ncon,
                                    int mcon, int cnp, int pnp, int mnp,
                                    void *func_adata, void *jac_adata)
{
  chkjac("sba_motstr_chkjac_x", func, fjac, p, idxij, rcidxs, rcsubs, ncon,
         mcon, cnp, pnp, mnp, func_adata, jac_adata);
}

SBA_PUBLIC void sba_mot_chkjac_x(sbai_func_t func, sbai_fjac_t fjac,
                                 double *p, struct sba_crsm *idxij,
                                 int *rcidxs, int *rcsubs, int mcon, int cnp,
                                 int mnp, void *func_adata, void *jac_adata)
{
  chkjac("sba_mot_chkjac_x", func, fjac, p, idxij, rcidxs, rcsubs, 0, mcon,
         cnp, 0, mnp, func_adata, jac_adata);
}

SBA_PUBLIC void sba_str_chkjac_x(sbai_func_t func, sbai_fjac_t fjac,
                                 double *p, struct sba_crsm *idxij,
                                 int *rcidxs, int *rcsubs, int ncon, int pnp,
                                 int mnp, void *func_adata, void *jac_adata)
{
  chkjac("sba_str_chkjac_x", func, fjac, p, idxij, rcidxs, rcsubs, ncon, 0, 0,
         pnp, mnp, func_adata, jac_adata);
}
