/*
 * shared_cost.c: what a shared intrinsics block costs per iteration
 * (issue 14; docs/performance.md, "Shared intrinsics").
 *
 *   shared_cost FILE.bal [--itmax N] [--rounds R] [--solver NAME]
 *               [--threads T]
 *
 * Adjusts the BAL problem FILE four ways, alternating them R times (the
 * machine's speed drifts; the medians are printed):
 *   own     every camera its own (f, k1, k2): cnp 9 (models/bal_camera.c, its
 *           per-camera rotation records),
 *   shared  one (f, k1, k2) for all cameras: cnp 6 + one shared block of 3,
 *           models/bal_camera.c's shared callbacks (sba_bal_shared_fjac:
 *           the blocks written in sba_ext.h's layout directly),
 *   wrapped the same problem through demo/shared_model.c's wrapper of the
 *           per-camera callbacks (a pass over the Jacobian to re-lay it),
 *   fixed   the wrapper with the intrinsics held (cnp 6, ng 0): the
 *           bordered solve's own cost is wrapped minus fixed.
 * Each run does N iterations (the stop tests off).  Printed per run kind:
 * the seconds per linear system of the library's own work (forming the
 * normal equations over the Jacobian evaluations, plus the solves), and
 * per iteration in all (the callbacks included), wall-clock and the
 * process's CPU time (the machine being shared: CPU is steadier).
 *
 * Copyright (c) 2026 The sba developers.  BSD-2-Clause, see LICENSE.
 */
#define _POSIX_C_SOURCE 199309L
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "sba_bal_camera.h"
#include "sba_bal_io.h"
#include "shared_model.h"
#include "sba_ext.h"

#define MAXR 15

static double cpu_now(void)
{
  struct timespec ts;
  clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &ts);
  return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

static int cmp(const void *a, const void *b)
{
  const double x = *(const double *)a, y = *(const double *)b;
  return x < y ? -1 : x > y;
}

int main(int argc, char **argv)
{
  struct sba_bal_problem bp;
  struct sba_bal_globs g;
  struct shared_model sh[2]; /* wrapped (ng 1), fixed (ng 0) */
  struct sba_bal_shared bs;
  const char *names[4] = {"own", "shared", "wrapped", "fixed"};
  double lib[4][MAXR], tot[4][MAXR], cpu[4][MAXR], cost[4] = {0, 0, 0, 0};
  char err[512];
  int itmax = 10, rounds = 5, solver = SBA_SOLVER_AUTO, threads = 1;
  int used = SBA_SOLVER_AUTO, a, r, v;
  double *p, c0;

  if (argc < 2) {
    fprintf(stderr, "usage: shared_cost FILE.bal [--itmax N] [--rounds R] "
                    "[--solver dense|sparse|pcg|cholmod] [--threads T]\n");
    return 1;
  }
  for (a = 2; a + 1 < argc; a += 2) {
    if (!strcmp(argv[a], "--itmax")) itmax = atoi(argv[a + 1]);
    else if (!strcmp(argv[a], "--rounds")) rounds = atoi(argv[a + 1]);
    else if (!strcmp(argv[a], "--threads")) threads = atoi(argv[a + 1]);
    else if (!strcmp(argv[a], "--solver"))
      solver = !strcmp(argv[a + 1], "dense")    ? SBA_SOLVER_DENSE
               : !strcmp(argv[a + 1], "sparse") ? SBA_SOLVER_SPARSE
               : !strcmp(argv[a + 1], "pcg")    ? SBA_SOLVER_PCG
               : !strcmp(argv[a + 1], "cholmod") ? SBA_SOLVER_CHOLMOD
                                                 : -1;
    else solver = -1;
  }
  if (solver < 0 || itmax < 1 || rounds < 1 || rounds > MAXR || threads < 0) {
    fprintf(stderr, "shared_cost: bad option\n");
    return 1;
  }
  if (sba_bal_read(argv[1], SBA_BAL_NO_VMASK, &bp, err, sizeof err)) {
    fprintf(stderr, "shared_cost: %s\n", err);
    return 1;
  }
  if (sba_bal_globs_init(&g, bp.m) ||
      shared_model_init(&sh[0], bp.n, bp.m, bp.nvis, 2, 9, 3, 0, 6, 3, bp.p,
                        NULL, 1, sba_bal_func, sba_bal_fjac, &g) ||
      shared_model_init(&sh[1], bp.n, bp.m, bp.nvis, 2, 9, 3, 0, 6, 3, bp.p,
                        NULL, 1, sba_bal_func, sba_bal_fjac, &g) ||
      shared_model_hold(&sh[1]) ||
      sba_bal_shared_init(&bs, bp.m, 1, sh[0].group, NULL)) {
    fprintf(stderr, "shared_cost: out of memory\n");
    return 1;
  }
  p = malloc(((size_t)bp.m * 9 + (size_t)bp.n * 3 + 3) * sizeof(double));
  if (!p) return 1;
  for (r = 0; r < rounds; ++r)
    for (v = 0; v < 4; ++v) {
      struct sba_problem pr;
      struct sba_options o;
      struct sba_result res;
      memset(&pr, 0, sizeof pr);
      pr.n = bp.n, pr.m = bp.m, pr.mnp = 2, pr.pnp = 3;
      pr.obs_ptr = bp.rowptr, pr.obs_cam = bp.colidx, pr.x = bp.x;
      if (v == 0) {
        pr.cnp = 9, pr.func = sba_bal_func, pr.fjac = sba_bal_fjac, pr.adata = &g;
        memcpy(p, bp.p, ((size_t)bp.m * 9 + (size_t)bp.n * 3) * sizeof(double));
      } else {
        struct shared_model *s = &sh[v == 3];
        const size_t len = (size_t)bp.m * 6 + (size_t)bp.n * 3 + 3;
        pr.cnp = 6, pr.func = shared_model_func, pr.fjac = shared_model_fjac;
        pr.adata = s;
        if (v == 1) {
          pr.func = sba_bal_shared_func, pr.fjac = sba_bal_shared_fjac;
          pr.adata = &bs;
        }
        pr.ng = v != 3, pr.gnp = 3, pr.cam_group = s->group;
        memcpy(p, s->p, len * sizeof(double));
      }
      sba_options_default(&o);
      o.itmax = itmax;
      o.eps1 = o.eps2 = o.eps3 = 0.0;
      o.linear_solver = solver;
      o.nthreads = threads;
      c0 = cpu_now();
      if (sba_ext_levmar(&pr, p, &o, &res) == SBA_ERROR) {
        fprintf(stderr, "shared_cost: %s failed\n", names[v]);
        return 1;
      }
      if (v == 1) used = res.linear_solver;
      lib[v][r] = (res.time_normal + res.time_solve) / res.info[9];
      tot[v][r] = res.time_total / res.iterations;
      cpu[v][r] = (cpu_now() - c0) / res.iterations;
      cost[v] = res.final_error / (double)bp.nvis;
      printf("round %d %-7s: %d iterations, %g systems, %ld CG, %.4f s/system "
             "(library), %.4f s/iteration (CPU %.4f), cost %.6g per "
             "observation\n",
             r + 1, names[v], res.iterations, res.info[9], res.cg_iterations,
             lib[v][r], tot[v][r], cpu[v][r], cost[v]);
      fflush(stdout);
    }
  for (v = 0; v < 4; ++v) {
    qsort(lib[v], (size_t)rounds, sizeof(double), cmp);
    qsort(tot[v], (size_t)rounds, sizeof(double), cmp);
    qsort(cpu[v], (size_t)rounds, sizeof(double), cmp);
  }
  printf("\n%s: %d cameras, %d points, %d observations; solver %d, %d "
         "iterations, %d threads, medians of %d rounds\n",
         argv[1], bp.m, bp.n, bp.nvis, used, itmax, threads, rounds);
  printf("| run | library s/system | all s/iteration | CPU s/iteration | "
         "shared / this: library, all, CPU |\n");
  printf("|---|---|---|---|---|\n");
  for (v = 0; v < 4; ++v)
    printf("| %s | %.4f | %.4f | %.4f | %.3f, %.3f, %.3f |\n", names[v],
           lib[v][rounds / 2], tot[v][rounds / 2], cpu[v][rounds / 2],
           lib[1][rounds / 2] / lib[v][rounds / 2],
           tot[1][rounds / 2] / tot[v][rounds / 2],
           cpu[1][rounds / 2] / cpu[v][rounds / 2]);
  sba_bal_shared_free(&bs);
  shared_model_free(&sh[0]);
  shared_model_free(&sh[1]);
  sba_bal_globs_free(&g);
  sba_bal_free(&bp);
  free(p);
  return 0;
}
