/*
 * eucsbademo: Euclidean bundle adjustment of the reconstructions in sba
 * 1.6's demo files (formats and output: ../shared/docs/demo-spec.md).
 *
 *   eucsbademo [options] CAMS PTS [CALIB]
 *   eucsbademo [options] --bal FILE [--out-bal FILE]
 *
 * reads the cameras, the points with their image measurements and, for
 * cameras of fixed intrinsics, the shared calibration; refines them with
 * the sba library (by default motion and structure, analytic Jacobians,
 * expert driver) and prints the summary line of sba 1.6's demo.  With
 * --bal it does the same for a "Bundle Adjustment in the Large" problem
 * (bal_io.h, bal_camera.h).
 *
 * Copyright (c) 2026 The sba developers.  BSD-2-Clause, see LICENSE.
 */
#define _POSIX_C_SOURCE 200112L /* clock_gettime */

#include <errno.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "sba.h"
#include "sba_ext.h"
#include "sba_models.h"
#include "shared_model.h"
#include "sparsity_svg.h"
#include "covariance_out.h"
#include "trace_csv.h"

enum mode { MODE_MOTSTR, MODE_MOT, MODE_STR };

struct options {
  int mode;
  int mcon;      /* --fix-cameras */
  int nccalib, ncdist;
  int simple;    /* simple driver instead of the expert one */
  int fd;        /* finite-difference Jacobians */
  int itmax;     /* -1: the mode's default */
  double opts[SBA_OPTSSZ];
  int verbose;
  const char *outcams, *outpts;
  const char *bal, *outbal; /* --bal, --out-bal */
  const char *files[3];
  int nfiles;
  /* the extended interface (sba_ext.h) */
  int robust;          /* --robust: SBA_ROBUST_* */
  double robust_scale; /* --robust KIND:SCALE, pixels */
  int damping;         /* --damping: SBA_DAMP_* */
  int solver;          /* --solver: SBA_SOLVER_* */
  int ext;             /* run sba_ext_levmar instead of the sba 1.6 driver */
  int opts_given;      /* bit k: --opts gave opts[k] */
  int damping_given;
  int nthreads;        /* --threads */
  const char *trace;   /* --trace FILE.csv */
  int backtrack;       /* --backtrack yes|no; -1 not given */
  double stall_tol;    /* --stall TOL[:WINDOW] */
  int stall_window;
  const char *sparsity; /* --sparsity: the SVG of S's pattern */
  int shared;          /* --shared-intrinsics, --intrinsics-groups */
  const char *groups;  /* --intrinsics-groups FILE */
  const char *covariance, *outliers; /* --covariance, --outliers FILE */
  int variance_factor;  /* --variance-factor */
};

static const char *progname = "eucsbademo";

static void usage(FILE *f)
{
  fprintf(f,
      "Usage: %s [options] CAMS PTS [CALIB]\n"
      "       %s [options] --bal FILE\n"
      "Bundle adjustment of the cameras in CAMS and the points in PTS (with\n"
      "their image measurements). Camera lines of 7 numbers (quaternion,\n"
      "translation) need the calibration file CALIB; 12 numbers add the\n"
      "intrinsics fu u0 v0 ar s, 17 also the distortion kc0..kc4.\n"
      "\n"
      "Options:\n"
      "  -m, --mode MODE      motstr (cameras and points, the default), mot\n"
      "                       (cameras only) or str (points only)\n"
      "      --fix-cameras N  hold the first N cameras fixed (default 0)\n"
      "      --nccalib N      hold the last N of fu u0 v0 ar s fixed\n"
      "                       (varying intrinsics; default 2)\n"
      "      --ncdist N       hold the last N of kc0..kc4 fixed (default 3)\n"
      "      --simple         use the simple drivers (one measurement per\n"
      "                       callback) instead of the expert ones\n"
      "      --fd             approximate the Jacobians by finite differences\n"
      "      --itmax N        at most N iterations (default 150 for motstr,\n"
      "                       100 for mot and str; 0 checks the Jacobian)\n"
      "      --opts T,E1,E2,E3,E4\n"
      "                       tau and the stopping thresholds eps1..eps4\n"
      "                       (default 1e-3,1e-12,1e-12,1e-12,0); fewer\n"
      "                       than five numbers keep the remaining defaults\n"
      "                       (those of --bal with --bal), e.g. --opts 1e-2\n"
      "  -v, --verbose        print a line per iteration and a report of the\n"
      "                       run at the end; -vv (or -v -v) also every step\n"
      "                       tried and the choice of threads (with\n"
      "                       --simple, sba's drivers: -v the start line,\n"
      "                       -vv the iterations, -vvv the steps)\n"
      "      --stall TOL[:W]  stop when the cost fell by less than TOL of\n"
      "                       itself over W (default 10) accepted steps,\n"
      "                       0 never (default: the library's 1e-4 with\n"
      "                       --bal, never on sba's files, whose output\n"
      "                       stays sba 1.6's)\n"
      "      --backtrack yes|no  backtrack a rejected step along its\n"
      "                       direction before raising the damping\n"
      "                       (default: yes with --bal, no on sba's\n"
      "                       files, whose output stays sba 1.6's)\n"
      "      --trace FILE     write one CSV row per iteration to FILE\n"
      "                       (demo/plot_trace.py draws it)\n"
      "      --covariance FILE  write the covariance of every free camera\n"
      "                       and point after the adjustment to FILE, one\n"
      "                       block a line (docs/formats.md), the gauge\n"
      "                       (the similarity the held cameras leave\n"
      "                       free) removed; print its quality control\n"
      "      --outliers FILE  write the measurements whose normalized\n"
      "                       residual fails the test at level 0.001\n"
      "      --variance-factor  scale the covariance by the a posteriori\n"
      "                       variance factor (default: sigma^2 = 1)\n"
      , progname, progname);
  fprintf(f,
      "      --out-cams FILE  write the refined cameras to FILE\n"
      "      --out-pts FILE   write the refined points to FILE\n"
      "      --robust KIND[:C] robust cost huber, cauchy or none, with the\n"
      "                       scale C in pixels (default 1)\n"
      "      --damping KIND   additive (sba's, the default) or marquardt\n"
      "                       (with --bal: marquardt and --opts\n"
      "                       1e-4,1e-12,1e-12,1e-12,5e-7 by default)\n"
      "      --solver KIND    reduced camera system: auto (default), dense,\n"
      "                       sparse (envelope), cholmod or pcg\n"
      "      --threads N      N threads (default: automatic, one unless\n"
      "                       more are measured to pay, at most\n"
      "                       OMP_NUM_THREADS, else one per core)\n"
      "      --bal FILE       adjust the Bundle Adjustment in the Large\n"
      "                       problem in FILE instead (motstr only)\n"
      "      --out-bal FILE   write the refined BAL problem to FILE\n"
      "      --shared-intrinsics  adjust one set of intrinsics for all\n"
      "                       cameras (--bal: f, k1, k2; varying-intrinsics\n"
      "                       files: K and distortion), starting at the\n"
      "                       mean of the cameras' values\n"
      "      --intrinsics-groups FILE  one group number per camera in FILE\n"
      "                       (-1: the camera keeps its own, held): one set\n"
      "                       of intrinsics per group\n"
      "      --sparsity FILE  first write an SVG picture of the block\n"
      "                       pattern of the reduced camera system, as\n"
      "                       sba_ext_levmar with --solver would factor it\n"
      "                       (its order, S's blocks, the fill), to FILE\n"
      "  -h, --help           print this help and exit\n"
      "      --version        print the library's version and exit\n"
      "\n"
      "\"error\" in the summary line is the mean squared reprojection error\n"
      "per image projection, in pixels^2, after [and before] the adjustment\n"
      "(sba's demo's convention); \"cost\" in the progress lines and the\n"
      "report is the sum over the projections (of the robust cost, with\n"
      "--robust).\n");
}

static void bad_usage(const char *fmt, const char *arg)
{
  fprintf(stderr, "%s: ", progname);
  fprintf(stderr, fmt, arg);
  fprintf(stderr, "\nTry '%s --help'.\n", progname);
  exit(1);
}

static int parse_int(const char *s, const char *opt, int lo, int hi)
{
  char *end;
  long v;
  errno = 0;
  v = strtol(s, &end, 10);
  if (errno || end == s || *end != '\0' || v < lo || v > hi) {
    fprintf(stderr, "%s: %s: bad value '%s' (an integer from %d to %d)\n",
            progname, opt, s, lo, hi);
    fprintf(stderr, "Try '%s --help'.\n", progname);
    exit(1);
  }
  return (int)v;
}

static void parse_opts(const char *s, double opts[SBA_OPTSSZ], int *given)
{
  const char *q = s;
  int k = 0;
  while (k < SBA_OPTSSZ) {
    char *end;
    errno = 0;
    opts[k] = strtod(q, &end);
    if (errno || end == q || (*end != ',' && *end != '\0') || opts[k] < 0.0)
      bad_usage("--opts: bad list '%s' (up to 5 non-negative numbers "
                "separated by commas)", s);
    *given |= 1 << k;
    ++k;
    if (*end == '\0')
      return;
    q = end + 1;
  }
  bad_usage("--opts: more than 5 numbers in '%s'", s);
}

/* The file's first line is three counts and nothing else, as a BAL
   file's "cameras points observations" header (sba's camera files have
   7, 12 or 17 numbers a line). */
static int looks_like_bal(const char *path)
{
  char line[256], rest[2];
  long a, b, c;
  FILE *f = fopen(path, "r");
  int yes = 0;
  if (!f) return 0;
  if (fgets(line, sizeof line, f))
    yes = sscanf(line, "%ld %ld %ld %1s", &a, &b, &c, rest) == 3 && a > 0 &&
          b > 0 && c > 0;
  fclose(f);
  return yes;
}

/* the hint when path looks like a BAL file; 1 if given */
static int bal_hint(const char *path)
{
  if (!looks_like_bal(path)) return 0;
  fprintf(stderr,
          "%s: hint: %s looks like a BAL problem (its first line holds "
          "three counts): use --bal %s\n",
          progname, path, path);
  return 1;
}

static void parse_args(int argc, char **argv, struct options *o)
{
  int a, only_files = 0;

  o->mode = MODE_MOTSTR;
  o->mcon = 0;
  o->nccalib = 2;
  o->ncdist = 3;
  o->simple = o->fd = 0;
  o->itmax = -1;
  o->opts[0] = SBA_INIT_MU;
  o->opts[1] = o->opts[2] = o->opts[3] = SBA_STOP_THRESH;
  o->opts[4] = 0.0;
  o->verbose = 0;
  o->outcams = o->outpts = NULL;
  o->bal = o->outbal = NULL;
  o->nfiles = 0;
  o->robust = SBA_ROBUST_NONE;
  o->robust_scale = 1.0;
  o->damping = SBA_DAMP_ADDITIVE;
  o->solver = SBA_SOLVER_AUTO;
  o->ext = 0;
  o->opts_given = o->damping_given = 0;
  o->nthreads = 0;
  o->trace = NULL;
  o->stall_tol = -1.0; /* not given */
  o->backtrack = -1;
  o->stall_window = 10;
  o->sparsity = NULL;
  o->shared = 0;
  o->groups = NULL;
  o->covariance = o->outliers = NULL;
  o->variance_factor = 0;

  for (a = 1; a < argc; ++a) {
    const char *arg = argv[a];
    const char *val = NULL;
    char name[32];
    const char *eq;

    if (only_files || arg[0] != '-' || arg[1] == '\0') {
      if (o->nfiles == 3)
        bad_usage("too many file arguments ('%s')", arg);
      o->files[o->nfiles++] = arg;
      continue;
    }
    if (strcmp(arg, "--") == 0) {
      only_files = 1;
      continue;
    }
    /* --name=value */
    eq = strncmp(arg, "--", 2) == 0 ? strchr(arg, '=') : NULL;
    if (eq) {
      size_t len = (size_t)(eq - arg);
      if (len >= sizeof name)
        bad_usage("unknown option '%s'", arg);
      memcpy(name, arg, len);
      name[len] = '\0';
      val = eq + 1;
    } else {
      if (strlen(arg) >= sizeof name)
        bad_usage("unknown option '%s'", arg);
      strcpy(name, arg);
    }

    if ((!strcmp(name, "-h") || !strcmp(name, "--help") ||
         !strcmp(name, "--version")) && val)
      bad_usage("option '%s' takes no value", name);
    if (!strcmp(name, "-h") || !strcmp(name, "--help")) {
      usage(stdout);
      exit(0);
    }
    if (!strcmp(name, "--version")) {
      printf("%s (sba library %s)\n", progname, SBA_VERSION);
      exit(0);
    }
    if (!strcmp(name, "--verbose") ||
        (name[0] == '-' && name[1] == 'v' &&
         strspn(name + 1, "v") == strlen(name + 1))) { /* -v, -vv, ... */
      if (val)
        bad_usage("option '%s' takes no value", name);
      o->verbose += name[1] == '-' ? 1 : (int)strlen(name + 1);
      continue;
    }
    if (!strcmp(name, "--variance-factor")) {
      if (val) bad_usage("option '%s' takes no value", name);
      o->variance_factor = 1;
      o->ext = 1;
      continue;
    }
    if (!strcmp(name, "--shared-intrinsics")) {
      if (val) bad_usage("option '%s' takes no value", name);
      o->shared = o->ext = 1;
      continue;
    }
    if (!strcmp(name, "--simple") || !strcmp(name, "--fd")) {
      if (val)
        bad_usage("option '%s' takes no value", name);
      if (name[2] == 's')
        o->simple = 1;
      else
        o->fd = 1;
      continue;
    }
    /* the rest take a value */
    if (!strcmp(name, "-m") || !strcmp(name, "--mode") ||
        !strcmp(name, "--fix-cameras") || !strcmp(name, "--nccalib") ||
        !strcmp(name, "--ncdist") || !strcmp(name, "--itmax") ||
        !strcmp(name, "--opts") || !strcmp(name, "--out-cams") ||
        !strcmp(name, "--out-pts") || !strcmp(name, "--bal") ||
        !strcmp(name, "--out-bal") || !strcmp(name, "--robust") ||
        !strcmp(name, "--damping") || !strcmp(name, "--solver") ||
        !strcmp(name, "--covariance") || !strcmp(name, "--outliers") ||
        !strcmp(name, "--threads") || !strcmp(name, "--trace") ||
        !strcmp(name, "--stall") || !strcmp(name, "--intrinsics-groups") ||
        !strcmp(name, "--backtrack") ||
        !strcmp(name, "--sparsity")) {
      if (!val) {
        if (a + 1 >= argc)
          bad_usage("option '%s' needs a value", name);
        val = argv[++a];
      }
    } else {
      bad_usage("unknown option '%s'", arg);
    }

    if (!strcmp(name, "-m") || !strcmp(name, "--mode")) {
      if (!strcmp(val, "motstr"))
        o->mode = MODE_MOTSTR;
      else if (!strcmp(val, "mot"))
        o->mode = MODE_MOT;
      else if (!strcmp(val, "str"))
        o->mode = MODE_STR;
      else
        bad_usage("--mode: '%s' is none of motstr, mot, str", val);
    } else if (!strcmp(name, "--fix-cameras")) {
      o->mcon = parse_int(val, name, 0, 1000000000);
    } else if (!strcmp(name, "--nccalib")) {
      o->nccalib = parse_int(val, name, 0, 5);
    } else if (!strcmp(name, "--ncdist")) {
      o->ncdist = parse_int(val, name, 0, 5);
    } else if (!strcmp(name, "--itmax")) {
      o->itmax = parse_int(val, name, 0, 1000000000);
    } else if (!strcmp(name, "--opts")) {
      parse_opts(val, o->opts, &o->opts_given);
    } else if (!strcmp(name, "--out-cams")) {
      o->outcams = val;
    } else if (!strcmp(name, "--bal")) {
      o->bal = val;
    } else if (!strcmp(name, "--out-bal")) {
      o->outbal = val;
    } else if (!strcmp(name, "--sparsity")) {
      o->sparsity = val;
    } else if (!strcmp(name, "--intrinsics-groups")) {
      o->groups = val;
      o->shared = o->ext = 1;
    } else if (!strcmp(name, "--robust")) {
      const char *c = strchr(val, ':');
      size_t len = c ? (size_t)(c - val) : strlen(val);
      char *end;
      if (len == 5 && !strncmp(val, "huber", 5))
        o->robust = SBA_ROBUST_HUBER;
      else if (len == 6 && !strncmp(val, "cauchy", 6))
        o->robust = SBA_ROBUST_CAUCHY;
      else if (len == 4 && !strncmp(val, "none", 4))
        o->robust = SBA_ROBUST_NONE;
      else
        bad_usage("--robust: '%s' is none of huber, cauchy, none", val);
      if (c) {
        o->robust_scale = strtod(c + 1, &end);
        if (end == c + 1 || *end || !(o->robust_scale > 0.0) ||
            o->robust_scale > 1e300)
          bad_usage("--robust: bad scale in '%s' (a number > 0)", val);
      }
      o->ext = 1;
    } else if (!strcmp(name, "--trace")) {
      o->trace = val;
      o->ext = 1;
    } else if (!strcmp(name, "--covariance") || !strcmp(name, "--outliers")) {
      if (name[2] == 'c') o->covariance = val;
      else o->outliers = val;
      o->ext = 1;
    } else if (!strcmp(name, "--backtrack")) {
      if (!strcmp(val, "yes")) o->backtrack = 1;
      else if (!strcmp(val, "no")) o->backtrack = 0;
      else bad_usage("--backtrack: '%s' is not yes or no", val);
      o->ext = 1;
    } else if (!strcmp(name, "--stall")) {
      const char *c = strchr(val, ':');
      char *end;
      errno = 0;
      o->stall_tol = strtod(val, &end);
      if (errno || end == val || (c ? end != c : *end != '\0') ||
          !(o->stall_tol >= 0.0 && o->stall_tol < 1.0))
        bad_usage("--stall: bad tolerance in '%s' (a number in [0, 1))", val);
      if (c) o->stall_window = parse_int(c + 1, "--stall", 1, 1000000000);
      o->ext = 1;
    } else if (!strcmp(name, "--threads")) {
      o->nthreads = parse_int(val, name, 1, 1024);
      o->ext = 1;
    } else if (!strcmp(name, "--damping")) {
      if (!strcmp(val, "additive"))
        o->damping = SBA_DAMP_ADDITIVE;
      else if (!strcmp(val, "marquardt"))
        o->damping = SBA_DAMP_MARQUARDT;
      else
        bad_usage("--damping: '%s' is none of additive, marquardt", val);
      o->ext = 1;
      o->damping_given = 1;
    } else if (!strcmp(name, "--solver")) {
      if (!strcmp(val, "auto"))
        o->solver = SBA_SOLVER_AUTO;
      else if (!strcmp(val, "dense"))
        o->solver = SBA_SOLVER_DENSE;
      else if (!strcmp(val, "sparse"))
        o->solver = SBA_SOLVER_SPARSE;
      else if (!strcmp(val, "pcg"))
        o->solver = SBA_SOLVER_PCG;
      else if (!strcmp(val, "cholmod"))
        o->solver = SBA_SOLVER_CHOLMOD;
      else
        bad_usage("--solver: '%s' is none of auto, dense, sparse, pcg, "
                  "cholmod", val);
      o->ext = 1;
    } else {
      o->outpts = val;
    }
  }
  if (o->bal && (o->nfiles > 0 || o->mode != MODE_MOTSTR))
    bad_usage("--bal '%s': no other files, and motstr only", o->bal);
  if (o->outbal && !o->bal)
    bad_usage("--out-bal '%s' needs --bal", o->outbal);
  if (o->nfiles < 2 && !o->bal) {
    fprintf(stderr, "%s: missing file arguments\n", progname);
    if (o->nfiles == 1 && bal_hint(o->files[0])) exit(1);
    usage(stderr);
    exit(1);
  }
  if (o->itmax < 0)
    o->itmax = o->mode == MODE_MOTSTR ? 150 : 100;
  /* BAL problems are badly scaled across parameters (f ~ 1e3 against
     k2 ~ 1e-2): Marquardt's damping from mu = 1e-4 (the initial trust
     region of 1e4 that Ceres uses), stopping when ||e|| falls by less
     than 5e-7 relative, i.e. the cost by less than 1e-6 (Ceres' function
     tolerance) */
  if (o->bal && !o->simple) {
    if (!o->damping_given) o->damping = SBA_DAMP_MARQUARDT;
    if (!(o->opts_given & 1)) o->opts[0] = 1e-4;
    if (!(o->opts_given & 16)) o->opts[4] = 5e-7;
  }
  if (o->shared && (o->simple || o->itmax == 0))
    bad_usage("--shared-intrinsics and --intrinsics-groups go with the "
              "expert driver: not with %s",
              o->simple ? "--simple" : "--itmax 0");
  if (o->ext && o->simple)
    bad_usage("--robust, --damping, --solver, --threads, --stall, "
              "--backtrack, --trace, "
              "--covariance, --outliers and --variance-factor go with the "
              "expert driver, not %s", "--simple");
  if (o->itmax == 0 && (o->covariance || o->outliers))
    bad_usage("--covariance or --outliers '%s' and --itmax 0 (the "
              "Jacobian check) do not go together",
              o->covariance ? o->covariance : o->outliers);
  /* the extended driver prints the progress through its callback, with
     the same iterates as the sba 1.6 driver; --itmax 0 stays sba's
     Jacobian check */
  if (o->verbose && !o->simple) o->ext = 1;
  if (o->itmax == 0 && o->trace)
    bad_usage("--trace '%s' and --itmax 0 (the Jacobian check, no "
              "iterations) do not go together", o->trace);
  if (o->itmax == 0) o->ext = 0;
}

/* --trace FILE (trace_csv.h): opened with its header, the callback set
   in so (no --trace: nothing).  0, or SBA_ERROR with a message. */
static int trace_open(const struct options *o, struct trace_csv *tr,
                      long nvis, struct sba_options *so)
{
  tr->f = NULL;
  if (!o->trace) return 0;
  if (trace_csv_open(tr, o->trace, nvis)) {
    fprintf(stderr, "%s: --trace %s: %s\n", progname, o->trace,
            strerror(errno));
    return SBA_ERROR;
  }
  so->callback = trace_csv_row;
  so->cbdata = tr;
  return 0;
}

/* closes the trace; a write error sets *trace_bad (the adjustment
   stands; the exit status says the trace failed) */
static void trace_close(const struct options *o, struct trace_csv *tr,
                        int *trace_bad)
{
  if (tr->f && trace_csv_close(tr)) {
    fprintf(stderr, "%s: --trace %s: write error\n", progname, o->trace);
    *trace_bad = 1;
  }
  tr->f = NULL;
}

/* the extended interface's options of the command line */
static void ext_options(const struct options *o, struct sba_options *so)
{
  sba_options_default(so);
  so->tau = o->opts[0];
  so->eps1 = o->opts[1];
  so->eps2 = o->opts[2];
  so->eps3 = o->opts[3];
  so->eps4 = o->opts[4];
  so->itmax = o->itmax;
  so->robust = o->robust;
  so->robust_scale = o->robust_scale;
  so->damping = o->damping;
  so->linear_solver = o->solver;
  so->nthreads = o->nthreads;
  /* the stagnation stop: --stall; else the library's default for --bal,
     and off for sba's text files, whose runs then print the compatible
     drivers' iterates and counts (those of sba 1.6's demo), with -v too */
  if (o->stall_tol >= 0.0)
    so->stall_tol = o->stall_tol;
  else if (!o->bal)
    so->stall_tol = 0.0;
  so->stall_window = o->stall_window;
  /* backtracking: --backtrack; else on for --bal (issue 15) */
  so->backtrack = o->backtrack >= 0 ? o->backtrack : o->bal != NULL;
}

/* the first mcon cameras held, for so->cam_fixed: NULL when none (or out
   of memory: *nomem) */
static char *held_cameras(int m, int cnp, int mcon, int *nomem)
{
  char *fixed = NULL;
  *nomem = 0;
  if (mcon > 0 && cnp > 0) {
    fixed = calloc((size_t)m, 1);
    if (!fixed) *nomem = 1;
    else memset(fixed, 1, (size_t)mcon);
  }
  return fixed;
}

/* the gauge's null space at p (sba_similarity_gauge.h) */
struct gauge {
  void (*fn)(const void *data, const double *p, double *N);
  const void *data;
};

static void bal_gauge(const void *data, const double *p, double *N)
{
  const struct sba_problem *pr = data;
  sba_bal_similarity_gauge(p, pr->m, pr->n, N);
}

static void euc_gauge(const void *data, const double *p, double *N)
{
  sba_euc_similarity_gauge(data, p, N);
}

/* --covariance, --outliers of the adjusted p: 0, or 1 with a message */
static int covariance(const struct options *o, const struct sba_problem *pr,
                      const double *p, int mcon, const struct gauge *gauge)
{
  const size_t np = (size_t)pr->m * pr->cnp + (size_t)pr->n * pr->pnp;
  struct sba_options so;
  double *N = NULL;
  int ret, nomem;
  ext_options(o, &so);
  so.verbose = o->verbose > 2 ? 2 : o->verbose;
  so.cam_fixed = held_cameras(pr->m, pr->cnp, mcon, &nomem);
  if (nomem) {
    fprintf(stderr, "%s: out of memory\n", progname);
    return 1;
  }
  if (gauge) {
    N = malloc(SBA_SIMILARITY_DOF * np * sizeof(double));
    if (!N) {
      fprintf(stderr, "%s: out of memory\n", progname);
      free((char *)so.cam_fixed);
      return 1;
    }
    gauge->fn(gauge->data, p, N);
  }
  ret = covariance_write(progname, pr, p, &so, N, SBA_SIMILARITY_DOF,
                         o->variance_factor, o->covariance, o->outliers);
  free(N);
  free((char *)so.cam_fixed);
  return ret;
}

/* Runs sba_model_adjust (sba_ext_levmar) on mp with the options of the
   command line (the first mcon cameras fixed), and fills info as sba's
   drivers do; with st, keeps what the covariance needs in it. */
/* a finished adjustment's info[] as sba's drivers fill it, and with -v
   its report */
static void took_result(const struct options *o, const struct sba_result *res,
                        double info[SBA_INFOSZ])
{
  memcpy(info, res->info, sizeof res->info);
  if (o->verbose) {
    char text[4096];
    sba_report(res, 1, text, sizeof text);
    fputs(text, stdout);
  }
}

static int adjust_ext(const struct options *o, struct sba_model_problem *mp,
                      long nvis, int mcon, double info[SBA_INFOSZ],
                      int *trace_bad, struct sba_model_state *st)
{
  struct sba_options so;
  struct sba_result res;
  struct trace_csv tr;
  char *fixed = NULL;
  int ret, nomem;

  ext_options(o, &so);
  so.verbose = o->verbose > 2 ? 2 : o->verbose;
  if (trace_open(o, &tr, nvis, &so)) return SBA_ERROR;
  fixed = held_cameras(mp->m, mp->mode == SBA_MODEL_STR ? 0 : 1, mcon, &nomem);
  if (nomem) {
    if (tr.f) fclose(tr.f);
    return SBA_ERROR;
  }
  so.cam_fixed = fixed;
  ret = sba_model_adjust_state(mp, &so, &res, st);
  trace_close(o, &tr, trace_bad);
  if (ret != SBA_ERROR) {
    took_result(o, &res, info);
  }
  free(fixed);
  return ret;
}

static double now_seconds(void)
{
  struct timespec ts;
  if (clock_gettime(CLOCK_MONOTONIC, &ts) != 0)
    return (double)clock() / CLOCKS_PER_SEC;
  return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

static const char *kind_text(int model)
{
  switch (model) {
  case SBA_MODEL_EUC_FIXED_K: return "fixed intrinsics";
  case SBA_MODEL_EUC_VAR_K: return "varying intrinsics";
  default: return "varying intrinsics and distortion";
  }
}

/* --covariance, --outliers of a shared-intrinsics adjustment pr (sh->p):
   the similarity's 7 generators Nfull in the per-camera layout of sh (m
   cameras of sh->cf, n points), or NULL (motion only: the points fix the
   gauge), moved to the shared layout: the poses' and the points' columns
   (a similarity moves no intrinsics: the shared parameters' are 0).  0,
   or 1 with a message. */
static int shared_covariance(const struct options *o,
                             const struct sba_problem *pr,
                             const struct shared_model *sh,
                             const struct sba_options *so,
                             const double *Nfull)
{
  const size_t cnp = (size_t)(sh->cf - sh->gk), cf = (size_t)sh->cf;
  const size_t nfull = (size_t)sh->m * cf + (size_t)sh->n * sh->pnp;
  const size_t np = (size_t)sh->m * cnp + (size_t)sh->n * sh->pnp +
                    (size_t)sh->ng * sh->gk;
  double *N = NULL;
  size_t v, j, c;
  int ret;
  if (Nfull) {
    N = calloc(SBA_SIMILARITY_DOF * np, sizeof(double));
    if (!N) {
      fprintf(stderr, "%s: out of memory\n", progname);
      return 1;
    }
    for (v = 0; v < SBA_SIMILARITY_DOF; ++v) {
      const double *a = Nfull + v * nfull;
      double *b = N + v * np;
      for (j = 0; j < (size_t)sh->m; ++j)
        for (c = 0; c < cnp; ++c) b[j * cnp + c] = a[j * cf + sh->pose_at + c];
      memcpy(b + (size_t)sh->m * cnp, a + (size_t)sh->m * cf,
             (size_t)sh->n * sh->pnp * sizeof(double));
    }
  }
  ret = covariance_write(progname, pr, sh->p, so, N, SBA_SIMILARITY_DOF,
                         o->variance_factor, o->covariance, o->outliers);
  free(N);
  return ret;
}

/* --bal --shared-intrinsics / --intrinsics-groups: the BAL cameras' poses
   with one (f, k1, k2) per group (demo/shared_model.h lays the problem
   out; the model's shared callbacks, sba_bal_shared_fjac, write the
   blocks), each group from the mean of its cameras, adjusted by
   sba_ext_levmar with the command line's options; the groups printed, and
   every camera of bp given its group's; --trace, and --covariance and
   --outliers (their report printed after the groups; *t_end the time
   the adjustment ended, before them).  The return value of
   sba_ext_levmar, info as sba's drivers fill it; a failed trace or
   covariance sets *status. */
static int adjust_shared(const struct options *o, struct sba_bal_problem *bp,
                         double info[SBA_INFOSZ], int *status, double *t_end)
{
  static const char *const names[3] = {"f", "k1", "k2"};
  struct sba_bal_globs g;
  struct sba_bal_shared bs;
  struct shared_model sh;
  struct sba_problem pr;
  struct sba_options so;
  struct sba_result res;
  struct trace_csv tr;
  char err[512], *fixed;
  int *groups = NULL, ng = 1, nomem, ret, h, c, j, cnt;
  size_t goff;

  *t_end = 0.0;
  if (o->groups &&
      shared_groups_read(o->groups, bp->m, &groups, &ng, err, sizeof err)) {
    fprintf(stderr, "%s: %s\n", progname, err);
    return SBA_ERROR;
  }
  if (sba_bal_globs_init(&g, bp->m) != 0) {
    free(groups);
    fprintf(stderr, "%s: out of memory\n", progname);
    return SBA_ERROR;
  }
  if (shared_model_init(&sh, bp->n, bp->m, bp->nvis, SBA_BAL_MNP,
                        SBA_BAL_CNP, 3, 0, 6, SBA_BAL_PNP, bp->p, groups, ng,
                        sba_bal_func, sba_bal_fjac, &g)) {
    free(groups);
    sba_bal_globs_free(&g);
    fprintf(stderr, "%s: out of memory\n", progname);
    return SBA_ERROR;
  }
  if (sba_bal_shared_init(&bs, bp->m, sh.ng, sh.group, sh.own)) {
    shared_model_free(&sh);
    free(groups);
    sba_bal_globs_free(&g);
    fprintf(stderr, "%s: out of memory\n", progname);
    return SBA_ERROR;
  }
  memset(&pr, 0, sizeof pr);
  pr.n = bp->n, pr.m = bp->m, pr.mnp = SBA_BAL_MNP;
  pr.cnp = shared_model_cnp(&sh), pr.pnp = SBA_BAL_PNP;
  pr.obs_ptr = bp->rowptr, pr.obs_cam = bp->colidx, pr.x = bp->x;
  pr.func = sba_bal_shared_func;
  pr.fjac = o->fd ? NULL : sba_bal_shared_fjac;
  pr.adata = &bs;
  pr.ng = sh.ng, pr.gnp = sh.gk, pr.cam_group = sh.group;
  ext_options(o, &so);
  so.verbose = o->verbose > 2 ? 2 : o->verbose;
  fixed = held_cameras(bp->m, 1, o->mcon, &nomem);
  so.cam_fixed = fixed;
  if (nomem) fprintf(stderr, "%s: out of memory\n", progname);
  ret = nomem || trace_open(o, &tr, bp->nvis, &so)
            ? SBA_ERROR
            : sba_ext_levmar(&pr, sh.p, &so, &res);
  if (!nomem) trace_close(o, &tr, status);
  *t_end = now_seconds();
  if (ret != SBA_ERROR) {
    took_result(o, &res, info);
    goff = (size_t)bp->m * pr.cnp + (size_t)bp->n * pr.pnp;
    for (h = 0; h < sh.ng; ++h) {
      for (cnt = 0, j = 0; j < bp->m; ++j) cnt += sh.group[j] == h;
      printf("Shared intrinsics %d (%d cameras):", h, cnt);
      for (c = 0; c < sh.gk; ++c)
        printf(" %s %.10g", names[c], sh.p[goff + (size_t)h * sh.gk + c]);
      printf("\n");
    }
    shared_model_store(&sh, bp->p);
    if (o->covariance || o->outliers) {
      const size_t nf = (size_t)bp->m * SBA_BAL_CNP + (size_t)bp->n * 3;
      double *N = malloc(SBA_SIMILARITY_DOF * nf * sizeof(double));
      so.callback = NULL;
      if (N) sba_bal_similarity_gauge(bp->p, bp->m, bp->n, N);
      else fprintf(stderr, "%s: out of memory\n", progname);
      if (!N || shared_covariance(o, &pr, &sh, &so, N)) *status = 1;
      free(N);
    }
  }
  free(fixed);
  sba_bal_shared_free(&bs);
  shared_model_free(&sh);
  sba_bal_globs_free(&g);
  free(groups);
  return ret;
}

/* sba's text files of varying intrinsics with --shared-intrinsics /
   --intrinsics-groups: one K (and distortion) per group over the
   Euclidean model's callbacks, as adjust_shared does for BAL; cams (file
   layout, nparams numbers a camera) and X (motion and structure) refined
   in place.  The held intrinsics (--nccalib, --ncdist) come from cam0, set
   to the group's starting values, so that finite differences hold them
   too.  Structure only (-m str): the cameras and the shared blocks held
   (at the groups' starting values), the points adjusted.  --trace,
   --covariance and --outliers, *status and *t_end as adjust_shared's. */
static int adjust_shared_euc(const struct options *o, int model, int m,
                             int n, int nvis, double *cams, int nparams,
                             double *X, const char *vmask, const double *x,
                             const double *covx, double info[SBA_INFOSZ],
                             int *status, double *t_end)
{
  static const char *const names[10] = {"fu", "u0", "v0", "ar", "s",
                                        "kc0", "kc1", "kc2", "kc3", "kc4"};
  const int kind = model == SBA_MODEL_EUC_VAR_K ? SBA_EUC_VAR_K
                                                : SBA_EUC_VAR_KD;
  const int cf = sba_euc_cnp(kind), gk = cf - 6;
  const int pnp = o->mode == MODE_MOT ? 0 : 3;
  struct sba_euc_globs g;
  struct shared_model sh;
  struct sba_problem pr;
  struct sba_options so;
  struct sba_result res;
  struct trace_csv tr;
  char err[512], *fixed = NULL, *gfix = NULL;
  int *groups = NULL, ng = 1, nomem = 0, ret = SBA_ERROR, h, c, j, cnt;
  double *pf = NULL, *cam0 = NULL;
  size_t goff;

  *t_end = 0.0;
  memset(&g, 0, sizeof g);
  memset(&sh, 0, sizeof sh);
  if (o->groups &&
      shared_groups_read(o->groups, m, &groups, &ng, err, sizeof err)) {
    fprintf(stderr, "%s: %s\n", progname, err);
    return SBA_ERROR;
  }
  pf = malloc(((size_t)m * cf + (size_t)n * 3) * sizeof(double));
  cam0 = malloc((size_t)m * cf * sizeof(double));
  if (!pf || !cam0 ||
      sba_euc_globs_init(&g, kind, m, n, o->nccalib, o->ncdist, NULL) != 0)
    goto nomem;
  for (j = 0; j < m; ++j)
    if (sba_euc_cam_from_file(kind, cams + (size_t)j * nparams,
                              pf + (size_t)j * cf, g.q0 + 4 * (size_t)j)) {
      fprintf(stderr, "%s: camera %d has a zero quaternion\n", progname, j);
      goto done;
    }
  memcpy(pf + (size_t)m * cf, X, (size_t)n * 3 * sizeof(double));
  g.p = pf;
  if (shared_model_init(&sh, n, m, nvis, 2, cf, gk, gk, 0, pnp, pf, groups,
                        ng, pnp ? sba_euc_func_motstr : sba_euc_func_mot,
                        pnp ? sba_euc_fjac_motstr : sba_euc_fjac_mot, &g))
    goto nomem;
  goff = (size_t)m * (cf - gk) + (size_t)n * pnp;
  memcpy(cam0, pf, (size_t)m * cf * sizeof(double));
  for (j = 0; j < m; ++j)
    if (sh.group[j] >= 0)
      memcpy(cam0 + (size_t)j * cf, sh.p + goff + (size_t)sh.group[j] * gk,
             (size_t)gk * sizeof(double));
  g.cam0 = cam0;
  memset(&pr, 0, sizeof pr);
  pr.n = n, pr.m = m, pr.mnp = 2, pr.cnp = cf - gk, pr.pnp = pnp;
  pr.vmask = vmask, pr.x = x, pr.covx = covx;
  pr.func = shared_model_func;
  pr.fjac = o->fd ? NULL : shared_model_fjac;
  pr.adata = &sh;
  pr.ng = sh.ng, pr.gnp = gk, pr.cam_group = sh.group;
  ext_options(o, &so);
  so.verbose = o->verbose > 2 ? 2 : o->verbose;
  fixed = held_cameras(m, 1, o->mode == MODE_STR ? m : o->mcon, &nomem);
  if (nomem) goto nomem;
  so.cam_fixed = fixed;
  if (o->mode == MODE_STR) { /* and the shared blocks */
    if (!(gfix = malloc((size_t)sh.ng))) goto nomem;
    memset(gfix, 1, (size_t)sh.ng);
    so.shared_fixed = gfix;
  }
  if (trace_open(o, &tr, nvis, &so)) goto done;
  ret = sba_ext_levmar(&pr, sh.p, &so, &res);
  trace_close(o, &tr, status);
  *t_end = now_seconds();
  if (ret != SBA_ERROR) {
    took_result(o, &res, info);
    for (h = 0; h < sh.ng; ++h) {
      for (cnt = 0, j = 0; j < m; ++j) cnt += sh.group[j] == h;
      printf("Shared intrinsics %d (%d cameras):", h, cnt);
      for (c = 0; c < gk; ++c)
        printf(" %s %.10g", names[c], sh.p[goff + (size_t)h * gk + c]);
      printf("\n");
    }
    shared_model_store(&sh, pf);
    if (o->covariance || o->outliers) { /* the gauge: motion only none */
      double *N = pnp && o->mode != MODE_STR ? malloc(SBA_SIMILARITY_DOF *
                               ((size_t)m * cf + (size_t)n * 3) *
                               sizeof(double))
                      : NULL;
      so.callback = NULL;
      const int need = pnp && o->mode != MODE_STR;
      if (need && !N) fprintf(stderr, "%s: out of memory\n", progname);
      if (N) sba_euc_similarity_gauge(&g, pf, N);
      if ((need && !N) || shared_covariance(o, &pr, &sh, &so, N)) *status = 1;
      free(N);
    }
    for (j = 0; j < m; ++j)
      sba_euc_cam_to_file(kind, pf + (size_t)j * cf, g.q0 + 4 * (size_t)j,
                          cams + (size_t)j * nparams);
    if (pnp) memcpy(X, pf + (size_t)m * cf, (size_t)n * 3 * sizeof(double));
  }
  goto done;
nomem:
  fprintf(stderr, "%s: out of memory\n", progname);
  ret = SBA_ERROR;
done:
  free(fixed);
  free(gfix);
  shared_model_free(&sh);
  sba_euc_globs_free(&g);
  free(pf);
  free(cam0);
  free(groups);
  return ret;
}

/* --bal: read, adjust motion and structure with the BAL camera model,
 * print the summary, write --out-bal.  Returns the exit status. */
static int run_bal(const struct options *o)
{
  struct sba_bal_problem bp;
  struct sba_model_problem mp;
  struct sba_model_state st;
  const struct gauge gauge = {bal_gauge, &st.prob};
  double info[SBA_INFOSZ], t0, t1 = 0.0;
  char err[512];
  int ret, status = 0;

  /* the expert driver runs through the extended interface, on sparse
     observation lists: no n*m mask (a Venice-size problem's would take
     1.8 GB) */
  const int use_ext = !o->simple && o->itmax > 0;

  if (sba_bal_read(o->bal, use_ext ? SBA_BAL_NO_VMASK : 0, &bp, err,
                   sizeof err) != 0) {
    fprintf(stderr, "%s: %s\n", progname, err);
    return 1;
  }
  if (o->mcon > bp.m) {
    fprintf(stderr, "%s: --fix-cameras %d: there are only %d cameras\n",
            progname, o->mcon, bp.m);
    sba_bal_free(&bp);
    return 1;
  }
  sba_model_problem_bal(&mp, &bp); /* bp.p: adjusted in place */
  mp.numeric = o->fd;
  printf("SBA using %d 3D pts, %d frames and %d image projections, %d "
         "variables\n",
         bp.n, bp.m, bp.nvis, bp.m * SBA_BAL_CNP + bp.n * SBA_BAL_PNP);
  printf("Motion and structure bundle adjustment, BAL cameras (angle-axis, "
         "f, k1, k2), %s Jacobians, %s driver\n",
         o->fd ? "finite-difference" : "analytic",
         o->simple ? "simple" : "expert");
  fflush(stdout);
  if (o->sparsity &&
      sparsity_svg(o->sparsity, o->bal, bp.n, bp.m, SBA_BAL_CNP, SBA_BAL_PNP,
                   bp.vmask, bp.rowptr, bp.colidx, o->mcon, o->solver)) {
    sba_bal_free(&bp);
    return 1;
  }

  memset(info, 0, sizeof info);
  memset(&st, 0, sizeof st);
  t0 = now_seconds();
  if (o->shared)
    ret = adjust_shared(o, &bp, info, &status, &t1);
  else if (use_ext)
    ret = adjust_ext(o, &mp, bp.nvis, o->mcon, info, &status, &st);
  else
    ret = sba_model_levmar(&mp, o->mcon, o->simple, o->itmax, o->verbose,
                           o->opts, info);
  if (!o->shared) t1 = now_seconds();

  if (ret == SBA_ERROR) {
    printf("SBA returned %d\n", ret);
    fprintf(stderr, "%s: the adjustment failed\n", progname);
    status = 1;
  } else if (o->itmax == 0) {
    printf("Jacobian checked (--itmax 0): nothing adjusted\n");
  } else {
    printf("SBA returned %d in %g iter, reason %g, error %g [initial %g], "
           "%d/%d func/fjac evals, %d lin. systems\n",
           ret, info[5], info[6], info[1] / bp.nvis, info[0] / bp.nvis,
           (int)info[7], (int)info[8], (int)info[9]);
    printf("Elapsed time: %.2f seconds, %.2f msecs\n", t1 - t0,
           (t1 - t0) * 1000.0);
    if (!o->shared && (o->covariance || o->outliers) &&
        covariance(o, &st.prob, st.p, o->mcon, &gauge))
      status = 1;
    if (o->outbal &&
        sba_bal_write(o->outbal, &bp, NULL, 0, err, sizeof err) != 0) {
      fprintf(stderr, "%s: %s\n", progname, err);
      status = 1;
    }
  }
  sba_model_state_free(&st);
  sba_bal_free(&bp);
  return status;
}

int main(int argc, char **argv)
{
  struct options o;
  struct sba_eucio_cameras cams;
  struct sba_eucio_points pts;
  struct sba_model_problem mp;
  struct sba_model_state st;
  const struct gauge gauge = {euc_gauge, &st.euc};
  double Kmat[9], info[SBA_INFOSZ];
  char err[512];
  int model, cnp, m, n, nvis, nvars, ret, status = 0;
  double t0, t1 = 0.0;

  memset(&cams, 0, sizeof cams);
  memset(&pts, 0, sizeof pts);
  memset(&st, 0, sizeof st);
  parse_args(argc, argv, &o);
  if (o.bal)
    return run_bal(&o);
  sba_model_problem_init(&mp);

  /* ---- read ---- */
  if (o.nfiles == 3) {
    if (sba_eucio_read_calib(o.files[2], Kmat, err, sizeof err) != 0) {
      fprintf(stderr, "%s: %s\n", progname, err);
      return 1;
    }
    mp.K[0] = Kmat[0];
    mp.K[1] = Kmat[2];
    mp.K[2] = Kmat[5];
    mp.K[3] = Kmat[4] / Kmat[0];
    mp.K[4] = Kmat[1];
  }
  if (sba_eucio_read_cameras(o.files[0],
                             o.nfiles == 3 ? SBA_EUCIO_CAM_FIXED : 0, &cams,
                             err, sizeof err) != 0) {
    fprintf(stderr, "%s: %s\n", progname, err);
    bal_hint(o.files[0]);
    return 1;
  }
  switch (cams.nparams) {
  case SBA_EUCIO_CAM_FIXED: model = SBA_MODEL_EUC_FIXED_K; break;
  case SBA_EUCIO_CAM_VARK: model = SBA_MODEL_EUC_VAR_K; break;
  case SBA_EUCIO_CAM_VARKD: model = SBA_MODEL_EUC_VAR_KD; break;
  default:
    fprintf(stderr, "%s: %s: %d numbers per camera\n", progname, o.files[0],
            cams.nparams);
    sba_eucio_free_cameras(&cams);
    return 1;
  }
  if (model == SBA_MODEL_EUC_FIXED_K && o.nfiles != 3) {
    fprintf(stderr,
            "%s: %s: cameras of fixed intrinsics (7 numbers a line) need a "
            "calibration file\n",
            progname, o.files[0]);
    sba_eucio_free_cameras(&cams);
    return 1;
  }
  if (sba_eucio_read_points(o.files[1], cams.m, &pts, err, sizeof err) != 0) {
    fprintf(stderr, "%s: %s\n", progname, err);
    sba_eucio_free_cameras(&cams);
    return 1;
  }
  m = cams.m;
  n = pts.n;
  nvis = pts.nvis;
  cnp = cams.nparams - 1; /* the optimizer's: a local rotation of 3 */
  if (nvis <= 0) {
    fprintf(stderr, "%s: %s: no image projections\n", progname, o.files[1]);
    status = 1;
    goto done;
  }
  if (o.mcon > m) {
    fprintf(stderr, "%s: --fix-cameras %d: there are only %d cameras\n",
            progname, o.mcon, m);
    status = 1;
    goto done;
  }

  /* ---- the problem ---- */
  mp.model = model;
  mp.mode = o.mode == MODE_MOT   ? SBA_MODEL_MOT
            : o.mode == MODE_STR ? SBA_MODEL_STR
                                 : SBA_MODEL_MOTSTR;
  mp.m = m, mp.n = n;
  mp.cams = cams.params, mp.pts = pts.X; /* refined in place */
  mp.vmask = pts.vmask, mp.x = pts.x, mp.covx = pts.covx;
  mp.nccalib = o.nccalib, mp.ncdist = o.ncdist;
  mp.numeric = o.fd;

  switch (o.mode) {
  case MODE_MOT: nvars = m * cnp; break;
  case MODE_STR: nvars = n * 3; break;
  default: nvars = m * cnp + n * 3; break;
  }
  printf("SBA using %d 3D pts, %d frames and %d image projections, %d "
         "variables\n",
         n, m, nvis, nvars);
  printf("%s bundle adjustment, %s, %s Jacobians, %s driver%s\n",
         o.mode == MODE_MOTSTR ? "Motion and structure"
                               : (o.mode == MODE_MOT ? "Motion only"
                                                     : "Structure only"),
         kind_text(model), o.fd ? "finite-difference" : "analytic",
         o.simple ? "simple" : "expert",
         pts.covx ? ", with measurement covariances" : "");
  fflush(stdout);

  if (o.sparsity &&
      sparsity_svg(o.sparsity, o.files[0], n, m, o.mode == MODE_STR ? 0 : cnp,
                   o.mode == MODE_MOT ? 0 : 3, pts.vmask, NULL, NULL,
                   o.mode == MODE_STR ? 0 : o.mcon, o.solver)) {
    status = 1;
    goto done;
  }

  /* ---- adjust ---- */
  memset(info, 0, sizeof info);
  t0 = now_seconds();
  if (o.shared && model == SBA_MODEL_EUC_FIXED_K) {
    fprintf(stderr, "%s: --shared-intrinsics: %s has the fixed intrinsics of "
            "a calibration file; give cameras of 12 or 17 numbers a line\n",
            progname, o.files[0]);
    ret = SBA_ERROR;
  } else if (o.shared)
    ret = adjust_shared_euc(&o, model, m, n, nvis, cams.params, cams.nparams,
                            pts.X, pts.vmask, pts.x, pts.covx, info, &status,
                            &t1);
  else if (o.ext)
    ret = adjust_ext(&o, &mp, nvis, o.mode == MODE_STR ? 0 : o.mcon, info,
                     &status, &st);
  else
    ret = sba_model_levmar(&mp, o.mode == MODE_STR ? 0 : o.mcon, o.simple,
                           o.itmax, o.verbose, o.opts, info);
  if (!o.shared || model == SBA_MODEL_EUC_FIXED_K) t1 = now_seconds();

  if (ret == SBA_ERROR) {
    printf("SBA returned %d\n", ret);
    fprintf(stderr, "%s: the adjustment failed\n", progname);
    status = 1;
    goto done;
  }
  if (o.itmax == 0) {
    /* the library compared the Jacobian with finite differences */
    printf("Jacobian checked (--itmax 0): nothing adjusted\n");
    goto done;
  }
  printf("SBA returned %d in %g iter, reason %g, error %g [initial %g], "
         "%d/%d func/fjac evals, %d lin. systems\n",
         ret, info[5], info[6], info[1] / nvis, info[0] / nvis, (int)info[7],
         (int)info[8], (int)info[9]);
  printf("Elapsed time: %.2f seconds, %.2f msecs\n", t1 - t0,
         (t1 - t0) * 1000.0);
  if (!o.shared && (o.covariance || o.outliers) &&
      covariance(&o, &st.prob, st.p, o.mode == MODE_STR ? 0 : o.mcon,
                 o.mode == MODE_MOTSTR ? &gauge : NULL))
    status = 1;

  /* ---- write ---- */
  if (o.outcams &&
      sba_eucio_write_cameras(o.outcams, cams.params, m, cams.nparams, 0, err,
                              sizeof err) != 0) {
    fprintf(stderr, "%s: %s\n", progname, err);
    status = 1;
  }
  if (o.outpts && sba_eucio_write_points(o.outpts, n, m, pts.X, pts.vmask,
                                         pts.x, pts.covx, 0, err,
                                         sizeof err) != 0) {
    fprintf(stderr, "%s: %s\n", progname, err);
    status = 1;
  }

done:
  sba_model_state_free(&st);
  sba_eucio_free_cameras(&cams);
  sba_eucio_free_points(&pts);
  return status;
}
