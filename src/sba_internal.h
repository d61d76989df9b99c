/*
 * sba_internal.h: the engine's data model, shared by the files of src/.
 *
 * One problem description (struct sbai_problem) serves the three kinds of
 * adjustment of the sba paper: motion and structure (cnp > 0, pnp > 0),
 * motion only (pnp == 0: p holds the cameras, jac the A_ij) and structure
 * only (cnp == 0: p holds the points, jac the B_ij).  With these
 * conventions the layouts of p, x, hx and jac of sba 1.6 are the same in
 * all three cases, and one Levenberg-Marquardt loop (lm.c) serves them all.
 *
 * Nothing here is visible outside the library: internal symbols use the
 * prefix sbai_ and hidden visibility; public ones are marked SBA_PUBLIC.
 */
#ifndef SBA_INTERNAL_H
#define SBA_INTERNAL_H

#include <float.h>
#include <stddef.h>
#include "sba.h"
#include "sba_ext.h"

#if defined(__GNUC__)
#define SBA_PUBLIC __attribute__((visibility("default")))
/* the small-block kernels, inlined so that constant block sizes unroll */
#define SBAI_INLINE static inline __attribute__((always_inline))
#else
#define SBA_PUBLIC
#define SBAI_INLINE static inline
#endif

/* OpenMP pragmas that vanish (without an unknown-pragma warning) in
   builds without OpenMP */
#ifdef _OPENMP
#define SBAI_OMP_(x) _Pragma(#x)
#define SBAI_OMP(x) SBAI_OMP_(x)
#else
#define SBAI_OMP(x)
#endif

/* for (i = lo; i < hi; ++i) { body } on nt OpenMP threads with the extra
   clauses (schedule, reduction), and, when nt <= 1, with no parallel
   region at all: an OpenMP runtime allocates a team for every region, even
   of one thread, and libgomp exits the process when it cannot, which a
   call on one thread must never risk. */
#define SBAI_PARALLEL_FOR(nt, clauses, i, lo, hi, ...)                        \
  do {                                                                        \
    if ((nt) > 1) {                                                           \
      SBAI_OMP(omp parallel for num_threads(nt) clauses)                      \
      for (i = (lo); i < (hi); ++i) {                                         \
        __VA_ARGS__                                                           \
      }                                                                       \
    } else {                                                                  \
      for (i = (lo); i < (hi); ++i) {                                         \
        __VA_ARGS__                                                           \
      }                                                                       \
    }                                                                         \
  } while (0)

/* a robust scale c whose square is a positive normal finite number, so
   that the costs rho(s) of sba_ext.h stay finite and meaningful */
static inline int sbai_scale_ok(double c)
{
  const double c2 = c * c;
  return c > 0.0 && c2 >= DBL_MIN && c2 <= DBL_MAX;
}

/* block sizes whose pairwise products (the sizes of A_ij, B_ij, W_ij,
   U_j, V_i and a covariance, as ints in the kernels) fit an int; cnp, pnp
   >= 0, mnp >= 1 */
static inline int sbai_blocks_ok(int cnp, int pnp, int mnp)
{
  const double c = cnp, q = pnp, r = mnp, lim = 2147483647.0;
  return r * r <= lim && c * c <= lim && q * q <= lim && r * (c + q) <= lim &&
         c * q <= lim;
}

/* callback types of the expert drivers */
typedef void (*sbai_func_t)(double *p, struct sba_crsm *idxij, int *rcidxs,
                            int *rcsubs, double *hx, void *adata);
typedef void (*sbai_fjac_t)(double *p, struct sba_crsm *idxij, int *rcidxs,
                            int *rcsubs, double *jac, void *adata);

/* ---- messages (msg.c) ---- */
/* Where a call's messages go (sba_options.message) and what it is named
   in them.  Library code writes nothing but through these. */
struct sbai_log {
  const char *who; /* the public function: the prefix of error lines */
  void (*fn)(int level, const char *text, void *data); /* NULL: stdio */
  void *data;
  int verbose; /* sbai_say writes levels 1 .. verbose */
};
/* lg for the call who with options o (NULL: defaults, verbose 0) */
void sbai_log_init(struct sbai_log *lg, const char *who,
                   const struct sba_options *o);
/* "who: " and the message, at SBA_MSG_ERROR (default: a line on stderr) */
#if defined(__GNUC__)
__attribute__((format(printf, 2, 3)))
#endif
void sbai_error(const struct sbai_log *lg, const char *fmt, ...);
/* the message as formatted, at level >= 1 when level <= verbose (default:
   a line on stdout) */
#if defined(__GNUC__)
__attribute__((format(printf, 3, 4)))
#endif
void sbai_say(const struct sbai_log *lg, int level, const char *fmt, ...);

/* ---- a distributed adjustment (libsba_mpi, src/mpi/; docs/distributed.md)
   ---- The problem of one rank: its points with all their measurements,
   the cameras it owns, and ghost copies of cameras owned elsewhere that its
   points see.  The LM loop (lm.c) runs on every rank; what it needs of the
   others comes through these hooks.  NULL in every call of libsba itself. */
struct sbai_solver_type;
struct sbai_dist {
  void *ctx;
  /* the entries [ghost_lo, ghost_hi) of p, g and dp are the ghost cameras'
     (copies of other ranks' entries, not counted in norms) */
  size_t ghost_lo, ghost_hi;
  /* v[0..n-1] := the sums (max != 0: the maxima) of the ranks' v, the
     same bits on every rank, in an order fixed for a given rank count */
  void (*reduce)(void *ctx, double *v, int n, int max);
  /* v: bs doubles per camera of the rank (owned, then ghosts); each
     camera's entries := the sum of its partials over the ranks (at the
     owner and at every ghost copy).  0, or SBA_ERROR on every rank */
  int (*cam_sum)(void *ctx, double *v, int bs);
  const struct sbai_solver_type *solver; /* of the reduced camera system */
};

struct sbai_problem {
  struct sbai_log log; /* the call's messages */
  const struct sbai_dist *dist; /* NULL, or the other ranks' hooks */
  int n, m;          /* points, cameras */
  int ncon, mcon;    /* the first ncon points, mcon cameras are fixed */
  int cnp, pnp, mnp; /* cnp == 0: structure only; pnp == 0: motion only */
  int nvis;          /* measurements */
  size_t nparams;    /* m*cnp + n*pnp + ng*gnp, the length of p */
  /* shared blocks (sba_ext.h; shared.c): ng blocks of gnp parameters at
     p + goff; cam_group[j] the block of camera j or -1; gfix NULL or ng
     flags of blocks held fixed.  The C_ij blocks (mnp x gnp) follow the
     nvis (A_ij, B_ij) blocks in jac, at jac + coff.  ng == 0: none. */
  int ng, gnp;
  const int *cam_group;
  const char *gfix;
  size_t goff, coff;

  struct sba_crsm idx; /* point-major: row i = cameras seeing point i,
                          val = measurement index (0..nvis-1) */
  /* camera-major view of the same measurements: for camera j,
     cam_meas[cam_ptr[j]..cam_ptr[j+1]-1] are its measurement indices in
     increasing point order.  Measurement k is entry k of idx (val[k] ==
     k): its camera is idx.colidx[k]. */
  int *cam_ptr, *cam_meas;

  const double *x;  /* nvis*mnp measurements */
  double *wfac;     /* NULL, or nvis lower-triangular mnp x mnp factors
                       R_ij = L_ij^-1 with Sigma_ij = L L^T, so that
                       R^T R = Sigma_ij^-1 (row-major, zeros stored) */

  sbai_func_t func;
  sbai_fjac_t fjac; /* NULL: finite differences */
  void *adata;
  int *rcidxs, *rcsubs; /* scratch for the callbacks, max(n, m) each */
  int direct_only; /* the compatible drivers: SBA_SOLVER_AUTO means exact
                      (Cholesky) solves, as sba 1.6's */
  int nthreads;    /* the most OpenMP threads of this call, >= 1 (set
                      once, by sbai_levmar, from sba_options.nthreads):
                      what per-thread scratch and work ranges are sized
                      for */
  int team;        /* the threads of the phase now running, 1 ..
                      nthreads: set by the LM loop before each phase
                      (lm.c, the automatic choice); results never depend
                      on it */
};

/* the threads a parallel region of `parts` work ranges runs on */
static inline int sbai_team(const struct sbai_problem *pb, int parts)
{
  return pb->team < parts ? pb->team : parts;
}

/* ---- large buffers (bigalloc.c) ---- */
#define SBAI_BIG_MIN ((size_t)2 << 20) /* bytes */
/* bytes of memory (aligned for double), on transparent huge pages when at
   least SBAI_BIG_MIN and the system has them; NULL when out of memory;
   freed with sbai_big_free (NULL: nothing) */
void *sbai_big_alloc(size_t bytes);
void sbai_big_free(void *buf);

/* ---- index structure (index.c: built from vmask in one scan) ---- */
/* Fills idx, cam_ptr, cam_meas, rcidxs, rcsubs.
   Returns 0, or SBA_ERROR when out of memory (nothing left allocated). */
int sbai_index_from_mask(struct sbai_problem *pb, const char *vmask);
/* The same from point-major lists (sba_ext.h's obs_ptr, obs_cam), checked:
   SBA_ERROR with a message on pb->log for an index out of range or cameras
   not strictly increasing within a point, or when out of memory. */
int sbai_index_from_lists(struct sbai_problem *pb, const int *obs_ptr,
                          const int *obs_cam);
void sbai_index_free(struct sbai_problem *pb);

/* ---- measurement weights (weights.c) ---- */
/* From covx (nvis mnp x mnp covariances) compute wfac.  Returns 0, or
   SBA_ERROR (with a message on pb->log) for a covariance that is not
   symmetric positive definite or when out of memory. */
int sbai_weights_from_cov(struct sbai_problem *pb, const double *covx);

/* ---- finite differences (fdjac.c) ---- */
/* Approximates every Jacobian block at p by central differences of func,
   perturbing one parameter of every free camera (or point) at once.
   hp and hm are nvis*mnp scratch.  The blocks of fixed cameras
   and points are set to zero.  Returns the number of func calls, or
   SBA_ERROR when out of memory. */
int sbai_fdjac(const struct sbai_problem *pb, double *p, double *hp,
               double *hm, double *jac);

/* ---- the one front door of every driver (front.c) ---- */
/* Which driver calls: sba_ext_levmar, or one of sba 1.6's three kinds of
   compatible driver (expert or simple), with sba 1.6's checks. */
enum sbai_front_mode {
  SBAI_FRONT_EXT = 0,
  SBAI_FRONT_MOTSTR = 1,
  SBAI_FRONT_MOT = 2, /* prob->pnp == 0 */
  SBAI_FRONT_STR = 3,  /* prob->cnp == 0 */
  SBAI_FRONT_PATTERN = 4 /* sba_rcs_pattern: the checks of EXT that need no
                            numbers (p, x and func are not read) */
};
/* what differs between the drivers' calls */
struct sbai_front {
  const char *who; /* the public function, named in the messages */
  int mode;        /* enum sbai_front_mode */
  int ncon, mcon;  /* compatible drivers: the first ncon points and mcon
                      cameras are fixed; ignored for EXT */
};
/* Checks prob, p and o (not yet checked; o != NULL, its message/verbose
   fields are the call's log), builds the problem, then runs sbai_levmar
   (the compatible drivers check the Jacobian first when itmax == 0).
   res may be NULL.  Returns the iteration count, or SBA_ERROR with a
   message for invalid arguments or options, or when out of memory. */
int sbai_adjust(const struct sba_problem *prob, double *p,
                const struct sba_options *o, const struct sbai_front *how,
                struct sba_result *res);
/* The first half of sbai_adjust: prob and o checked (except the numbers:
   x, covx, p), pb made (its index; no weights yet).  0, or SBA_ERROR with
   the message and nothing left allocated.  sbai_front_close frees pb. */
int sbai_front_open(struct sbai_problem *pb, const struct sba_problem *prob,
                    const double *p, const struct sba_options *o,
                    const struct sbai_front *how);
void sbai_front_close(struct sbai_problem *pb);
/* The second half's checks: x, covx and p finite, and the weights of the
   covariances (pb->wfac).  0, or SBA_ERROR with the message. */
int sbai_front_numbers(struct sbai_problem *pb, const struct sba_problem *prob,
                       const double *p);

/* ---- the Levenberg-Marquardt loop (lm.c) ---- */
/* Options of the loop: the public struct sba_options, already validated
   (front.c).  The compatible drivers use tau..eps4, itmax and
   verbose only. */
/* Runs the LM iterations of the paper's Fig. 1 on pb from p, filling res
   (never NULL here).  Returns the iteration count or SBA_ERROR (out of
   memory). */
int sbai_levmar(struct sbai_problem *pb, double *p,
                const struct sba_options *o, struct sba_result *res);
/* Checks o; 0, or SBA_ERROR with a message on lg naming the option. */
int sbai_options_check(const struct sbai_log *lg,
                       const struct sba_options *o);

/* ---- the normal equations (normal_eqs.c: paper eqs. 11-14) ---- */
/* The blocks of J^T W J and J^T W e from the whitened Jacobian blocks and
   residuals.  Blocks of fixed cameras and points are not formed. */
struct sbai_normal {
  double *U;  /* m blocks cnp x cnp (row-major, full), free cameras */
  double *V;  /* n blocks pnp x pnp, free points */
  const double *jac; /* the whitened Jacobian blocks they were built from;
                       W_ij = A_ij^T B_ij is computed from them where
                       needed, never stored */
  double *g;  /* nparams: (eps_a, eps_b) = J^T W e, zero at fixed params */
  double diagmax; /* max diagonal element of U and V (free blocks), and
                     of G */
  /* shared blocks (pb->ng > 0, shared.c), else NULL: */
  double *G;  /* ng blocks gnp x gnp: sum of C_ij^T C_ij of the block */
};
int sbai_normal_alloc(const struct sbai_problem *pb, struct sbai_normal *ne);
void sbai_normal_free(struct sbai_normal *ne);
/* jac, e: whitened blocks and residuals.  Fills ne. */
void sbai_normal_build(const struct sbai_problem *pb, const double *jac,
                       const double *e, struct sbai_normal *ne);

/* The linearization at p alone, as the LM loop makes it (lm.c), for the
   covariance (covariance.c): e the residuals and jac the Jacobian blocks,
   whitened by the covariances, scaled by sqrt(rho'(s)) with a robust cost
   (sw, else NULL), fixed cameras' and points' blocks zero, no Marquardt
   scaling; ne the normal equations of them; cost and plain sum of squared
   errors at p. */
struct sbai_linear {
  double *e, *jac, *sw;
  struct sbai_normal ne;
  double cost, sqerror;
};
/* 0, or SBA_ERROR with a message (out of memory, not finite at p); lin is
   then empty */
int sbai_linearize(const struct sbai_problem *pb, const struct sba_options *o,
                   double *p, struct sbai_linear *lin);
void sbai_linear_free(struct sbai_linear *lin);

/* ---- shared blocks (shared.c) ---- */
/* G and the shared part of g from the whitened jac and e (called by
   sbai_normal_build when pb->ng > 0); G's diagonal into ne->diagmax */
void sbai_shared_normal(const struct sbai_problem *pb, const double *jac,
                        const double *e, struct sbai_normal *ne);
/* The border of the reduced system of the free cameras: with V*_i =
   V_i + mu I and Z_ih = sum_{j in block h} B_ij^T C_ij,
     E = Y - W V*^-1 Z   (rows: the camera parameters, placed by rowof),
     F0 = G + mu I - Z^T V*^-1 Z,   rg = eps_g - Z^T V*^-1 eps_b,
   the border of S (Triggs et al. section 6.1's arrowhead).  nr rows;
   rowof[j] the first row of camera j or -1 (not in S), pos[a] the row
   offset of its parameter a or -1 (inactive).  E: nr x ncols column by
   column (ncols = ng*gnp), F0 ncols x ncols (full), rg ncols.  Without
   points (pnp == 0) Z is 0.  0, 1 when a V*_i is not positive definite,
   SBA_ERROR when out of memory. */
int sbai_border_form(const struct sbai_problem *pb,
                     const struct sbai_normal *ne, double mu, size_t nr,
                     const int *rowof, const int *pos, double *E,
                     double *F0, double *rg);
/* The border eliminated last: given X = S^-1 E (nr x ncols) and y = S^-1
   ra, F = F0 - E^T X, dg = F^-1 (rg - E^T y), y -= X dg (then da).  dg
   (ncols) is zero for fixed blocks.  0, or 1 when F is not positive
   definite; F0 and rg are overwritten. */
int sbai_border_finish(const struct sbai_problem *pb, size_t nr,
                       const double *E, const double *X, double *F0,
                       double *rg, double *y, double *dg);
/* gb := gb - Z dg: the points' right-hand sides with the shared step
   (sum over each point's measurements of B_ij^T C_ij dg_h) */
void sbai_shared_point_rhs(const struct sbai_problem *pb, const double *jac,
                           const double *dg, double *gb);

/* ---- the reduced camera system ----
   solver.h: the interface of its solvers; schur.h: the elimination of the
   points; schur_store.h: the storage of S; smallmat.h: small kernels. */

/* The block sizes (cnp, pnp, mnp) for which the inner loops of the
   normal equations (normal_eqs.c) and of PCG (solver_pcg.c) are compiled
   with constants, so that the small products unroll: BAL's cameras (9),
   and the Euclidean demo's with fixed, varying, varying and distorted
   intrinsics (6, 11, 16), with 3D points and 2D measurements.  X(a, b, C,
   P, M) is expanded for each; a and b are passed through. */
#define SBAI_BLOCK_SIZES(X, a, b)                                             \
  X(a, b, 9, 3, 2) X(a, b, 6, 3, 2) X(a, b, 11, 3, 2) X(a, b, 16, 3, 2)

#endif /* SBA_INTERNAL_H */
