/*
 * model_adjust.c: the one-call adjustment of a problem of the models'
 * cameras (sba_models.h): the cameras from their given layout to the
 * optimizer's parameters, the model's callbacks, sba_ext_levmar or sba
 * 1.6's drivers, and the refined parameters back.
 *
 * Copyright (c) 2026 The sba developers.  BSD-2-Clause, see LICENSE.
 */
#include <limits.h>
#include <stdarg.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "sba_models.h"

static void say(const struct sba_options *o, const char *fmt, ...)
{
  char text[256];
  va_list ap;
  va_start(ap, fmt);
  vsnprintf(text, sizeof text, fmt, ap);
  va_end(ap);
  if (o && o->message)
    o->message(SBA_MSG_ERROR, text, o->msgdata);
  else
    fprintf(stderr, "sba_model: %s\n", text);
}

void sba_model_problem_init(struct sba_model_problem *mp)
{
  memset(mp, 0, sizeof *mp);
  mp->model = SBA_MODEL_BAL;
  mp->mode = SBA_MODEL_MOTSTR;
  mp->nccalib = 2;
  mp->ncdist = 3;
}

void sba_model_problem_bal(struct sba_model_problem *mp,
                           struct sba_bal_problem *bp)
{
  sba_model_problem_init(mp);
  mp->model = SBA_MODEL_BAL;
  mp->m = bp->m, mp->n = bp->n;
  mp->cams = bp->cams, mp->pts = bp->pts;
  mp->vmask = bp->vmask;
  mp->obs_ptr = bp->rowptr, mp->obs_cam = bp->colidx;
  mp->x = bp->x;
}

int sba_model_cam_params(int model)
{
  switch (model) {
  case SBA_MODEL_BAL: return SBA_BAL_CNP;
  case SBA_MODEL_EUC_FIXED_K: return SBA_EUCIO_CAM_FIXED;
  case SBA_MODEL_EUC_VAR_K: return SBA_EUCIO_CAM_VARK;
  case SBA_MODEL_EUC_VAR_KD: return SBA_EUCIO_CAM_VARKD;
  default: return -1;
  }
}

void sba_model_options_default(int model, struct sba_options *o)
{
  sba_options_default(o);
  o->itmax = 150;
  /* BAL problems are badly scaled across parameters (f ~ 1e3 against k2
     ~ 1e-2): Marquardt's damping from mu = 1e-4 (Ceres' initial trust
     region of 1e4), stopping when ||e|| falls by less than 5e-7 of
     itself, the cost by 1e-6 (Ceres' function tolerance); rejected steps
     backtracked (issue 15: a city with outliers) */
  if (model == SBA_MODEL_BAL) {
    o->damping = SBA_DAMP_MARQUARDT;
    o->tau = 1e-4;
    o->eps4 = 5e-7;
    o->backtrack = 1;
  }
}

static void setup_free(struct sba_model_state *s)
{
  free(s->owned);
  free(s->cam0);
  sba_euc_globs_free(&s->euc);
  sba_bal_globs_free(&s->bal);
  memset(s, 0, sizeof *s);
}

/* Checks mp and fills s; 0, or -1 with a message. */
static int setup_init(struct sba_model_state *s, const struct sba_model_problem *mp,
                      const struct sba_options *o)
{
  const int fcnp = sba_model_cam_params(mp ? mp->model : -1);
  size_t m, n, np;
  int j;

  memset(s, 0, sizeof *s);
  if (!mp) {
    say(o, "the problem is NULL");
    return -1;
  }
  if (fcnp < 0) {
    say(o, "unknown camera model %d", mp->model);
    return -1;
  }
  if (mp->mode < SBA_MODEL_MOTSTR || mp->mode > SBA_MODEL_STR ||
      (mp->model == SBA_MODEL_BAL && mp->mode != SBA_MODEL_MOTSTR)) {
    say(o, "mode %d: BAL cameras take %d (motion and structure) only, "
           "the others %d, %d or %d", mp->mode, SBA_MODEL_MOTSTR,
        SBA_MODEL_MOTSTR, SBA_MODEL_MOT, SBA_MODEL_STR);
    return -1;
  }
  if (mp->m < 1 || mp->n < 1 || !mp->cams || !mp->pts) {
    say(o, "%d cameras and %d points (at least one each, cams and pts "
           "not NULL)", mp->m, mp->n);
    return -1;
  }
  m = (size_t)mp->m, n = (size_t)mp->n;
  s->fcnp = fcnp;
  if (mp->model == SBA_MODEL_BAL) {
    s->cnp = SBA_BAL_CNP;
    np = m * SBA_BAL_CNP + n * 3;
    if (np / 3 < n || np > SIZE_MAX / sizeof(double)) goto nomem;
    if (mp->pts == mp->cams + m * SBA_BAL_CNP) {
      s->params = mp->cams;
    } else {
      s->params = s->owned = malloc(np * sizeof(double));
      if (!s->params) goto nomem;
      memcpy(s->params, mp->cams, m * SBA_BAL_CNP * sizeof(double));
      memcpy(s->params + m * SBA_BAL_CNP, mp->pts, n * 3 * sizeof(double));
    }
    if (sba_bal_globs_init(&s->bal, mp->m) != 0) goto nomem;
    return 0;
  }

  s->euc_kind = mp->model == SBA_MODEL_EUC_FIXED_K ? SBA_EUC_FIXED_K
                : mp->model == SBA_MODEL_EUC_VAR_K ? SBA_EUC_VAR_K
                                                   : SBA_EUC_VAR_KD;
  s->cnp = sba_euc_cnp(s->euc_kind);
  if (mp->nccalib < 0 || mp->nccalib > 5 || mp->ncdist < 0 ||
      mp->ncdist > 5) {
    say(o, "nccalib %d, ncdist %d: each from 0 to 5", mp->nccalib,
        mp->ncdist);
    return -1;
  }
  if (m > SIZE_MAX / sizeof(double) / SBA_EUC_MAXCNP / 2 ||
      n > SIZE_MAX / sizeof(double) / 6)
    goto nomem;
  np = m * (size_t)s->cnp + n * 3;
  if (sba_euc_globs_init(&s->euc, s->euc_kind, mp->m, mp->n, mp->nccalib,
                         mp->ncdist, mp->K) != 0)
    goto nomem;
  s->params = s->owned = malloc(np * sizeof(double));
  s->cam0 = malloc(m * (size_t)s->cnp * sizeof(double));
  if (!s->params || !s->cam0) goto nomem;
  for (j = 0; j < mp->m; ++j)
    if (sba_euc_cam_from_file(s->euc_kind, mp->cams + (size_t)j * fcnp,
                              s->params + (size_t)j * s->cnp,
                              s->euc.q0 + 4 * (size_t)j) != 0) {
      say(o, "camera %d has a zero quaternion", j);
      setup_free(s);
      return -1;
    }
  memcpy(s->params + m * (size_t)s->cnp, mp->pts, n * 3 * sizeof(double));
  memcpy(s->cam0, s->params, m * (size_t)s->cnp * sizeof(double));
  s->euc.cam0 = s->cam0;
  s->euc.p = s->params;
  return 0;

nomem:
  say(o, "out of memory for %d cameras and %d points", mp->m, mp->n);
  setup_free(s);
  return -1;
}

/* The refined parameters back into mp->cams and mp->pts. */
static void setup_store(const struct sba_model_state *s, struct sba_model_problem *mp)
{
  const size_t m = (size_t)mp->m, n = (size_t)mp->n;
  size_t j;
  if (s->params == mp->cams) return; /* adjusted in place */
  if (mp->model == SBA_MODEL_BAL) {
    memcpy(mp->cams, s->params, m * SBA_BAL_CNP * sizeof(double));
  } else { /* unchanged for SBA_MODEL_STR, written as adjusted ones */
    for (j = 0; j < m; ++j)
      sba_euc_cam_to_file(s->euc_kind, s->params + j * (size_t)s->cnp,
                          s->euc.q0 + 4 * j, mp->cams + j * (size_t)s->fcnp);
  }
  if (mp->mode != SBA_MODEL_MOT)
    memcpy(mp->pts, s->params + m * (size_t)s->cnp, n * 3 * sizeof(double));
}

void sba_model_state_free(struct sba_model_state *st)
{
  if (st) setup_free(st);
}

int sba_model_adjust_state(struct sba_model_problem *mp,
                           const struct sba_options *opt,
                           struct sba_result *res, struct sba_model_state *st)
{
  struct sba_options dflt, so;
  struct sba_model_state local, *s = st ? st : &local;
  struct sba_problem *pr = &s->prob;
  int ret;

  if (!opt) {
    sba_model_options_default(mp ? mp->model : SBA_MODEL_BAL, &dflt);
    opt = &dflt;
  }
  if (setup_init(s, mp, opt) != 0) return SBA_ERROR;
  so = *opt;
  pr->n = mp->n, pr->m = mp->m, pr->mnp = 2;
  pr->cnp = mp->mode == SBA_MODEL_STR ? 0 : s->cnp;
  pr->pnp = mp->mode == SBA_MODEL_MOT ? 0 : 3;
  /* the lists when both are given (sba_ext_levmar takes one) */
  pr->vmask = mp->obs_ptr ? NULL : mp->vmask;
  pr->obs_ptr = mp->obs_ptr, pr->obs_cam = mp->obs_cam;
  pr->x = mp->x, pr->covx = mp->covx;
  if (mp->model == SBA_MODEL_BAL) {
    pr->func = sba_bal_func;
    pr->fjac = mp->numeric ? NULL : sba_bal_fjac;
    pr->adata = &s->bal;
  } else {
    pr->func = mp->mode == SBA_MODEL_MOT   ? sba_euc_func_mot
               : mp->mode == SBA_MODEL_STR ? sba_euc_func_str
                                           : sba_euc_func_motstr;
    pr->fjac = mp->numeric                 ? NULL
               : mp->mode == SBA_MODEL_MOT ? sba_euc_fjac_mot
               : mp->mode == SBA_MODEL_STR ? sba_euc_fjac_str
                                           : sba_euc_fjac_motstr;
    pr->adata = &s->euc;
  }
  if (mp->mode == SBA_MODEL_STR) so.cam_fixed = NULL;
  if (mp->mode == SBA_MODEL_MOT) so.pt_fixed = NULL;
  s->p = mp->mode == SBA_MODEL_STR
             ? s->params + (size_t)mp->m * (size_t)s->cnp
             : s->params;
  ret = sba_ext_levmar(pr, s->p, &so, res);
  if (ret != SBA_ERROR) setup_store(s, mp);
  if (ret == SBA_ERROR || !st) setup_free(s);
  return ret;
}

int sba_model_adjust(struct sba_model_problem *mp,
                     const struct sba_options *opt, struct sba_result *res)
{
  return sba_model_adjust_state(mp, opt, res, NULL);
}

int sba_model_levmar(struct sba_model_problem *mp, int mcon, int simple,
                     int itmax, int verbose, const double opts[SBA_OPTSSZ],
                     double info[SBA_INFOSZ])
{
  struct sba_model_state s;
  double *p, *pts;
  int ret, n, m, cnp;
  char *vm;
  double *x, *covx;

  if (mp && !mp->vmask) {
    say(NULL, "sba 1.6's drivers need the mask vmask");
    return SBA_ERROR;
  }
  if (setup_init(&s, mp, NULL) != 0) return SBA_ERROR;
  /* sba.h's drivers take non-const pointers, and read them only */
  vm = (char *)mp->vmask, x = (double *)mp->x, covx = (double *)mp->covx;
  n = mp->n, m = mp->m, cnp = s.cnp, p = s.params;
  pts = p + (size_t)m * (size_t)cnp;
  if (mp->model == SBA_MODEL_BAL) {
    if (simple)
      ret = sba_motstr_levmar(n, 0, m, mcon, vm, p, cnp, 3, x, covx, 2,
                              sba_bal_proj,
                              mp->numeric ? NULL : sba_bal_projac, &s.bal,
                              itmax, verbose, opts, info);
    else
      ret = sba_motstr_levmar_x(n, 0, m, mcon, vm, p, cnp, 3, x, covx, 2,
                                sba_bal_func,
                                mp->numeric ? NULL : sba_bal_fjac, &s.bal,
                                itmax, verbose, opts, info);
  } else if (mp->mode == SBA_MODEL_MOT) {
    if (simple)
      ret = sba_mot_levmar(n, m, mcon, vm, p, cnp, x, covx, 2,
                           sba_euc_proj_mot,
                           mp->numeric ? NULL : sba_euc_projac_mot, &s.euc,
                           itmax, verbose, opts, info);
    else
      ret = sba_mot_levmar_x(n, m, mcon, vm, p, cnp, x, covx, 2,
                             sba_euc_func_mot,
                             mp->numeric ? NULL : sba_euc_fjac_mot, &s.euc,
                             itmax, verbose, opts, info);
  } else if (mp->mode == SBA_MODEL_STR) {
    if (simple)
      ret = sba_str_levmar(n, 0, m, vm, pts, 3, x, covx, 2, sba_euc_proj_str,
                           mp->numeric ? NULL : sba_euc_projac_str, &s.euc,
                           itmax, verbose, opts, info);
    else
      ret = sba_str_levmar_x(n, 0, m, vm, pts, 3, x, covx, 2,
                             sba_euc_func_str,
                             mp->numeric ? NULL : sba_euc_fjac_str, &s.euc,
                             itmax, verbose, opts, info);
  } else {
    if (simple)
      ret = sba_motstr_levmar(n, 0, m, mcon, vm, p, cnp, 3, x, covx, 2,
                              sba_euc_proj_motstr,
                              mp->numeric ? NULL : sba_euc_projac_motstr,
                              &s.euc, itmax, verbose, opts, info);
    else
      ret = sba_motstr_levmar_x(n, 0, m, mcon, vm, p, cnp, 3, x, covx, 2,
                                sba_euc_func_motstr,
                                mp->numeric ? NULL : sba_euc_fjac_motstr,
                                &s.euc, itmax, verbose, opts, info);
  }
  if (ret != SBA_ERROR) setup_store(&s, mp);
  setup_free(&s);
  return ret;
}
