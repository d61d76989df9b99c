/*
 * tuner.c: the automatic thread count (tuner.h).
 */
#include <string.h>

#include "tuner.h"

double sbai_tune_work(const struct sbai_problem *pb)
{
  const double c = pb->cnp, q = pb->pnp, mnp = pb->mnp;
  double pairs = 0.0;
  int i, k;
  for (i = pb->ncon; i < pb->n; ++i) { /* free cameras of each free point */
    double d = 0.0;
    for (k = pb->idx.rowptr[i]; k < pb->idx.rowptr[i + 1]; ++k)
      d += pb->idx.colidx[k] >= pb->mcon;
    pairs += 0.5 * d * (d + 1.0);
  }
  /* J^T J blocks and J^T e; each camera pair's W V*^-1 W^T block */
  return 2.0 * pb->nvis * mnp * (c + q) * (c + q + 1.0) +
         2.0 * pairs * c * c * q;
}

int sbai_tune_init(struct sbai_tuner *tu, int nmax, int fixed, double work,
                   int say)
{
  memset(tu, 0, sizeof *tu);
  /* too little work: as if there were one thread */
  tu->nmax = nmax > 1 && (fixed || work >= SBAI_TUNE_MIN_WORK) ? nmax : 1;
  tu->fixed = fixed;
  tu->work = work;
  tu->say = say;
  tu->mode = fixed && tu->nmax > 1;
  tu->best = -1;
  tu->most = tu->mode ? tu->nmax : 1;
  return tu->most;
}

void sbai_tune_add(struct sbai_tuner *tu, int ph, double dt, long units)
{
  tu->t[tu->mode][ph] += dt;
  tu->c[tu->mode][ph] += units;
  tu->tall[ph] += dt;
  tu->call[ph] += units;
}

/* a new stretch of mode md: its measurements forgotten */
static void forget(struct sbai_tuner *tu, int md)
{
  int ph;
  for (ph = 0; ph < PH_COUNT; ++ph) tu->t[md][ph] = 0.0, tu->c[md][ph] = 0;
}

/* the time of the call's work so far had it all run in mode md, from md's
   latest stretch (a phase not measured in md: the other mode's mean, so
   that it cancels) */
static double score(const struct sbai_tuner *tu, int md)
{
  double s = 0.0;
  int ph;
  for (ph = 0; ph < PH_COUNT; ++ph) {
    const int u = tu->c[md][ph] ? md : 1 - md;
    if (tu->c[u][ph])
      s += tu->t[u][ph] / (double)tu->c[u][ph] * (double)tu->call[ph];
  }
  return s;
}

int sbai_tune_choose(struct sbai_tuner *tu, const struct sbai_log *lg, int k)
{
  int md = tu->mode;
  if (tu->nmax > 1 && !tu->fixed) {
    if (k == 2) {
      md = 1; /* the trial: iteration 2 warms the team up (its threads
                 are created, their scratch first touched) */
    } else if (k == 3) {
      const double s0 = score(tu, 0), s1 = score(tu, 1);
      if (s1 > SBAI_TUNE_ABORT * s0) { /* far slower even allowing for the
                                         warm-up: the cores are busy, and
                                         the trial ends here, lost */
        if (lg)
          sbai_say(lg, tu->say,
                   "sba: iteration 2 took %.3g s on %d threads against "
                   "%.3g s on one: trial given up", s1 / (k - 1), tu->nmax,
                   s0 / (k - 1));
        tu->best = 0;
        tu->gap = SBAI_TUNE_GAP;
        tu->next = k + tu->gap;
        md = 0;
      } else {
        md = 1; /* the warm-up is forgotten: iteration 3 is measured */
        forget(tu, 1);
      }
    } else if (k == 4 && tu->best < 0) {
      md = 0;
    } else if (k > 4 && (tu->best < 0 || md != tu->best)) {
      /* the first two stretches, or a trial, have ended */
      const double s0 = score(tu, 0), s1 = score(tu, 1);
      const int win = s1 < SBAI_TUNE_MARGIN * s0;
      if (lg)
        sbai_say(lg, tu->say,
                 "sba: measured %.3g s an iteration on one thread, %.3g s "
                 "on %d", s0 / (k - 1), s1 / (k - 1), tu->nmax);
      if (tu->best < 0 || win != tu->best)
        tu->gap = SBAI_TUNE_GAP;
      else if (tu->gap < (1 << 24))
        tu->gap *= 2;
      tu->best = win;
      tu->next = k + tu->gap;
      md = win;
    } else if (k > 4 && k >= tu->next) {
      md = 1 - tu->best; /* a trial */
    }
    if (md != tu->mode) forget(tu, md);
  }
  if (lg && !tu->fixed && k == 1)
    sbai_say(lg, tu->say,
             "sba: %.3g flops an iteration in parallel phases: %s", tu->work,
             tu->nmax > 1 ? "all threads to be tried in iteration 2"
                          : "one thread");
  if (lg && !tu->fixed && md != tu->mode)
    sbai_say(lg, tu->say, "sba: iteration %d on %d thread%s", k,
             md ? tu->nmax : 1, md ? "s" : "");
  tu->mode = md;
  if (md && tu->nmax > tu->most) tu->most = tu->nmax;
  return md ? tu->nmax : 1;
}
