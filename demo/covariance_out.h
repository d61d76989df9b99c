/*
 * covariance_out.h: eucsbademo's --covariance and --outliers files
 * (docs/formats.md): the blocks and the flagged measurements of
 * sba_covariance().
 *
 * Copyright (c) 2026 The sba developers.  BSD-2-Clause, see LICENSE.
 */
#ifndef COVARIANCE_OUT_H
#define COVARIANCE_OUT_H

#include <stdio.h>

#include "sba_covariance.h"

/* The covariance of the adjusted p of pr, adjusted with the options so
   (held cameras, robust cost), the gauge's null space N (nullity vectors
   of p's length, or NULL: fixed by held cameras), sigma^2 a posteriori
   when variance_factor: the quality control's report on stdout; the
   blocks into covfile (NULL: none), one per line, "c J v11 .. vkk" for
   each free camera J and "p I v11 .. v33" for each point I (%.10e,
   row-major), with shared blocks (pr->ng > 0) "s H v11 .. vgg" for each
   shared block H and "x J H v11 .. vkg" for each free camera J of a
   block H, its cross block with H; the flagged measurements into outfile
   (NULL: none), "I J t" per line (point, camera, statistic).  Returns 0,
   or 1 with a message on stderr (prefixed by prog). */
int covariance_write(const char *prog, const struct sba_problem *pr,
                     const double *p, const struct sba_options *so,
                     const double *N, int nullity, int variance_factor,
                     const char *covfile, const char *outfile);

#endif /* COVARIANCE_OUT_H */
