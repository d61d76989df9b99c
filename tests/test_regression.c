/*
 * test_regression.c: regression tests against real sequences.
 *
 *   test_regression --sba-demo DIR   sba 1.6's six demo runs (DIR holds
 *       7cams.txt ... calib.txt): the initial error equals sba 1.6's to the
 *       digits it prints, the final error is within 0.1% of sba 1.6's or
 *       lower, the fixed-intrinsics runs take within 25% of sba 1.6's
 *       iterations, and the varying-intrinsics runs at most 150.
 *   test_regression --house PREFIX   the Oxford Model House as converted by
 *       vgg2sba (PREFIX-camsvarK.txt, PREFIX-pts.txt): adjusting the
 *       reconstruction lowers its error, and from a deterministic
 *       perturbation of it the adjustment converges back to within 1% of
 *       the same final error.
 * Both exit 77 (skipped, with a message) when the data is absent.
 * The reference figures are sba 1.6's on this project's kind of machine
 * (../shared/data/README.md).
 */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "sba_euc_camera.h"
#include "sba_euc_io.h"
#include "sba.h"

#ifdef _OPENMP
#include <omp.h>
#endif

#include "check.h"

struct scene {
  struct sba_eucio_cameras cams;
  struct sba_eucio_points pts;
  struct sba_euc_globs g;
  double *p, *cam0;
  int kind, cnp;
};

static void scene_free(struct scene *s)
{
  sba_eucio_free_cameras(&s->cams);
  sba_eucio_free_points(&s->pts);
  sba_euc_globs_free(&s->g);
  free(s->p);
  free(s->cam0);
  memset(s, 0, sizeof *s);
}

/* reads the files as eucsbademo does; 0, -1 on error, 77 if absent */
static int scene_read(struct scene *s, const char *cams, const char *pts,
                      const char *calib)
{
  char err[512];
  double Kmat[9], K[5] = {0, 0, 0, 0, 0};
  FILE *f = fopen(cams, "r");
  int j;
  memset(s, 0, sizeof *s);
  if (!f) {
    printf("SKIP: %s not found\n", cams);
    return 77;
  }
  fclose(f);
  if (calib) {
    if (sba_eucio_read_calib(calib, Kmat, err, sizeof err)) goto bad;
    K[0] = Kmat[0], K[1] = Kmat[2], K[2] = Kmat[5];
    K[3] = Kmat[4] / Kmat[0], K[4] = Kmat[1];
  }
  if (sba_eucio_read_cameras(cams, calib ? SBA_EUCIO_CAM_FIXED : 0, &s->cams, err,
                         sizeof err) ||
      sba_eucio_read_points(pts, s->cams.m, &s->pts, err, sizeof err))
    goto bad;
  s->kind = s->cams.nparams == SBA_EUCIO_CAM_FIXED  ? SBA_EUC_FIXED_K
            : s->cams.nparams == SBA_EUCIO_CAM_VARK ? SBA_EUC_VAR_K
                                                : SBA_EUC_VAR_KD;
  s->cnp = sba_euc_cnp(s->kind);
  if (sba_euc_globs_init(&s->g, s->kind, s->cams.m, s->pts.n, 2, 3,
                     calib ? K : NULL))
    goto nomem;
  s->p = malloc(sizeof(double) *
                ((size_t)s->cams.m * s->cnp + (size_t)s->pts.n * 3));
  s->cam0 = malloc(sizeof(double) * (size_t)s->cams.m * s->cnp);
  if (!s->p || !s->cam0) goto nomem;
  for (j = 0; j < s->cams.m; ++j)
    sba_euc_cam_from_file(s->kind, s->cams.params + (size_t)j * s->cams.nparams,
                      s->p + (size_t)j * s->cnp, s->g.q0 + 4 * j);
  memcpy(s->p + (size_t)s->cams.m * s->cnp, s->pts.X,
         sizeof(double) * 3 * (size_t)s->pts.n);
  memcpy(s->cam0, s->p, sizeof(double) * (size_t)s->cams.m * s->cnp);
  s->g.cam0 = s->cam0;
  s->g.p = s->p;
  return 0;
bad:
  printf("FAIL: %s\n", err);
  scene_free(s);
  return -1;
nomem:
  printf("FAIL: out of memory\n");
  scene_free(s);
  return -1;
}

/* motion and structure, expert driver, analytic Jacobians, sba's defaults
   (as eucsbademo runs it) */
static int adjust(struct scene *s, double info[SBA_INFOSZ])
{
  const double opts[SBA_OPTSSZ] = {1e-3, 1e-12, 1e-12, 1e-12, 0.0};
  return sba_motstr_levmar_x(s->pts.n, 0, s->cams.m, 0, s->pts.vmask, s->p,
                             s->cnp, 3, s->pts.x, s->pts.covx, 2,
                             sba_euc_func_motstr, sba_euc_fjac_motstr, &s->g, 150, 0,
                             opts, info);
}

/* the same number as printed by sba 1.6's demo (%g: 6 digits) */
static int same_printed(double a, double b)
{
  char sa[32], sb[32];
  snprintf(sa, sizeof sa, "%g", a);
  snprintf(sb, sizeof sb, "%g", b);
  return strcmp(sa, sb) == 0;
}

static int sba_demo(const char *dir)
{
  static const struct {
    const char *cams, *pts, *calib;
    int iter;           /* sba 1.6's iterations */
    double final, init; /* sba 1.6's errors per projection */
  } runs[] = {
      {"7cams", "7pts", "calib", 17, 0.675396, 19.0947},
      {"9cams", "9pts", "calib", 14, 0.619559, 8.17604},
      {"54cams", "54pts", "calib", 20, 0.176473, 2.14707},
      {"7camsvarK", "7pts", NULL, 62, 0.660448, 19.0947},
      {"54camsvarK", "54pts", NULL, 41, 0.134928, 2.14707},
      {"54camsvarKD", "54pts", NULL, 35, 0.128779, 2.14707},
  };
  char c[1024], pt[1024], k[1024];
  size_t r;
  for (r = 0; r < sizeof runs / sizeof runs[0]; ++r) {
    struct scene s;
    double info[SBA_INFOSZ], fin, ini;
    int ret, rc;
    snprintf(c, sizeof c, "%s/%s.txt", dir, runs[r].cams);
    snprintf(pt, sizeof pt, "%s/%s.txt", dir, runs[r].pts);
    if (runs[r].calib) snprintf(k, sizeof k, "%s/%s.txt", dir, runs[r].calib);
    rc = scene_read(&s, c, pt, runs[r].calib ? k : NULL);
    if (rc == 77) return 77;
    if (rc) {
      ++nfail;
      continue;
    }
    ret = adjust(&s, info);
    fin = info[1] / s.pts.nvis;
    ini = info[0] / s.pts.nvis;
    printf("%-12s %3d iterations (sba 1.6: %3d), reason %g, error %g "
           "(sba 1.6: %g) [initial %g]\n",
           runs[r].cams, ret, runs[r].iter, info[6], fin, runs[r].final, ini);
    CHECK(ret > 0, "%s: the driver returned %d", runs[r].cams, ret);
    CHECK(same_printed(ini, runs[r].init), "%s: initial %g, sba 1.6 %g",
          runs[r].cams, ini, runs[r].init);
    CHECK(fin <= runs[r].final * 1.001,
          "%s: final %g more than 0.1%% above sba 1.6's %g", runs[r].cams,
          fin, runs[r].final);
    if (runs[r].calib)
      CHECK(fabs((double)ret - runs[r].iter) <= 0.25 * runs[r].iter,
            "%s: %d iterations, not within 25%% of sba 1.6's %d",
            runs[r].cams, ret, runs[r].iter);
    else
      CHECK(ret <= 150, "%s: %d iterations, more than 150", runs[r].cams,
            ret);
#ifdef _OPENMP
    if (r == sizeof runs / sizeof runs[0] - 1 && omp_get_max_threads() > 1) {
      /* the largest system (S of 54 x 11 active parameters, formed and
         factored by several threads): the same bits with one thread */
      const size_t np = (size_t)s.cams.m * s.cnp + (size_t)s.pts.n * 3;
      const int nt = omp_get_max_threads();
      double info1[SBA_INFOSZ];
      struct scene s1;
      if (scene_read(&s1, c, pt, NULL) == 0) {
        omp_set_num_threads(1);
        adjust(&s1, info1);
        omp_set_num_threads(nt);
        CHECK(memcmp(info, info1, sizeof info) == 0 &&
                  memcmp(s.p, s1.p, np * sizeof(double)) == 0,
              "%s: %d threads and 1 thread give different results",
              runs[r].cams, nt);
        scene_free(&s1);
      }
    }
#endif
    scene_free(&s);
  }
  return 0;
}

/* splitmix64, for a perturbation that is the same on every machine */
static double uniform(unsigned long long *st)
{
  unsigned long long z = (*st += 0x9e3779b97f4a7c15ULL);
  z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ULL;
  z = (z ^ (z >> 27)) * 0x94d049bb133111ebULL;
  z ^= z >> 31;
  return (double)(z >> 11) / 9007199254740992.0 * 2.0 - 1.0; /* [-1, 1) */
}

static int house(const char *prefix)
{
  char c[1024], pt[1024];
  struct scene s;
  double info[SBA_INFOSZ], e1, e0, ext = 0.0, *orig;
  unsigned long long st = 2026;
  size_t q, np;
  int ret, rc, j, i, t;

  snprintf(c, sizeof c, "%s-camsvarK.txt", prefix);
  snprintf(pt, sizeof pt, "%s-pts.txt", prefix);
  rc = scene_read(&s, c, pt, NULL);
  if (rc == 77) return 77;
  if (rc) return 1;
  np = (size_t)s.cams.m * s.cnp + (size_t)s.pts.n * 3;
  orig = malloc(np * sizeof(double));
  if (!orig) return 1;
  memcpy(orig, s.p, np * sizeof(double));
  ret = adjust(&s, info);
  e0 = info[0] / s.pts.nvis;
  e1 = info[1] / s.pts.nvis;
  printf("Model House: %d cameras, %d points, %d projections; %d "
         "iterations, reason %g, error %g [initial %g]\n",
         s.cams.m, s.pts.n, s.pts.nvis, ret, info[6], e1, e0);
  CHECK(ret > 0 && e1 < e0, "the adjustment does not lower the error: %g -> %g",
        e0, e1);

  /* the perturbation: each point by up to 2% of the scene's extent, each
     camera's translation by as much, its local rotation by up to 0.01 */
  for (i = 0; i < s.pts.n; ++i)
    for (t = 0; t < 3; ++t) {
      const double v = fabs(orig[(size_t)s.cams.m * s.cnp + 3 * i + t]);
      if (v > ext) ext = v;
    }
  memcpy(s.p, orig, np * sizeof(double));
  for (j = 0; j < s.cams.m; ++j) {
    double *a = s.p + (size_t)j * s.cnp + (s.cnp - 6);
    for (t = 0; t < 3; ++t) a[t] += 0.01 * uniform(&st);
    for (t = 3; t < 6; ++t) a[t] += 0.02 * ext * uniform(&st);
  }
  for (q = (size_t)s.cams.m * s.cnp; q < np; ++q)
    s.p[q] += 0.02 * ext * uniform(&st);
  ret = adjust(&s, info);
  printf("Model House perturbed: %d iterations, reason %g, error %g "
         "[initial %g]\n",
         ret, info[6], info[1] / s.pts.nvis, info[0] / s.pts.nvis);
  CHECK(info[0] / s.pts.nvis > 10.0 * e1,
        "the perturbation is too small to test anything (%g)",
        info[0] / s.pts.nvis);
  CHECK(ret > 0 && fabs(info[1] / s.pts.nvis - e1) <= 0.01 * e1,
        "from the perturbed start: %g, not within 1%% of %g",
        info[1] / s.pts.nvis, e1);
  free(orig);
  scene_free(&s);
  return 0;
}

int main(int argc, char **argv)
{
  int rc;
  if (argc != 3 || (strcmp(argv[1], "--sba-demo") && strcmp(argv[1], "--house"))) {
    fprintf(stderr, "usage: %s --sba-demo DIR | --house PREFIX\n", argv[0]);
    return 2;
  }
  rc = strcmp(argv[1], "--house") ? sba_demo(argv[2]) : house(argv[2]);
  if (rc == 77) return 77;
  if (nfail) {
    printf("test_regression: %d of %d checks FAILED\n", nfail, nchecks);
    return 1;
  }
  printf("test_regression: all %d checks passed\n", nchecks);
  return rc;
}
