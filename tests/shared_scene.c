/*
 * shared_scene.c: the tests' scene with shared intrinsics (shared_scene.h).
 *
 * Copyright (c) 2026 The sba developers.  BSD-2-Clause, see LICENSE.
 */
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "shared_scene.h"



/* x = f q + (cx, cy), q the normalized projection of synth_proj */
void shared_project(const double *a, const double *b, const double *g,
                    double *x, double *A, double *B, double *C)
{
  double y[2], As[12], Bs[6], q[2];
  int r, c;
  synth_proj(a, b, y);
  q[0] = (y[0] - SYNTH_CX) / SYNTH_F;
  q[1] = (y[1] - SYNTH_CY) / SYNTH_F;
  x[0] = g[0] * q[0] + g[1];
  x[1] = g[0] * q[1] + g[2];
  if (!A) return;
  synth_projac(a, b, As, Bs);
  for (r = 0; r < 2; ++r) {
    for (c = 0; c < 6; ++c) A[r * 6 + c] = g[0] / SYNTH_F * As[r * 6 + c];
    for (c = 0; c < 3 && B; ++c) B[r * 3 + c] = g[0] / SYNTH_F * Bs[r * 3 + c];
    C[r * 3 + 0] = q[r];
    C[r * 3 + 1] = r == 0;
    C[r * 3 + 2] = r == 1;
  }
}

static const double *shared_of(const struct shared_model *md, const double *p,
                               int j)
{
  const synth_scene *sc = md->sc;
  static const double none[GNP] = {SYNTH_F, SYNTH_CX, SYNTH_CY};
  const size_t goff = (size_t)sc->m * 6 + (md->mot ? 0 : (size_t)sc->n * 3);
  return md->group[j] < 0 ? none : p + goff + (size_t)md->group[j] * GNP;
}

void shared_func(double *p, struct sba_crsm *idx, int *ri, int *rs,
                 double *hx, void *adata)
{
  const struct shared_model *md = adata;
  int i, k;
  (void)ri, (void)rs;
  for (i = 0; i < idx->nr; ++i)
    for (k = idx->rowptr[i]; k < idx->rowptr[i + 1]; ++k) {
      const int j = idx->colidx[k], v = idx->val[k];
      const double *b = md->mot ? md->pts + 3 * i : p + 6 * md->sc->m + 3 * i;
      shared_project(p + 6 * j, b, shared_of(md, p, j), hx + 2 * v, NULL, NULL,
              NULL);
    }
}

void shared_fjac(double *p, struct sba_crsm *idx, int *ri, int *rs,
                 double *jac, void *adata)
{
  const struct shared_model *md = adata;
  const size_t stride = md->mot ? 12 : 18;
  const size_t coff = (size_t)md->nvis * stride;
  double x[2];
  int i, k;
  (void)ri, (void)rs;
  for (i = 0; i < idx->nr; ++i)
    for (k = idx->rowptr[i]; k < idx->rowptr[i + 1]; ++k) {
      const int j = idx->colidx[k], v = idx->val[k];
      const double *b = md->mot ? md->pts + 3 * i : p + 6 * md->sc->m + 3 * i;
      double *J = jac + (size_t)v * stride;
      shared_project(p + 6 * j, b, shared_of(md, p, j), x, J, md->mot ? NULL : J + 12,
              jac + coff + (size_t)v * 6);
    }
  for (k = 0; md->nan_c && k < idx->nnz; ++k)
    if (md->group[idx->colidx[k]] == md->ng - 1) {
      jac[coff + (size_t)idx->val[k] * 6 + 5] = NAN;
      break;
    }
}


int shared_setup_make(struct shared_setup *s, int n, int m, int ng, int none,
                      int mot, double noise, unsigned long long seed)
{
  synth_params sp;
  synth_rng rng;
  size_t goff, q;
  int h, j, i, k;
  memset(s, 0, sizeof *s);
  synth_default_params(&sp, n, m, seed);
  sp.vis_prob = 0.5;
  sp.rot_pert = 0.002, sp.tr_pert = 0.01, sp.pt_pert = 0.01;
  if (synth_make_scene(&s->sc, &sp)) return -1;
  s->ng = ng, s->mot = mot;
  goff = (size_t)m * 6 + (mot ? 0 : (size_t)n * 3);
  s->plen = goff + (size_t)ng * GNP;
  s->group = malloc((size_t)m * sizeof(int));
  s->ptrue = malloc(s->plen * sizeof(double));
  s->pstart = malloc(s->plen * sizeof(double));
  s->x = malloc((size_t)s->sc.nvis * 2 * sizeof(double));
  s->pts = malloc((size_t)n * 3 * sizeof(double));
  s->obs_ptr = malloc(((size_t)n + 1) * sizeof(int));
  s->obs_cam = malloc((size_t)s->sc.nvis * sizeof(int));
  if (!s->group || !s->ptrue || !s->pstart || !s->x || !s->pts ||
      !s->obs_ptr || !s->obs_cam)
    return -1;
  for (j = 0; j < m; ++j) s->group[j] = j % ng;
  if (none) s->group[m - 1] = -1;
  memcpy(s->ptrue, s->sc.ptrue, (size_t)m * 6 * sizeof(double));
  memcpy(s->pstart, s->sc.pstart, (size_t)m * 6 * sizeof(double));
  memcpy(s->pts, s->sc.ptrue + (size_t)m * 6, (size_t)n * 3 * sizeof(double));
  if (!mot) {
    memcpy(s->ptrue + (size_t)m * 6, s->pts, (size_t)n * 3 * sizeof(double));
    memcpy(s->pstart + (size_t)m * 6, s->sc.pstart + (size_t)m * 6,
           (size_t)n * 3 * sizeof(double));
  }
  for (h = 0; h < ng; ++h) {
    double *gt = s->ptrue + goff + (size_t)h * GNP;
    double *gs = s->pstart + goff + (size_t)h * GNP;
    gt[0] = SYNTH_F * (1.0 + 0.05 * h), gt[1] = SYNTH_CX + 7.0 * h;
    gt[2] = SYNTH_CY - 5.0 * h;
    gs[0] = gt[0] * 1.08, gs[1] = gt[1] + 15.0, gs[2] = gt[2] - 15.0;
  }
  s->md.sc = &s->sc, s->md.mot = mot, s->md.pts = s->pts;
  s->md.group = s->group, s->md.ng = ng, s->md.nvis = s->sc.nvis;
  /* the lists and the measurements with the groups' K */
  synth_rng_seed(&rng, seed + 99);
  for (i = 0, k = 0; i < n; ++i) {
    s->obs_ptr[i] = k;
    for (j = 0; j < m; ++j)
      if (s->sc.vmask[(size_t)i * m + j]) {
        s->obs_cam[k] = j;
        shared_project(s->ptrue + 6 * j, s->pts + 3 * i,
                shared_of(&s->md, s->ptrue, j), s->x + 2 * k, NULL, NULL,
                NULL);
        for (q = 0; q < 2; ++q) s->x[2 * k + q] += noise * synth_sym(&rng);
        ++k;
      }
  }
  s->obs_ptr[n] = k;
  return 0;
}

void shared_setup_free(struct shared_setup *s)
{
  synth_free_scene(&s->sc);
  free(s->group);
  free(s->ptrue);
  free(s->pstart);
  free(s->x);
  free(s->pts);
  free(s->obs_ptr);
  free(s->obs_cam);
}

void shared_problem(struct shared_setup *s, struct sba_problem *pr, int analytic)
{
  memset(pr, 0, sizeof *pr);
  pr->n = s->sc.n, pr->m = s->sc.m;
  pr->cnp = 6, pr->pnp = s->mot ? 0 : 3, pr->mnp = 2;
  pr->obs_ptr = s->obs_ptr, pr->obs_cam = s->obs_cam;
  pr->x = s->x;
  pr->func = shared_func;
  pr->fjac = analytic ? shared_fjac : NULL;
  pr->adata = &s->md;
  pr->ng = s->ng, pr->gnp = GNP, pr->cam_group = s->group;
}

