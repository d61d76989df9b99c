/*
 * sparsity_svg.h: eucsbademo --sparsity FILE.svg, a picture of the block
 * pattern of the reduced camera system S as the solver factors it (the
 * order, S's blocks and the fill of the Cholesky factor), from
 * sba_rcs_pattern() (sba_ext.h); plain SVG text.
 *
 * Copyright (c) 2026 The sba developers.  BSD-2-Clause, see LICENSE.
 */
#ifndef EUCDEMO_SPARSITY_SVG_H
#define EUCDEMO_SPARSITY_SVG_H

#include <stddef.h>

#include "sba_ext.h"

/* Writes pat as SVG to path: block row K of the lower triangle from top
   to bottom, one rect per run of consecutive blocks of S (blue) and of
   the fill L - S (orange), and a title line (label, solver, cameras,
   blocks of S and of L, the fill ratio L/S).  0, or -1 with a message in
   err. */
int sparsity_svg_write(const char *path, const struct sba_rcs_pattern *pat,
                       const char *label, char *err, size_t errsz);

/* The picture for eucsbademo: the problem of n points and m cameras seen
   as the lists ptr/cam (point-major; NULL: the mask vmask), cnp and pnp
   parameters a camera and a point (0: structure or motion only), the first
   mcon cameras held, with solver (SBA_SOLVER_*) as sba_ext_levmar would
   choose it; a line on stdout says what was written.  0, or -1 with a
   message on stderr. */
int sparsity_svg(const char *path, const char *label, int n, int m, int cnp,
                 int pnp, const char *vmask, const int *ptr, const int *cam,
                 int mcon, int solver);

#endif /* EUCDEMO_SPARSITY_SVG_H */
