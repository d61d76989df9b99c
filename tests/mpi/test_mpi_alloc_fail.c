/*
 * test_mpi_alloc_fail.c: libsba_mpi survives the failure of any of its
 * allocations on any one rank (issue 16): sba_mpi_bal_read and
 * sba_mpi_levmar then fail on every rank (-1, SBA_ERROR), none left
 * waiting in a collective (ctest's timeout), the message on rank 0, and
 * nothing leaked.  For each victim rank and k = 1, 2, ... the victim's
 * k-th allocation of a read and a two-iteration adjustment fails (the
 * wrapping of alloc_wrap.h, in the static link of the library's objects),
 * until a run completes without reaching it.
 *
 * Also: the iteration callback, called on rank 0 only, stops every rank
 * when it asks to.
 *
 * Usage: mpirun -np 2 test_mpi_alloc_fail FILE.bal
 *
 * Copyright (c) 2026 The sba developers.  BSD-2-Clause, see LICENSE.
 */
#include <stdio.h>
#include <string.h>

#include "alloc_wrap.h"
#include "sba_bal_camera.h"
#include "sba_mpi.h"

static int g_rank, g_failed;

#define CHECK(cond, ...)                                                      \
  do {                                                                        \
    if (!(cond)) {                                                            \
      fprintf(stderr, "rank %d: FAIL: ", g_rank);                             \
      fprintf(stderr, __VA_ARGS__);                                           \
      fprintf(stderr, "\n");                                                  \
      g_failed = 1;                                                           \
    }                                                                         \
  } while (0)

static void keep_error(int level, const char *text, void *data)
{
  if (level == SBA_MSG_ERROR) snprintf(data, 512, "%s", text);
}

/* stops after iteration 1; counts its calls */
static int stop_after_one(const struct sba_iteration *it, void *data)
{
  ++*(int *)data;
  return it->iteration >= 1;
}

/* one read and adjustment, the victim's allocation k failing (0: none):
   *rd, *lm their results; 1 if the victim reached allocation k; with
   calls, the callback stop_after_one counting into it */
static int run(const char *path, int victim, long k, int *rd, int *lm,
               char *msg, int *calls)
{
  struct sba_mpi_bal bp;
  struct sba_bal_globs g;
  struct sba_problem pr;
  struct sba_options o;
  char err[512] = "";
  int hit;
  g_nalloc = 0, g_failat = g_rank == victim ? k : 0, g_failafter = 0;
  g_hit = 0, g_nlive = 0, g_badfree = 0, g_overflow = 0;
  msg[0] = '\0';
  *lm = SBA_ERROR;
  g_armed = 1;
  *rd = sba_mpi_bal_read(MPI_COMM_WORLD, path, &bp, err, sizeof err);
  g_armed = 0;
  if (*rd == 0) {
    if (sba_bal_globs_init(&g, bp.nown + bp.nghost)) return -1;
    memset(&pr, 0, sizeof pr);
    pr.n = bp.npts, pr.m = bp.nown + bp.nghost;
    pr.cnp = SBA_BAL_CNP, pr.pnp = SBA_BAL_PNP, pr.mnp = SBA_BAL_MNP;
    pr.obs_ptr = bp.obs_ptr, pr.obs_cam = bp.obs_cam, pr.x = bp.x;
    pr.func = sba_bal_func, pr.fjac = sba_bal_fjac, pr.adata = &g;
    sba_options_default(&o);
    o.itmax = 2;
    o.damping = SBA_DAMP_MARQUARDT;
    o.message = keep_error;
    o.msgdata = msg;
    if (calls) o.callback = stop_after_one, o.cbdata = calls;
    g_armed = 1;
    *lm = sba_mpi_levmar(MPI_COMM_WORLD, &pr, bp.nown, bp.ghost, bp.p, &o,
                         NULL);
    sba_mpi_bal_free(&bp);
    g_armed = 0;
    sba_bal_globs_free(&g);
  } else {
    snprintf(msg, 512, "%s", err);
  }
  hit = g_hit;
  MPI_Allreduce(MPI_IN_PLACE, &hit, 1, MPI_INT, MPI_LOR, MPI_COMM_WORLD);
  return hit;
}

int main(int argc, char **argv)
{
  int size, victim, rd, lm, hit, lo[2], hi[2], runs = 0;
  long k;
  char msg[512];
  MPI_Init(&argc, &argv);
  MPI_Comm_rank(MPI_COMM_WORLD, &g_rank);
  MPI_Comm_size(MPI_COMM_WORLD, &size);
  if (argc != 2) {
    if (g_rank == 0) fprintf(stderr, "usage: test_mpi_alloc_fail FILE.bal\n");
    MPI_Finalize();
    return 2;
  }
  hit = run(argv[1], -1, 0, &rd, &lm, msg, NULL);
  CHECK(rd == 0 && lm == 2 && !hit, "the reference run: read %d, levmar %d",
        rd, lm);
  {
    int calls = 0;
    run(argv[1], -1, 0, &rd, &lm, msg, &calls);
    CHECK(lm == 1 && calls == (g_rank == 0 ? 2 : 0),
          "the callback's stop: levmar %d, %d calls on this rank", lm, calls);
  }
  for (victim = 0; victim < size && victim < 2; ++victim)
    for (k = 1;; ++k) {
      hit = run(argv[1], victim, k, &rd, &lm, msg, NULL);
      ++runs;
      lo[0] = rd, lo[1] = lm, hi[0] = rd, hi[1] = lm;
      MPI_Allreduce(MPI_IN_PLACE, lo, 2, MPI_INT, MPI_MIN, MPI_COMM_WORLD);
      MPI_Allreduce(MPI_IN_PLACE, hi, 2, MPI_INT, MPI_MAX, MPI_COMM_WORLD);
      CHECK(lo[0] == hi[0] && lo[1] == hi[1],
            "victim %d, allocation %ld: the ranks disagree (read %d..%d, "
            "levmar %d..%d)", victim, k, lo[0], hi[0], lo[1], hi[1]);
      CHECK(g_nlive == 0 && !g_badfree && !g_overflow,
            "victim %d, allocation %ld: %d blocks leaked%s", victim, k,
            g_nlive, g_badfree ? ", a bad free" : "");
      if (!hit) break; /* the victim has fewer allocations (all agree) */
      CHECK(rd != 0 || lm == SBA_ERROR,
            "victim %d, allocation %ld failed, yet read %d, levmar %d",
            victim, k, rd, lm);
      if (g_rank == 0)
        CHECK(strstr(msg, "out of memory") != NULL,
              "victim %d, allocation %ld: rank 0's message is '%s'", victim,
              k, msg);
      MPI_Allreduce(MPI_IN_PLACE, &g_failed, 1, MPI_INT, MPI_LOR,
                    MPI_COMM_WORLD);
      if (g_failed) break;
    }
  if (g_rank == 0 && !g_failed)
    printf("ok: %d runs, each allocation of ranks 0..%d failing in turn: "
           "every rank failed, the message on rank 0, nothing leaked\n",
           runs, size < 2 ? 0 : 1);
  MPI_Allreduce(MPI_IN_PLACE, &g_failed, 1, MPI_INT, MPI_LOR, MPI_COMM_WORLD);
  sba_mpi_finalize();
  MPI_Finalize();
  return g_failed;
}
