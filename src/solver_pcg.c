/*
 * solver_pcg.c: the reduced camera system solved by preconditioned conjugate
 * gradients with S applied implicitly, never formed (sba paper eq. 21;
 * Triggs et al. section 7 on iterative methods, conjugate gradients and
 * preconditioning):
 *
 *   S x = U* x - W V*^-1 W^T x,
 *   W^T x |_i = sum_j B_ij^T (A_ij x_j),   W t |_j = sum_i A_ij^T (B_ij t_i),
 *
 * so one product costs four small matrix-vector products per measurement
 * and nothing of size nvis*cnp*pnp (W, Y) or (m*cnp)^2 (S) is stored.  The
 * preconditioner is block Jacobi on the camera blocks of S,
 *   S_jj = U*_j - sum_i W_ij V*_i^-1 W_ij^T,
 * each factored by Cholesky.  CG starts from 0 and stops when
 * ||r|| <= eta ||b||: every iterate then lowers the quadratic model, so the
 * LM step (with the points back-substituted exactly, eq. 23) is a descent
 * step however early CG stops; the caller chooses eta by a forcing
 * sequence (inexact Newton) and computes the gain ratio from the model's
 * actual reduction, 2 g^T dp - ||J dp||^2.
 *
 * Each product is one pass over the points (their Jacobian blocks read
 * once, in storage order), the camera sums accumulated in partial arrays of
 * fixed chunks of points and added in chunk order; the per-camera and
 * per-point loops write each output from one thread: results do not depend
 * on the thread count.
 *
 * With shared blocks (shared.c) CG runs on the bordered system [S E; E^T
 * F0] of the cameras and the shared blocks: E (nc x ng gnp) and F0 are
 * formed (small), S stays implicit.  The preconditioner is the arrowhead
 * [M E; E^T F0], M the block-Jacobi camera blocks, applied exactly by
 * block elimination (X = M^-1 E and the factor of F0 - E^T X made once per
 * solve, two products with E or X per application), which keeps the
 * border's coupling to every camera; F0 alone as one more block would
 * leave it out (and on a city of 1000 cameras took twice the CG
 * iterations).  Should F0 - E^T X not be positive definite, F0 alone.
 */
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "smallmat.h"
#include "solver.h"

#define PCG_NCHUNK 16 /* fixed point ranges of the accumulations */
#define PCG_MAXB 32   /* largest cnp, pnp, mnp the PCG solver takes */

struct sbai_pcg {
  double *Vinv; /* n blocks pnp x pnp: (V_i + mu I)^-1 */
  double *M;    /* m blocks cnp x cnp: Cholesky factors of S_jj */
  double *t;    /* n*pnp point vector */
  double *vec;  /* 5 camera vectors of m*cnp: b, r, z, d, q */
  double *part; /* nchunk partial sums of camera vectors or blocks */
  int nchunk;   /* fixed ranges of points accumulated separately */
  int nt;       /* OpenMP threads */
  size_t ncols;  /* ng*gnp: the border's columns (0: none) */
  double *E;     /* the border: nc x ncols, column by column, then F0
                    (ncols^2), the factor of the preconditioner's border
                    block (ncols^2), rg (ncols), dg, X = M^-1 E (nc x
                    ncols) */
  int arrow;     /* the preconditioner is the arrowhead [M E; E^T F0]
                    (else blockdiag(M, F0)) */
  int *rowof;    /* m + cnp: rows of the cameras, positions (identity) */
  double eta_max; /* the forcing sequence's largest relative residual */
  int maxit;    /* most CG iterations per solve */
  int nown;     /* the cameras 0 .. nown-1 are this rank's (all, but in a
                   distributed solve: sbai_pcg_set_owned); the others are
                   ghosts, whose products and blocks are partial sums
                   without U*, eps_a */
};

int sbai_pcg_applies(const struct sbai_problem *pb)
{
  return pb->cnp > 0 && pb->pnp > 0 && pb->cnp <= PCG_MAXB &&
         pb->pnp <= PCG_MAXB && pb->mnp <= PCG_MAXB;
}

static void pcg_free(void *state)
{
  struct sbai_pcg *w = state;
  if (!w) return;
  free(w->Vinv);
  free(w->M);
  free(w->t);
  free(w->vec);
  free(w->part);
  free(w->E);
  free(w->rowof);
  free(w);
}

static int pcg_alloc(void **state, const struct sbai_problem *pb,
                     const struct sba_options *o)
{
  const size_t nc = (size_t)pb->m * pb->cnp, cnp = (size_t)pb->cnp;
  const size_t pnp = (size_t)pb->pnp;
  struct sbai_pcg *w = calloc(1, sizeof *w);
  *state = w;
  if (!w) return SBA_ERROR;
  w->nt = pb->nthreads > 1 ? pb->nthreads : 1;
  w->eta_max = o->pcg_eta;
  w->maxit = o->pcg_maxit;
  w->nown = pb->m;
  w->Vinv = malloc(((size_t)pb->n * pnp * pnp + 1) * sizeof(double));
  w->M = malloc(((size_t)pb->m * cnp * cnp + 1) * sizeof(double));
  w->t = malloc(((size_t)pb->n * pnp + 1) * sizeof(double));
  w->ncols = (size_t)pb->ng * pb->gnp;
  w->vec = malloc((5 * (nc + w->ncols) + 1) * sizeof(double));
  if (w->ncols) {
    const size_t nb = w->ncols;
    size_t j;
    w->E = malloc(((2 * nc + 2 * nb + 2) * nb + 1) * sizeof(double));
    w->rowof = malloc(((size_t)pb->m + cnp + 1) * sizeof(int));
    if (!w->E || !w->rowof) {
      pcg_free(w);
      *state = NULL;
      return SBA_ERROR;
    }
    for (j = 0; j < (size_t)pb->m; ++j)
      w->rowof[j] = (int)j < pb->mcon ? -1 : (int)(j * cnp);
    for (j = 0; j < cnp; ++j) w->rowof[pb->m + j] = (int)j;
  }
  /* as many chunks as fit 4M doubles of partial sums, at most PCG_NCHUNK */
  w->nchunk = PCG_NCHUNK;
  while (w->nchunk > 1 && (double)w->nchunk * pb->m * cnp * cnp > 4194304.0)
    w->nchunk /= 2;
  if (w->nchunk > pb->n - pb->ncon) w->nchunk = pb->n - pb->ncon;
  if (w->nchunk < 1) w->nchunk = 1;
  w->part = malloc(((size_t)w->nchunk * pb->m * cnp * (cnp > 1 ? cnp : 1) + 1) *
                   sizeof(double));
  if (!w->Vinv || !w->M || !w->t || !w->vec || !w->part) {
    pcg_free(w);
    *state = NULL;
    return SBA_ERROR;
  }
  return 0;
}

/* the loops, on the phase's threads, at most w->nt (none with one:
   SBAI_PARALLEL_FOR) */
#define PCG_FOR(i, lo, hi, ...)                                               \
  SBAI_PARALLEL_FOR(sbai_team(pb, w->nt), schedule(static), i, lo, hi, __VA_ARGS__)
#define PCG_FOR_OR(i, lo, hi, ...)                                            \
  SBAI_PARALLEL_FOR(sbai_team(pb, w->nt), schedule(static) reduction(| : fail), i, lo, hi,  \
                    __VA_ARGS__)

/* s = gb_i + sum_j B_ij^T (A_ij x_j) over the free cameras of point i
   (x == NULL: gb_i; gb == NULL: 0) */
SBAI_INLINE void point_s(const struct sbai_problem *pb, const double *jac,
                         const double *x, const double *gb, double *s, int i,
                         const int cnp, const int pnp, const int mnp)
{
  const size_t jstride = (size_t)mnp * (cnp + pnp);
  double u[PCG_MAXB];
  int k, c;
  for (c = 0; c < pnp; ++c) s[c] = gb ? gb[(size_t)i * pnp + c] : 0.0;
  if (x)
    for (k = pb->idx.rowptr[i]; k < pb->idx.rowptr[i + 1]; ++k) {
      const int j = pb->idx.colidx[k];
      const double *A = jac + (size_t)k * jstride;
      if (j < pb->mcon) continue;
      sbai_btax(s, A, A + mnp * cnp, x + (size_t)j * cnp, u, cnp, pnp, mnp,
                0);
    }
}

/* point i: t_i = V*_i^-1 (gb_i + sum_j B_ij^T (A_ij x_j)), x over all
   cameras (the fixed ones skipped); x == NULL: t_i = V*_i^-1 gb_i.  t may
   be gb: each point reads its own entries before writing them. */
SBAI_INLINE void point_body(const struct sbai_problem *pb, const double *jac,
                            const struct sbai_pcg *w, const double *x,
                            const double *gb, double *t, int i, const int cnp,
                            const int pnp, const int mnp)
{
  double s[PCG_MAXB];
  point_s(pb, jac, x, gb, s, i, cnp, pnp, mnp);
  sbai_matvec(t + (size_t)i * pnp, w->Vinv + (size_t)i * pnp * pnp, s, pnp,
              pnp);
}

/* point i's share of S x (x != NULL) or of the right-hand side (x ==
   NULL, gb given): t = V*_i^-1 (gb_i + sum_j B_ij^T A_ij x_j), then
   y_j -= A_ij^T B_ij t for each free camera j seeing it.  One pass over the
   point's Jacobian blocks, which stay in cache between the two halves. */
SBAI_INLINE void point_S(const struct sbai_problem *pb, const double *jac,
                         const struct sbai_pcg *w, const double *x,
                         const double *gb, double *y, int i, const int cnp,
                         const int pnp, const int mnp)
{
  const size_t jstride = (size_t)mnp * (cnp + pnp);
  const int k0 = pb->idx.rowptr[i], k1 = pb->idx.rowptr[i + 1];
  double s[PCG_MAXB], t[PCG_MAXB], u[PCG_MAXB];
  int k;
  point_s(pb, jac, x, gb, s, i, cnp, pnp, mnp);
  sbai_matvec(t, w->Vinv + (size_t)i * pnp * pnp, s, pnp, pnp);
  for (k = k0; k < k1; ++k) {
    const int j = pb->idx.colidx[k];
    const double *A = jac + (size_t)k * jstride;
    if (j < pb->mcon) continue;
    sbai_sub_atbt(y + (size_t)j * cnp, A, A + mnp * cnp, t, u, cnp, pnp, mnp);
  }
}

/* point i's share of the preconditioner: M_j -= W_ij V*_i^-1 W_ij^T
   (lower triangle), W_ij = A_ij^T B_ij, for each free camera j */
SBAI_INLINE void point_M(const struct sbai_problem *pb, const double *jac,
                     const struct sbai_pcg *w, double *Mp, int i,
                     const int cnp, const int pnp, const int mnp)
{
  const size_t jstride = (size_t)mnp * (cnp + pnp);
  const double *Vi = w->Vinv + (size_t)i * pnp * pnp;
  double Wb[PCG_MAXB * PCG_MAXB], Z[PCG_MAXB * PCG_MAXB];
  int k, a, c, t;
  for (k = pb->idx.rowptr[i]; k < pb->idx.rowptr[i + 1]; ++k) {
    const int j = pb->idx.colidx[k];
    double *M = Mp + (size_t)j * cnp * cnp;
    if (j < pb->mcon) continue;
    sbai_w_block(jac + (size_t)k * jstride, cnp, pnp, mnp, Wb); /* A^T B */
    for (a = 0; a < cnp; ++a) /* Z = W V*^-1 */
      for (c = 0; c < pnp; ++c) {
        double v = 0.0;
        for (t = 0; t < pnp; ++t) v += Wb[a * pnp + t] * Vi[t * pnp + c];
        Z[a * pnp + c] = v;
      }
    for (a = 0; a < cnp; ++a) /* M -= Z W^T */
      for (c = 0; c <= a; ++c) {
        double v = 0.0;
        for (t = 0; t < pnp; ++t) v += Z[a * pnp + t] * Wb[c * pnp + t];
        M[a * cnp + c] -= v;
      }
  }
}

/* The free points are cut into w->nchunk fixed contiguous ranges, each
   accumulating into its own partial camera array; the partials are then
   added in chunk order.  The chunks depend on the problem only, so the
   sums, and the results, do not depend on the number of threads.  The
   loops are compiled with the block sizes as constants for the common
   models (BAL's 9, the Euclidean demo's 6, 11 and 16 camera parameters;
   3 point parameters; 2 per measurement), so that the small products
   unroll, and once generic. */
#define DEFINE_LOOPS(SUF, CNP, PNP, MNP)                                      \
  static void points_loop##SUF(const struct sbai_problem *pb,                 \
                               const double *jac, const struct sbai_pcg *w,   \
                               const double *x, const double *gb, double *t)  \
  {                                                                           \
    int i;                                                                    \
    PCG_FOR(i, pb->ncon, pb->n,                                               \
            point_body(pb, jac, w, x, gb, t, i, CNP, PNP, MNP););             \
  }                                                                           \
  static void chunks_S##SUF(const struct sbai_problem *pb, const double *jac, \
                            const struct sbai_pcg *w, const double *x,        \
                            const double *gb, size_t len)                     \
  {                                                                           \
    int c;                                                                    \
    PCG_FOR(c, 0, w->nchunk,                                                  \
      double *y = w->part + (size_t)c * len;                                  \
      int i, i1 = chunk_end(pb, w, c);                                        \
      memset(y, 0, len * sizeof(double));                                     \
      for (i = chunk_end(pb, w, c - 1); i < i1; ++i)                          \
        point_S(pb, jac, w, x, gb, y, i, CNP, PNP, MNP););                    \
  }                                                                           \
  static void chunks_M##SUF(const struct sbai_problem *pb, const double *jac, \
                            const struct sbai_pcg *w, size_t len)             \
  {                                                                           \
    int c;                                                                    \
    PCG_FOR(c, 0, w->nchunk,                                                  \
      double *y = w->part + (size_t)c * len;                                  \
      int i, i1 = chunk_end(pb, w, c);                                        \
      memset(y, 0, len * sizeof(double));                                     \
      for (i = chunk_end(pb, w, c - 1); i < i1; ++i)                          \
        point_M(pb, jac, w, y, i, CNP, PNP, MNP););                           \
  }

/* one past the last point of chunk c (c = -1: the first free point) */
static int chunk_end(const struct sbai_problem *pb, const struct sbai_pcg *w,
                     int c)
{
  const long nf = pb->n - pb->ncon;
  return pb->ncon + (int)(nf * (c + 1) / w->nchunk);
}

#define LOOPS_FOR(a, b, C, P, M) DEFINE_LOOPS(_##C##_##P##_##M, C, P, M)
SBAI_BLOCK_SIZES(LOOPS_FOR, ~, ~)
DEFINE_LOOPS(_gen, pb->cnp, pb->pnp, pb->mnp)

#define DISPATCH_IF(fn, args, C, P, M)                                        \
  if (pb->cnp == C && pb->pnp == P && pb->mnp == M) fn##_##C##_##P##_##M args; \
  else
#define DISPATCH(fn, args)                                                    \
  do {                                                                        \
    SBAI_BLOCK_SIZES(DISPATCH_IF, fn, args)                                   \
    fn##_gen args;                                                            \
  } while (0)

static void points_apply(const struct sbai_problem *pb, const double *jac,
                         const struct sbai_pcg *w, const double *x,
                         const double *gb, double *t)
{
  DISPATCH(points_loop, (pb, jac, w, x, gb, t));
}

/* y = (U* x or ga) - W V*^-1 W^T x (or - W V*^-1 gb) over the free
   cameras */
static void apply_S(const struct sbai_problem *pb, const double *jac,
                    const struct sbai_normal *ne, double mu,
                    const struct sbai_pcg *w, const double *x,
                    const double *ga, const double *gb, double *y)
{
  const int cnp = pb->cnp;
  const size_t len = (size_t)pb->m * cnp;
  int j;
  DISPATCH(chunks_S, (pb, jac, w, x, gb, len));
  PCG_FOR(j, pb->mcon, pb->m,
    double *yj = y + (size_t)j * cnp;
    int r, c;
    if (j >= w->nown) {
      memset(yj, 0, (size_t)cnp * sizeof(double));
    } else if (x) {
      const double *Uj = ne->U + (size_t)j * cnp * cnp;
      const double *xj = x + (size_t)j * cnp;
      for (r = 0; r < cnp; ++r) {
        double v = mu * xj[r];
        for (c = 0; c < cnp; ++c) v += Uj[r * cnp + c] * xj[c];
        yj[r] = v;
      }
    } else {
      memcpy(yj, ga + (size_t)j * cnp, (size_t)cnp * sizeof(double));
    }
    for (c = 0; c < w->nchunk; ++c) {
      const double *pj = w->part + (size_t)c * len + (size_t)j * cnp;
      for (r = 0; r < cnp; ++r) yj[r] += pj[r];
    });
}

/* the camera blocks S_jj = U*_j - sum_i W_ij V*_i^-1 W_ij^T (lower
   triangles) into w->M, the ghosts' without U*_j; with factor, the own
   ones factored: 0, or 1 if one is not positive definite */
static int precond_build(const struct sbai_problem *pb, const double *jac,
                         const struct sbai_normal *ne, double mu,
                         const struct sbai_pcg *w, int factor)
{
  const int cnp = pb->cnp;
  const size_t bsz = (size_t)cnp * cnp, len = (size_t)pb->m * bsz;
  int j, fail = 0;
  DISPATCH(chunks_M, (pb, jac, w, len));
  PCG_FOR_OR(j, pb->mcon, pb->m,
    double *M = w->M + (size_t)j * bsz;
    size_t q;
    int a, c;
    if (j < w->nown) {
      memcpy(M, ne->U + (size_t)j * bsz, bsz * sizeof(double));
      for (a = 0; a < cnp; ++a) M[a * cnp + a] += mu;
    } else {
      memset(M, 0, bsz * sizeof(double));
    }
    for (c = 0; c < w->nchunk; ++c) {
      const double *pj = w->part + (size_t)c * len + (size_t)j * bsz;
      for (q = 0; q < bsz; ++q) M[q] += pj[q];
    }
    if (factor && j < w->nown && sbai_chol_lower(M, cnp)) fail = 1;);
  return fail;
}

/* z = M^-1 r, M block diagonal with Cholesky factors L_j (lower), and
   the border's F0 */
static void precondition(const struct sbai_problem *pb,
                         const struct sbai_pcg *w, const double *r, double *z)
{
  const int cnp = pb->cnp;
  const size_t nc = (size_t)pb->m * cnp, nb = w->ncols;
  int j;
  for (j = pb->mcon; j < w->nown; ++j)
    sbai_chol_solve(w->M + (size_t)j * cnp * cnp, r + (size_t)j * cnp,
                    z + (size_t)j * cnp, cnp);
  if (nb) {
    const double *E = w->E, *Fc = E + nc * nb + nb * nb;
    const double *X = Fc + nb * nb + 2 * nb;
    double *zg = z + nc;
    size_t a, q;
    for (a = 0; a < nb; ++a) { /* zg = r_g - E^T M^-1 r_a */
      double v = r[nc + a];
      for (q = 0; w->arrow && q < nc; ++q) v -= E[a * nc + q] * z[q];
      zg[a] = v;
    }
    sbai_chol_solve(Fc, zg, zg, (int)nb);
    for (a = 0; w->arrow && a < nb; ++a) /* z_a -= X zg */
      for (q = 0; q < nc; ++q) z[q] -= X[a * nc + q] * zg[a];
  }
}

/* the border's share of the bordered product: y_a += E x_g, y_g = E^T x_a
   + F0 x_g (x, y: nc + ncols) */
static void border_apply(const struct sbai_problem *pb,
                         const struct sbai_pcg *w, const double *x,
                         double *y)
{
  const size_t nc = (size_t)pb->m * pb->cnp, nb = w->ncols;
  const double *E = w->E, *F0 = E + nc * nb;
  size_t a, b, q;
  for (b = 0; b < nb; ++b) {
    const double *eb = E + b * nc, xb = x[nc + b];
    double v = 0.0;
    for (q = 0; q < nc; ++q) {
      y[q] += eb[q] * xb;
      v += eb[q] * x[q];
    }
    for (a = 0; a < nb; ++a) v += F0[b * nb + a] * x[nc + a];
    y[nc + b] = v;
  }
}

/* the points' step db_i = -V*_i^-1 (w->t_i + sum_j W_ij^T da_j) (eq. 23,
   w->t holding minus their right-hand sides), zero at fixed points */
static void points_back(const struct sbai_problem *pb, const double *jac,
                        struct sbai_pcg *w, double *dp)
{
  const size_t nc = (size_t)pb->m * pb->cnp, pnp = (size_t)pb->pnp;
  double *db = dp + nc;
  size_t s;
  int i;
  points_apply(pb, jac, w, dp, w->t, w->t);
  for (s = 0; s < (size_t)pb->n * pnp; ++s) db[s] = -w->t[s];
  for (i = 0; i < pb->ncon; ++i) memset(db + (size_t)i * pnp, 0, pnp * sizeof(double));
}

int sbai_pcg_points_inverse(const struct sbai_problem *pb,
                            const struct sbai_normal *ne, double mu,
                            struct sbai_pcg *w)
{
  const int pnp = pb->pnp;
  int i, fail = 0;
  PCG_FOR_OR(i, pb->ncon, pb->n,
    double *Vi = w->Vinv + (size_t)i * pnp * pnp;
    int a;
    memcpy(Vi, ne->V + (size_t)i * pnp * pnp, (size_t)pnp * pnp * sizeof(double));
    for (a = 0; a < pnp; ++a) Vi[a * pnp + a] += mu;
    if (sbai_spd_inverse(Vi, pnp)) fail = 1;);
  return fail;
}

static double dot(const double *a, const double *b, size_t lo, size_t hi)
{
  double s = 0.0;
  size_t q;
  for (q = lo; q < hi; ++q) s += a[q] * b[q];
  return s;
}

/* CG on the reduced camera system to the relative residual eta (at most
   maxit iterations), the points exactly; *jdp2 = ||J dp||^2, *iters the
   CG iterations.  0, or 1 when not positive definite. */
static int pcg_run(const struct sbai_problem *pb, const double *jac,
                   const struct sbai_normal *ne, double mu, double eta,
                   int maxit, struct sbai_pcg *w, double *dp, double *jdp2,
                   long *iters)
{
  const int cnp = pb->cnp, pnp = pb->pnp;
  const size_t nc = (size_t)pb->m * cnp, lo = (size_t)pb->mcon * cnp;
  const size_t nb = w->ncols, nt = nc + nb; /* cameras, then the border */
  const double *ga = ne->g, *gb = ne->g + nc;
  double *b = w->vec, *r = b + nt, *z = r + nt, *d = z + nt, *q = d + nt;
  double *da = dp, rz, bnorm, alpha, beta, dq;
  double *F0 = nb ? w->E + nc * nb : NULL, *Fc = F0 ? F0 + nb * nb : NULL;
  double *rg = Fc ? Fc + nb * nb : NULL, *dg = rg ? rg + nb : NULL;
  int it, fail = 0;
  size_t s;

  memset(dp, 0, pb->nparams * sizeof(double));
  memset(w->vec, 0, 5 * nt * sizeof(double));
  if (nb) memset(dg, 0, nb * sizeof(double));
  *iters = 0;

  if (sbai_pcg_points_inverse(pb, ne, mu, w)) return 1;

  /* block Jacobi: S_jj = U*_j - sum_i W_ij V*_i^-1 W_ij^T, factored */
  fail = precond_build(pb, jac, ne, mu, w, 1);
  if (fail) return 1;
  if (nb) { /* the border */
    fail = sbai_border_form(pb, ne, mu, nc, w->rowof, w->rowof + pb->m, w->E,
                            F0, rg);
    if (fail) return fail; /* 1, or SBA_ERROR */
  }
  if (nb) { /* X = M^-1 E, the arrowhead's border block F0 - E^T X */
    double *X = dg + nb;
    size_t a, c2, q;
    int j;
    memset(X, 0, nc * nb * sizeof(double));
    for (a = 0; a < nb; ++a) /* X = M^-1 E */
      for (j = pb->mcon; j < pb->m; ++j)
        sbai_chol_solve(w->M + (size_t)j * cnp * cnp,
                        w->E + a * nc + (size_t)j * cnp,
                        X + a * nc + (size_t)j * cnp, cnp);
    for (a = 0; a < nb; ++a) /* F0 - E^T X, lower triangle */
      for (c2 = 0; c2 <= a; ++c2) {
        double v = F0[a * nb + c2];
        for (q = lo; q < nc; ++q) v -= w->E[a * nc + q] * X[c2 * nc + q];
        Fc[a * nb + c2] = v;
      }
    w->arrow = sbai_chol_lower(Fc, (int)nb) == 0;
    if (!w->arrow) {
      memcpy(Fc, F0, nb * nb * sizeof(double));
      if (sbai_chol_lower(Fc, (int)nb)) return 1;
    }
  }

  /* b = eps_a - W V*^-1 eps_b (and rg) */
  apply_S(pb, jac, ne, mu, w, NULL, ga, gb, b);
  if (nb) memcpy(b + nc, rg, nb * sizeof(double));
  bnorm = sqrt(dot(b, b, lo, nt));
  if (bnorm == 0.0) goto backsub;

  memcpy(r, b, nt * sizeof(double));
  precondition(pb, w, r, z);
  memcpy(d, z, nt * sizeof(double));
  rz = dot(r, z, lo, nt);
  for (it = 1; it <= maxit; ++it) {
    apply_S(pb, jac, ne, mu, w, d, NULL, NULL, q);
    if (nb) border_apply(pb, w, d, q);
    dq = dot(d, q, lo, nt);
    if (!(dq > 0.0)) { /* S not numerically positive definite */
      if (it == 1) return 1;
      break;
    }
    alpha = rz / dq;
    for (s = lo; s < nc; ++s) {
      da[s] += alpha * d[s];
      r[s] -= alpha * q[s];
    }
    for (s = nc; s < nt; ++s) {
      dg[s - nc] += alpha * d[s];
      r[s] -= alpha * q[s];
    }
    *iters = it;
    if (sqrt(dot(r, r, lo, nt)) <= eta * bnorm) break;
    precondition(pb, w, r, z);
    beta = dot(r, z, lo, nt);
    beta /= rz;
    rz = beta * rz;
    for (s = lo; s < nt; ++s) d[s] = z[s] + beta * d[s];
  }

backsub: /* db_i = V*_i^-1 (eps_b_i - sum_j W_ij^T da_j - Z_i dg), eq. 23 */
  if (nb) {
    for (s = 0; s < nb; ++s)
      if (pb->gfix && pb->gfix[s / (size_t)pb->gnp]) dg[s] = 0.0;
    memcpy(dp + pb->goff, dg, nb * sizeof(double));
    memcpy(w->t, gb, (size_t)pb->n * pnp * sizeof(double));
    sbai_shared_point_rhs(pb, jac, dg, w->t);
    for (s = 0; s < (size_t)pb->n * pnp; ++s) w->t[s] = -w->t[s];
  } else {
    for (s = 0; s < (size_t)pb->n * pnp; ++s) w->t[s] = -gb[s];
  }
  points_back(pb, jac, w, dp);
  *jdp2 = sbai_pcg_jdp2(pb, jac, dp, dg);
  for (s = 0; s < pb->nparams; ++s)
    if (!isfinite(dp[s])) return 1;
  return 0;
}

/* ||J dp||^2 for the model's reduction, over pb's measurements (dg: the
   shared blocks' step, read only with them) */
double sbai_pcg_jdp2(const struct sbai_problem *pb, const double *jac,
                     const double *dp, const double *dg)
{
  const int cnp = pb->cnp, pnp = pb->pnp, mnp = pb->mnp;
  const size_t jstride = (size_t)mnp * (cnp + pnp), nb = (size_t)pb->ng * pb->gnp;
  const double *da = dp, *db = dp + (size_t)pb->m * cnp;
  double jj = 0.0;
  int i;
  for (i = 0; i < pb->n; ++i) {
    int k, rr, c;
    for (k = pb->idx.rowptr[i]; k < pb->idx.rowptr[i + 1]; ++k) {
      const double *A = jac + (size_t)k * jstride, *B = A + mnp * cnp;
      const double *daj = da + (size_t)pb->idx.colidx[k] * cnp;
      const double *dbi = db + (size_t)i * pnp;
      const int h = nb ? pb->cam_group[pb->idx.colidx[k]] : -1;
      const double *C = jac + pb->coff + (size_t)k * mnp * pb->gnp;
      for (rr = 0; rr < mnp; ++rr) {
        double v = 0.0;
        for (c = 0; c < cnp; ++c) v += A[rr * cnp + c] * daj[c];
        for (c = 0; c < pnp; ++c) v += B[rr * pnp + c] * dbi[c];
        for (c = 0; h >= 0 && c < pb->gnp; ++c)
          v += C[rr * pb->gnp + c] * dg[(size_t)h * pb->gnp + c];
        jj += v * v;
      }
    }
  }
  return jj;
}

double sbai_pcg_forcing(const void *state, const struct sbai_solve_in *in,
                        int *maxit)
{
  const struct sbai_pcg *w = state;
  /* forcing sequence: solve more exactly as the gradient vanishes */
  double eta = sqrt(in->gnorm / in->gnorm0);
  if (eta > w->eta_max || !isfinite(eta)) eta = w->eta_max;
  *maxit = w->maxit;
  return eta;
}

static int pcg_solve(void *state, const struct sbai_problem *pb,
                     const struct sbai_normal *ne,
                     const struct sbai_solve_in *in, double *dp,
                     struct sbai_solve_out *out)
{
  struct sbai_pcg *w = state;
  int maxit, fail;
  double eta = sbai_pcg_forcing(w, in, &maxit), jdp2 = 0.0, dL;
  size_t q;
  fail = pcg_run(pb, ne->jac, ne, in->mu, eta, maxit, w, dp, &jdp2,
                 &out->iters);
  if (fail == SBA_ERROR) return SBAI_FATAL;
  /* the model's actual reduction, the solve being inexact */
  for (dL = -jdp2, q = 0; q < pb->nparams; ++q) dL += 2.0 * dp[q] * ne->g[q];
  out->dL = dL;
  return fail ? SBAI_NOT_PD : SBAI_OK;
}

/* ---- the pieces the distributed solver reuses (solver.h) ---- */

void sbai_pcg_set_owned(void *state, int nown)
{
  ((struct sbai_pcg *)state)->nown = nown;
}

double *sbai_pcg_blocks(void *state)
{
  return ((struct sbai_pcg *)state)->M;
}

int sbai_pcg_blocks_form(const struct sbai_problem *pb,
                         const struct sbai_normal *ne, double mu, void *state)
{
  struct sbai_pcg *w = state;
  if (sbai_pcg_points_inverse(pb, ne, mu, w)) return 1;
  precond_build(pb, ne->jac, ne, mu, w, 0);
  return 0;
}

int sbai_pcg_blocks_factor(const struct sbai_problem *pb, void *state)
{
  struct sbai_pcg *w = state;
  const size_t bsz = (size_t)pb->cnp * pb->cnp;
  int j;
  for (j = pb->mcon; j < w->nown; ++j)
    if (sbai_chol_lower(w->M + (size_t)j * bsz, pb->cnp)) return 1;
  return 0;
}

void sbai_pcg_apply(const struct sbai_problem *pb, const struct sbai_normal *ne,
                    double mu, void *state, const double *x, double *y)
{
  if (x)
    apply_S(pb, ne->jac, ne, mu, state, x, NULL, NULL, y);
  else
    apply_S(pb, ne->jac, ne, mu, state, NULL, ne->g,
            ne->g + (size_t)pb->m * pb->cnp, y);
}

void sbai_pcg_precondition(const struct sbai_problem *pb, void *state,
                           const double *r, double *z)
{
  precondition(pb, state, r, z);
}

void sbai_pcg_back_substitute(const struct sbai_problem *pb,
                              const struct sbai_normal *ne, void *state,
                              double *dp)
{
  struct sbai_pcg *w = state;
  const size_t nc = (size_t)pb->m * pb->cnp, len = (size_t)pb->n * pb->pnp;
  size_t s;
  for (s = 0; s < len; ++s) w->t[s] = -ne->g[nc + s];
  points_back(pb, ne->jac, w, dp);
}

const struct sbai_solver_type sbai_solver_pcg = {
    "PCG", SBA_SOLVER_PCG, 1, pcg_alloc, pcg_solve, pcg_free};
