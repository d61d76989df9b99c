/*
 * shared_model.c: shared intrinsics over a per-camera model
 * (shared_model.h).
 *
 * Copyright (c) 2026 The sba developers.  BSD-2-Clause, see LICENSE.
 */
#include <errno.h>
#include <limits.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "shared_model.h"

int shared_model_cnp(const struct shared_model *s) { return s->cf - s->gk; }

int shared_model_init(struct shared_model *s, int n, int m, int nvis,
                      int mnp, int cf, int gk, int pose_at, int intr_at,
                      int pnp, const double *pfull, const int *group, int ng,
                      shared_cb func, shared_cb fjac, void *adata)
{
  const int cnp = cf - gk;
  size_t goff, j;
  double *cnt;
  int h, c;
  memset(s, 0, sizeof *s);
  if (!group) ng = 1;
  if (n < 1 || m < 1 || nvis < 1 || mnp < 1 || gk < 1 || cnp < 1 ||
      ng < 1 || pnp < 0 || pose_at < 0 || intr_at < 0 ||
      pose_at + cnp > cf || intr_at + gk > cf || mnp * (cf + pnp) > 4096)
    return -1;
  s->n = n, s->m = m, s->nvis = nvis, s->ng = ng, s->mnp = mnp;
  s->cf = cf, s->gk = gk, s->pose_at = pose_at, s->intr_at = intr_at;
  s->pnp = pnp, s->func = func, s->fjac = fjac, s->adata = adata;
  goff = (size_t)m * cnp + (size_t)n * pnp;
  s->group = malloc((size_t)m * sizeof(int));
  s->p = malloc((goff + (size_t)ng * gk) * sizeof(double));
  s->own = malloc((size_t)m * gk * sizeof(double));
  s->pf = malloc(((size_t)m * cf + (size_t)n * pnp + 1) * sizeof(double));
  s->cscr = malloc(((size_t)nvis * mnp * gk + 1) * sizeof(double));
  cnt = calloc((size_t)ng, sizeof(double));
  if (!s->group || !s->p || !s->own || !s->pf || !s->cscr || !cnt) {
    free(cnt);
    shared_model_free(s);
    return -1;
  }
  memset(s->p + goff, 0, (size_t)ng * gk * sizeof(double));
  for (j = 0; j < (size_t)m; ++j) {
    const double *a = pfull + j * cf;
    s->group[j] = group ? group[j] : 0;
    if (s->group[j] < -1 || s->group[j] >= ng) {
      free(cnt);
      shared_model_free(s);
      return -1;
    }
    memcpy(s->p + j * cnp, a + pose_at, (size_t)cnp * sizeof(double));
    memcpy(s->own + j * gk, a + intr_at, (size_t)gk * sizeof(double));
    if ((h = s->group[j]) < 0) continue;
    for (c = 0; c < gk; ++c) s->p[goff + (size_t)h * gk + c] += a[intr_at + c];
    cnt[h] += 1.0;
  }
  memcpy(s->p + (size_t)m * cnp, pfull + (size_t)m * cf,
         (size_t)n * pnp * sizeof(double));
  for (h = 0; h < ng; ++h) /* the mean; of all cameras for an empty group */
    for (c = 0; c < gk; ++c) {
      double *v = s->p + goff + (size_t)h * gk + c;
      if (cnt[h] > 0) {
        *v /= cnt[h];
      } else {
        for (*v = 0.0, j = 0; j < (size_t)m; ++j) *v += s->own[j * gk + c];
        *v /= (double)m;
      }
    }
  free(cnt);
  return 0;
}

void shared_model_free(struct shared_model *s)
{
  free(s->group);
  free(s->p);
  free(s->own);
  free(s->pf);
  free(s->cscr);
  free(s->jfull);
  memset(s, 0, sizeof *s);
}

/* pf := p in the per-camera layout */
static void layout(const struct shared_model *s, const double *p, double *pf)
{
  const int cnp = s->cf - s->gk, gk = s->gk;
  const size_t goff = (size_t)s->m * cnp + (size_t)s->n * s->pnp;
  /* held (shared_model_hold): the problem's p ends with the points */
  const double *g = (s->jfull ? s->p : p) + goff;
  int j;
  for (j = 0; j < s->m; ++j) {
    double *a = pf + (size_t)j * s->cf;
    const int h = s->group[j];
    memcpy(a + s->pose_at, p + (size_t)j * cnp, (size_t)cnp * sizeof(double));
    memcpy(a + s->intr_at,
           h < 0 ? s->own + (size_t)j * gk : g + (size_t)h * gk,
           (size_t)gk * sizeof(double));
  }
  memcpy(pf + (size_t)s->m * s->cf, p + (size_t)s->m * cnp,
         (size_t)s->n * s->pnp * sizeof(double));
}

void shared_model_store(const struct shared_model *s, double *pfull)
{
  layout(s, s->p, pfull);
}

void shared_model_func(double *p, struct sba_crsm *idxij, int *rcidxs,
                       int *rcsubs, double *hx, void *adata)
{
  struct shared_model *s = adata;
  layout(s, p, s->pf);
  s->func(s->pf, idxij, rcidxs, rcsubs, hx, s->adata);
}

/* Block v of the per-camera model is mnp x (cf + pnp) at v (cf + pnp) mnp;
   its new place mnp x (cnp + pnp) at v (cnp + pnp) mnp ends before the
   next old block begins, so increasing v reads each block before
   anything is written over it (the C blocks go to scratch first, then
   after the nvis (A, B) blocks). */
void shared_model_fjac(double *p, struct sba_crsm *idxij, int *rcidxs,
                       int *rcsubs, double *jac, void *adata)
{
  struct shared_model *s = adata;
  const int cf = s->cf, gk = s->gk, cnp = cf - gk, pnp = s->pnp;
  const int mnp = s->mnp;
  const size_t in = (size_t)mnp * (cf + pnp), out = (size_t)mnp * (cnp + pnp);
  const size_t nv = (size_t)s->nvis, ccnt = (size_t)mnp * gk;
  double blk[64 * 64];
  size_t v;
  int r, c;
  const double *src = s->jfull ? s->jfull : jac;
  layout(s, p, s->pf);
  s->fjac(s->pf, idxij, rcidxs, rcsubs, s->jfull ? s->jfull : jac, s->adata);
  for (v = 0; v < nv; ++v) {
    double *A = jac + v * out, *B = A + (size_t)mnp * cnp;
    double *C = s->cscr + v * ccnt;
    const double *Bi = blk + (size_t)mnp * cf;
    memcpy(blk, src + v * in, in * sizeof(double));
    for (r = 0; r < mnp; ++r) {
      for (c = 0; c < cnp; ++c) A[r * cnp + c] = blk[r * cf + s->pose_at + c];
      for (c = 0; c < gk; ++c) C[r * gk + c] = blk[r * cf + s->intr_at + c];
    }
    for (c = 0; c < mnp * pnp; ++c) B[c] = Bi[c];
  }
  if (!s->jfull) memcpy(jac + nv * out, s->cscr, nv * ccnt * sizeof(double));
}

int shared_model_hold(struct shared_model *s)
{
  s->jfull = malloc(((size_t)s->nvis * s->mnp * (s->cf + s->pnp) + 1) *
                    sizeof(double));
  return s->jfull ? 0 : -1;
}

int shared_groups_read(const char *path, int m, int **groups, int *ng,
                       char *err, size_t errsz)
{
  FILE *f = fopen(path, "r");
  int *g = NULL, cnt = 0, line = 1, ch, max = -1;
  *groups = NULL, *ng = 0;
  if (!f) {
    snprintf(err, errsz, "%s: %s", path, strerror(errno));
    return -1;
  }
  g = malloc((size_t)m * sizeof(int));
  if (!g) {
    snprintf(err, errsz, "%s: out of memory", path);
    fclose(f);
    return -1;
  }
  while ((ch = fgetc(f)) != EOF) {
    char tok[32];
    int len = 0;
    long v;
    char *end;
    if (ch == '\n') { ++line; continue; }
    if (ch == ' ' || ch == '\t' || ch == '\r') continue;
    if (ch == '#') {
      while ((ch = fgetc(f)) != EOF && ch != '\n') continue;
      ++line;
      continue;
    }
    while (ch != EOF && ch != ' ' && ch != '\t' && ch != '\r' && ch != '\n' &&
           ch != '#' && len < 31) {
      tok[len++] = (char)ch;
      ch = fgetc(f);
    }
    tok[len] = 0;
    if (ch != EOF) ungetc(ch, f);
    errno = 0;
    v = strtol(tok, &end, 10);
    if (len == 31 || *end || errno || v < -1 || v > INT_MAX - 1) {
      snprintf(err, errsz, "%s:%d: expected a group number >= -1, found '%s'",
               path, line, tok);
      goto fail;
    }
    if (cnt == m) {
      snprintf(err, errsz, "%s:%d: more than the %d group numbers of the %d "
               "cameras", path, line, m, m);
      goto fail;
    }
    g[cnt++] = (int)v;
    if (v > max) max = (int)v;
  }
  if (ferror(f) || cnt < m || max < 0) {
    snprintf(err, errsz, "%s: %s", path,
             ferror(f) ? "read error"
             : cnt < m ? "fewer group numbers than cameras"
                       : "no camera in a group");
    if (cnt < m && !ferror(f))
      snprintf(err, errsz, "%s: %d group numbers for %d cameras", path, cnt, m);
    goto fail;
  }
  fclose(f);
  *groups = g, *ng = max + 1;
  return 0;
fail:
  free(g);
  fclose(f);
  return -1;
}
