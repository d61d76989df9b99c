/*
 * stall_scenes.c: benchmark of the extended interface's default
 * stagnation stop (sba_options.stall_tol; docs/api.md) on synthetic scenes
 * (tests/synth_scene.c): scenes whose cameras all share one centre (the
 * points' depths weakly observable, as in test_stagnation.c) and a
 * well-posed one.  Each is adjusted without the stop (stall_tol 0) and with
 * the default, the two alternated REPS times, in turn first (the host's
 * speed drifts), and
 * a markdown row gives both: iterations, reason, cost per measurement,
 * median wall time, and the ratio of the times.
 *
 *   stall_scenes [REPS [ITMAX]]    (default 7 and 150)
 */
#define _POSIX_C_SOURCE 199309L
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "sba_ext.h"
#include "synth_scene.h"

static double now(void)
{
  struct timespec ts;
  clock_gettime(CLOCK_MONOTONIC, &ts);
  return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

static int cmp(const void *a, const void *b)
{
  const double x = *(const double *)a, y = *(const double *)b;
  return (x > y) - (x < y);
}

int main(int argc, char **argv)
{
  static const struct {
    const char *name;
    int n, m, one_centre;
    double vis;
  } scenes[] = {
      {"one centre, 100 pts, 20 cams, 60% seen", 100, 20, 1, 0.6},
      {"one centre, 100 pts, 20 cams, all seen", 100, 20, 1, 1.0},
      {"one centre, 200 pts, 10 cams, all seen", 200, 10, 1, 1.0},
      {"one centre, 60 pts, 6 cams (slow, steady)", 60, 6, 1, 0.6},
      {"one centre, 50 pts, 30 cams, all seen", 50, 30, 1, 1.0},
      {"well posed, 200 pts, 12 cams", 200, 12, 0, 0.6},
  };
  const int reps = argc > 1 ? atoi(argv[1]) : 7;
  const int itmax = argc > 2 ? atoi(argv[2]) : 150;
  size_t s;
  printf("| scene | off: iter, reason, error | default: iter, reason, "
         "error | off s | default s | time ratio |\n|---|---|---|---|---|---|"
         "\n");
  for (s = 0; s < sizeof scenes / sizeof scenes[0]; ++s) {
    synth_params sp;
    synth_scene sc;
    synth_adata ad;
    struct sba_problem pr;
    struct sba_options o;
    struct sba_result r[2];
    double *p, *t[2];
    size_t len;
    int rep, w, it[2] = {0, 0};
    synth_default_params(&sp, scenes[s].n, scenes[s].m, 7);
    sp.one_centre = scenes[s].one_centre;
    if (sp.one_centre) sp.arc = 0.4;
    sp.vis_prob = scenes[s].vis;
    sp.noise = 0.5;
    if (synth_make_scene(&sc, &sp)) return 1;
    synth_adata_init(&ad, &sc, SYNTH_MOTSTR);
    len = synth_plen(&sc, SYNTH_MOTSTR);
    p = malloc(len * sizeof(double));
    t[0] = malloc((size_t)reps * sizeof(double));
    t[1] = malloc((size_t)reps * sizeof(double));
    if (!p || !t[0] || !t[1] || reps < 1) return 1;
    memset(&pr, 0, sizeof pr);
    pr.n = sc.n, pr.m = sc.m;
    pr.cnp = SYNTH_CNP, pr.pnp = SYNTH_PNP, pr.mnp = SYNTH_MNP;
    pr.vmask = sc.vmask, pr.x = sc.x;
    pr.func = synth_func_motstr, pr.fjac = synth_fjac_motstr, pr.adata = &ad;
    for (rep = 0; rep < reps; ++rep)
      for (w = 0; w < 2; ++w) { /* off and default alternated, ABBA */
        const int v = w ^ (rep & 1);
        double t0;
        sba_options_default(&o);
        o.itmax = itmax;
        o.nthreads = 1;
        if (v == 0) o.stall_tol = 0.0;
        memcpy(p, sc.pstart, len * sizeof(double));
        t0 = now();
        it[v] = sba_ext_levmar(&pr, p, &o, &r[v]);
        t[v][rep] = now() - t0;
      }
    qsort(t[0], (size_t)reps, sizeof(double), cmp);
    qsort(t[1], (size_t)reps, sizeof(double), cmp);
    printf("| %s | %d, %d, %.6g | %d, %d, %.6g | %.4f | %.4f | %.2f |\n",
           scenes[s].name, it[0], r[0].stop_reason,
           r[0].final_error / sc.nvis, it[1], r[1].stop_reason,
           r[1].final_error / sc.nvis, t[0][reps / 2], t[1][reps / 2],
           t[1][reps / 2] / t[0][reps / 2]);
    free(p);
    free(t[0]);
    free(t[1]);
    synth_free_scene(&sc);
  }
  return 0;
}
