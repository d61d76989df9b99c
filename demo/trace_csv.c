/*
 * trace_csv.c: the demos' --trace FILE (trace_csv.h).
 *
 * Copyright (c) 2026 The sba developers.  BSD-2-Clause, see LICENSE.
 */
#include <math.h>

#include "trace_csv.h"

int trace_csv_open(struct trace_csv *t, const char *path, long nvis)
{
  t->nvis = nvis > 0 ? nvis : 1, t->failed = 0;
  t->f = fopen(path, "w");
  if (!t->f) return -1;
  if (fprintf(t->f, "iteration,seconds,cost,sqerror,cost_per_measurement,"
                    "grad_inf,dp_norm,mu,accepted,solves,cg_iterations,"
                    "stop\n") < 0)
    t->failed = 1;
  return 0;
}

int trace_csv_row(const struct sba_iteration *it, void *data)
{
  struct trace_csv *t = data;
  if (fprintf(t->f, "%d,%.6f,%.17g,%.17g,%.17g,%.17g,%.17g,%.17g,%d,%d,%ld,%d\n",
              it->iteration, it->elapsed, it->error, it->sqerror,
              it->error / (double)t->nvis, it->grad_inf, sqrt(it->dp_norm2),
              it->mu, it->accepted, it->solves, it->cg_iterations,
              it->stop_reason) < 0)
    t->failed = 1;
  return 0;
}

int trace_csv_close(struct trace_csv *t)
{
  const int bad = fclose(t->f) != 0 || t->failed;
  t->f = NULL;
  return bad ? -1 : 0;
}
