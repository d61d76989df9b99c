/*
 * test_fdjac_chkjac.c: finite-difference Jacobians and Jacobian checks.
 *
 * 1. With fjac / projac NULL, one LM step equals the dense step computed
 *    with a central-difference Jacobian (the engine's scheme, see
 *    src/sba_internal.h) that uses the documented step
 *    max(SBA_DELTA_SCALE*|p_k|, SBA_MIN_DELTA) (synth_dense_lm_step, fd).
 *    The dense forward-difference step differs from it by far more than
 *    the tolerance, so a different scheme or step would be caught.
 * 2. sba_{motstr,mot,str}_chkjac_x print, for a correct Jacobian, a line
 *    with "worst relative error" and a small number and no "MISMATCH";
 *    for a Jacobian with one sign flipped, "MISMATCH" and a large worst
 *    error.  A wrong block of a fixed point / camera is ignored.
 * 3. A driver with itmax == 0 runs the check, returns 0 and leaves p
 *    alone.
 * stdout is captured through a temporary file (dup2).
 *
 * Copyright (c) 2026 The sba developers.  BSD-2-Clause, see LICENSE.
 */
#define _POSIX_C_SOURCE 200809L
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "sba.h"
#include "synth_scene.h"

static const char *mode_name[] = {"motstr", "mot", "str"};

/* ---- stdout capture ---- */
static int g_saved = -1, g_capfd = -1;
static char g_cappath[64];

static void capture_begin(void)
{
  fflush(stdout);
  strcpy(g_cappath, "/tmp/sba_chkjac_XXXXXX");
  g_capfd = mkstemp(g_cappath);
  if (g_capfd < 0) return;
  g_saved = dup(1);
  dup2(g_capfd, 1);
}

/* returns the captured text (malloc'ed, possibly empty) */
static char *capture_end(void)
{
  char *buf;
  long len;
  fflush(stdout);
  if (g_capfd < 0) return NULL;
  dup2(g_saved, 1);
  close(g_saved);
  len = (long)lseek(g_capfd, 0, SEEK_END);
  if (len < 0) len = 0;
  buf = malloc((size_t)len + 1);
  if (buf) {
    long got = 0;
    lseek(g_capfd, 0, SEEK_SET);
    while (got < len) {
      ssize_t r = read(g_capfd, buf + got, (size_t)(len - got));
      if (r <= 0) break;
      got += (long)r;
    }
    buf[got] = '\0';
  }
  close(g_capfd);
  unlink(g_cappath);
  g_capfd = -1;
  return buf;
}

/* the number following the last "worst relative error" (the summary line;
   -1 if absent) */
static double worst_of(const char *out)
{
  const char *key = "worst relative error", *q = NULL, *t = out;
  while (t && (t = strstr(t, key)) != NULL) q = t++;
  if (!q) return -1.0;
  for (q += strlen(key); *q && *q != '\n'; q++) {
    char *end;
    double v;
    if (!(*q == '-' || *q == '+' || *q == '.' || (*q >= '0' && *q <= '9')))
      continue;
    v = strtod(q, &end);
    if (end != q) return fabs(v);
  }
  return -1.0;
}

static int has(const char *out, const char *word)
{
  return out && strstr(out, word) != NULL;
}

static void show(const char *tag, const char *out)
{
  printf("---- output of %s ----\n%s---- end ----\n", tag, out ? out : "(none)");
}

/* ---- 1. finite-difference step ---- */
static void fd_step_case(const synth_scene *sc, int mode, int expert,
                         int cov, int mcon, int ncon)
{
  size_t plen = synth_plen(sc, mode);
  double *p0 = malloc(plen * sizeof(double)), *p1 = malloc(plen * sizeof(double));
  double *p = malloc(plen * sizeof(double)), *pa = malloc(plen * sizeof(double));
  double err0, dp2, mu, info[SBA_INFOSZ], opts[SBA_OPTSSZ] = {1e-3, 0, 0, 0, 0};
  double *covx = cov ? sc->covx : NULL, d, dstep;
  synth_adata ad;
  int ret;
  char tag[128];
  sprintf(tag, "fd step %s %s cov=%d mcon=%d ncon=%d", mode_name[mode],
          expert ? "expert" : "simple", cov, mcon, ncon);
  if (!p0 || !p1 || !p || !pa) {
    CHECK(0, "out of memory in the test");
    goto done;
  }
  synth_adata_init(&ad, sc, mode);
  synth_start(sc, mode, mcon, ncon, 0, p0);
  if (synth_dense_lm_step(sc, mode, mcon, ncon, covx, &ad, p0, opts[0], 2, p1,
                          &err0, &dp2, &mu) != 0) {
    CHECK(0, "%s: test setup: dense system not positive definite", tag);
    goto done;
  }
  memcpy(p, p0, plen * sizeof(double));
  ret = synth_run(mode, expert, 0, sc, mcon, ncon, p, covx, &ad, 1, 0, opts,
                  info);
  CHECK(ret == 1 && info[9] == synth_systems_per_solve(sc, mode, mcon, ncon),
        "%s: returned %d, info[9] = %g "
        "(expected one iteration, one linear system)", tag, ret,
        ret >= 0 ? info[9] : -1.0);
  if (ret != 1) goto done;
  CHECK(ad.njac == 0, "%s: the Jacobian callback was called", tag);
  d = synth_dist(p, p1, plen);
  dstep = synth_dist(p1, p0, plen);
  CHECK(d <= 1e-8 * dstep, "%s: step differs from the dense central-"
        "difference step by %g relative", tag, d / dstep);
  /* a forward-difference step is far off: the check has teeth */
  memcpy(pa, p0, plen * sizeof(double));
  if (synth_dense_lm_step(sc, mode, mcon, ncon, covx, &ad, p0, opts[0], 1, pa,
                          &err0, &dp2, &mu) == 0)
    CHECK(synth_dist(pa, p1, plen) > 1e-6 * dstep,
          "%s: test is blind: forward and central dense steps agree to %g",
          tag, synth_dist(pa, p1, plen) / dstep);
done:
  free(p0);
  free(p1);
  free(p);
  free(pa);
}

/* ---- 2. chkjac ---- */
static void chkjac_case(const synth_scene *sc, int mode, int wrong, int mcon,
                        int ncon, int expect_mismatch)
{
  size_t plen = synth_plen(sc, mode);
  double *p = malloc(plen * sizeof(double)), *pc = malloc(plen * sizeof(double));
  struct sba_crsm idx;
  int *rcidxs = malloc((size_t)(sc->n > sc->m ? sc->n : sc->m) * sizeof(int));
  int *rcsubs = malloc((size_t)(sc->n > sc->m ? sc->n : sc->m) * sizeof(int));
  synth_adata ad;
  char tag[128], *out;
  double worst;
  int before = synth_nfails;
  sprintf(tag, "%s_chkjac_x %s mcon=%d ncon=%d", mode_name[mode],
          wrong == 0 ? "correct" : wrong == 1 ? "wrong" : "wrong in block 0",
          mcon, ncon);
  memset(&idx, 0, sizeof idx);
  if (!p || !pc || !rcidxs || !rcsubs || synth_build_idxij(sc, &idx) != 0) {
    CHECK(0, "out of memory in the test");
    goto done;
  }
  synth_start(sc, mode, 0, 0, 0, p);
  memcpy(pc, p, plen * sizeof(double));
  synth_adata_init(&ad, sc, mode);
  ad.wrong_jac = wrong;
  capture_begin();
  if (mode == SYNTH_MOTSTR)
    sba_motstr_chkjac_x(synth_func_motstr, synth_fjac_motstr, p, &idx, rcidxs,
                        rcsubs, ncon, mcon, 6, 3, 2, &ad, &ad);
  else if (mode == SYNTH_MOT)
    sba_mot_chkjac_x(synth_func_mot, synth_fjac_mot, p, &idx, rcidxs, rcsubs,
                     mcon, 6, 2, &ad, &ad);
  else
    sba_str_chkjac_x(synth_func_str, synth_fjac_str, p, &idx, rcidxs, rcsubs,
                     ncon, 3, 2, &ad, &ad);
  out = capture_end();
  CHECK(out != NULL, "%s: could not capture stdout", tag);
  worst = worst_of(out);
  CHECK(worst >= 0.0, "%s: no \"worst relative error\" line", tag);
  CHECK(ad.njac >= 1 && ad.nfunc >= 1, "%s: callbacks not called (func %ld, "
        "fjac %ld)", tag, ad.nfunc, ad.njac);
  CHECK(memcmp(p, pc, plen * sizeof(double)) == 0, "%s: p modified", tag);
  if (expect_mismatch) {
    CHECK(has(out, "MISMATCH"), "%s: wrong Jacobian not reported as MISMATCH",
          tag);
    CHECK(worst > 0.1, "%s: worst relative error %g for a flipped sign", tag,
          worst);
  } else {
    CHECK(!has(out, "MISMATCH"), "%s: correct Jacobian reported as MISMATCH",
          tag);
    CHECK(worst >= 0.0 && worst < 1e-2, "%s: worst relative error %g for a "
          "correct Jacobian", tag, worst);
  }
  if (synth_nfails > before) show(tag, out);
  free(out);
done:
  sba_crsm_free(&idx);
  free(p);
  free(pc);
  free(rcidxs);
  free(rcsubs);
}

/* a broken index structure (issue 11): refused with its reason, no
   callback called, nothing read out of bounds (ASan in CI) */
static void chkjac_bad_index(const synth_scene *sc)
{
  static const char *const what[] = {
      "val NULL",       "colidx NULL",        "rowptr NULL",
      "rowptr[0] != 0", "rowptr decreasing",  "column index = nc",
      "column index < 0", "columns repeated", "val out of range",
      "val repeated",   "nr = 0",             "p NULL",
      "rowptr past nnz, then back"};
  const int nbad = (int)(sizeof what / sizeof what[0]);
  size_t plen = synth_plen(sc, SYNTH_MOTSTR);
  double *p = malloc(plen * sizeof(double));
  int *rcidxs = malloc((size_t)(sc->n > sc->m ? sc->n : sc->m) * sizeof(int));
  int *rcsubs = malloc((size_t)(sc->n > sc->m ? sc->n : sc->m) * sizeof(int));
  struct sba_crsm idx, bad;
  int b, *rp = NULL, *ci = NULL, *va = NULL;
  memset(&idx, 0, sizeof idx);
  if (!p || !rcidxs || !rcsubs || synth_build_idxij(sc, &idx) != 0 ||
      !(rp = malloc(((size_t)idx.nr + 1) * sizeof(int))) ||
      !(ci = malloc((size_t)idx.nnz * sizeof(int))) ||
      !(va = malloc((size_t)idx.nnz * sizeof(int)))) {
    CHECK(0, "out of memory in the test");
    goto done;
  }
  synth_start(sc, SYNTH_MOTSTR, 0, 0, 0, p);
  for (b = 0; b < nbad; ++b) {
    synth_adata ad;
    char *out;
    double *pp = p;
    memcpy(rp, idx.rowptr, ((size_t)idx.nr + 1) * sizeof(int));
    memcpy(ci, idx.colidx, (size_t)idx.nnz * sizeof(int));
    memcpy(va, idx.val, (size_t)idx.nnz * sizeof(int));
    bad = idx;
    bad.rowptr = rp, bad.colidx = ci, bad.val = va;
    switch (b) {
    case 0: bad.val = NULL; break;
    case 1: bad.colidx = NULL; break;
    case 2: bad.rowptr = NULL; break;
    case 3: rp[0] = 1; break;
    case 4: rp[2] = rp[1] - 1; break;
    case 5: ci[0] = idx.nc; break;
    case 6: ci[1] = -1; break;
    case 7: ci[1] = ci[0]; break;
    case 8: va[3] = idx.nnz; break;
    case 9: va[3] = va[4]; break;
    case 10: bad.nr = 0; break;
    case 11: pp = NULL; break;
    default: rp[1] = idx.nnz + 1000; break;
    }
    synth_adata_init(&ad, sc, SYNTH_MOTSTR);
    capture_begin();
    sba_motstr_chkjac_x(synth_func_motstr, synth_fjac_motstr, pp, &bad,
                        rcidxs, rcsubs, 0, 0, 6, 3, 2, &ad, &ad);
    out = capture_end();
    CHECK(out && has(out, "invalid arguments"),
          "chkjac with %s: not refused", what[b]);
    CHECK(ad.njac == 0 && ad.nfunc == 0,
          "chkjac with %s: the callbacks were called", what[b]);
    free(out);
  }
done:
  sba_crsm_free(&idx);
  free(rp);
  free(ci);
  free(va);
  free(p);
  free(rcidxs);
  free(rcsubs);
}

/* ---- 3. itmax == 0 in the drivers ---- */
static void itmax0_case(const synth_scene *sc, int mode, int expert,
                        int wrong)
{
  size_t plen = synth_plen(sc, mode);
  double *p = malloc(plen * sizeof(double)), *pc = malloc(plen * sizeof(double));
  double info[SBA_INFOSZ];
  synth_adata ad;
  char tag[128], *out;
  int ret, before = synth_nfails;
  sprintf(tag, "%s %s itmax=0 %s", mode_name[mode],
          expert ? "expert" : "simple", wrong ? "wrong" : "correct");
  if (!p || !pc) {
    CHECK(0, "out of memory in the test");
    goto done;
  }
  synth_start(sc, mode, 1, 1, 0, p);
  memcpy(pc, p, plen * sizeof(double));
  synth_adata_init(&ad, sc, mode);
  ad.wrong_jac = wrong;
  capture_begin();
  ret = synth_run(mode, expert, 1, sc, mode == SYNTH_STR ? 0 : 1,
                  mode == SYNTH_MOT ? 0 : 1, p, NULL, &ad, 0, 0, NULL, info);
  out = capture_end();
  CHECK(ret == 0, "%s: returned %d, expected 0", tag, ret);
  CHECK(memcmp(p, pc, plen * sizeof(double)) == 0, "%s: p modified", tag);
  CHECK(ad.njac >= 1, "%s: the Jacobian was not evaluated", tag);
  CHECK(worst_of(out) >= 0.0, "%s: no \"worst relative error\" line", tag);
  if (wrong)
    CHECK(has(out, "MISMATCH"), "%s: no MISMATCH reported", tag);
  else
    CHECK(!has(out, "MISMATCH"), "%s: MISMATCH for a correct Jacobian", tag);
  if (synth_nfails > before) show(tag, out);
  free(out);
done:
  free(p);
  free(pc);
}

int main(void)
{
  synth_params sp;
  synth_scene sc;
  int mode, cov, expert;

  synth_begin("test_fdjac_chkjac");
  CHECK(synth_selftest() == 0, "camera model self-test failed");
  synth_default_params(&sp, 20, 5, 6060ULL);
  sp.with_cov = 1;
  sp.rot_pert = 2e-3;
  sp.tr_pert = 1e-2;
  sp.pt_pert = 1e-2;
  if (synth_make_scene(&sc, &sp) != 0) {
    printf("test_fdjac_chkjac: cannot make the scene\n");
    return 1;
  }
  for (cov = 0; cov < 2; cov++)
    for (expert = 1; expert >= 0; expert--) {
      fd_step_case(&sc, SYNTH_MOTSTR, expert, cov, 0, 0);
      fd_step_case(&sc, SYNTH_MOTSTR, expert, cov, 1, 2);
      fd_step_case(&sc, SYNTH_MOT, expert, cov, 1, 0);
      fd_step_case(&sc, SYNTH_STR, expert, cov, 0, 2);
    }
  for (mode = 0; mode < 3; mode++) {
    chkjac_case(&sc, mode, 0, 0, 0, 0);
    chkjac_case(&sc, mode, 1, 0, 0, 1);
    chkjac_case(&sc, mode, 2, 0, 0, 1);
  }
  /* a wrong block of a fixed point (motstr, str) or camera (mot) is not
     looked at */
  chkjac_case(&sc, SYNTH_MOTSTR, 2, 0, 1, 0);
  chkjac_case(&sc, SYNTH_STR, 2, 0, 1, 0);
  chkjac_case(&sc, SYNTH_MOT, 2, 1, 0, 0);
  chkjac_bad_index(&sc);
  for (mode = 0; mode < 3; mode++)
    for (expert = 1; expert >= 0; expert--) {
      itmax0_case(&sc, mode, expert, 0);
      itmax0_case(&sc, mode, expert, 1);
    }
  synth_free_scene(&sc);
  return synth_finish("test_fdjac_chkjac");
}
