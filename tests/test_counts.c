/*
 * test_counts.c: the compatible drivers' info[7..9] counted as sba 1.6
 * counts them (docs/api.md, "opts and info"), on synthetic scenes:
 * - a simple driver's info[7] and info[8] are the calls of its
 *   per-measurement proj and projac, as the test's own callbacks count
 *   them, and equal to the expert driver's evaluations times the
 *   measurements (both drivers take the same iterates);
 * - the motion-only and structure-only drivers' info[9] is the linear
 *   systems of sba_ext_levmar on the same problem (accepted + rejected
 *   steps) times the free cameras or points: one system per block.
 *
 * Copyright (c) 2026 The sba developers.  BSD-2-Clause, see LICENSE.
 */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "sba_ext.h"
#include "synth_scene.h"

static const char *mode_name[] = {"motstr", "mot", "str"};

int main(void)
{
  synth_scene sc;
  synth_params sp;
  int mode;

  synth_begin("test_counts");
  synth_default_params(&sp, 80, 6, 3);
  if (synth_make_scene(&sc, &sp)) return 1;
  for (mode = SYNTH_MOTSTR; mode <= SYNTH_STR; ++mode) {
    const size_t len = synth_plen(&sc, mode);
    const int mcon = mode == SYNTH_STR ? 0 : 1, ncon = 0;
    double *p = malloc(len * sizeof(double)), *q = malloc(len * sizeof(double));
    double ie[SBA_INFOSZ], is[SBA_INFOSZ];
    synth_adata ae, as;
    int re, rs;
    if (!p || !q) return 1;
    synth_start(&sc, mode, mcon, ncon, 1, p);
    memcpy(q, p, len * sizeof(double));
    synth_adata_init(&ae, &sc, mode);
    synth_adata_init(&as, &sc, mode);
    re = synth_run(mode, 1, 1, &sc, mcon, ncon, p, NULL, &ae, 100, 0, NULL,
                   ie);
    rs = synth_run(mode, 0, 1, &sc, mcon, ncon, q, NULL, &as, 100, 0, NULL,
                   is);
    CHECK(re > 0 && re == rs && memcmp(p, q, len * sizeof(double)) == 0,
          "%s: expert %d and simple %d iterations, other iterates", mode_name[mode],
          re, rs);
    CHECK(is[7] == (double)as.nfunc && is[8] == (double)as.njac,
          "%s: simple driver's info[7], info[8] = %g, %g; its callbacks were "
          "called %ld, %ld times", mode_name[mode], is[7], is[8], as.nfunc,
          as.njac);
    CHECK(is[7] == ie[7] * sc.nvis && is[8] == ie[8] * sc.nvis &&
              is[9] == ie[9],
          "%s: simple %g/%g/%g against expert %g/%g/%g times %d "
          "measurements", mode_name[mode], is[7], is[8], is[9], ie[7], ie[8],
          ie[9], sc.nvis);
    if (mode != SYNTH_MOTSTR) { /* one linear system per block */
      struct sba_problem pr;
      struct sba_options o;
      struct sba_result r;
      char *fixed = calloc((size_t)sc.m, 1);
      synth_adata ax;
      if (!fixed) return 1;
      memset(&pr, 0, sizeof pr);
      pr.n = sc.n, pr.m = sc.m, pr.mnp = 2;
      pr.cnp = mode == SYNTH_MOT ? 6 : 0;
      pr.pnp = mode == SYNTH_STR ? 3 : 0;
      pr.vmask = sc.vmask, pr.x = sc.x;
      pr.func = mode == SYNTH_MOT ? synth_func_mot : synth_func_str;
      pr.fjac = mode == SYNTH_MOT ? synth_fjac_mot : synth_fjac_str;
      synth_adata_init(&ax, &sc, mode);
      pr.adata = &ax;
      sba_options_default(&o);
      if (mcon) fixed[0] = 1, o.cam_fixed = fixed;
      synth_start(&sc, mode, mcon, ncon, 1, q);
      CHECK(sba_ext_levmar(&pr, q, &o, &r) == re &&
                memcmp(p, q, len * sizeof(double)) == 0,
            "%s: sba_ext_levmar took other iterates", mode_name[mode]);
      {
        const int blocks = mode == SYNTH_MOT ? sc.m - mcon : sc.n - ncon;
        CHECK(ie[9] == (double)(r.accepted + r.rejected) * blocks,
              "%s: info[9] = %g, expected %d systems times %d blocks",
              mode_name[mode], ie[9], r.accepted + r.rejected, blocks);
      }
      free(fixed);
    }
    free(p);
    free(q);
  }
  synth_free_scene(&sc);
  return synth_finish("test_counts");
}
