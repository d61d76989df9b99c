/*
 * eucsbademo-mpi: eucsbademo --bal distributed on MPI (libsba_mpi,
 * sba_mpi.h; docs/distributed.md).
 *
 *   mpirun -np P eucsbademo-mpi --bal FILE [--out-bal FILE] [options]
 *
 * Each rank reads its part of FILE, the adjustment runs on all ranks with
 * the reduced camera system solved by PETSc's CG, rank 0 prints
 * eucsbademo's summary lines, and the refined problem is written once
 * (MPI-IO).  The options are those of eucsbademo --bal that apply, with
 * its defaults for BAL (Marquardt damping, --opts
 * 1e-4,1e-12,1e-12,1e-12,5e-7, at most 150 iterations).
 *
 * Copyright (c) 2026 The sba developers.  BSD-2-Clause, see LICENSE.
 */
#include <errno.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/resource.h>

#include "sba_bal_camera.h"
#include "sba_mpi.h"
#include "trace_csv.h"

static const char *progname = "eucsbademo-mpi";

struct options {
  const char *bal, *outbal, *trace;
  struct sba_options so;
  int verbose;
};

static void usage(FILE *f)
{
  fprintf(f,
      "Usage: mpirun -np P %s --bal FILE [options]\n"
      "The bundle adjustment of the BAL problem in FILE on P MPI ranks, the\n"
      "reduced camera system solved by PETSc's conjugate gradients.\n"
      "\n"
      "Options (those of eucsbademo --bal):\n"
      "      --bal FILE       the problem (each rank reads its part)\n"
      "      --out-bal FILE   write the refined problem to FILE\n"
      "      --itmax N        at most N iterations (default 150)\n"
      "      --opts T,E1,E2,E3,E4  tau and eps1..eps4 (default\n"
      "                       1e-4,1e-12,1e-12,1e-12,5e-7)\n"
      "  -v, --verbose        a line per iteration, the report and the\n"
      "                       communication counts; -vv every step\n"
      "      --stall TOL[:W]  the stagnation stop (default 1e-4:10)\n"
      "      --robust KIND[:C] huber, cauchy or none, scale C pixels\n"
      "      --damping KIND   marquardt (default) or additive\n"
      "      --solver KIND    pcg (default, the only one; auto means pcg)\n"
      "      --threads N      OpenMP threads per rank\n"
      "      --trace FILE     one CSV row per iteration (eucsbademo's)\n"
      "  -h, --help           this help\n", progname);
}

/* a message and the exit status 1, on rank 0 */
static int bad_usage(int rank, const char *what, const char *arg)
{
  if (rank == 0) {
    fprintf(stderr, "%s: %s '%s'\n", progname, what, arg);
    fprintf(stderr, "Try '%s --help'.\n", progname);
  }
  return 1;
}

static int parse_num(const char *s, double lo, double hi, double *v)
{
  char *end;
  errno = 0;
  *v = strtod(s, &end);
  return !errno && end != s && *end == '\0' && *v >= lo && *v <= hi;
}

/* 0, or the exit status */
static int parse_args(int argc, char **argv, int rank, struct options *o)
{
  int a;
  double v;
  memset(o, 0, sizeof *o);
  sba_options_default(&o->so);
  o->so.damping = SBA_DAMP_MARQUARDT;
  o->so.backtrack = 1; /* eucsbademo --bal's */
  o->so.tau = 1e-4;
  o->so.eps4 = 5e-7;
  o->so.itmax = 150;
  o->so.linear_solver = SBA_SOLVER_PCG;
  for (a = 1; a < argc; ++a) {
    const char *name = argv[a], *val = a + 1 < argc ? argv[a + 1] : NULL;
    if (!strcmp(name, "-h") || !strcmp(name, "--help")) {
      if (rank == 0) usage(stdout);
      return -1;
    }
    if (!strcmp(name, "-v") || !strcmp(name, "--verbose")) {
      o->verbose++;
      continue;
    }
    if (!strcmp(name, "-vv")) {
      o->verbose += 2;
      continue;
    }
    if (!val) return bad_usage(rank, "unknown option or no value:", name);
    ++a;
    if (!strcmp(name, "--bal")) {
      o->bal = val;
    } else if (!strcmp(name, "--out-bal")) {
      o->outbal = val;
    } else if (!strcmp(name, "--trace")) {
      o->trace = val;
    } else if (!strcmp(name, "--itmax")) {
      if (!parse_num(val, 1, 1e9, &v) || v != (int)v)
        return bad_usage(rank, "--itmax: not an integer in 1..1e9:", val);
      o->so.itmax = (int)v;
    } else if (!strcmp(name, "--threads")) {
      if (!parse_num(val, 1, 1024, &v) || v != (int)v)
        return bad_usage(rank, "--threads: not an integer in 1..1024:", val);
      o->so.nthreads = (int)v;
    } else if (!strcmp(name, "--opts")) {
      double *dst[5];
      const char *q = val;
      int k;
      dst[0] = &o->so.tau, dst[1] = &o->so.eps1, dst[2] = &o->so.eps2;
      dst[3] = &o->so.eps3, dst[4] = &o->so.eps4;
      for (k = 0; k < 5; ++k) {
        char *end;
        errno = 0;
        *dst[k] = strtod(q, &end);
        if (errno || end == q || (*end != ',' && *end) || *dst[k] < 0.0)
          return bad_usage(rank, "--opts: bad list", val);
        if (!*end) break;
        q = end + 1;
      }
      if (k == 5) return bad_usage(rank, "--opts: more than 5 numbers in", val);
    } else if (!strcmp(name, "--stall")) {
      char buf[64], *c;
      snprintf(buf, sizeof buf, "%s", val);
      c = strchr(buf, ':');
      if (c) *c = '\0';
      if (!parse_num(buf, 0, 0.999999, &o->so.stall_tol))
        return bad_usage(rank, "--stall: bad tolerance in", val);
      if (c && (!parse_num(c + 1, 1, 1e9, &v) || v != (int)v))
        return bad_usage(rank, "--stall: bad window in", val);
      if (c) o->so.stall_window = (int)v;
    } else if (!strcmp(name, "--robust")) {
      char buf[64], *c;
      snprintf(buf, sizeof buf, "%s", val);
      c = strchr(buf, ':');
      if (c) *c = '\0';
      if (!strcmp(buf, "huber")) o->so.robust = SBA_ROBUST_HUBER;
      else if (!strcmp(buf, "cauchy")) o->so.robust = SBA_ROBUST_CAUCHY;
      else if (!strcmp(buf, "none")) o->so.robust = SBA_ROBUST_NONE;
      else return bad_usage(rank, "--robust: none of huber, cauchy, none:", val);
      if (c && !parse_num(c + 1, 1e-300, 1e300, &o->so.robust_scale))
        return bad_usage(rank, "--robust: bad scale in", val);
    } else if (!strcmp(name, "--damping")) {
      if (!strcmp(val, "marquardt")) o->so.damping = SBA_DAMP_MARQUARDT;
      else if (!strcmp(val, "additive")) o->so.damping = SBA_DAMP_ADDITIVE;
      else return bad_usage(rank, "--damping: none of additive, marquardt:", val);
    } else if (!strcmp(name, "--solver")) {
      if (strcmp(val, "pcg") && strcmp(val, "auto"))
        return bad_usage(rank, "--solver: distributed, the reduced camera "
                         "system is solved by PETSc's CG only (pcg), not", val);
    } else {
      return bad_usage(rank, "unknown option", name);
    }
  }
  if (!o->bal) return bad_usage(rank, "no problem given:", "--bal FILE");
  o->so.verbose = o->verbose > 2 ? 2 : o->verbose;
  return 0;
}

static int run(const struct options *o, int rank, int size)
{
  struct sba_mpi_bal bp;
  struct sba_bal_globs g;
  struct sba_problem pr;
  struct sba_result res;
  struct sba_options so = o->so;
  struct trace_csv tr;
  char err[512];
  double t0, t1;
  int ret, ok, all = 0, trace_bad = 0;

  if (sba_mpi_bal_read(MPI_COMM_WORLD, o->bal, &bp, err, sizeof err)) {
    if (rank == 0) fprintf(stderr, "%s: %s\n", progname, err);
    return 1;
  }
  tr.f = NULL;
  ok = sba_bal_globs_init(&g, bp.nown + bp.nghost) == 0;
  if (o->trace) { /* the same options on every rank; called on rank 0 */
    so.callback = trace_csv_row;
    so.cbdata = &tr;
  }
  if (ok && rank == 0 && o->trace && trace_csv_open(&tr, o->trace, bp.nvis)) {
    fprintf(stderr, "%s: --trace %s: %s\n", progname, o->trace,
            strerror(errno));
    ok = 0, trace_bad = 1;
  }
  MPI_Allreduce(&ok, &all, 1, MPI_INT, MPI_LAND, MPI_COMM_WORLD);
  if (!all) {
    if (rank == 0 && !trace_bad)
      fprintf(stderr, "%s: out of memory\n", progname);
    if (tr.f) trace_csv_close(&tr);
    sba_bal_globs_free(&g);
    sba_mpi_bal_free(&bp);
    return 1;
  }
  if (rank == 0) {
    printf("SBA using %d 3D pts, %d frames and %ld image projections, %ld "
           "variables\n", bp.n, bp.m, bp.nvis,
           (long)bp.m * SBA_BAL_CNP + (long)bp.n * SBA_BAL_PNP);
    printf("Motion and structure bundle adjustment, BAL cameras (angle-axis, "
           "f, k1, k2), analytic Jacobians, expert driver, PETSc CG on %d "
           "MPI rank%s\n", size, size == 1 ? "" : "s");
    fflush(stdout);
  }
  memset(&pr, 0, sizeof pr);
  pr.n = bp.npts, pr.m = bp.nown + bp.nghost;
  pr.cnp = SBA_BAL_CNP, pr.pnp = SBA_BAL_PNP, pr.mnp = SBA_BAL_MNP;
  pr.obs_ptr = bp.obs_ptr, pr.obs_cam = bp.obs_cam, pr.x = bp.x;
  pr.func = sba_bal_func, pr.fjac = sba_bal_fjac, pr.adata = &g;
  MPI_Barrier(MPI_COMM_WORLD);
  t0 = MPI_Wtime();
  ret = sba_mpi_levmar(MPI_COMM_WORLD, &pr, bp.nown, bp.ghost, bp.p, &so,
                       &res);
  t1 = MPI_Wtime();
  sba_bal_globs_free(&g);
  if (tr.f && trace_csv_close(&tr)) {
    fprintf(stderr, "%s: --trace %s: write error\n", progname, o->trace);
    ret = SBA_ERROR;
  }
  if (ret == SBA_ERROR) {
    if (rank == 0) {
      printf("SBA returned %d\n", ret);
      fprintf(stderr, "%s: the adjustment failed\n", progname);
    }
    sba_mpi_bal_free(&bp);
    return 1;
  }
  if (rank == 0) {
    if (o->verbose) {
      char text[4096];
      sba_report(&res, 1, text, sizeof text);
      fputs(text, stdout);
    }
    printf("SBA returned %d in %g iter, reason %g, error %g [initial %g], "
           "%d/%d func/fjac evals, %d lin. systems\n",
           ret, res.info[5], res.info[6], res.info[1] / (double)bp.nvis,
           res.info[0] / (double)bp.nvis, (int)res.info[7], (int)res.info[8],
           (int)res.info[9]);
    printf("Elapsed time: %.2f seconds, %.2f msecs\n", t1 - t0,
           (t1 - t0) * 1000.0);
    fflush(stdout);
  }
  if (o->verbose) { /* each rank's peak memory and CPU time */
    struct rusage ru;
    double me[2], *all = malloc(2 * (size_t)size * sizeof(double));
    int r;
    getrusage(RUSAGE_SELF, &ru);
    me[0] = (double)ru.ru_maxrss / 1024.0;
    me[1] = (double)ru.ru_utime.tv_sec + 1e-6 * (double)ru.ru_utime.tv_usec +
            (double)ru.ru_stime.tv_sec + 1e-6 * (double)ru.ru_stime.tv_usec;
    MPI_Gather(me, 2, MPI_DOUBLE, all, 2, MPI_DOUBLE, 0, MPI_COMM_WORLD);
    for (r = 0; rank == 0 && all && r < size; ++r)
      printf("rank %d: peak memory %.1f MiB, CPU %.2f s\n", r, all[2 * r],
             all[2 * r + 1]);
    free(all);
  }
  ret = 0;
  if (o->outbal &&
      sba_mpi_bal_write(MPI_COMM_WORLD, o->outbal, &bp, 0, err, sizeof err)) {
    if (rank == 0) fprintf(stderr, "%s: %s\n", progname, err);
    ret = 1;
  }
  sba_mpi_bal_free(&bp);
  return ret;
}

int main(int argc, char **argv)
{
  struct options o;
  int rank = 0, size = 1, status;
  MPI_Init(&argc, &argv);
  MPI_Comm_rank(MPI_COMM_WORLD, &rank);
  MPI_Comm_size(MPI_COMM_WORLD, &size);
  status = parse_args(argc, argv, rank, &o);
  if (status == 0) status = run(&o, rank, size);
  if (status < 0) status = 0; /* --help */
  sba_mpi_finalize();
  MPI_Finalize();
  return status;
}
