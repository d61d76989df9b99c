/*
 * test_one_thread.c: a call on one thread enters no OpenMP parallel region
 * at all (issue 11): an OpenMP runtime allocates a team for every region,
 * even of one thread, and libgomp exits the process when that allocation
 * fails, which a library call must never risk.  GOMP_parallel, the entry
 * of libsba.a's regions (built by GCC), and the dynamic combined loop's,
 * are wrapped (-Wl,--wrap=...) to count the regions: none with nthreads = 1
 * (and with the compatible drivers under omp_set_num_threads(1)), none
 * with the automatic count (nthreads = 0, the default) on a problem this
 * small, some with two threads, which shows that the count works.
 *
 * Copyright (c) 2026 The sba developers.  BSD-2-Clause, see LICENSE.
 */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "sba_ext.h"
#include "synth_scene.h"

#ifdef _OPENMP
#include <omp.h>

static long g_regions;
void __real_GOMP_parallel(void (*fn)(void *), void *data, unsigned nthreads,
                          unsigned flags);
void __wrap_GOMP_parallel(void (*fn)(void *), void *data, unsigned nthreads,
                          unsigned flags);
void __wrap_GOMP_parallel(void (*fn)(void *), void *data, unsigned nthreads,
                          unsigned flags)
{
  ++g_regions;
  __real_GOMP_parallel(fn, data, nthreads, flags);
}

/* the combined parallel loop with a dynamic schedule (schur.c's back
   substitution) enters through this one */
void __real_GOMP_parallel_loop_nonmonotonic_dynamic(
    void (*fn)(void *), void *data, unsigned nthreads, long start, long end,
    long incr, long chunk, unsigned flags);
void __wrap_GOMP_parallel_loop_nonmonotonic_dynamic(
    void (*fn)(void *), void *data, unsigned nthreads, long start, long end,
    long incr, long chunk, unsigned flags);
void __wrap_GOMP_parallel_loop_nonmonotonic_dynamic(
    void (*fn)(void *), void *data, unsigned nthreads, long start, long end,
    long incr, long chunk, unsigned flags)
{
  ++g_regions;
  __real_GOMP_parallel_loop_nonmonotonic_dynamic(fn, data, nthreads, start,
                                                 end, incr, chunk, flags);
}

static long regions_of(const synth_scene *sc, synth_adata *ad, int solver,
                       int nthreads, const double *p0, double *p)
{
  struct sba_problem pr;
  struct sba_options o;
  int ret;
  memset(&pr, 0, sizeof pr);
  pr.n = sc->n, pr.m = sc->m, pr.cnp = 6, pr.pnp = 3, pr.mnp = 2;
  pr.vmask = sc->vmask, pr.x = sc->x;
  pr.func = synth_func_motstr, pr.fjac = synth_fjac_motstr, pr.adata = ad;
  sba_options_default(&o);
  o.linear_solver = solver;
  o.itmax = 5;
  o.nthreads = nthreads;
  memcpy(p, p0, synth_plen(sc, SYNTH_MOTSTR) * sizeof(double));
  g_regions = 0;
  ret = sba_ext_levmar(&pr, p, &o, NULL);
  CHECK(ret > 0, "solver %d, %d threads: returned %d", solver, nthreads, ret);
  return g_regions;
}
#endif

int main(void)
{
#ifdef _OPENMP
  static const int solvers[] = {SBA_SOLVER_DENSE, SBA_SOLVER_SPARSE,
                                SBA_SOLVER_PCG, SBA_SOLVER_CHOLMOD};
  synth_scene sc;
  synth_params sp;
  synth_adata ad;
  double *p0, *p, info[SBA_INFOSZ];
  size_t len;
  long r0, r1, r2;
  int s, ret;

  synth_begin("test_one_thread");
  synth_default_params(&sp, 600, 20, 7); /* big enough for S's threads */
  if (synth_make_scene(&sc, &sp)) return 1;
  synth_adata_init(&ad, &sc, SYNTH_MOTSTR);
  len = synth_plen(&sc, SYNTH_MOTSTR);
  p0 = malloc(len * sizeof(double));
  p = malloc(len * sizeof(double));
  if (!p0 || !p) return 1;
  synth_start(&sc, SYNTH_MOTSTR, 1, 0, 1, p0);
  for (s = 0; s < 4; ++s) {
    r0 = regions_of(&sc, &ad, solvers[s], 0, p0, p);
    r1 = regions_of(&sc, &ad, solvers[s], 1, p0, p);
    r2 = regions_of(&sc, &ad, solvers[s], 2, p0, p);
    /* the automatic count (tuner.h): a few milliseconds of parallel work
       an iteration never start a team */
    CHECK(r0 == 0, "solver %d, nthreads 0 (automatic) on a small problem: "
          "%ld parallel regions", solvers[s], r0);
    CHECK(r1 == 0, "solver %d, nthreads 1: %ld parallel regions", solvers[s],
          r1);
    CHECK(r2 > 0, "solver %d, nthreads 2: no parallel region counted: is "
          "the wrap in effect?", solvers[s]);
    printf("test_one_thread: solver %d: %ld regions with 1 thread, %ld with "
           "2\n", solvers[s], r1, r2);
  }
  /* called from the threads of the caller's own OpenMP team, each with
     its own copy: the library's scratch slots must not follow the
     caller's thread numbers (nthreads 1: no team of the library's; 0: the
     nested default) */
  {
    int bad = 0, nt;
    for (nt = 0; nt <= 1; ++nt) {
#pragma omp parallel num_threads(3) reduction(+ : bad)
      {
        double *q = malloc(len * sizeof(double));
        synth_adata adt;
        struct sba_problem pr;
        struct sba_options o;
        synth_adata_init(&adt, &sc, SYNTH_MOTSTR);
        memset(&pr, 0, sizeof pr);
        pr.n = sc.n, pr.m = sc.m, pr.cnp = 6, pr.pnp = 3, pr.mnp = 2;
        pr.vmask = sc.vmask, pr.x = sc.x;
        pr.func = synth_func_motstr, pr.fjac = synth_fjac_motstr;
        pr.adata = &adt;
        sba_options_default(&o);
        o.linear_solver = SBA_SOLVER_SPARSE;
        o.itmax = 5;
        o.nthreads = nt;
        if (!q) {
          bad += 1;
        } else {
          memcpy(q, p0, len * sizeof(double));
          bad += sba_ext_levmar(&pr, q, &o, NULL) <= 0;
          free(q);
        }
      }
    }
    CHECK(bad == 0, "calls from the caller's own OpenMP threads: %d failed",
          bad);
  }
  /* the compatible drivers: their threads are the OpenMP default */
  omp_set_num_threads(1);
  memcpy(p, p0, len * sizeof(double));
  g_regions = 0;
  ret = synth_run(SYNTH_MOTSTR, 1, 1, &sc, 1, 0, p, NULL, &ad, 5, 0, NULL,
                  info);
  CHECK(ret > 0 && g_regions == 0,
        "sba_motstr_levmar_x on one thread: %ld parallel regions (ret %d)",
        g_regions, ret);
  free(p0);
  free(p);
  synth_free_scene(&sc);
  return synth_finish("test_one_thread");
#else
  printf("test_one_thread: built without OpenMP: nothing to check\n");
  return 0;
#endif
}
