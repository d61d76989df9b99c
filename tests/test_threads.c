/*
 * test_threads.c: adjustments running at the same time in different
 * threads give bit-identical results (info[] and p) to the same
 * adjustments run one after the other: the library keeps no shared
 * mutable state.
 *
 * Copyright (c) 2026 The sba developers.  BSD-2-Clause, see LICENSE.
 */
#define _POSIX_C_SOURCE 200809L
#include <pthread.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "sba.h"
#include "synth_scene.h"

#define NJOBS 4

typedef struct {
  const char *name;
  synth_scene sc;
  int mode, expert, analytic, cov, mcon, ncon;
  size_t plen;
  double *p0;
  /* result of a run */
  double *p;
  double info[SBA_INFOSZ];
  int ret;
  pthread_barrier_t *bar;
} job;

static void *run_job(void *arg)
{
  job *jb = arg;
  synth_adata ad;
  int k;
  synth_adata_init(&ad, &jb->sc, jb->mode);
  memcpy(jb->p, jb->p0, jb->plen * sizeof(double));
  for (k = 0; k < SBA_INFOSZ; k++) jb->info[k] = 0.0;
  if (jb->bar) pthread_barrier_wait(jb->bar);
  jb->ret = synth_run(jb->mode, jb->expert, jb->analytic, &jb->sc, jb->mcon,
                      jb->ncon, jb->p, jb->cov ? jb->sc.covx : NULL, &ad, 150,
                      0, NULL, jb->info);
  return NULL;
}

static int setup(job *jb, const char *name, int n, int m,
                 unsigned long long seed, int mode, int expert, int analytic,
                 int cov, int mcon, int ncon)
{
  synth_params sp;
  memset(jb, 0, sizeof *jb);
  jb->name = name;
  synth_default_params(&sp, n, m, seed);
  sp.with_cov = cov;
  sp.noise = 0.3; /* a nonzero residual: many iterations, real work */
  if (synth_make_scene(&jb->sc, &sp) != 0) return -1;
  jb->mode = mode;
  jb->expert = expert;
  jb->analytic = analytic;
  jb->cov = cov;
  jb->mcon = mcon;
  jb->ncon = ncon;
  jb->plen = synth_plen(&jb->sc, mode);
  jb->p0 = malloc(jb->plen * sizeof(double));
  jb->p = malloc(jb->plen * sizeof(double));
  if (!jb->p0 || !jb->p) return -1;
  synth_start(&jb->sc, mode, mcon, ncon, 1, jb->p0);
  return 0;
}

int main(void)
{
  job jobs[NJOBS];
  double *refp[NJOBS], refinfo[NJOBS][SBA_INFOSZ];
  int refret[NJOBS], j, round, nthreads;
  pthread_t th[NJOBS];
  pthread_barrier_t bar;

  synth_begin("test_threads");
  CHECK(synth_selftest() == 0, "camera model self-test failed");
  if (setup(&jobs[0], "motstr expert analytic cov", 150, 10, 11ULL,
            SYNTH_MOTSTR, 1, 1, 1, 1, 0) ||
      setup(&jobs[1], "motstr simple fd", 120, 8, 22ULL, SYNTH_MOTSTR, 0, 0,
            0, 2, 0) ||
      setup(&jobs[2], "mot expert fd cov", 80, 9, 33ULL, SYNTH_MOT, 1, 0, 1,
            0, 0) ||
      setup(&jobs[3], "str simple analytic", 200, 7, 44ULL, SYNTH_STR, 0, 1,
            0, 0, 3)) {
    printf("test_threads: cannot set up the scenes\n");
    return 1;
  }
  /* one after the other */
  for (j = 0; j < NJOBS; j++) {
    jobs[j].bar = NULL;
    run_job(&jobs[j]);
    refret[j] = jobs[j].ret;
    memcpy(refinfo[j], jobs[j].info, sizeof refinfo[j]);
    refp[j] = malloc(jobs[j].plen * sizeof(double));
    if (!refp[j]) return 1;
    memcpy(refp[j], jobs[j].p, jobs[j].plen * sizeof(double));
    CHECK(refret[j] >= 1, "%s: sequential run returned %d", jobs[j].name,
          refret[j]);
    CHECK(refinfo[j][1] < refinfo[j][0], "%s: sequential run did not reduce "
          "the error (%g -> %g)", jobs[j].name, refinfo[j][0], refinfo[j][1]);
  }
  /* two at once (jobs 0 and 1, the brief's case), then all four at once,
     a few times */
  for (round = 0; round < 10; round++) {
    nthreads = round < 5 ? 2 : NJOBS;
    if (pthread_barrier_init(&bar, NULL, (unsigned)nthreads) != 0) return 1;
    for (j = 0; j < nthreads; j++) {
      jobs[j].bar = &bar;
      if (pthread_create(&th[j], NULL, run_job, &jobs[j]) != 0) {
        printf("test_threads: pthread_create failed\n");
        return 1;
      }
    }
    for (j = 0; j < nthreads; j++) pthread_join(th[j], NULL);
    pthread_barrier_destroy(&bar);
    for (j = 0; j < nthreads; j++) {
      CHECK(jobs[j].ret == refret[j], "round %d, %s: returned %d in a "
            "thread, %d alone", round, jobs[j].name, jobs[j].ret, refret[j]);
      CHECK(memcmp(jobs[j].info, refinfo[j], sizeof refinfo[j]) == 0,
            "round %d, %s: info[] differs from the sequential run "
            "(info[1] %.17g vs %.17g)", round, jobs[j].name, jobs[j].info[1],
            refinfo[j][1]);
      CHECK(memcmp(jobs[j].p, refp[j], jobs[j].plen * sizeof(double)) == 0,
            "round %d, %s: p differs from the sequential run by %g", round,
            jobs[j].name, synth_dist(jobs[j].p, refp[j], jobs[j].plen));
    }
  }
  for (j = 0; j < NJOBS; j++) {
    free(refp[j]);
    free(jobs[j].p0);
    free(jobs[j].p);
    synth_free_scene(&jobs[j].sc);
  }
  return synth_finish("test_threads");
}
