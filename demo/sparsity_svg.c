/*
 * sparsity_svg.c: the picture of eucsbademo --sparsity (sparsity_svg.h).
 *
 * The matrix is drawn in block units inside a scaled group, so that every
 * coordinate is a small integer; a block row's consecutive blocks of the
 * same kind are one rect, so that the file grows with the runs of the
 * pattern, not with its blocks (a sequence's S is a few runs a row).
 *
 * Copyright (c) 2026 The sba developers.  BSD-2-Clause, see LICENSE.
 */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "sparsity_svg.h"

#define SVG_SIDE 800.0  /* the matrix's side in pixels, at most */
#define SVG_CELL 16.0   /* a block's side in pixels, at most */
#define SVG_MARGIN 12.0
#define SVG_TOP 54.0    /* room for the two text lines */

static const char *solver_text(const struct sba_rcs_pattern *pat)
{
  if (pat->solver == SBA_SOLVER_DENSE && pat->l_blocks == (size_t)pat->ncams)
    return "block-diagonal Cholesky"; /* motion only (or one camera) */
  switch (pat->solver) {
  case SBA_SOLVER_DENSE: return "dense Cholesky";
  case SBA_SOLVER_SPARSE: return "envelope Cholesky";
  case SBA_SOLVER_PCG: return "PCG (no factorization)";
  case SBA_SOLVER_CHOLMOD: return "CHOLMOD Cholesky";
  default: return "?";
  }
}

/* s with &, <, >, " escaped */
static void put_escaped(FILE *f, const char *s)
{
  for (; *s; ++s) switch (*s) {
    case '&': fputs("&amp;", f); break;
    case '<': fputs("&lt;", f); break;
    case '>': fputs("&gt;", f); break;
    case '"': fputs("&quot;", f); break;
    default: fputc(*s, f);
    }
}

int sparsity_svg_write(const char *path, const struct sba_rcs_pattern *pat,
                       const char *label, char *err, size_t errsz)
{
  const int nb = pat->ncams;
  const double cell = nb > 0 && SVG_SIDE / nb < SVG_CELL ? SVG_SIDE / nb
                                                         : SVG_CELL;
  const double side = cell * (nb > 0 ? nb : 1);
  const double width = side + 2 * SVG_MARGIN < 560.0 ? 560.0
                                                     : side + 2 * SVG_MARGIN;
  char title[512];
  FILE *f = fopen(path, "w");
  int K, bad;
  if (!f) {
    snprintf(err, errsz, "%s: cannot write", path);
    return -1;
  }
  if (pat->l_ptr)
    snprintf(title, sizeof title,
             "%s, %d cameras: S %lu blocks, L %lu blocks (fill %lu, L/S "
             "%.2f)",
             solver_text(pat), nb, (unsigned long)pat->s_blocks,
             (unsigned long)pat->l_blocks,
             (unsigned long)(pat->l_blocks - pat->s_blocks),
             pat->s_blocks ? (double)pat->l_blocks / pat->s_blocks : 0.0);
  else
    snprintf(title, sizeof title, "%s, %d cameras: S %lu blocks",
             solver_text(pat), nb, (unsigned long)pat->s_blocks);
  fprintf(f,
          "<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n"
          "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"%.0f\" "
          "height=\"%.0f\" viewBox=\"0 0 %.0f %.0f\">\n",
          width, side + SVG_TOP + SVG_MARGIN, width,
          side + SVG_TOP + SVG_MARGIN);
  fputs("<title>", f);
  put_escaped(f, label ? label : "");
  fputs(": ", f);
  put_escaped(f, title);
  fputs("</title>\n<style>.s{fill:#1f4e9c}.f{fill:#e8833a}"
        "text{font-family:sans-serif;font-size:13px}</style>\n"
        "<rect width=\"100%\" height=\"100%\" fill=\"white\"/>\n",
        f);
  fprintf(f, "<text x=\"%.0f\" y=\"18\">", SVG_MARGIN);
  put_escaped(f, label ? label : "");
  fputs(": ", f);
  put_escaped(f, title);
  fprintf(f,
          "</text>\n<text x=\"%.0f\" y=\"38\">lower triangle of S in the "
          "factorization's order, block (K, J) for cameras K, J sharing "
          "points: <tspan class=\"s\">&#9632; S</tspan>%s</text>\n",
          SVG_MARGIN,
          pat->l_ptr ? " <tspan class=\"f\">&#9632; fill of L</tspan>" : "");
  fprintf(f,
          "<rect x=\"%.2f\" y=\"%.2f\" width=\"%.2f\" height=\"%.2f\" "
          "fill=\"none\" stroke=\"#999\" stroke-width=\"0.5\"/>\n",
          SVG_MARGIN - 0.5, SVG_TOP - 0.5, side + 1.0, side + 1.0);
  fprintf(f,
          "<g transform=\"translate(%.0f %.0f) scale(%.6g)\" "
          "shape-rendering=\"crispEdges\">\n",
          SVG_MARGIN, SVG_TOP, cell);
  for (K = 0; K < nb; ++K) {
    /* S's runs, then the fill's: the columns of L's row not in S's */
    size_t t = pat->s_ptr[K], u;
    while (t < pat->s_ptr[K + 1]) {
      u = t + 1;
      while (u < pat->s_ptr[K + 1] && pat->s_idx[u] == pat->s_idx[u - 1] + 1)
        ++u;
      fprintf(f, "<rect class=\"s\" x=\"%d\" y=\"%d\" width=\"%lu\" "
              "height=\"1\"/>\n", pat->s_idx[t], K, (unsigned long)(u - t));
      t = u;
    }
    if (pat->l_ptr) {
      size_t s = pat->s_ptr[K];
      int start = -1, prev = -2;
      for (t = pat->l_ptr[K]; t <= pat->l_ptr[K + 1]; ++t) {
        int fill = 0, J = -1;
        if (t < pat->l_ptr[K + 1]) {
          J = pat->l_idx[t];
          while (s < pat->s_ptr[K + 1] && pat->s_idx[s] < J) ++s;
          fill = !(s < pat->s_ptr[K + 1] && pat->s_idx[s] == J);
        }
        if (start >= 0 && (!fill || J != prev + 1)) { /* a run ends */
          fprintf(f, "<rect class=\"f\" x=\"%d\" y=\"%d\" width=\"%d\" "
                  "height=\"1\"/>\n", start, K, prev - start + 1);
          start = -1;
        }
        if (fill) {
          if (start < 0) start = J;
          prev = J;
        }
      }
    }
  }
  fputs("</g>\n</svg>\n", f);
  bad = ferror(f);
  if (fclose(f) != 0 || bad) {
    snprintf(err, errsz, "%s: write error", path);
    return -1;
  }
  return 0;
}

int sparsity_svg(const char *path, const char *label, int n, int m, int cnp,
                 int pnp, const char *vmask, const int *ptr, const int *cam,
                 int mcon, int solver)
{
  struct sba_problem pr;
  struct sba_options o;
  struct sba_rcs_pattern pat;
  char *fixed = NULL, err[512];
  int ret;
  memset(&pr, 0, sizeof pr);
  pr.n = n, pr.m = m, pr.cnp = cnp, pr.pnp = pnp;
  pr.mnp = 2; /* the demo's measurements are pixels, BAL's too */
  if (ptr && cam)
    pr.obs_ptr = ptr, pr.obs_cam = cam;
  else
    pr.vmask = vmask;
  sba_options_default(&o);
  o.linear_solver = solver;
  if (mcon > 0) {
    fixed = calloc((size_t)m, 1);
    if (!fixed) {
      fprintf(stderr, "eucsbademo: --sparsity: out of memory\n");
      return -1;
    }
    memset(fixed, 1, (size_t)(mcon < m ? mcon : m));
    o.cam_fixed = fixed;
  }
  ret = sba_rcs_pattern(&pr, &o, &pat); /* says why it fails */
  free(fixed);
  if (ret != 0) {
    fprintf(stderr, "eucsbademo: --sparsity %s: no pattern\n", path);
    return -1;
  }
  if (label && strrchr(label, '/')) label = strrchr(label, '/') + 1;
  ret = sparsity_svg_write(path, &pat, label, err, sizeof err);
  if (ret != 0) {
    fprintf(stderr, "eucsbademo: --sparsity: %s\n", err);
  } else {
    char ltext[96] = ", no factor";
    if (pat.l_ptr)
      snprintf(ltext, sizeof ltext, ", L %lu blocks (L/S %.2f)",
               (unsigned long)pat.l_blocks,
               pat.s_blocks ? (double)pat.l_blocks / pat.s_blocks : 0.0);
    printf("Sparsity of the reduced camera system: %s, %d cameras, S %lu "
           "blocks%s, in %s\n",
           solver_text(&pat), pat.ncams, (unsigned long)pat.s_blocks,
           ltext, path);
    fflush(stdout);
  }
  sba_rcs_pattern_free(&pat);
  return ret;
}
