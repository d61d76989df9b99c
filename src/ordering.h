/*
 * ordering.h: an ordering of the free cameras that keeps the envelope
 * (profile) of the reduced camera system small, whatever the numbering of
 * the cameras in the input.
 *
 * The graph: one node per free camera (camera J + mcon is node J, J in
 * 0 .. nfc-1, nfc = m - mcon), an edge between two free cameras that see a
 * common free point (point i >= ncon): exactly the off-diagonal blocks of
 * S that are structurally nonzero.  Reverse Cuthill-McKee numbers it
 * breadth first from a pseudo-peripheral node of each connected component
 * (George and Liu, "An implementation of a pseudoperipheral node finder",
 * ACM TOMS 5, 1979), neighbours in increasing degree (ties by index), and
 * reverses the whole numbering (A. George, 1971).
 *
 * Copyright (c) 2026 The sba developers.  BSD-2-Clause, see LICENSE.
 */
#ifndef SBA_ORDERING_H
#define SBA_ORDERING_H

#include "sba_internal.h"

/* perm: m - mcon entries (nothing is written when m <= mcon).
   perm[J] = the new position of free camera J (camera J + mcon), a
   permutation of 0 .. m-mcon-1.  Only pb->n, m, ncon, mcon and
   idx.rowptr, idx.colidx are read.  Deterministic: the result depends on
   the index structure only.  Work and memory O(nvis + edges) beyond the
   sum over the free points of (free cameras seeing it)^2 to find the
   edges.  Returns 0, or SBA_ERROR when out of memory (nothing
   allocated is left; perm is then unspecified). */
int sbai_order_rcm(const struct sbai_problem *pb, int *perm);

/* The order of the free cameras in the envelope solver's S
   (camera_order.c): *perm NULL (the given numbering, when its envelope
   costs at most 1.1 times RCM's), or RCM's perm (malloc'ed, m - mcon
   entries); and, when first is not NULL, the envelope of S in that order
   (as sbai_schur_envelope's).  The caller frees both.  0 or SBA_ERROR
   (out of memory). */
int sbai_camera_order(const struct sbai_problem *pb, int **perm,
                      int **first);

#endif /* SBA_ORDERING_H */
