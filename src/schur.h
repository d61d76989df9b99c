/*
 * schur.h: the elimination of the points (the reduced camera system S of
 * sba paper eq. 21) and the back substitution (eq. 23), shared by the
 * Cholesky solvers.  schur.c says how; schur_store.h where S is kept.
 *
 * A Cholesky solver's step (solver_direct.c):
 *   bs = sbai_schur_active(...)     the camera parameters S has
 *   (lay its storage out for bs)
 *   sbai_schur_eliminate(...)       S and its right-hand side sc->rhs
 *   (factor S, sc->rhs := S^-1 sc->rhs)
 *   sbai_schur_back(...)            da from sc->rhs, then db
 *
 * Copyright (c) 2026 The sba developers.  BSD-2-Clause, see LICENSE.
 */
#ifndef SBA_SCHUR_H
#define SBA_SCHUR_H

#include <string.h>

#include "schur_store.h"
#include "smallmat.h"

struct sbai_schur {
  int nfc;       /* free cameras: the blocks of S */
  int bs;        /* active camera parameters of the last step */
  int maxq;      /* most free cameras seeing one point */
  int nthreads;  /* threads of forming S and back substitution */
  int *act;      /* cnp: the active parameters (the others have zero
                    Jacobians) */
  int actid;     /* act[a] == a for a < bs (the first bs parameters) */
  int *perm, *iperm; /* NULL, or the block of free camera J and back */
  int *krange;   /* nthreads + 1: the block columns each thread forms */
  double *Vinv;  /* n blocks pnp x pnp: (V_i + mu I)^-1 */
  double *rhs;   /* nfc*cnp: the right-hand side, then the solution */
  double *tmp;   /* per thread scratch of tmpsz doubles */
  size_t tmpsz;
  double **cptr; /* per thread maxq block pointers */
  int *iscr;     /* per thread 5 maxq ints */
};

/* For motion and structure (cnp, pnp > 0).  perm: NULL (camera order) or
   the block of each free camera (copied); maxq from sbai_schur_envelope.
   Threads: pb->nthreads, or 1 for small problems.  0 or SBA_ERROR. */
int sbai_schur_init(struct sbai_schur *sc, const struct sbai_problem *pb,
                    const int *perm, int maxq);
void sbai_schur_free(struct sbai_schur *sc);

/* The envelope of S in the order perm (NULL: camera order): *first (m -
   mcon ints, malloc'ed: the caller frees it), first[K] the first block
   sharing a free point with block K; *maxq the most free cameras of a
   point.  0 or SBA_ERROR. */
int sbai_schur_envelope(const struct sbai_problem *pb, const int *perm,
                        int **first, int *maxq);

/* The block pattern of S in the order perm (NULL: camera order), by block
   column K: rows[kptr[K] .. kptr[K+1]-1] the blocks J <= K sharing a free
   point with K, increasing, ending with K (*kptr_out: m - mcon + 1 ints,
   *rows_out: kptr[m - mcon]; malloc'ed, the caller frees them); *maxq as
   sbai_schur_envelope's.  0 or SBA_ERROR (out of memory, or more blocks
   than an int counts). */
int sbai_schur_pattern(const struct sbai_problem *pb, const int *perm,
                       int **kptr_out, int **rows_out, int *maxq);

/* The most free cameras seeing one free point. */
int sbai_schur_maxq(const struct sbai_problem *pb);

/* The active camera parameters of ne (sc->act, sc->bs); returns bs. */
int sbai_schur_active(struct sbai_schur *sc, const struct sbai_problem *pb,
                      const struct sbai_normal *ne);
/* S (into st, laid out for sc->bs; NULL: S has no blocks, only rhs and
   the V*_i^-1 are formed) and sc->rhs.  0, or 1 when some V_i + mu I is
   not positive definite. */
int sbai_schur_eliminate(struct sbai_schur *sc, const struct sbai_problem *pb,
                         const struct sbai_normal *ne, double mu,
                         const struct sbai_store *st);
/* dp from the solution in sc->rhs: da (the inactive parameters by their
   own equations), then db by eq. 23; dp must be zero at the fixed
   parameters on entry.  0, or 1 when some V_i + mu I is not positive
   definite. */
int sbai_schur_back(const struct sbai_schur *sc, const struct sbai_problem *pb,
                    const struct sbai_normal *ne, double mu, double *dp);

/* vi := (V_i + mu I)^-1 (pnp x pnp); 0, or -1 when it is not positive
   definite */
SBAI_INLINE int sbai_vstar_inverse(const struct sbai_normal *ne, int i,
                                   int pnp, double mu, double *vi)
{
  const size_t vcnt = (size_t)pnp * pnp;
  int a;
  if (pnp == 3) return sbai_shifted_inverse3(ne->V + (size_t)i * 9, mu, vi);
  memcpy(vi, ne->V + (size_t)i * vcnt, vcnt * sizeof(double));
  for (a = 0; a < pnp; ++a) vi[a * pnp + a] += mu;
  return sbai_spd_inverse(vi, pnp);
}

#endif /* SBA_SCHUR_H */
