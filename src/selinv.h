/*
 * selinv.h: the inverse of the reduced camera system S (sba paper eq. 21)
 * where the covariance needs it (covariance.c): either all of S^-1, for a
 * small S (LAPACK dpotrf, dpotri), or only its entries on the pattern of
 * the Cholesky factor L of S, the selected inverse, for a large one.
 *
 * The selected inverse (Takahashi, Fagan and Chen 1973; Erisman and Tinney
 * 1975) follows from Z L = L^-T, Z = S^-1 = L^-T L^-1: for a supernode of
 * L with columns C and the rows R below them (a clique of the filled
 * graph, so Z_RR lies on the pattern of the later supernodes),
 *
 *   Z_RC = -Z_RR L_RC L_CC^-1,
 *   Z_CC = L_CC^-T L_CC^-1 - (L_RC L_CC^-1)^T Z_RC,
 *
 * computed from the last supernode to the first with dense kernels
 * (dtrsm, dsymm, dlauum, dgemm) on CHOLMOD's supernodal factor.  Z then
 * holds S^-1 on the pattern of L, which contains every block (J, K) of
 * two cameras that see a common point (Triggs et al., section 6.3): all
 * that the camera and point blocks of the covariance need.  Its memory is
 * that of L's numbers; the dense S^-1 of a large problem never exists.
 *
 * Copyright (c) 2026 The sba developers.  BSD-2-Clause, see LICENSE.
 */
#ifndef SBA_SELINV_H
#define SBA_SELINV_H

#include <stddef.h>

#include "schur_store.h"

struct sbai_selinv {
  int nb, bs, n; /* blocks, their size, scalars n = nb bs */
  int dense;     /* 1: F and Z dense; 0: CHOLMOD's factor */
  double *F;     /* dense: the Cholesky factor (lower, column-major) */
  double *Z;     /* dense: S^-1, n x n, both triangles */
  void *chm;     /* sparse: CHOLMOD's factor and the selected inverse */
};

/* Factors S held in st (dense or block-sparse storage, laid out for bs;
   its upper triangle as schur.c forms it): dense = 1 with LAPACK (st must
   be dense), 0 with CHOLMOD's supernodal Cholesky (st block-sparse; only
   with CHOLMOD).  Returns SBAI_OK, SBAI_NOT_PD (S is not numerically
   positive definite; *bad the scalar row that failed, in S's
   numbering, or -1) or SBAI_FATAL (out of memory, no CHOLMOD). */
int sbai_selinv_factor(struct sbai_selinv *si, const struct sbai_store *st,
                       int dense, int *bad);
/* S^-1 on L's pattern (dense: all of it).  SBAI_OK or SBAI_FATAL. */
int sbai_selinv_invert(struct sbai_selinv *si);
/* The block (J, K) of S^-1 into out (bs x bs, row-major): J and K share a
   point, or J == K (sparse: on L's pattern; any pair when dense). */
void sbai_selinv_block(const struct sbai_selinv *si, int J, int K,
                       double *out);
/* b (n x nrhs, column-major) := S^-1 b.  SBAI_OK or SBAI_FATAL. */
int sbai_selinv_solve(const struct sbai_selinv *si, double *b, int nrhs);
/* bytes held (factor and inverse) */
size_t sbai_selinv_bytes(const struct sbai_selinv *si);
void sbai_selinv_free(struct sbai_selinv *si);

#endif /* SBA_SELINV_H */
