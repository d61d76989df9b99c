/*
 * chkjac.c: checks a user's analytic Jacobian against the central
 * differences of the projection function computed by fdjac.c.  It prints,
 * on stdout, the worst relative disagreement per parameter and overall, and
 * "MISMATCH" where it exceeds what the differences' own truncation error
 * explains.  These public functions take no options, so their report goes
 * through msg.c with the default destination: always written, to stdout.
 */
#include <math.h>
#include <stdint.h>
#include <stdlib.h>
#include <string.h>

#include "sba_internal.h"

#define CHK_RELTOL 1e-3 /* beyond this, the analytic Jacobian is wrong */

/* The index structure as the check needs it: nr points and nc cameras
   (>= 1), rowptr from 0 to nnz and non-decreasing, each row's cameras in
   0 .. nc-1 and increasing, val a permutation of 0 .. nnz-1 (each
   measurement once).  NULL, or what is wrong. */
static const char *bad_index(const struct sba_crsm *idx)
{
  int i, k, *seen;
  if (idx->nr < 1 || idx->nc < 1) return "nr or nc < 1";
  if (idx->nnz < 0) return "nnz < 0";
  if (!idx->rowptr || (idx->nnz > 0 && (!idx->colidx || !idx->val)))
    return "rowptr, colidx or val is NULL";
  if (idx->rowptr[0] != 0 || idx->rowptr[idx->nr] != idx->nnz)
    return "rowptr does not run from 0 to nnz";
  for (i = 0; i < idx->nr; ++i) /* first: then 0 <= rowptr <= nnz */
    if (idx->rowptr[i + 1] < idx->rowptr[i]) return "rowptr decreases";
  for (i = 0; i < idx->nr; ++i) {
    for (k = idx->rowptr[i]; k < idx->rowptr[i + 1]; ++k)
      if (idx->colidx[k] < 0 || idx->colidx[k] >= idx->nc ||
          (k > idx->rowptr[i] && idx->colidx[k] <= idx->colidx[k - 1]))
        return "a column index is out of range or not increasing";
  }
  seen = calloc((size_t)idx->nnz + 1, sizeof(int));
  if (!seen) return "out of memory";
  for (k = 0; k < idx->nnz; ++k) {
    if (idx->val[k] < 0 || idx->val[k] >= idx->nnz || seen[idx->val[k]]) {
      free(seen);
      return "val is not a permutation of the measurements";
    }
    seen[idx->val[k]] = 1;
  }
  free(seen);
  return NULL;
}

/* Compares each Jacobian entry with its central difference (fdjac.c) and
   prints, per parameter, the worst relative disagreement. */
static void chkjac(const char *who, sbai_func_t func, sbai_fjac_t fjac,
                   double *p, struct sba_crsm *idx, int *rcidxs, int *rcsubs,
                   int ncon, int mcon, int cnp, int pnp, int mnp,
                   void *func_adata, void *jac_adata)
{
  struct sbai_problem pb;
  double *ana = NULL, *fd = NULL, *hp = NULL, *hm = NULL;
  int *cam_of = NULL, *pt_of = NULL; /* of each measurement */
  double worst = -1.0;
  int wpar = 0, wmeas = 0, i, k, c, r, nvis;
  size_t jstride, nj, nx;
  struct sbai_log lg;
  const char *why = NULL;
  sbai_log_init(&lg, who, NULL);
  lg.verbose = SBA_MSG_INFO; /* the report is the output: always written */
  if (!func || !fjac || !p || !idx)
    why = "a NULL argument";
  else if (mnp < 1 || cnp < 0 || pnp < 0 || (cnp == 0 && pnp == 0) ||
           !sbai_blocks_ok(cnp, pnp, mnp))
    why = "cnp, pnp or mnp out of range";
  else
    why = bad_index(idx);
  if (!why && (ncon < 0 || ncon > idx->nr || mcon < 0 || mcon > idx->nc))
    why = "ncon or mcon out of range";
  if (!why && (double)idx->nnz * mnp * ((double)cnp + pnp) >
                  (double)(SIZE_MAX / sizeof(double) / 2))
    why = "the Jacobian is too large to address";
  if (why) {
    sbai_say(&lg, SBA_MSG_INFO, "%s: invalid arguments (%s), nothing checked",
             who, why);
    return;
  }
  memset(&pb, 0, sizeof pb);
  pb.n = idx->nr, pb.m = idx->nc, pb.ncon = ncon, pb.mcon = mcon;
  pb.cnp = cnp, pb.pnp = pnp, pb.mnp = mnp, pb.nvis = nvis = idx->nnz;
  pb.nparams = (size_t)pb.m * cnp + (size_t)pb.n * pnp;
  pb.idx = *idx, pb.rcidxs = rcidxs, pb.rcsubs = rcsubs;
  pb.func = func, pb.adata = func_adata;
  jstride = (size_t)mnp * (cnp + pnp);
  nj = (size_t)nvis * jstride + 1;
  nx = (size_t)nvis * mnp + 1;
  ana = malloc(nj * sizeof(double));
  fd = malloc(nj * sizeof(double));
  hp = malloc(nx * sizeof(double));
  hm = malloc(nx * sizeof(double));
  cam_of = malloc(((size_t)nvis + 1) * sizeof(int));
  pt_of = malloc(((size_t)nvis + 1) * sizeof(int));
  if (!ana || !fd || !hp || !hm || !cam_of || !pt_of) {
    sbai_say(&lg, SBA_MSG_INFO, "%s: out of memory, nothing checked",
             who);
    goto out;
  }
  /* measurement val[k] is point i's view in camera colidx[k] */
  for (i = 0; i < pb.n; ++i)
    for (k = idx->rowptr[i]; k < idx->rowptr[i + 1]; ++k) {
      cam_of[idx->val[k]] = idx->colidx[k];
      pt_of[idx->val[k]] = i;
    }
  fjac(p, idx, rcidxs, rcsubs, ana, jac_adata);
  if (sbai_fdjac(&pb, p, hp, hm, fd) < 0) {
    sbai_say(&lg, SBA_MSG_INFO, "%s: out of memory, nothing checked",
             who);
    goto out;
  }
  for (c = 0; c < cnp + pnp; ++c) {
    const int is_cam = c < cnp, ncol = is_cam ? cnp : pnp;
    const int col = is_cam ? c : c - cnp;
    const size_t ofs = is_cam ? 0 : (size_t)mnp * cnp;
    double cw = -1.0, ca = 0.0, cf = 0.0;
    int cm = -1;
    for (k = 0; k < nvis; ++k) {
      if (is_cam ? cam_of[k] < mcon : pt_of[k] < ncon) continue;
      for (r = 0; r < mnp; ++r) {
        const size_t q = (size_t)k * jstride + ofs + (size_t)r * ncol + col;
        const double scale = fmax(fmax(fabs(fd[q]), fabs(ana[q])), 1e-6);
        const double rel = isfinite(ana[q]) && isfinite(fd[q])
                               ? fabs(fd[q] - ana[q]) / scale
                               : HUGE_VAL;
        if (rel > cw) cw = rel, ca = ana[q], cf = fd[q], cm = k;
      }
    }
    if (cm < 0) continue; /* fixed or unobserved */
    sbai_say(&lg, SBA_MSG_INFO,
             "%s: %s parameter %d: worst relative error %.3g at measurement "
             "%d (analytic %.9g, differences %.9g)%s",
             who, is_cam ? "camera" : "point", col, cw, cm, ca, cf,
             cw > CHK_RELTOL ? " MISMATCH" : "");
    if (cw > worst) worst = cw, wpar = c, wmeas = cm;
  }
  if (worst < 0.0)
    sbai_say(&lg, SBA_MSG_INFO,
             "%s: no free parameter is observed, nothing checked", who);
  else
    sbai_say(&lg, SBA_MSG_INFO,
             "%s: worst relative error %.3g, %s parameter %d of measurement "
             "%d: %s",
             who, worst, wpar < cnp ? "camera" : "point",
             wpar < cnp ? wpar : wpar - cnp, wmeas,
             worst > CHK_RELTOL ? "MISMATCH, the Jacobian looks wrong"
                                : "the Jacobian agrees");
out:
  free(ana);
  free(fd);
  free(hp);
  free(hm);
  free(cam_of);
  free(pt_of);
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
