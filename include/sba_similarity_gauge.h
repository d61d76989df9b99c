/*
 * sba_similarity_gauge.h: the gauge freedom of the demo's camera models, for
 * sba_covariance() (SBA_GAUGE_NULLSPACE).
 *
 * A similarity of the whole scene, X -> (1 + s) (I + [w]x) X + c to first
 * order, changes no projection when every camera is moved with it:
 * Xc = R X + t stays Xc (up to the scale 1 + s, which the perspective
 * division removes) with R' = R (I - [w]x) and t' = (1 + s) t - R c.
 * Its 7 generators (c along x, y, z; w about x, y, z; s) are the null
 * space of the Jacobian of a problem with nothing held fixed (Triggs et
 * al., "Bundle Adjustment - A Modern Synthesis", section 9.1); these
 * functions give them in the parameters the optimizer sees.
 *
 * Copyright (c) 2026 The sba developers.  BSD-2-Clause, see LICENSE.
 */
#ifndef SBA_SIMILARITY_GAUGE_H
#define SBA_SIMILARITY_GAUGE_H

#include "sba_euc_camera.h"

#ifdef __cplusplus
extern "C" {
#endif

#define SBA_SIMILARITY_DOF 7

/* BAL cameras (bal_camera.h) at p = (m cameras of 9, n points of 3): N
   gets 7 vectors of m*9 + n*3, one after the other.  The angle-axis w of
   a camera moves by -J_r(w)^-1 omega, J_r the right Jacobian of SO(3). */
void sba_bal_similarity_gauge(const double *p, int m, int n, double *N);

/* The Euclidean cameras of g (euc_camera.h: intrinsics, then the local
   rotation v of qs = (w, v), then t) at p = (m cameras of g->cnp, n
   points): the rotation qs q0 turned by R' = R (I - [omega]x) is
   qs (1, u) q0 with u = -R(q0) omega / 2, so v moves by w u + v x u. */
void sba_euc_similarity_gauge(const struct sba_euc_globs *g, const double *p,
                          double *N);

#ifdef __cplusplus
}
#endif

#endif /* SBA_SIMILARITY_GAUGE_H */
