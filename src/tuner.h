/*
 * tuner.h: the automatic thread count of an adjustment
 * (sba_options.nthreads == 0).
 *
 * Threads pay only when a phase has work enough and the cores are free.
 * On a machine where other jobs hold cores, OpenMP's workers wait for the
 * core they share (libgomp's default is to spin first), and every parallel
 * region costs up to a scheduling slice.  Since no result depends on the
 * thread count, each iteration may run on one thread or on all, and the
 * choice is made by measuring the call's own phases:
 * - problems whose parallel phases (the normal equations, forming the
 *   reduced camera system) take under SBAI_TUNE_MIN_WORK floating-point
 *   operations an iteration, as counted from the problem's structure, stay
 *   on one thread: a trial would cost more than it can gain (a parallel
 *   region costs up to a scheduling slice, milliseconds, where a core is
 *   busy); counted, not timed, so that this does not depend on the load;
 * - otherwise iteration 1 runs on one thread, iterations 2 and 3 on all
 *   threads (the first warms the team up and is not counted; if it took
 *   more than SBAI_TUNE_ABORT times one thread's, the cores are busy and
 *   the trial ends there, lost) and iteration 4 on one, and
 *   from then on the faster of the two; the other is tried again for one
 *   iteration SBAI_TUNE_GAP iterations later, then twice as many each time
 *   it loses (so trials cost a bounded share of the call);
 * - "faster" compares the mean time of each phase (the projections, the
 *   Jacobian, the normal equations, a unit of solve: a direct solve, or a
 *   CG iteration with two more for a PCG solve's set-up), weighted by how
 *   often the call has run each, over each mode's latest stretch: the
 *   serial phases slowed down by spinning workers count too.  All threads
 *   win only below SBAI_TUNE_MARGIN of one thread's time: one thread is
 *   the safe choice, and a single iteration's time on a loaded machine is
 *   noisy.
 * A caller's explicit thread count is used as given (no measuring).
 */
#ifndef SBA_TUNER_H
#define SBA_TUNER_H

#include "sba_internal.h"

#define SBAI_TUNE_MIN_WORK 1e8 /* flops an iteration */
#define SBAI_TUNE_GAP 16
#define SBAI_TUNE_MARGIN 0.9
#define SBAI_TUNE_ABORT 1.5

enum { PH_FUNC, PH_JAC, PH_NORMAL, PH_SOLVE, PH_COUNT };

struct sbai_tuner {
  int nmax;              /* the most threads; 1: nothing to choose */
  int fixed;             /* the caller chose the thread count */
  int best;              /* -1 undecided, 0 one thread, 1 nmax threads */
  int next, gap;         /* the iteration of the next trial of the other */
  int mode;              /* this iteration's (0 or 1) */
  double t[2][PH_COUNT]; /* time and units of each phase in each mode's */
  long c[2][PH_COUNT];   /* latest stretch */
  double tall[PH_COUNT]; /* and over the call */
  long call[PH_COUNT];
  int most;              /* the most threads an iteration ran on */
  double work;           /* flops of an iteration's parallel phases */
  int say;               /* the verbose level of its lines (DEBUG) */
};

/* nmax >= 1 threads at most; fixed: the caller's count, always nmax;
   work: the flops of an iteration's parallel phases; say: the verbose
   level of its lines.  Returns the team of the start (before iteration
   1); tu->nmax is then the most threads the call can use (1 for too
   little work). */
int sbai_tune_init(struct sbai_tuner *tu, int nmax, int fixed, double work,
                   int say);
/* the work of the normal equations and of forming S, for the above */
double sbai_tune_work(const struct sbai_problem *pb);
/* phase ph took dt seconds for `units` units of work */
void sbai_tune_add(struct sbai_tuner *tu, int ph, double dt, long units);
/* the team of iteration k = 1, 2, ... (its choices said on lg at
   SBA_MSG_DEBUG; lg may be NULL) */
int sbai_tune_choose(struct sbai_tuner *tu, const struct sbai_log *lg, int k);

#endif /* SBA_TUNER_H */
