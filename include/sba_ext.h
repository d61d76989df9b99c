/*
 * sba_ext.h: the extended interface, past sba 1.6.
 *
 * One driver, sba_ext_levmar(), adjusts motion and structure, motion only
 * or structure only, with options in a struct whose defaults come from
 * sba_options_default() (so that new options never break callers), a
 * result struct with everything sba's info[] holds plus per-phase timings,
 * a per-iteration callback that may stop the adjustment, any set of fixed
 * cameras and points, a choice of damping, robust cost functions (Triggs et
 * al., "Bundle Adjustment - A Modern Synthesis", section 3.3 and 4.3), and
 * observations given either by sba's dense mask or as sparse point-major
 * lists, so that nothing of size n*m is needed.
 *
 * The callbacks are those of sba's expert drivers (sba.h).  The compatible
 * drivers of sba.h keep sba 1.6's behaviour exactly; this interface is where
 * the improvements that change iterates live.  See docs/api.md.
 *
 * Copyright (c) 2026 The sba developers.  BSD-2-Clause, see LICENSE.
 */
#ifndef SBA_EXT_H
#define SBA_EXT_H

#include <stddef.h> /* size_t */

#include "sba.h"

#ifdef __cplusplus
extern "C" {
#endif

/* damping of the augmented normal equations */
#define SBA_DAMP_ADDITIVE 0  /* sba's: J^T J + mu I */
#define SBA_DAMP_MARQUARDT 1 /* J^T J + mu D, D = diag(J^T J) floored at
                                1e-6 of its largest value in the call:
                                scale invariant */

/* robust cost rho(s) of a measurement's squared (Mahalanobis) error s */
#define SBA_ROBUST_NONE 0   /* rho(s) = s */
#define SBA_ROBUST_HUBER 1  /* s <= c^2: s; else 2 c sqrt(s) - c^2 */
#define SBA_ROBUST_CAUCHY 2 /* c^2 log(1 + s / c^2) */

/* how the reduced camera system S da = rhs is solved */
#define SBA_SOLVER_AUTO 0   /* by predicted work: Cholesky up to ~3000
                               camera parameters, and beyond where an
                               exact solve costs about what 20 CG
                               iterations do (a sequence's banded S);
                               PCG else (docs/algorithm.md) */
#define SBA_SOLVER_DENSE 1  /* S formed, dense Cholesky (LAPACK) */
#define SBA_SOLVER_SPARSE 2 /* S formed on the block pattern of camera
                               pairs sharing points, envelope Cholesky */
#define SBA_SOLVER_PCG 3    /* conjugate gradients, S applied implicitly,
                               block-Jacobi preconditioner */
#define SBA_SOLVER_CHOLMOD 4 /* S formed, CHOLMOD's sparse Cholesky on its
                               block pattern with a fill-reducing ordering
                               (SPARSE when built without CHOLMOD) */

/* Why the adjustment stopped: sba 1.6's reasons 1..7 (info[6]) and ours,
   8 to 10.  sba_stop_text() gives a short text for each. */
enum sba_stop_reason {
  SBA_STOP_SMALL_GRADIENT = 1, /* ||J^T e||_inf <= eps1 */
  SBA_STOP_SMALL_DP = 2,       /* ||dp|| <= eps2 ||p|| */
  SBA_STOP_ITMAX = 3,          /* itmax iterations */
  SBA_STOP_SMALL_REDUCTION = 4, /* ||e|| fell by less than eps4 ||e||, or
                                   no step can lower the cost by more than
                                   its rounding noise */
  SBA_STOP_SMALL_ERROR = 5,    /* ||e|| <= eps3 */
  SBA_STOP_DAMPING = 6,        /* the damping cannot grow further: no step
                                  lowers the cost */
  SBA_STOP_NONFINITE = 7,      /* a prediction or Jacobian is not finite */
  SBA_STOP_CALLBACK = 8,       /* the iteration callback asked to stop */
  SBA_STOP_STAGNATION = 9,     /* the cost fell by less than stall_tol
                                  over stall_window accepted steps */
  SBA_STOP_NULL_SPACE = 10     /* stagnation as 9, the steps lying in the
                                  null space of J: large steps with a
                                  negligible predicted reduction (the
                                  parameters drift along the gauge or
                                  another direction the measurements do
                                  not determine) */
};

/* A short text (no newline) for reason r of enum sba_stop_reason, or
   "unknown stop reason" for any other value; never NULL, static. */
extern const char *sba_stop_text(int r);

/* Levels of the messages the library writes (sba_options.message). */
enum sba_message_level {
  SBA_MSG_ERROR = 0, /* why a call failed (bad argument, out of memory) */
  SBA_MSG_INFO = 1,  /* verbose >= 1: the progress of the adjustment */
  SBA_MSG_DEBUG = 2  /* verbose >= 2: every step tried */
};

/* What the iteration callback sees: the initial state (iteration 0, before
   any step), then the state after each iteration, the last one included.
   The members up to p are those of version 3; the rest were added in 4. */
struct sba_iteration {
  int iteration;     /* 0 (the start), 1, 2, ... */
  double error;      /* cost at the current estimate: the sum of rho(s) over
                        the measurements, s the squared (Mahalanobis) error;
                        rho(s) = s without a robust cost */
  double mu;         /* damping after the iteration */
  double dp_norm2;   /* ||dp||^2 of the last step tried (0 at the start) */
  int accepted;      /* the iteration ended with an accepted step */
  const double *p;   /* the current estimate (read only) */
  double sqerror;    /* the plain sum of s at the current estimate */
  double grad_inf;   /* ||J^T e||_inf at the current estimate */
  double elapsed;    /* wall-clock seconds since the call began */
  int solves;        /* linear systems solved in this iteration */
  long cg_iterations; /* CG iterations of those solves (PCG; else 0) */
  int stop_reason;   /* 0, or the SBA_STOP_* that ends the call after this
                        iteration (the callback's return is then ignored) */
};

struct sba_options {
  double tau;  /* initial damping mu = tau * max diag(J^T J); default 1e-3 */
  double eps1; /* stop when ||J^T e||_inf <= eps1; default 1e-12 */
  double eps2; /* stop when ||dp|| <= eps2 ||p||; default 1e-12 */
  double eps3; /* stop when ||e|| <= eps3; default 1e-12 */
  double eps4; /* stop when (||e|| - ||e_new||) < eps4 ||e||; default 0 */
  int itmax;   /* at most this many iterations; default 100 */
  int verbose; /* 0 silent (default); 1 a line per iteration on stdout;
                  2 also every step tried and the thread choices */
  int damping; /* SBA_DAMP_*; default SBA_DAMP_ADDITIVE */
  int robust;  /* SBA_ROBUST_*; default SBA_ROBUST_NONE */
  double robust_scale;          /* c, in the units of x (pixels), or of the
                                   whitened errors with covariances; default 1 */
  const double *robust_scales;  /* NULL, or one c per measurement */
  const char *cam_fixed;  /* NULL, or m flags: nonzero holds camera j fixed */
  const char *pt_fixed;   /* NULL, or n flags: nonzero holds point i fixed */
  /* called with the initial state and after every iteration (struct
     sba_iteration); a nonzero return stops with SBA_STOP_CALLBACK.  NULL:
     none. */
  int (*callback)(const struct sba_iteration *it, void *cbdata);
  void *cbdata;
  int linear_solver; /* SBA_SOLVER_*; default SBA_SOLVER_AUTO */
  double pcg_eta;    /* PCG: the forcing sequence's largest relative
                        residual, eta_k = min(pcg_eta, sqrt(||g_k||/||g_0||));
                        default 0.1 */
  int pcg_maxit;     /* PCG: most CG iterations per step; default 500 */
  int nthreads;      /* OpenMP threads of the adjustment: 0 (default)
                        automatic: one, or the OpenMP default
                        (OMP_NUM_THREADS, else one per core) where this
                        call measures that they pay (docs/api.md);
                        n >= 1: n (at most the OpenMP default).  Results
                        do not depend on it.  Without OpenMP: one. */
  /* Where the library's messages go: NULL (default) writes errors
     (SBA_MSG_ERROR) to stderr and the verbose lines to stdout, as sba
     1.6's drivers do; otherwise each message, one line of text without
     its newline, is passed here with its level (enum sba_message_level)
     and nothing is printed.  Verbose levels above `verbose` are never
     produced. */
  void (*message)(int level, const char *text, void *msgdata);
  void *msgdata;
  /* added in version 4: stop with SBA_STOP_STAGNATION (or, when the
     steps lay in the null space of J, SBA_STOP_NULL_SPACE) when the cost
     fell by less than stall_tol times itself over the last stall_window
     iterations that accepted a step.  Default 1e-4 and 10: ends the slow
     crawl of ill-conditioned and degenerate problems along a flat valley
     (docs/api.md); stall_tol 0: never (the compatible drivers' rule).
     stall_window >= 1. */
  double stall_tol;
  int stall_window;
  /* added in version 5: NULL (default), or ng flags: nonzero holds that
     shared block (sba_problem.ng) fixed */
  const char *shared_fixed;
  /* added in version 6: nonzero backtracks a rejected step along its
     direction (one func call at p + alpha dp, alpha in [0.1, 0.5]) before
     mu grows (docs/algorithm.md, section 6): fewer linear systems where
     the nonlinearity holds mu near a critical value (a city with outliers
     and a robust cost: eucsbademo --bal turns it on).  Default 0: the
     steps of the compatible drivers. */
  int backtrack;
};

struct sba_result {
  double info[SBA_INFOSZ]; /* exactly as sba's info[] (sba.h) */
  double initial_error;    /* cost at the initial p (= info[0]) */
  double final_error;      /* cost at the final p (= info[1]) */
  double initial_sqerror;  /* plain sum of squared (Mahalanobis) errors */
  double final_sqerror;
  int iterations, stop_reason;
  int linear_solver;  /* the SBA_SOLVER_* used (never AUTO) */
  long cg_iterations; /* PCG: CG iterations in all */
  /* wall-clock seconds */
  double time_total, time_func, time_jac, time_normal, time_solve;
  /* added in version 4: */
  int cameras, points;    /* of the problem (m, n) */
  long measurements;      /* image points */
  long parameters;        /* free parameters: those of the cameras and
                             points not held fixed */
  int accepted, rejected; /* steps: accepted, and tried but rejected (a
                             system not positive definite included) */
  int threads;            /* the most threads an iteration ran on */
};
/* (sba_result.parameters counts the free shared parameters too.) */

/* A report of a finished adjustment as text, in the manner of
   snprintf: the text (lines ending in newline) is written into buf, at
   most size bytes with its terminating NUL (buf may be NULL when size
   is 0); returns the length of the whole text, so that a buffer of that
   plus one holds it.  full == 0: one line (sizes, iterations, the final
   cost, the stop reason); full != 0: a table with the problem's size, the
   solver and threads, iterations, accepted and rejected steps, initial
   and final cost and sum of squared errors (and their means per
   measurement), the stop reason in words, the time of each phase, and CG
   iterations.  r NULL: returns 0 and writes "" (if size > 0). */
extern size_t sba_report(const struct sba_result *r, int full, char *buf,
                         size_t size);

/* The observations and the model. */
struct sba_problem {
  int n, m;          /* points, cameras */
  int cnp, pnp, mnp; /* pnp == 0: motion only (p holds the cameras);
                        cnp == 0: structure only (p holds the points) */
  /* which camera sees which point: either the dense mask of sba (n*m,
     vmask[i*m+j]), or point-major lists: the cameras of point i are
     obs_cam[obs_ptr[i] .. obs_ptr[i+1]-1], strictly increasing.  Exactly
     one of the two must be given. */
  const char *vmask;
  const int *obs_ptr; /* n+1 offsets, obs_ptr[0] == 0 */
  const int *obs_cam;
  const double *x;    /* measurements, point-major, cameras increasing */
  const double *covx; /* NULL, or an mnp x mnp covariance per measurement */
  void (*func)(double *p, struct sba_crsm *idxij, int *rcidxs, int *rcsubs,
               double *hx, void *adata);
  void (*fjac)(double *p, struct sba_crsm *idxij, int *rcidxs, int *rcsubs,
               double *jac, void *adata); /* NULL: finite differences */
  void *adata;
  /* added in version 5: parameters shared by several cameras (intrinsics
     common to the images of one physical camera, a rig's relative poses).
     ng blocks of gnp parameters each, held in p after the points (p: m*cnp
     camera, n*pnp point, then ng*gnp shared parameters); cam_group[j] is
     the block camera j uses, or -1 for none.  fjac then writes, after the
     nvis (A_ij, B_ij) blocks of sba's layout, nvis blocks C_ij = dx_ij/dg
     (mnp x gnp, row-major, in the same measurement order) for the block g
     of measurement ij's camera (zeros for a camera without one).
     ng == 0 (a zeroed struct): none, as before; gnp and cam_group are then
     not read.  See docs/api.md, "Shared parameters". */
  int ng, gnp;
  const int *cam_group; /* m entries in -1 .. ng-1 */
};

/* Fills o with the defaults listed above. */
extern void sba_options_default(struct sba_options *o);

/* Adjusts p (m*cnp camera then n*pnp point parameters).  opt NULL: the
   defaults; res may be NULL.  Returns the number of iterations, or
   SBA_ERROR (with a message: a line on stderr unless opt->message is set)
   for invalid arguments or options, or when out of memory. */
extern int sba_ext_levmar(const struct sba_problem *prob, double *p,
                          const struct sba_options *opt,
                          struct sba_result *res);

/* ---- the pattern of the reduced camera system (rcs_pattern.c) ----
   S (sba paper eq. 21) has a block row and column per free camera; block
   (J, K) is nonzero when the cameras at J and K see a common free point.
   sba_rcs_pattern() gives, for a problem and options as sba_ext_levmar
   takes them, without adjusting anything (x, covx, func, fjac and adata
   are not read, nor called): the solver sba_ext_levmar would use, the
   order of the cameras in its factorization, the block pattern of S's
   lower triangle in that order, and that of the Cholesky factor L
   (S = L L^T).  Each pattern is by block rows: row K holds the columns
   idx[ptr[K] .. ptr[K+1]-1], increasing, the last one K.  L's pattern:
   SBA_SOLVER_SPARSE, the envelope (each row from its first block of S to
   the diagonal: what the envelope solver stores); SBA_SOLVER_CHOLMOD, the
   exact symbolic factor in CHOLMOD's order (CHOLMOD's supernodes may
   store some zeros more); SBA_SOLVER_DENSE, the full triangle, or the
   diagonal for motion only (the block-diagonal solver); SBA_SOLVER_PCG:
   none (no factorization; l_ptr, l_idx NULL, l_blocks 0).  Held cameras
   and points (cam_fixed, pt_fixed) are not unknowns of S: the pattern is
   that of the free ones. */
struct sba_rcs_pattern {
  int solver;     /* SBA_SOLVER_* (never AUTO), as sba_result's */
  int ncams;      /* block rows of S: the free cameras (0 when cnp == 0) */
  int block_size; /* numbers per block row and column: cnp */
  int *order;     /* ncams: order[K] = the camera (0 .. m-1) at block K;
                     the camera order for dense and PCG */
  size_t s_blocks, l_blocks; /* blocks of S's lower triangle and of L,
                                diagonal included; the fill is their
                                difference */
  size_t *s_ptr;  /* ncams + 1 */
  int *s_idx;     /* s_blocks */
  size_t *l_ptr;  /* ncams + 1, or NULL (PCG) */
  int *l_idx;     /* l_blocks, or NULL (PCG) */
  /* added in version 6: the border of the shared blocks (sba_problem.ng >
     0; else 0 and NULL), ordered after the cameras (Triggs et al.
     section 6.1's arrowhead): border block B, of border_size (gnp) rows
     and columns, is the free shared block border[B]; its coupling E to
     the cameras has the camera blocks e_idx[e_ptr[B] .. e_ptr[B+1]-1]
     (increasing, in the order above): the cameras of the block, and
     those that see a free point that one of them sees.  The border's own
     blocks (F0, ng gnp square) are dense, and so are the factor's border
     rows (the factor is [L 0; (L^-1 E)^T chol(F)]). */
  int nborder, border_size;
  int *border;    /* nborder */
  size_t *e_ptr;  /* nborder + 1 */
  int *e_idx;     /* e_ptr[nborder] */
};

/* Fills *pat (its arrays allocated by the library: free them with
   sba_rcs_pattern_free).  opt NULL: the defaults.  Returns 0, or
   SBA_ERROR (with a message, as sba_ext_levmar's: prob or pat NULL, the
   sizes, observations and options that sba_ext_levmar refuses, out of
   memory), *pat then empty and nothing allocated. */
extern int sba_rcs_pattern(const struct sba_problem *prob,
                           const struct sba_options *opt,
                           struct sba_rcs_pattern *pat);
/* Frees pat's arrays and empties it; NULL or an empty pattern: nothing. */
extern void sba_rcs_pattern_free(struct sba_rcs_pattern *pat);

#ifdef __cplusplus
}
#endif

#endif /* SBA_EXT_H */
