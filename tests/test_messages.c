/*
 * test_messages.c: the library is silent unless asked.
 * 1. With sba_options.message set, the error of a bad call (sizes, options,
 *    observation lists, covariances) reaches the callback once, at
 *    SBA_MSG_ERROR, as "sba_ext_levmar: <what is wrong>" without a newline,
 *    and nothing is written to stdout or stderr meanwhile.
 * 2. msg.c's sbai_say passes levels 1 .. verbose to the callback and drops
 *    the others; without a callback they go to stdout.  The compatible
 *    drivers' "no analytic Jacobian to check" line (itmax == 0, verbose 1)
 *    is unchanged on stdout.
 * 3. sba_stop_text gives a distinct non-empty text for each of 1..9 (the
 *    values of enum sba_stop_reason) and "unknown stop reason" otherwise.
 * 4. With message == NULL (and from the compatible drivers, which have no
 *    options) the error lines on stderr are exactly those of before.
 * 5. A check that the compatible drivers and sba_ext_levmar share (it is
 *    written once, front.c) gives them the same wording after "who: ".
 * 2b. The compatible drivers print at verbose 1 only the start line, the
 *    iterations at 2, the steps tried at 3.
 * 6. The verbose lines of the LM loop at levels 1 and 2 go through the
 *    callback, nothing on stdout.
 *
 * The outputs are captured by pointing fds 1 and 2 at temporary files
 * (dup/dup2) around each call.  A tiny bilinear model (x_ij = a_j b_i, one
 * parameter per camera and per point, one number per measurement) keeps
 * the test self-contained.
 *
 * Copyright (c) 2026 The sba developers.  BSD-2-Clause, see LICENSE.
 */
#define _POSIX_C_SOURCE 200809L
#include <limits.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "check.h"
#include "sba.h"
#include "sba_ext.h"
#include "sba_internal.h"

#define NPT 6
#define NCAM 3

/* ---- the model: hx_ij = a_j * b_i ---- */
static void func(double *p, struct sba_crsm *idx, int *rcidxs, int *rcsubs,
                 double *hx, void *adata)
{
  int i, k;
  (void)rcidxs, (void)rcsubs, (void)adata;
  for (i = 0; i < idx->nr; ++i)
    for (k = idx->rowptr[i]; k < idx->rowptr[i + 1]; ++k)
      hx[idx->val[k]] = p[idx->colidx[k]] * p[NCAM + i];
}

static void fjac(double *p, struct sba_crsm *idx, int *rcidxs, int *rcsubs,
                 double *jac, void *adata)
{
  int i, k;
  (void)rcidxs, (void)rcsubs, (void)adata;
  for (i = 0; i < idx->nr; ++i)
    for (k = idx->rowptr[i]; k < idx->rowptr[i + 1]; ++k) {
      jac[2 * idx->val[k]] = p[NCAM + i];            /* d/da_j */
      jac[2 * idx->val[k] + 1] = p[idx->colidx[k]]; /* d/db_i */
    }
}

static char vmask[NPT * NCAM];
static double xmeas[NPT * NCAM], p0[NCAM + NPT];

/* every point in every camera, from a_j = 1 + j/2, b_i = 2 - i/4, started
   off by a few percent */
static void scene(void)
{
  int i, j;
  for (i = 0; i < NPT; ++i)
    for (j = 0; j < NCAM; ++j) {
      vmask[i * NCAM + j] = 1;
      xmeas[i * NCAM + j] = (1.0 + 0.5 * j) * (2.0 - 0.25 * i);
    }
  for (j = 0; j < NCAM; ++j) p0[j] = (1.0 + 0.5 * j) * (1.0 + 0.03 * j);
  for (i = 0; i < NPT; ++i) p0[NCAM + i] = (2.0 - 0.25 * i) * 0.97;
}

static void problem(struct sba_problem *pr)
{
  memset(pr, 0, sizeof *pr);
  pr->n = NPT, pr->m = NCAM, pr->cnp = 1, pr->pnp = 1, pr->mnp = 1;
  pr->vmask = vmask;
  pr->x = xmeas;
  pr->func = func;
  pr->fjac = fjac;
}

/* ---- what the callback received ---- */
#define MAXMSG 64
struct inbox {
  int count;
  int level[MAXMSG];
  char text[MAXMSG][256];
};

static void collect(int level, const char *text, void *data)
{
  struct inbox *b = data;
  if (b->count < MAXMSG) {
    b->level[b->count] = level;
    strncpy(b->text[b->count], text, sizeof b->text[0] - 1);
    b->text[b->count][sizeof b->text[0] - 1] = '\0';
  }
  ++b->count;
}

/* ---- stdout and stderr into temporary files around a call ---- */
struct capture {
  FILE *f[2];
  int saved[2];
  char out[4096], err[4096]; /* what was written, NUL-terminated */
};

static int capture_begin(struct capture *c)
{
  int k;
  fflush(stdout);
  fflush(stderr);
  for (k = 0; k < 2; ++k) {
    c->f[k] = tmpfile();
    c->saved[k] = dup(k + 1);
    if (!c->f[k] || c->saved[k] < 0 || dup2(fileno(c->f[k]), k + 1) < 0) {
      fprintf(stderr, "test_messages: cannot capture fd %d\n", k + 1);
      exit(1);
    }
  }
  return 0;
}

static void capture_end(struct capture *c)
{
  int k;
  fflush(stdout);
  fflush(stderr);
  for (k = 0; k < 2; ++k) {
    char *buf = k == 0 ? c->out : c->err;
    size_t len;
    dup2(c->saved[k], k + 1);
    close(c->saved[k]);
    rewind(c->f[k]);
    len = fread(buf, 1, sizeof c->out - 1, c->f[k]);
    buf[len] = '\0';
    fclose(c->f[k]);
  }
}

/* ---- 1. errors through the callback ---- */
typedef void (*edit_fn)(struct sba_problem *pr, struct sba_options *o);

static double g_cov[NPT * NCAM];
static int g_ptr[NPT + 1], g_cam[NPT * NCAM];

static void ed_n0(struct sba_problem *pr, struct sba_options *o)
{
  (void)o;
  pr->n = 0;
}
static void ed_tau(struct sba_problem *pr, struct sba_options *o)
{
  (void)pr;
  o->tau = -1.0;
}
static void ed_lists(struct sba_problem *pr, struct sba_options *o)
{
  int i, j, k = 0;
  (void)o;
  for (i = 0; i < NPT; ++i) {
    g_ptr[i] = k;
    for (j = 0; j < NCAM; ++j) g_cam[k++] = j;
  }
  g_ptr[NPT] = k;
  g_cam[4] = g_cam[3]; /* point 1 lists camera 0 twice */
  pr->vmask = NULL, pr->obs_ptr = g_ptr, pr->obs_cam = g_cam;
}
static void ed_cov(struct sba_problem *pr, struct sba_options *o)
{
  int k;
  (void)o;
  for (k = 0; k < NPT * NCAM; ++k) g_cov[k] = 1.0;
  g_cov[7] = -2.0; /* measurement 7: point 2, camera 1 */
  pr->covx = g_cov;
}

static void error_to_callback(const char *what, edit_fn edit,
                              const char *expected)
{
  struct sba_problem pr;
  struct sba_options o;
  struct inbox box;
  struct capture c;
  double p[NCAM + NPT];
  int ret;

  problem(&pr);
  sba_options_default(&o);
  memset(&box, 0, sizeof box);
  o.message = collect;
  o.msgdata = &box;
  edit(&pr, &o);
  memcpy(p, p0, sizeof p);
  capture_begin(&c);
  ret = sba_ext_levmar(&pr, p, &o, NULL);
  capture_end(&c);
  CHECK(ret == SBA_ERROR, "%s: returned %d", what, ret);
  CHECK(box.count == 1, "%s: %d messages instead of one", what, box.count);
  CHECK(box.count < 1 || box.level[0] == SBA_MSG_ERROR,
        "%s: level %d, not SBA_MSG_ERROR", what, box.level[0]);
  CHECK(box.count < 1 || strcmp(box.text[0], expected) == 0,
        "%s: the callback got \"%s\", expected \"%s\"", what, box.text[0],
        expected);
  CHECK(box.count < 1 || !strchr(box.text[0], '\n'),
        "%s: a newline in \"%s\"", what, box.text[0]);
  CHECK(c.out[0] == '\0', "%s: written to stdout: \"%s\"", what, c.out);
  CHECK(c.err[0] == '\0', "%s: written to stderr: \"%s\"", what, c.err);
}

static void errors_to_callback(void)
{
  error_to_callback("n = 0", ed_n0,
                    "sba_ext_levmar: n = 0: need at least one point");
  error_to_callback("tau < 0", ed_tau,
                    "sba_ext_levmar: tau = -1 is out of range: must be > 0 "
                    "(opts[0])");
  error_to_callback("bad lists", ed_lists,
                    "sba_ext_levmar: the cameras of point 1 are not "
                    "strictly increasing (0 after 0)");
  error_to_callback("bad covariance", ed_cov,
                    "sba_ext_levmar: the covariance of measurement 7 "
                    "(point 2, camera 1) is not symmetric positive "
                    "definite");
}

/* a good call with a callback and verbose 0 produces no message at all */
static void quiet_success(void)
{
  struct sba_problem pr;
  struct sba_options o;
  struct inbox box;
  struct capture c;
  double p[NCAM + NPT];
  int ret;

  problem(&pr);
  sba_options_default(&o);
  memset(&box, 0, sizeof box);
  o.message = collect;
  o.msgdata = &box;
  o.cam_fixed = "\1\0\0"; /* the gauge: a_0 fixed */
  memcpy(p, p0, sizeof p);
  p[0] = 1.0;
  capture_begin(&c);
  ret = sba_ext_levmar(&pr, p, &o, NULL);
  capture_end(&c);
  CHECK(ret > 0, "a good call returned %d", ret);
  CHECK(box.count == 0, "a good call at verbose 0 sent %d messages (\"%s\")",
        box.count, box.text[0]);
  CHECK(c.out[0] == '\0' && c.err[0] == '\0',
        "a good call at verbose 0 printed \"%s\" / \"%s\"", c.out, c.err);
}

/* ---- 2. levels ---- */
static void say_levels(void)
{
  struct sba_options o;
  struct sbai_log lg;
  struct inbox box;
  struct capture c;
  int v;

  for (v = 0; v <= 2; ++v) {
    sba_options_default(&o);
    memset(&box, 0, sizeof box);
    o.message = collect;
    o.msgdata = &box;
    o.verbose = v;
    sbai_log_init(&lg, "who", &o);
    capture_begin(&c);
    sbai_say(&lg, SBA_MSG_INFO, "info %d", 1);
    sbai_say(&lg, SBA_MSG_DEBUG, "debug %d", 2);
    sbai_error(&lg, "error %d", 3);
    capture_end(&c);
    CHECK(box.count == v + 1, "verbose %d: %d messages", v, box.count);
    CHECK(c.out[0] == '\0' && c.err[0] == '\0',
          "verbose %d with a callback printed \"%s\" / \"%s\"", v, c.out,
          c.err);
    if (box.count != v + 1) continue;
    if (v >= 1)
      CHECK(box.level[0] == SBA_MSG_INFO && !strcmp(box.text[0], "info 1"),
            "verbose %d: level %d \"%s\"", v, box.level[0], box.text[0]);
    if (v >= 2)
      CHECK(box.level[1] == SBA_MSG_DEBUG && !strcmp(box.text[1], "debug 2"),
            "verbose %d: level %d \"%s\"", v, box.level[1], box.text[1]);
    CHECK(box.level[v] == SBA_MSG_ERROR &&
              !strcmp(box.text[v], "who: error 3"),
          "verbose %d: level %d \"%s\"", v, box.level[v], box.text[v]);
  }
  /* no callback: the verbose lines on stdout, the error on stderr */
  sba_options_default(&o);
  o.verbose = 1;
  sbai_log_init(&lg, "who", &o);
  capture_begin(&c);
  sbai_say(&lg, SBA_MSG_INFO, "info %d", 1);
  sbai_say(&lg, SBA_MSG_DEBUG, "debug %d", 2);
  sbai_error(&lg, "error %d", 3);
  capture_end(&c);
  CHECK(!strcmp(c.out, "info 1\n"), "stdout \"%s\"", c.out);
  CHECK(!strcmp(c.err, "who: error 3\n"), "stderr \"%s\"", c.err);
}

/* the compatible drivers' line at itmax == 0 without a Jacobian */
static void chkjac_line(void)
{
  static const char line[] =
      "sba_motstr_levmar_x: no analytic Jacobian to check\n";
  struct capture c;
  double p[NCAM + NPT], info[SBA_INFOSZ];
  int ret;
  scene();
  memcpy(p, p0, sizeof p);
  capture_begin(&c);
  ret = sba_motstr_levmar_x(NPT, 0, NCAM, 1, vmask, p, 1, 1, xmeas, NULL, 1,
                            func, NULL, NULL, 0, 1, NULL, info);
  capture_end(&c);
  CHECK(ret == 0, "itmax 0 returned %d", ret);
  CHECK(strncmp(c.out, line, sizeof line - 1) == 0,
        "stdout at itmax 0 begins \"%.60s\"", c.out);
  CHECK(c.err[0] == '\0', "stderr at itmax 0: \"%s\"", c.err);
}

/* the compatible drivers' verbose levels: 1 only the start line (sba
   1.6's initial error), 2 also each iteration and the stop, 3 the steps */
static int count_lines(const char *text, const char *prefix)
{
  int n = 0;
  const size_t len = strlen(prefix);
  const char *t = text;
  while (*t) {
    if (!strncmp(t, prefix, len)) ++n;
    t = strchr(t, '\n');
    if (!t) break;
    ++t;
  }
  return n;
}

static void compat_verbose(void)
{
  struct capture c;
  double p[NCAM + NPT], info[SBA_INFOSZ];
  int v, ret;
  for (v = 1; v <= 3; ++v) {
    int lines, starts, its, stops, tries;
    scene();
    memcpy(p, p0, sizeof p);
    capture_begin(&c);
    ret = sba_motstr_levmar_x(NPT, 0, NCAM, 1, vmask, p, 1, 1, xmeas, NULL,
                              1, func, fjac, NULL, 50, v, NULL, info);
    capture_end(&c);
    lines = count_lines(c.out, "");
    starts = count_lines(c.out, "sba: start:");
    its = count_lines(c.out, "sba: iteration ");
    stops = count_lines(c.out, "sba: stopped after");
    tries = count_lines(c.out, "sba:   try mu");
    CHECK(ret > 0 && c.err[0] == '\0', "compat verbose %d: ret %d, stderr "
          "\"%s\"", v, ret, c.err);
    if (v == 1)
      CHECK(lines == 1 && starts == 1, "compat verbose 1: %d lines on "
            "stdout (\"%.80s\"), expected the start line only", lines,
            c.out);
    else
      CHECK(starts == 1 && its == ret && stops == 1 &&
                (v == 2 ? tries == 0 : tries >= ret),
            "compat verbose %d: %d start, %d iteration (of %d), %d stop, %d "
            "try lines", v, starts, its, ret, stops, tries);
  }
}

/* ---- 3. stop reasons ---- */
static void stop_texts(void)
{
  static const int unknown[] = {0, 11, -1, INT_MAX, INT_MIN};
  const char *t[11];
  int r, s;
  CHECK(SBA_STOP_SMALL_GRADIENT == 1 && SBA_STOP_SMALL_DP == 2 &&
            SBA_STOP_ITMAX == 3 && SBA_STOP_SMALL_REDUCTION == 4 &&
            SBA_STOP_SMALL_ERROR == 5 && SBA_STOP_DAMPING == 6 &&
            SBA_STOP_NONFINITE == 7 && SBA_STOP_CALLBACK == 8 &&
            SBA_STOP_STAGNATION == 9 && SBA_STOP_NULL_SPACE == 10,
        "enum sba_stop_reason is not sba's numbering");
  for (r = 1; r <= 10; ++r) {
    t[r] = sba_stop_text(r);
    CHECK(t[r] && t[r][0] != '\0', "reason %d: empty text", r);
    if (!t[r]) continue;
    CHECK(strcmp(t[r], "unknown stop reason") != 0, "reason %d unknown", r);
    CHECK(!strchr(t[r], '\n'), "reason %d: a newline", r);
    for (s = 1; s < r; ++s)
      CHECK(!t[s] || strcmp(t[s], t[r]) != 0, "reasons %d and %d: \"%s\"", s,
            r, t[r]);
  }
  for (r = 0; r < (int)(sizeof unknown / sizeof unknown[0]); ++r) {
    const char *u = sba_stop_text(unknown[r]);
    CHECK(u && strcmp(u, "unknown stop reason") == 0, "reason %d: \"%s\"",
          unknown[r], u ? u : "(null)");
  }
}

/* ---- 4. the default destination, unchanged ---- */
static void default_stderr(void)
{
  struct sba_problem pr;
  struct sba_options o;
  struct capture c;
  double p[NCAM + NPT], info[SBA_INFOSZ];
  int ret;

  problem(&pr);
  pr.n = 0;
  memcpy(p, p0, sizeof p);
  sba_options_default(&o); /* message == NULL */
  capture_begin(&c);
  ret = sba_ext_levmar(&pr, p, &o, NULL);
  capture_end(&c);
  CHECK(ret == SBA_ERROR && !strcmp(c.err, "sba_ext_levmar: n = 0: need at "
                                           "least one point\n"),
        "ext, message NULL: stderr \"%s\"", c.err);
  CHECK(c.out[0] == '\0', "ext: stdout \"%s\"", c.out);

  capture_begin(&c);
  ret = sba_ext_levmar(&pr, p, NULL, NULL); /* default options */
  capture_end(&c);
  CHECK(ret == SBA_ERROR && !strcmp(c.err, "sba_ext_levmar: n = 0: need at "
                                           "least one point\n"),
        "ext, opt NULL: stderr \"%s\"", c.err);

  capture_begin(&c);
  ret = sba_ext_levmar(NULL, p, NULL, NULL);
  capture_end(&c);
  CHECK(ret == SBA_ERROR && !strcmp(c.err, "sba_ext_levmar: prob is NULL\n"),
        "ext, prob NULL: stderr \"%s\"", c.err);

  capture_begin(&c);
  ret = sba_mot_levmar_x(NPT, NCAM, NCAM, vmask, p, 1, xmeas, NULL, 1, func,
                         fjac, NULL, 10, 0, NULL, info);
  capture_end(&c);
  CHECK(ret == SBA_ERROR &&
            !strcmp(c.err, "sba_mot_levmar_x: all 3 cameras are fixed: "
                           "nothing to adjust\n"),
        "compat: stderr \"%s\"", c.err);
  CHECK(c.out[0] == '\0', "compat: stdout \"%s\"", c.out);

  capture_begin(&c);
  ret = sba_str_levmar(NPT, 0, NCAM, vmask, p, 1, xmeas, NULL, 1, NULL, NULL,
                       NULL, 10, 0, NULL, info);
  capture_end(&c);
  CHECK(ret == SBA_ERROR &&
            !strcmp(c.err, "sba_str_levmar: the projection callback is "
                           "NULL\n"),
        "compat simple: stderr \"%s\"", c.err);
}

/* ---- 5. one check, one wording ---- */
/* stderr of a compatible and of the extended call, "who: " stripped */
static void same_wording(const char *what, int n, int mnp, int sparse,
                         int badcov, double tau)
{
  static char vm[NPT * NCAM];
  struct sba_problem pr;
  struct sba_options o;
  struct capture c;
  double p[NCAM + NPT], info[SBA_INFOSZ], opts[SBA_OPTSSZ];
  char compat[512], ext[512];
  const char *a, *b;
  int i, ret1, ret2;

  memcpy(vm, vmask, sizeof vm);
  if (sparse) /* point i seen by camera i % 3 only: 6 numbers, 9 params */
    for (i = 0; i < NPT * NCAM; ++i) vm[i] = (char)(i % NCAM == (i / NCAM) % NCAM);
  for (i = 0; i < NPT * NCAM; ++i) g_cov[i] = 1.0;
  if (badcov) g_cov[5] = 0.0;
  opts[0] = tau, opts[1] = opts[2] = opts[3] = SBA_STOP_THRESH, opts[4] = 0.0;

  memcpy(p, p0, sizeof p);
  capture_begin(&c);
  ret1 = sba_motstr_levmar_x(n, 0, NCAM, 0, vm, p, 1, 1, xmeas,
                             badcov ? g_cov : NULL, mnp, func, fjac, NULL, 10,
                             0, opts, info);
  capture_end(&c);
  memcpy(compat, c.err, sizeof compat - 1);
  compat[sizeof compat - 1] = '\0';

  problem(&pr);
  pr.n = n, pr.mnp = mnp, pr.vmask = vm, pr.covx = badcov ? g_cov : NULL;
  sba_options_default(&o);
  o.tau = tau;
  memcpy(p, p0, sizeof p);
  capture_begin(&c);
  ret2 = sba_ext_levmar(&pr, p, &o, NULL);
  capture_end(&c);
  memcpy(ext, c.err, sizeof ext - 1);
  ext[sizeof ext - 1] = '\0';

  CHECK(ret1 == SBA_ERROR && ret2 == SBA_ERROR, "%s: returned %d and %d",
        what, ret1, ret2);
  CHECK(!strncmp(compat, "sba_motstr_levmar_x: ", 21), "%s: compat \"%s\"",
        what, compat);
  CHECK(!strncmp(ext, "sba_ext_levmar: ", 16), "%s: ext \"%s\"", what, ext);
  a = strchr(compat, ':');
  b = strchr(ext, ':');
  CHECK(a && b && !strcmp(a, b) && strlen(a) > 3,
        "%s: compat \"%s\" and ext \"%s\" differ", what, compat, ext);
}

static void shared_wording(void)
{
  same_wording("n = 0", 0, 1, 0, 0, SBA_INIT_MU);
  same_wording("mnp = 0", NPT, 0, 0, 0, SBA_INIT_MU);
  same_wording("tau < 0", NPT, 1, 0, 0, -1.0);
  same_wording("fewer measurements than parameters", NPT, 1, 1, 0,
               SBA_INIT_MU);
  same_wording("zero covariance", NPT, 1, 0, 1, SBA_INIT_MU);
}

/* ---- 6: the LM loop's verbose lines through the callback ---- */
static void verbose_lines(void)
{
  struct sba_problem pr;
  struct sba_options o;
  struct inbox box;
  struct capture c;
  double p[NCAM + NPT];
  int v, k, n1, n2, ret;

  for (v = 1; v <= 2; ++v) {
    problem(&pr);
    sba_options_default(&o);
    memset(&box, 0, sizeof box);
    o.message = collect;
    o.msgdata = &box;
    o.verbose = v;
    o.cam_fixed = "\1\0\0";
    memcpy(p, p0, sizeof p);
    p[0] = 1.0;
    capture_begin(&c);
    ret = sba_ext_levmar(&pr, p, &o, NULL);
    capture_end(&c);
    for (k = n1 = n2 = 0; k < box.count && k < MAXMSG; ++k) {
      n1 += box.level[k] == SBA_MSG_INFO;
      n2 += box.level[k] == SBA_MSG_DEBUG;
      CHECK(!strchr(box.text[k], '\n'), "verbose %d: newline in \"%s\"", v,
            box.text[k]);
    }
    CHECK(ret > 0, "verbose %d: returned %d", v, ret);
    CHECK(n1 >= 2, "verbose %d: %d lines at level 1", v, n1);
    CHECK(v == 2 ? n2 >= 1 : n2 == 0, "verbose %d: %d lines at level 2", v,
          n2);
    CHECK(c.out[0] == '\0', "verbose %d: stdout \"%.80s\"", v, c.out);
  }
}

int main(int argc, char **argv)
{
  scene();
  (void)argv;
  if (argc > 1) {
    fprintf(stderr, "usage: test_messages\n");
    return 2;
  } else {
    errors_to_callback();
    quiet_success();
    say_levels();
    chkjac_line();
    compat_verbose();
    stop_texts();
    default_stderr();
    shared_wording();
    verbose_lines();
  }
  if (nfail) {
    fprintf(stderr, "test_messages: %d of %d checks failed\n", nfail,
            nchecks);
    return 1;
  }
  printf("test_messages: all %d checks passed\n", nchecks);
  return 0;
}
