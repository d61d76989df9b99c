/*
 * mpi_internal.h: what the files of libsba_mpi share (src/mpi/): the
 * context of one distributed adjustment, behind the hooks of struct
 * sbai_dist (sba_internal.h), and its PETSc objects.
 *
 * Copyright (c) 2026 The sba developers.  BSD-2-Clause, see LICENSE.
 */
#ifndef SBA_MPI_INTERNAL_H
#define SBA_MPI_INTERNAL_H

#include <mpi.h>
#include <petscksp.h>

#include "sba_internal.h"
#include "solver.h"

/* What one rank sends and receives, counted for the benchmark
   (tests/bench/mpi_city.sh): doubles through the camera halos (each ghost
   copy's block, in one direction), doubles through the reductions of the
   LM loop, and the number of each. */
struct sbai_mpi_traffic {
  double halo_doubles, reduce_doubles;
  long halos, reduces;
};

struct sbai_mpi {
  MPI_Comm comm;
  int rank, size;
  int nown, nghost, cnp; /* cameras of this rank; block size */
  const int *ghost;      /* the ghosts' global indices */
  Vec cam;    /* ghosted, block cnp: camera sums and the CG right-hand side */
  Vec sol;    /* ghosted, block cnp: the CG solution */
  Vec xg, yg; /* ghosted, block cnp: the operands of S's product */
  Vec blk;    /* ghosted, block cnp^2: U_j, S_jj partials */
  Mat S;      /* MATSHELL: S applied by solver_pcg.c's product */
  KSP ksp;    /* CG, block-Jacobi preconditioner as a PCSHELL */
  double *gather; /* size * SBAI_MPI_MAXRED doubles */
  /* the solve in progress, for the shell callbacks */
  const struct sbai_problem *pb;
  const struct sbai_normal *ne;
  double mu;
  void *pcg; /* solver_pcg.c's state for the rank's problem */
  struct sbai_mpi_traffic traffic;
  struct sbai_dist dist;
};

#define SBAI_MPI_MAXRED 8 /* most doubles one reduction takes */

/* the hooks of dist.c */
void sbai_mpi_reduce(void *ctx, double *v, int n, int max);
/* every rank's ok, on every rank */
int sbai_mpi_all_ok(struct sbai_mpi *c, int ok);
/* v (bs doubles per local camera) through vec (ghosted, block bs): the
   ghosts' partials added at the owners; with back, the owners' sums
   copied back to the ghosts.  0 or SBA_ERROR on every rank. */
int sbai_mpi_halo(struct sbai_mpi *c, Vec vec, double *v, int bs, int back);

/* the solver of the reduced camera system (solver_petsc.c) */
extern const struct sbai_solver_type sbai_solver_petsc;
/* its PETSc objects for c (collective): 0 or a PETSc error code */
PetscErrorCode sbai_petsc_setup(struct sbai_mpi *c, const struct sbai_problem *pb,
                                const struct sba_options *o);
void sbai_petsc_destroy(struct sbai_mpi *c);

#endif /* SBA_MPI_INTERNAL_H */
