/*
 * solver_petsc.c: the reduced camera system S da = eps_a - W V*^-1 eps_b
 * (sba paper eq. 21) of a distributed adjustment, solved by PETSc's
 * conjugate gradients (KSPCG) behind the solver interface (solver.h):
 * docs/distributed.md section 2 (a).
 *
 * S is a MATSHELL whose product is solver_pcg.c's, between two halos of a
 * ghosted vector of block cnp (one entry block per owned camera, ghost
 * blocks for the cameras this rank's points see):
 *   x_j to the ghosts (INSERT_VALUES, SCATTER_FORWARD),
 *   y = U* x - W V*^-1 W^T x over the rank's points, the bracket only for
 *       owned cameras (sbai_pcg_apply),
 *   the ghosts' partials of y added at their owners (ADD_VALUES,
 *       SCATTER_REVERSE).
 * The preconditioner is solver_pcg.c's block Jacobi on the S_jj (a
 * PCSHELL): each rank forms its points' partial blocks, a reverse halo adds
 * them at the owners, which factor them.  CG stops at ||r|| <= eta ||b||
 * (KSP_NORM_UNPRECONDITIONED, abstol 0, no divergence test), eta from the
 * same forcing sequence as solver_pcg.c, from a zero initial guess; its
 * iterate is kept when the iteration limit is reached or S shows itself
 * indefinite after the first iteration, as serially.  The back
 * substitution (eq. 23) is local after one forward halo of da.
 *
 * Every status returned is the same on every rank: PETSc's reason comes
 * from reduced norms, and the local tests are agreed on.
 *
 * Copyright (c) 2026 The sba developers.  BSD-2-Clause, see LICENSE.
 */
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "mpi_internal.h"

struct petsc_state {
  struct sbai_mpi *c;
  void *pcg;   /* solver_pcg.c's state */
};

static PetscErrorCode shell_mult(Mat A, Vec x, Vec y)
{
  struct sbai_mpi *c;
  Vec xl, yl;
  const PetscScalar *xa;
  PetscScalar *ya;
  PetscFunctionBeginUser;
  PetscCall(MatShellGetContext(A, &c));
  PetscCall(VecCopy(x, c->xg));
  PetscCall(VecGhostUpdateBegin(c->xg, INSERT_VALUES, SCATTER_FORWARD));
  PetscCall(VecGhostUpdateEnd(c->xg, INSERT_VALUES, SCATTER_FORWARD));
  PetscCall(VecGhostGetLocalForm(c->xg, &xl));
  PetscCall(VecGhostGetLocalForm(c->yg, &yl));
  PetscCall(VecGetArrayRead(xl, &xa));
  PetscCall(VecGetArray(yl, &ya));
  sbai_pcg_apply(c->pb, c->ne, c->mu, c->pcg, xa, ya);
  PetscCall(VecRestoreArray(yl, &ya));
  PetscCall(VecRestoreArrayRead(xl, &xa));
  PetscCall(VecGhostRestoreLocalForm(c->yg, &yl));
  PetscCall(VecGhostRestoreLocalForm(c->xg, &xl));
  PetscCall(VecGhostUpdateBegin(c->yg, ADD_VALUES, SCATTER_REVERSE));
  PetscCall(VecGhostUpdateEnd(c->yg, ADD_VALUES, SCATTER_REVERSE));
  PetscCall(VecCopy(c->yg, y));
  c->traffic.halo_doubles += 2.0 * c->nghost * c->cnp;
  c->traffic.halos += 2;
  PetscFunctionReturn(0);
}

static PetscErrorCode shell_precond(PC pc, Vec r, Vec z)
{
  struct sbai_mpi *c;
  const PetscScalar *ra;
  PetscScalar *za;
  PetscFunctionBeginUser;
  PetscCall(PCShellGetContext(pc, &c));
  PetscCall(VecGetArrayRead(r, &ra));
  PetscCall(VecGetArray(z, &za));
  sbai_pcg_precondition(c->pb, c->pcg, ra, za);
  PetscCall(VecRestoreArray(z, &za));
  PetscCall(VecRestoreArrayRead(r, &ra));
  PetscFunctionReturn(0);
}

static PetscErrorCode ghosted(struct sbai_mpi *c, int bs, const PetscInt *gh,
                              Vec *v)
{
  PetscFunctionBeginUser;
  PetscCall(VecCreateGhostBlock(c->comm, bs, (PetscInt)c->nown * bs,
                                PETSC_DECIDE, c->nghost, gh, v));
  PetscFunctionReturn(0);
}

PetscErrorCode sbai_petsc_setup(struct sbai_mpi *c, const struct sbai_problem *pb,
                                const struct sba_options *o)
{
  const int cnp = pb->cnp;
  const PetscInt nloc = (PetscInt)c->nown * cnp;
  PetscInt *gh = NULL, k;
  PC pc;
  (void)o;
  PetscFunctionBeginUser;
  PetscCall(PetscMalloc1(c->nghost + 1, &gh));
  for (k = 0; k < c->nghost; ++k) gh[k] = c->ghost[k];
  PetscCall(ghosted(c, cnp, gh, &c->cam));
  PetscCall(ghosted(c, cnp, gh, &c->sol));
  PetscCall(ghosted(c, cnp, gh, &c->xg));
  PetscCall(ghosted(c, cnp, gh, &c->yg));
  PetscCall(ghosted(c, cnp * cnp, gh, &c->blk));
  PetscCall(PetscFree(gh));
  PetscCall(MatCreateShell(c->comm, nloc, nloc, PETSC_DETERMINE,
                           PETSC_DETERMINE, c, &c->S));
  PetscCall(MatShellSetOperation(c->S, MATOP_MULT, (void (*)(void))shell_mult));
  PetscCall(KSPCreate(c->comm, &c->ksp));
  PetscCall(KSPSetType(c->ksp, KSPCG));
  PetscCall(KSPSetOperators(c->ksp, c->S, c->S));
  PetscCall(KSPSetNormType(c->ksp, KSP_NORM_UNPRECONDITIONED));
  PetscCall(KSPSetInitialGuessNonzero(c->ksp, PETSC_FALSE));
  PetscCall(KSPGetPC(c->ksp, &pc));
  PetscCall(PCSetType(pc, PCSHELL));
  PetscCall(PCShellSetContext(pc, c));
  PetscCall(PCShellSetApply(pc, shell_precond));
  PetscCall(PCShellSetName(pc, "block Jacobi on the cameras"));
  PetscCall(KSPSetFromOptions(c->ksp)); /* PETSC_OPTIONS may add monitors */
  PetscFunctionReturn(0);
}

void sbai_petsc_destroy(struct sbai_mpi *c)
{
  KSPDestroy(&c->ksp);
  MatDestroy(&c->S);
  VecDestroy(&c->cam);
  VecDestroy(&c->sol);
  VecDestroy(&c->xg);
  VecDestroy(&c->yg);
  VecDestroy(&c->blk);
}

static void petsc_free(void *state)
{
  struct petsc_state *s = state;
  if (!s) return;
  sbai_solver_pcg.free(s->pcg);
  free(s);
}

static int petsc_alloc(void **state, const struct sbai_problem *pb,
                       const struct sba_options *o)
{
  struct petsc_state *s = calloc(1, sizeof *s);
  *state = s;
  if (!s) return SBA_ERROR;
  s->c = pb->dist->ctx;
  if (sbai_solver_pcg.alloc(&s->pcg, pb, o)) {
    s->pcg = NULL;
    petsc_free(s);
    *state = NULL;
    return SBA_ERROR;
  }
  sbai_pcg_set_owned(s->pcg, s->c->nown);
  return 0;
}

/* KSPSolve of the right-hand side formed in c->cam: 0, or a PETSc error */
static PetscErrorCode petsc_cg(struct sbai_mpi *c, double eta, int maxit,
                               double *rhs, double *da, KSPConvergedReason *why,
                               PetscInt *its)
{
  Vec loc;
  PetscScalar *a;
  const size_t len = (size_t)(c->nown + c->nghost) * c->cnp;
  PetscFunctionBeginUser;
  PetscCall(VecGhostGetLocalForm(c->cam, &loc));
  PetscCall(VecGetArray(loc, &a));
  memcpy(a, rhs, len * sizeof(double));
  PetscCall(VecRestoreArray(loc, &a));
  PetscCall(VecGhostRestoreLocalForm(c->cam, &loc));
  PetscCall(VecGhostUpdateBegin(c->cam, ADD_VALUES, SCATTER_REVERSE));
  PetscCall(VecGhostUpdateEnd(c->cam, ADD_VALUES, SCATTER_REVERSE));
  PetscCall(KSPSetTolerances(c->ksp, eta, 0.0, PETSC_MAX_REAL, maxit));
  PetscCall(KSPSolve(c->ksp, c->cam, c->sol));
  PetscCall(KSPGetConvergedReason(c->ksp, why));
  PetscCall(KSPGetIterationNumber(c->ksp, its));
  PetscCall(VecGhostUpdateBegin(c->sol, INSERT_VALUES, SCATTER_FORWARD));
  PetscCall(VecGhostUpdateEnd(c->sol, INSERT_VALUES, SCATTER_FORWARD));
  PetscCall(VecGhostGetLocalForm(c->sol, &loc));
  PetscCall(VecGetArray(loc, &a));
  memcpy(da, a, len * sizeof(double));
  PetscCall(VecRestoreArray(loc, &a));
  PetscCall(VecGhostRestoreLocalForm(c->sol, &loc));
  c->traffic.halo_doubles += 2.0 * c->nghost * c->cnp;
  c->traffic.halos += 2;
  PetscFunctionReturn(0);
}

static int petsc_solve(void *state, const struct sbai_problem *pb,
                       const struct sbai_normal *ne,
                       const struct sbai_solve_in *in, double *dp,
                       struct sbai_solve_out *out)
{
  struct petsc_state *s = state;
  struct sbai_mpi *c = s->c;
  const size_t lo = c->dist.ghost_lo, hi = c->dist.ghost_hi;
  int maxit, bad;
  const double eta = sbai_pcg_forcing(s->pcg, in, &maxit);
  double red[2];
  KSPConvergedReason why = KSP_CONVERGED_ITERATING;
  PetscInt its = 0;
  size_t q;

  out->iters = 0;
  c->pb = pb, c->ne = ne, c->mu = in->mu, c->pcg = s->pcg;
  memset(dp, 0, pb->nparams * sizeof(double));
  /* V*^-1 and the partial S_jj, summed at the owners and factored there */
  bad = sbai_pcg_blocks_form(pb, ne, in->mu, s->pcg);
  if (!sbai_mpi_all_ok(c, !bad)) return SBAI_NOT_PD;
  if (sbai_mpi_halo(c, c->blk, sbai_pcg_blocks(s->pcg),
                    pb->cnp * pb->cnp, 0))
    return SBAI_FATAL;
  bad = sbai_pcg_blocks_factor(pb, s->pcg);
  if (!sbai_mpi_all_ok(c, !bad)) return SBAI_NOT_PD;
  /* b's partials, then CG (dp's camera part as scratch for them) */
  sbai_pcg_apply(pb, ne, in->mu, s->pcg, NULL, dp);
  bad = petsc_cg(c, eta, maxit, dp, dp, &why, &its) != 0;
  if (!sbai_mpi_all_ok(c, !bad)) return SBAI_FATAL;
  out->iters = its;
  if (why < 0 && why != KSP_DIVERGED_ITS &&
      !(why == KSP_DIVERGED_INDEFINITE_MAT && its > 1))
    return SBAI_NOT_PD;
  sbai_pcg_back_substitute(pb, ne, s->pcg, dp);
  /* dL = 2 g^T dp - ||J dp||^2, the ghosts' entries counted at owners */
  red[0] = -sbai_pcg_jdp2(pb, ne->jac, dp, NULL);
  red[1] = 0.0;
  for (q = 0; q < pb->nparams; ++q) {
    if (!isfinite(dp[q])) red[1] = 1.0;
    if (q < lo || q >= hi) red[0] += 2.0 * dp[q] * ne->g[q];
  }
  sbai_mpi_reduce(c, red, 2, 0);
  out->dL = red[0];
  return red[1] != 0.0 ? SBAI_NOT_PD : SBAI_OK;
}

const struct sbai_solver_type sbai_solver_petsc = {
    "PETSc CG", SBA_SOLVER_PCG, 1, petsc_alloc, petsc_solve, petsc_free};
