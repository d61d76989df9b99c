/*
 * report.c: a finished adjustment's struct sba_result as text
 * (sba_report, sba_ext.h), one line or a table, written like snprintf.
 */
#include <stdarg.h>
#include <stdio.h>
#include <string.h>

#include "sba_internal.h"

/* text appended at the cursor, counted whether or not it fits */
struct out {
  char *buf;
  size_t size, len;
};

#if defined(__GNUC__)
__attribute__((format(printf, 2, 3)))
#endif
static void put(struct out *o, const char *fmt, ...)
{
  va_list ap;
  int n;
  char *at = o->len < o->size ? o->buf + o->len : NULL;
  const size_t room = at ? o->size - o->len : 0;
  va_start(ap, fmt);
  n = vsnprintf(at, room, fmt, ap);
  va_end(ap);
  if (n > 0) o->len += (size_t)n;
}

static const char *solver_name(int id)
{
  switch (id) {
  case SBA_SOLVER_DENSE: return "dense Cholesky (LAPACK)";
  case SBA_SOLVER_SPARSE: return "envelope Cholesky";
  case SBA_SOLVER_PCG: return "conjugate gradients (block Jacobi)";
  case SBA_SOLVER_CHOLMOD: return "sparse Cholesky (CHOLMOD)";
  default: return "none";
  }
}

/* a / n, or 0 without measurements */
static double per(double a, long n) { return n > 0 ? a / (double)n : 0.0; }

SBA_PUBLIC size_t sba_report(const struct sba_result *r, int full, char *buf,
                             size_t size)
{
  struct out o;
  const long nm = r ? r->measurements : 0;
  o.buf = buf, o.size = buf ? size : 0, o.len = 0;
  if (o.size) buf[0] = '\0';
  if (!r) return 0;
  if (!full) {
    put(&o,
        "sba: %d cameras, %d points, %ld measurements: %d iterations, cost "
        "%.6g -> %.6g (%.6g -> %.6g per measurement), %s, %.3f s\n",
        r->cameras, r->points, nm, r->iterations, r->initial_error,
        r->final_error, per(r->initial_error, nm), per(r->final_error, nm),
        sba_stop_text(r->stop_reason), r->time_total);
    return o.len;
  }
  put(&o, "Problem\n");
  put(&o, "  cameras %27d\n", r->cameras);
  put(&o, "  points %28d\n", r->points);
  put(&o, "  measurements %22ld\n", nm);
  put(&o, "  free parameters %19ld\n", r->parameters);
  put(&o, "Solver\n");
  put(&o, "  reduced camera system  %s\n", solver_name(r->linear_solver));
  put(&o, "  threads (most) %20d\n", r->threads);
  put(&o, "Iterations %25d\n", r->iterations);
  put(&o, "  steps accepted %20d\n", r->accepted);
  put(&o, "  steps rejected %20d\n", r->rejected);
  put(&o, "  projections (info[7]) %13.0f\n", r->info[7]);
  put(&o, "  Jacobians (info[8]) %15.0f\n", r->info[8]);
  put(&o, "  linear systems (info[9]) %10.0f\n", r->info[9]);
  if (r->linear_solver == SBA_SOLVER_PCG)
    put(&o, "  CG iterations %21ld\n", r->cg_iterations);
  put(&o, "Cost (sum of rho(s))      initial          final\n");
  put(&o, "  total           %14.6g %14.6g\n", r->initial_error,
      r->final_error);
  put(&o, "  per measurement %14.6g %14.6g\n", per(r->initial_error, nm),
      per(r->final_error, nm));
  if (r->initial_sqerror != r->initial_error ||
      r->final_sqerror != r->final_error) {
    put(&o, "Squared error (sum of s)\n");
    put(&o, "  total           %14.6g %14.6g\n", r->initial_sqerror,
        r->final_sqerror);
    put(&o, "  per measurement %14.6g %14.6g\n", per(r->initial_sqerror, nm),
        per(r->final_sqerror, nm));
  }
  put(&o, "Stop: %s (reason %d)\n", sba_stop_text(r->stop_reason),
      r->stop_reason);
  put(&o, "Time (s)\n");
  put(&o, "  projections %23.3f\n", r->time_func);
  put(&o, "  Jacobians %25.3f\n", r->time_jac);
  put(&o, "  normal equations %18.3f\n", r->time_normal);
  put(&o, "  solves %28.3f\n", r->time_solve);
  put(&o, "  other %29.3f\n", r->time_total - r->time_func - r->time_jac -
                                 r->time_normal - r->time_solve);
  put(&o, "  total %29.3f\n", r->time_total);
  return o.len;
}
