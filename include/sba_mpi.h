/*
 * sba_mpi.h: the adjustment distributed over the ranks of an MPI
 * communicator (libsba_mpi; docs/distributed.md), with the reduced camera
 * system solved by PETSc's conjugate gradients.
 *
 * Each rank holds a share of the problem: some points with all their
 * measurements, the cameras it owns, and ghost copies of the cameras owned
 * by other ranks that its points see.  Every rank calls sba_mpi_levmar()
 * with its share, collectively; the Levenberg-Marquardt loop of
 * sba_ext_levmar runs on every rank on scalars summed over the ranks, so
 * that all take the same steps.  For a given number of ranks and the same
 * shares the result is the same bit for bit from run to run.
 *
 * sba_mpi_bal_read() makes the shares from a BAL file ("Bundle Adjustment
 * in the Large", sba_bal_io.h), each rank reading only a byte range of it;
 * sba_mpi_bal_write() writes the refined problem into one file.
 *
 * Failures: every rank returns SBA_ERROR (or -1 for the BAL functions)
 * when any one fails, the message on rank 0.
 *
 * Copyright (c) 2026 The sba developers.  BSD-2-Clause, see LICENSE.
 */
#ifndef SBA_MPI_H
#define SBA_MPI_H

#include <stddef.h>
#include <mpi.h>

#include "sba_ext.h"

#ifdef __cplusplus
extern "C" {
#endif

/* Adjusts the shares of all ranks of comm, collectively.  prob: this
   rank's share as sba_ext_levmar takes a problem (no shared blocks; an
   analytic fjac), with prob->m = nown + nghost cameras: first the nown
   cameras it owns, then the nghost ghosts.  The owned cameras of all ranks,
   in rank order, are the global cameras 0, 1, ...; ghost[k] (0 <= k <
   nghost) is the global index of local camera nown + k, owned by another
   rank.  p: the local cameras' and points' parameters (prob->m * cnp, then
   prob->n * pnp), the ghosts' equal to their owners'; refined in place
   (ghosts included).  opt: the same on every rank (NULL: defaults); its
   messages, the verbose lines included, come from rank 0 only, and so do
   the calls of its callback (it->p: rank 0's local p), whose request to
   stop all ranks follow.  res (may be NULL): the counts of the whole
   problem, rank 0's timings.  Returns the iteration count
   on every rank, or SBA_ERROR on every rank. */
extern int sba_mpi_levmar(MPI_Comm comm, const struct sba_problem *prob,
                          int nown, const int *ghost, double *p,
                          const struct sba_options *opt,
                          struct sba_result *res);

/* PETSc is initialized by the first sba_mpi_levmar() when the caller has
   not (on comm, without PETSc's signal handler; errors returned, never
   aborting); sba_mpi_finalize() finalizes it (if initialized), to be
   called once before MPI_Finalize by a program that does not manage
   PETSc itself. */
extern void sba_mpi_finalize(void);

/* One rank's share of a BAL problem (cnp 9, pnp 3, mnp 2). */
struct sba_mpi_bal {
  int m, n;            /* the whole problem's cameras and points */
  long nvis;           /* and observations */
  int nown, nghost;    /* cameras: owned (global first .. first+nown-1),
                          then ghosts */
  int first;
  int *ghost;          /* nghost global camera indices */
  int npts;            /* points of this rank */
  int *pt_global;      /* npts: their indices in the file */
  int *obs_ptr;        /* npts + 1 */
  int *obs_cam;        /* the local cameras of each point, increasing */
  double *x;           /* 2 per observation, point-major */
  double *p;           /* 9 (nown + nghost) + 3 npts */
  /* what the writer needs: the observation lines this rank read */
  long fobs0, nfobs;   /* the file's observations fobs0 .. fobs0+nfobs-1 */
  int *fobs_ci;        /* 2 nfobs: camera, point */
  double *fobs_x;      /* 2 nfobs: x, y */
};

/* Reads path collectively: each rank reads about 1/P of the file's bytes
   (split at line boundaries), then the observations and parameters go to
   their ranks: cameras in P contiguous runs of about equal observation
   counts, each point to the rank of its first camera.  0, or -1 on every
   rank with the message ("FILE:LINE: ...") in err on rank 0; bp is then
   empty. */
extern int sba_mpi_bal_read(MPI_Comm comm, const char *path,
                            struct sba_mpi_bal *bp, char *err, size_t errsz);
/* Writes the problem with the parameters bp->p into path, one file, in
   the order it was read, collectively (MPI-IO).  prec as sba_bal_write.
   0, or -1 on every rank with the message on rank 0. */
extern int sba_mpi_bal_write(MPI_Comm comm, const char *path,
                             const struct sba_mpi_bal *bp, int prec,
                             char *err, size_t errsz);
extern void sba_mpi_bal_free(struct sba_mpi_bal *bp);

#ifdef __cplusplus
}
#endif

#endif /* SBA_MPI_H */
