/*
 * dist.c: the distributed adjustment's driver, sba_mpi_levmar (sba_mpi.h),
 * and the hooks through which lm.c's loop, running on every rank, reaches
 * the others (struct sbai_dist, sba_internal.h; docs/distributed.md
 * sections 2 and 4):
 *
 * - reductions of the loop's scalars: gathered from every rank and added
 *   in rank order, so that every rank has the same bits, for a given
 *   number of ranks, whatever reduction algorithm the MPI library takes;
 * - camera halos: the partial sums of a ghost camera's blocks (U_j,
 *   eps_a_j, Marquardt's column norms, S_jj) added at the owner through a
 *   PETSc ghosted vector (VecGhostUpdate, ADD_VALUES, SCATTER_REVERSE) and
 *   copied back to the ghosts (INSERT_VALUES, SCATTER_FORWARD).
 *
 * Faults: every failure a rank can meet on its own (a bad argument, out
 * of memory) is agreed on by all before the next collective, so that no
 * rank waits in one; the message goes to rank 0.
 *
 * Copyright (c) 2026 The sba developers.  BSD-2-Clause, see LICENSE.
 */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "mpi_internal.h"
#include "sba_mpi.h"

void sbai_mpi_reduce(void *ctx, double *v, int n, int max)
{
  struct sbai_mpi *c = ctx;
  int r, q;
  MPI_Allgather(v, n, MPI_DOUBLE, c->gather, n, MPI_DOUBLE, c->comm);
  for (q = 0; q < n; ++q) {
    double s = c->gather[q];
    for (r = 1; r < c->size; ++r) {
      const double t = c->gather[(size_t)r * n + q];
      if (max) s = t > s ? t : s;
      else s += t;
    }
    v[q] = s;
  }
  c->traffic.reduce_doubles += (double)n * (c->size - 1);
  c->traffic.reduces++;
}

int sbai_mpi_all_ok(struct sbai_mpi *c, int ok)
{
  int all = 0;
  MPI_Allreduce(&ok, &all, 1, MPI_INT, MPI_LAND, c->comm);
  return all;
}

static PetscErrorCode halo(struct sbai_mpi *c, Vec vec, double *v, int bs,
                           int back)
{
  const size_t len = (size_t)(c->nown + c->nghost) * bs;
  Vec loc;
  PetscScalar *a;
  PetscFunctionBeginUser;
  PetscCall(VecGhostGetLocalForm(vec, &loc));
  PetscCall(VecGetArray(loc, &a));
  memcpy(a, v, len * sizeof(double));
  PetscCall(VecRestoreArray(loc, &a));
  PetscCall(VecGhostUpdateBegin(vec, ADD_VALUES, SCATTER_REVERSE));
  PetscCall(VecGhostUpdateEnd(vec, ADD_VALUES, SCATTER_REVERSE));
  if (back) {
    PetscCall(VecGhostUpdateBegin(vec, INSERT_VALUES, SCATTER_FORWARD));
    PetscCall(VecGhostUpdateEnd(vec, INSERT_VALUES, SCATTER_FORWARD));
  }
  PetscCall(VecGetArray(loc, &a));
  memcpy(v, a, (back ? len : (size_t)c->nown * bs) * sizeof(double));
  PetscCall(VecRestoreArray(loc, &a));
  PetscCall(VecGhostRestoreLocalForm(vec, &loc));
  c->traffic.halo_doubles += (double)c->nghost * bs * (back ? 2 : 1);
  c->traffic.halos += back ? 2 : 1;
  PetscFunctionReturn(0);
}

int sbai_mpi_halo(struct sbai_mpi *c, Vec vec, double *v, int bs, int back)
{
  return sbai_mpi_all_ok(c, halo(c, vec, v, bs, back) == 0) ? 0 : SBA_ERROR;
}

/* the hook cam_sum: block cnp or cnp^2 */
static int cam_sum(void *ctx, double *v, int bs)
{
  struct sbai_mpi *c = ctx;
  return sbai_mpi_halo(c, bs == c->cnp ? c->cam : c->blk, v, bs, 1);
}

/* ---- messages: errors kept for rank 0, progress from rank 0 only ---- */
struct capture {
  const struct sba_options *user;
  int rank;
  char err[512];
};

static void capture_msg(int level, const char *text, void *data)
{
  struct capture *cp = data;
  if (level == SBA_MSG_ERROR) {
    if (!cp->err[0]) snprintf(cp->err, sizeof cp->err, "%s", text);
    return;
  }
  if (cp->rank != 0) return;
  if (cp->user->message)
    cp->user->message(level, text, cp->user->msgdata);
  else
    printf("%s\n", text);
}

/* the user's iteration callback, called on rank 0, its answer given to
   every rank (the loop calls it at the same points on all) */
struct callback {
  const struct sba_options *user;
  MPI_Comm comm;
  int rank;
};

static int callback_all(const struct sba_iteration *it, void *data)
{
  struct callback *cb = data;
  int stop = 0;
  if (cb->rank == 0) stop = cb->user->callback(it, cb->user->cbdata) != 0;
  MPI_Bcast(&stop, 1, MPI_INT, 0, cb->comm);
  return stop;
}

/* the first failing rank's message, on rank 0 (in its own way) */
static void report_error(struct sbai_mpi *c, struct capture *cp)
{
  int first = cp->err[0] ? c->rank : c->size, who = c->size;
  char text[600];
  MPI_Allreduce(&first, &who, 1, MPI_INT, MPI_MIN, c->comm);
  if (who == c->size) {
    if (c->rank == 0) snprintf(cp->err, sizeof cp->err, "sba_mpi_levmar: failed");
    who = 0;
  }
  MPI_Bcast(cp->err, (int)sizeof cp->err, MPI_CHAR, who, c->comm);
  if (c->rank != 0) return;
  if (who) snprintf(text, sizeof text, "rank %d: %s", who, cp->err);
  else snprintf(text, sizeof text, "%s", cp->err);
  if (cp->user->message)
    cp->user->message(SBA_MSG_ERROR, text, cp->user->msgdata);
  else
    fprintf(stderr, "%s\n", text);
}

static PetscErrorCode petsc_start(MPI_Comm comm)
{
  PetscBool done = PETSC_FALSE;
  PetscCall(PetscInitialized(&done));
  if (done) return 0;
  /* PETSc's signal handler would take over the program's signals */
  PetscCall(PetscOptionsSetValue(NULL, "-no_signal_handler", "true"));
  PETSC_COMM_WORLD = comm;
  return PetscInitializeNoArguments();
}

SBA_PUBLIC void sba_mpi_finalize(void)
{
  PetscBool init = PETSC_FALSE, fin = PETSC_FALSE;
  if (PetscInitialized(&init) == 0 && PetscFinalized(&fin) == 0 && init &&
      !fin)
    PetscFinalize();
}

/* the ghost cameras' range of p, g and dp */
static void ghost_range(struct sbai_mpi *c, const struct sbai_problem *pb)
{
  c->dist.ghost_lo = (size_t)c->nown * pb->cnp;
  c->dist.ghost_hi = (size_t)pb->m * pb->cnp;
}

/* the whole problem's counts in res */
static void global_counts(struct sbai_mpi *c, const struct sbai_problem *pb,
                          struct sba_result *res)
{
  double v[4];
  v[0] = c->nown, v[1] = pb->n, v[2] = pb->nvis;
  v[3] = (double)res->parameters - (double)c->nghost * pb->cnp;
  sbai_mpi_reduce(c, v, 4, 0);
  res->cameras = (int)v[0], res->points = (int)v[1];
  res->measurements = (long)v[2], res->parameters = (long)v[3];
}

/* verbose: what went between the ranks, for docs/performance.md */
static void traffic_say(struct sbai_mpi *c, const struct sbai_problem *pb,
                        const struct sba_result *r)
{
  double v[5];
  const double it = r->iterations > 0 ? r->iterations : 1;
  v[0] = c->nghost, v[1] = c->traffic.halo_doubles;
  v[2] = c->traffic.reduce_doubles, v[3] = (double)c->traffic.halos;
  v[4] = (double)c->traffic.reduces;
  sbai_mpi_reduce(c, v, 5, 0);
  sbai_say(&pb->log, SBA_MSG_INFO,
           "sba_mpi: %d ranks, %.0f ghost cameras; per LM iteration (of %d, "
           "%ld CG iterations in all), all ranks: %.4g doubles through "
           "camera halos (%.4g exchanges), %.4g through the LM loop's "
           "reductions (%.4g), and PETSc CG's 3 allreduces of 1 double per "
           "CG iteration",
           c->size, v[0], r->iterations, r->cg_iterations, v[1] / it,
           v[3] / it / c->size, v[2] / it, v[4] / it / c->size);
}

SBA_PUBLIC int sba_mpi_levmar(MPI_Comm comm, const struct sba_problem *prob,
                              int nown, const int *ghost, double *p,
                              const struct sba_options *opt,
                              struct sba_result *res)
{
  struct sbai_mpi c;
  struct sbai_problem pb;
  struct sbai_front how;
  struct sba_options o, def;
  struct sba_result r;
  struct capture cp;
  struct callback cb;
  int ok, opened = 0, setup = 0, ret = SBA_ERROR, j;

  memset(&c, 0, sizeof c);
  memset(&pb, 0, sizeof pb);
  memset(&cp, 0, sizeof cp);
  sba_options_default(&def);
  o = opt ? *opt : def;
  cp.user = opt ? opt : &def;
  c.comm = comm;
  if (MPI_Comm_rank(comm, &c.rank) != MPI_SUCCESS ||
      MPI_Comm_size(comm, &c.size) != MPI_SUCCESS)
    return SBA_ERROR;
  cp.rank = c.rank;
  if (c.rank != 0) o.verbose = 0;
  o.message = capture_msg;
  o.msgdata = &cp;
  cb.user = cp.user, cb.comm = comm, cb.rank = c.rank;
  if (o.callback) o.callback = callback_all, o.cbdata = &cb;

  /* this rank's checks */
  ok = 1;
  if (!prob || !p) {
    snprintf(cp.err, sizeof cp.err, "sba_mpi_levmar: no problem or no p");
    ok = 0;
  } else if (prob->ng || prob->cnp <= 0 || prob->pnp <= 0 || !prob->fjac) {
    snprintf(cp.err, sizeof cp.err,
             "sba_mpi_levmar: motion and structure (cnp, pnp > 0) with an "
             "analytic fjac and no shared blocks only (cnp %d, pnp %d, ng "
             "%d, fjac %s)", prob->cnp, prob->pnp, prob->ng,
             prob->fjac ? "given" : "NULL");
    ok = 0;
  } else if (nown < 0 || nown > prob->m || (nown < prob->m && !ghost)) {
    snprintf(cp.err, sizeof cp.err,
             "sba_mpi_levmar: nown = %d for %d cameras%s", nown, prob->m,
             nown < prob->m && !ghost ? " and no ghost list" : "");
    ok = 0;
  } else {
    c.nown = nown, c.nghost = prob->m - nown, c.cnp = prob->cnp;
    c.ghost = ghost;
    memset(&how, 0, sizeof how);
    how.who = "sba_mpi_levmar";
    how.mode = SBAI_FRONT_EXT;
    /* an empty share (no points) is the front door's error; it is fine
       here only with cameras to own */
    if (sbai_front_open(&pb, prob, p, &o, &how)) ok = 0;
    else {
      opened = 1;
      if (sbai_front_numbers(&pb, prob, p)) ok = 0;
    }
  }
  if (ok) {
    c.gather = malloc((size_t)c.size * SBAI_MPI_MAXRED * sizeof(double));
    if (!c.gather) {
      snprintf(cp.err, sizeof cp.err, "sba_mpi_levmar: out of memory");
      ok = 0;
    }
  }
  for (j = 0; ok && j < c.nghost; ++j)
    if (ghost[j] < 0) {
      snprintf(cp.err, sizeof cp.err,
               "sba_mpi_levmar: ghost camera %d has the global index %d",
               nown + j, ghost[j]);
      ok = 0;
    }
  if (!sbai_mpi_all_ok(&c, ok)) goto fail;

  /* PETSc, collective */
  if (petsc_start(comm) ||
      PetscPushErrorHandler(PetscReturnErrorHandler, NULL)) {
    snprintf(cp.err, sizeof cp.err, "sba_mpi_levmar: PETSc failed to start");
    ok = 0;
  }
  if (!sbai_mpi_all_ok(&c, ok)) goto fail;
  setup = 1;
  if (sbai_petsc_setup(&c, &pb, &o)) {
    snprintf(cp.err, sizeof cp.err,
             "sba_mpi_levmar: PETSc's vectors or solver could not be made "
             "(out of memory, or a ghost camera index out of range)");
    ok = 0;
  }
  if (!sbai_mpi_all_ok(&c, ok)) goto fail;

  c.dist.ctx = &c;
  c.dist.reduce = sbai_mpi_reduce;
  c.dist.cam_sum = cam_sum;
  c.dist.solver = &sbai_solver_petsc;
  ghost_range(&c, &pb);
  pb.dist = &c.dist;
  memset(&r, 0, sizeof r);
  ret = sbai_levmar(&pb, p, &o, &r);
  if (!sbai_mpi_all_ok(&c, ret != SBA_ERROR)) goto fail;
  global_counts(&c, &pb, &r);
  traffic_say(&c, &pb, &r);
  if (res) *res = r;
  goto done;

fail:
  ret = SBA_ERROR;
  report_error(&c, &cp);
done:
  if (setup) {
    sbai_petsc_destroy(&c);
    PetscPopErrorHandler();
  }
  if (opened) sbai_front_close(&pb);
  free(c.gather);
  return ret;
}
