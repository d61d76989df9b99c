/*
 * solver.h: one interface for the solvers of the augmented normal
 * equations (J^T W J + mu I) dp = J^T W e (sba paper eq. 8) through the
 * reduced camera system (eqs. 18-23), in the manner of GSL's
 * gsl_multifit_nlinear_solver: a table of functions with a name, an
 * opaque state made once per adjustment (symbolic work: patterns,
 * orderings, analyses), a solve per damping, and a free.  The LM loop
 * (lm.c) holds one struct sbai_solver and never names a solver; the
 * factory sbai_solver_open() resolves SBA_SOLVER_AUTO, once.
 *
 * The solvers, one file each:
 *   solver_dense.c     S formed, dense Cholesky (LAPACK dpotrf/dpotrs)
 *   solver_envelope.c  S formed on its block envelope, cameras ordered by
 *                      reverse Cuthill-McKee where that shrinks it,
 *                      envelope Cholesky (envchol.c)
 *   solver_cholmod.c   S formed block-sparse in CHOLMOD's own pattern,
 *                      CHOLMOD's fill-reducing supernodal Cholesky
 *   solver_pcg.c       conjugate gradients on S applied implicitly
 *   solver_blockdiag.c motion only or structure only: block diagonal
 * The three that form S share schur.c (elimination, back substitution)
 * and solver_direct.c (the step around a factorization).
 *
 * Adding a solver: a file defining a struct sbai_solver_type, and a line
 * in the factory (solver.c).
 *
 * Copyright (c) 2026 The sba developers.  BSD-2-Clause, see LICENSE.
 */
#ifndef SBA_SOLVER_H
#define SBA_SOLVER_H

#include "sba_internal.h"

/* What a solve ended with.  Only SBAI_NOT_PD is a rejected step (the LM
   loop raises the damping); SBAI_FATAL ends the adjustment with
   SBA_ERROR. */
enum sbai_status {
  SBAI_OK = 0,     /* dp and the predicted reduction are set */
  SBAI_NOT_PD = 1, /* the augmented system is not numerically positive
                      definite (or the step is not finite) */
  SBAI_FATAL = 2   /* out of memory, or a failure of a library used */
};

/* What the LM loop tells a solve besides the system. */
struct sbai_solve_in {
  double mu;            /* the damping */
  double gnorm, gnorm0; /* ||g|| now and at the start: an iterative
                           solver's forcing sequence */
};

/* What a solve returns besides dp. */
struct sbai_solve_out {
  double dL;  /* the model's predicted reduction of the cost, L(0) -
                 L(dp) = 2 g^T dp - ||J dp||^2 (for an exact solve
                 dp^T (mu dp + g)), in the coordinates of ne */
  long iters; /* inner iterations (CG), 0 for a direct solve */
};

struct sbai_solver_type {
  const char *name; /* e.g. "envelope" */
  int id;           /* the SBA_SOLVER_* reported in sba_result */
  int iterative;    /* inexact solves (the verbose lines name the solver) */
  /* symbolic work for pb; *state: the solver's.  0 or SBA_ERROR (out of
     memory; nothing left allocated) */
  int (*alloc)(void **state, const struct sbai_problem *pb,
               const struct sba_options *o);
  /* dp (nparams, zero at fixed parameters) for ne and in->mu:
     enum sbai_status */
  int (*solve)(void *state, const struct sbai_problem *pb,
               const struct sbai_normal *ne, const struct sbai_solve_in *in,
               double *dp, struct sbai_solve_out *out);
  void (*free)(void *state);
};

struct sbai_pcg;
struct sbai_solver {
  const struct sbai_solver_type *type;
  void *state;
};

extern const struct sbai_solver_type sbai_solver_dense;
extern const struct sbai_solver_type sbai_solver_envelope;
extern const struct sbai_solver_type sbai_solver_cholmod; /* with CHOLMOD */
extern const struct sbai_solver_type sbai_solver_pcg;
extern const struct sbai_solver_type sbai_solver_blockdiag;

/* The factory: the solver o->linear_solver asks for (SBA_SOLVER_AUTO
   resolved by the problem's size; a choice that does not apply replaced
   by the one that does), made for pb.  0 or SBA_ERROR (out of memory). */
int sbai_solver_open(struct sbai_solver *s, const struct sbai_problem *pb,
                     const struct sba_options *o);
void sbai_solver_close(struct sbai_solver *s);
/* The factory's decisions, for a problem with motion and structure (the
   others take the block-diagonal solver): the solver o->linear_solver
   resolves to by the problem's size and what applies, SBA_SOLVER_DENSE,
   SPARSE, PCG or CHOLMOD, or SBA_SOLVER_AUTO for "a Cholesky solver by
   its envelope's fill"; then, for that case, whether the dense one is
   taken for the envelope solver's fill (sbai_envelope_fill).
   sbai_solver_want returns SBA_ERROR when out of memory. */
int sbai_solver_want(const struct sbai_problem *pb,
                     const struct sba_options *o);
int sbai_solver_auto_dense(const struct sbai_problem *pb, double fill);

/* With CHOLMOD (solver_cholmod.c): the order of the free cameras in the
   CHOLMOD solver's factorization of S with blocks of bs x bs, from the
   analysis it makes (S's blocks in the envelope solver's camera order,
   CHOLMOD's fill-reducing permutation of the scalars): order[P] = the
   free camera (0 .. m-mcon-1) whose first scalar comes P-th among the
   blocks'.  0 or SBA_ERROR (out of memory, or too large). */
int sbai_cholmod_order(const struct sbai_problem *pb, int bs, int *order);
/* PCG takes pb (blocks small enough; solver_pcg.c) */
int sbai_pcg_applies(const struct sbai_problem *pb);
/* The pieces of the PCG solver (solver_pcg.c) that the distributed one
   (src/mpi/solver_petsc.c) runs between its halo exchanges, on a state
   made by sbai_solver_pcg.alloc for the rank's problem pb (no shared
   blocks).  The cameras nown .. m-1 are ghosts: their products and blocks
   are this rank's partial sums, without U*_j or eps_a_j. */
void sbai_pcg_set_owned(void *state, int nown);
/* the relative residual CG stops at for in, eta_k = min(pcg_eta,
   sqrt(||g_k|| / ||g_0||)) (the forcing sequence), and in *maxit the most
   CG iterations */
double sbai_pcg_forcing(const void *state, const struct sbai_solve_in *in,
                        int *maxit);
/* V*_i^-1 and the blocks S_jj (lower triangles, unfactored) into
   sbai_pcg_blocks(state): 0, or 1 if a V*_i is not positive definite */
int sbai_pcg_points_inverse(const struct sbai_problem *pb,
                            const struct sbai_normal *ne, double mu,
                            struct sbai_pcg *w);
int sbai_pcg_blocks_form(const struct sbai_problem *pb,
                         const struct sbai_normal *ne, double mu, void *state);
double *sbai_pcg_blocks(void *state);
/* the own blocks' Cholesky factors: 0, or 1 if one is not positive definite */
int sbai_pcg_blocks_factor(const struct sbai_problem *pb, void *state);
/* y = S x over the cameras (x != NULL), or the right-hand side
   eps_a - W V*^-1 eps_b (x == NULL) */
void sbai_pcg_apply(const struct sbai_problem *pb, const struct sbai_normal *ne,
                    double mu, void *state, const double *x, double *y);
/* z = M^-1 r over the own cameras */
void sbai_pcg_precondition(const struct sbai_problem *pb, void *state,
                           const double *r, double *z);
/* the points' part of dp from its cameras' part (eq. 23) */
void sbai_pcg_back_substitute(const struct sbai_problem *pb,
                              const struct sbai_normal *ne, void *state,
                              double *dp);
/* ||J dp||^2 over pb's measurements (dg: the shared blocks' step) */
double sbai_pcg_jdp2(const struct sbai_problem *pb, const double *jac,
                     const double *dp, const double *dg);
/* the envelope solver's factorization work over the dense one's, in (0,
   1] (solver_envelope.c); the same for an envelope env of S */
double sbai_envelope_fill(const void *state);
struct sbai_env;
double sbai_envelope_fill_of(const struct sbai_env *env);

/* ---- the step around a factorization of S (solver_direct.c) ---- */
/* The factorization half of a Cholesky solver. */
struct sbai_direct_ops {
  /* lay S's storage out for bs active camera parameters: 0 or SBA_ERROR */
  int (*layout)(void *fs, int bs);
  /* the storage S is formed in (as laid out) */
  const struct sbai_store *(*store)(void *fs);
  /* factor S and solve S x = rhs in place of rhs, for nrhs right-hand
     sides one after the other (S's order apart): enum sbai_status */
  int (*factor_solve)(void *fs, double *rhs, int nrhs, int nthreads);
};
/* A whole step of a Cholesky solver: active parameters, elimination,
   factor_solve, back substitution, dL = dp^T (mu dp + g). */
struct sbai_schur;
int sbai_direct_solve(struct sbai_schur *sc, const struct sbai_direct_ops *ops,
                      void *fs, const struct sbai_problem *pb,
                      const struct sbai_normal *ne,
                      const struct sbai_solve_in *in, double *dp,
                      struct sbai_solve_out *out);

#endif /* SBA_SOLVER_H */
