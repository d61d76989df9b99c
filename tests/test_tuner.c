/*
 * test_tuner.c: the automatic thread count's decisions (src/tuner.h), fed
 * with made-up phase times, against the rules written out by hand: small
 * problems (by their work) stay on one thread, however slow; otherwise all
 * threads are tried in iterations 2 and 3 (2 a warm-up), one in 4, and the
 * faster (all threads only by the margin) runs, the other tried again
 * after 16 iterations, then 32, ...; a change of load is followed; a
 * caller's count is kept.
 *
 * Copyright (c) 2026 The sba developers.  BSD-2-Clause, see LICENSE.
 */
#include <stdio.h>

#include "check.h"
#include "tuner.h"

/* one iteration: a projection, a Jacobian, a normal-equations build and a
   solve, taking t1 (one thread) or tn (all threads) seconds in all */
static int iterate(struct sbai_tuner *tu, int k, double t1, double tn)
{
  const int team = sbai_tune_choose(tu, NULL, k);
  const double t = team > 1 ? tn : t1;
  sbai_tune_add(tu, PH_FUNC, 0.1 * t, 1);
  sbai_tune_add(tu, PH_JAC, 0.2 * t, 1);
  sbai_tune_add(tu, PH_NORMAL, 0.2 * t, 1);
  sbai_tune_add(tu, PH_SOLVE, 0.5 * t, 1);
  return team;
}

/* the start: a projection, a Jacobian, the normal equations */
static void start(struct sbai_tuner *tu, double t1)
{
  sbai_tune_add(tu, PH_FUNC, 0.1 * t1, 1);
  sbai_tune_add(tu, PH_JAC, 0.2 * t1, 1);
  sbai_tune_add(tu, PH_NORMAL, 0.2 * t1, 1);
}

/* the teams of iterations 1..K with times t1, tn (switching to u1, un
   from iteration `change` on) into team[1..K] */
static void run(int nmax, int fixed, double work, double t1, double tn,
                int change, double u1, double un, int K, int *team)
{
  struct sbai_tuner tu;
  int k;
  team[0] = sbai_tune_init(&tu, nmax, fixed, work, SBA_MSG_DEBUG);
  start(&tu, t1);
  for (k = 1; k <= K; ++k)
    team[k] = k < change ? iterate(&tu, k, t1, tn) : iterate(&tu, k, u1, un);
}

/* team[k] against the expected: nmax at the listed iterations (a sorted,
   0-terminated list), 1 elsewhere */
static void expect(const char *what, const int *team, int K, int nmax,
                   const int *on)
{
  int k, q = 0, bad = 0;
  for (k = 1; k <= K; ++k) {
    const int want = on[q] == k ? (++q, nmax) : 1;
    if (team[k] != want) {
      if (!bad)
        fprintf(stderr, "test_tuner: %s: iteration %d on %d threads, "
                "expected %d\n", what, k, team[k], want);
      bad = 1;
    }
  }
  if (bad) ++nfail;
}

int main(void)
{
  enum { K = 80 };
  int team[K + 1], on[K + 1], k, q;
  const double big = 0.2;     /* s an iteration */
  const double work = 1e9;    /* flops an iteration: above the threshold */

  /* small: work below the threshold, even when slow: never a team */
  run(2, 0, 0.5 * SBAI_TUNE_MIN_WORK, 10.0, 1.0, K + 1, 0, 0, K, team);
  on[0] = 0;
  expect("small problem", team, K, 2, on);
  CHECK(team[0] == 1, "small problem: start on %d threads", team[0]);
  /* unless the caller asks */
  run(2, 1, 1e3, big, big, K + 1, 0, 0, K, team);
  for (k = 0; k <= K; ++k)
    CHECK(team[k] == 2, "caller's 2 threads, small problem: iteration %d "
          "on %d", k, team[k]);

  /* one thread to choose from, or the caller's count */
  run(1, 0, work, big, big / 2, K + 1, 0, 0, K, team);
  expect("nmax 1", team, K, 1, on);
  run(4, 1, work, big, 3 * big, K + 1, 0, 0, K, team);
  for (k = 0; k <= K; ++k)
    CHECK(team[k] == 4, "caller's 4 threads: iteration %d on %d", k, team[k]);

  /* two threads twice as fast: tried in 2 and 3, one thread in 4, then
     two, one thread tried at 5 + 16 = 21, at 22 + 32 = 54 */
  run(2, 0, work, big, big / 2, K + 1, 0, 0, K, team);
  for (k = 1, q = 0; k <= K; ++k)
    if (k == 2 || k == 3 || (k >= 5 && k != 21 && k != 54)) on[q++] = k;
  on[q] = 0;
  expect("two threads faster", team, K, 2, on);

  /* two threads slower (a busy machine): tried in 2-3, at 21, at 54 */
  run(2, 0, work, big, 1.3 * big, K + 1, 0, 0, K, team);
  on[0] = 2, on[1] = 3, on[2] = 21, on[3] = 54, on[4] = 0;
  expect("two threads slower", team, K, 2, on);

  /* a busy machine: iteration 2 on two threads takes twice one thread's
     time (more than SBAI_TUNE_ABORT, even as a warm-up): the trial ends
     there; two threads tried again at 3 + 16 = 19, at 20 + 32 = 52 */
  run(2, 0, work, big, 2 * big, K + 1, 0, 0, K, team);
  on[0] = 2, on[1] = 19, on[2] = 52, on[3] = 0;
  expect("trial given up", team, K, 2, on);

  /* two threads faster, but not by the margin: as slower */
  run(2, 0, work, big, 0.95 * big, K + 1, 0, 0, K, team);
  on[0] = 2, on[1] = 3, on[2] = 21, on[3] = 54, on[4] = 0;
  expect("two threads 5% faster", team, K, 2, on);
  /* the warm-up iteration is not counted: 1.4x slower there (below
     SBAI_TUNE_ABORT), twice as fast after: two threads win */
  {
    struct sbai_tuner tu;
    int t4, t5;
    sbai_tune_init(&tu, 2, 0, work, SBA_MSG_DEBUG);
    start(&tu, big);
    iterate(&tu, 1, big, big);
    iterate(&tu, 2, big, 1.4 * big);
    iterate(&tu, 3, big, big / 2);
    t4 = iterate(&tu, 4, big, big / 2);
    t5 = iterate(&tu, 5, big, big / 2);
    CHECK(t4 == 1 && t5 == 2, "warm-up: iterations 4, 5 on %d, %d threads",
          t4, t5);
  }

  /* idle, then from iteration 10 busy: two threads from 5 to 20; the
     trial of one thread at 21 wins, so one thread from 21, two tried
     again at 22 + 16 = 38 and 39 + 32 = 71 */
  run(2, 0, work, big, big / 2, 10, big, 2 * big, K, team);
  for (k = 1, q = 0; k <= K; ++k)
    if (k == 2 || k == 3 || (k >= 5 && k < 21) || k == 38 || k == 71)
      on[q++] = k;
  on[q] = 0;
  expect("load change", team, K, 2, on);

  if (nfail) return 1;
  printf("test_tuner: all checks passed\n");
  return 0;
}
