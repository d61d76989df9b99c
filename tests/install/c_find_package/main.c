/*
 * A program outside the sba tree, built against the installed package
 * (find_package(sba CONFIG)): a small synthetic scene adjusted twice.
 *
 *  1. structure only (sba_str_levmar): the cameras are known, the points
 *     start perturbed; they must come back to the true points.
 *  2. motion and structure (sba_motstr_levmar): cameras (translations) and
 *     points start perturbed, the first camera held fixed; the reprojection
 *     error must go from large to ~0.
 *
 * The camera looks down +z with focal length F: a camera is its centre t
 * (3 numbers), and X projects to F * (X - t)_xy / (X - t)_z.
 *
 * Copyright (c) 2026 The sba developers.  BSD-2-Clause, see LICENSE.
 */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include <sba.h>

#define NPTS 24
#define NCAMS 4
#define F 500.0

static unsigned long long rng = 88172645463325252ULL;
static double urand(double lo, double hi) /* xorshift64, deterministic */
{
  rng ^= rng << 13;
  rng ^= rng >> 7;
  rng ^= rng << 17;
  return lo + (hi - lo) * (double)(rng >> 11) / 9007199254740992.0;
}

static void project(const double *t, const double *X, double *x)
{
  double d0 = X[0] - t[0], d1 = X[1] - t[1], d2 = X[2] - t[2];
  x[0] = F * d0 / d2;
  x[1] = F * d1 / d2;
}

/* d x / d X (2x3, row-major); d x / d t is its negative. */
static void project_jac(const double *t, const double *X, double *B)
{
  double d0 = X[0] - t[0], d1 = X[1] - t[1], d2 = X[2] - t[2];
  B[0] = F / d2; B[1] = 0.0;    B[2] = -F * d0 / (d2 * d2);
  B[3] = 0.0;    B[4] = F / d2; B[5] = -F * d1 / (d2 * d2);
}

/* ---- callbacks of the structure-only driver; adata: the cameras ---- */
static void str_proj(int j, int i, double *bi, double *xij, void *adata)
{
  (void)i;
  project((const double *)adata + 3 * j, bi, xij);
}
static void str_projac(int j, int i, double *bi, double *Bij, void *adata)
{
  (void)i;
  project_jac((const double *)adata + 3 * j, bi, Bij);
}

/* ---- callbacks of the motion + structure driver ---- */
static void ms_proj(int j, int i, double *aj, double *bi, double *xij,
                    void *adata)
{
  (void)j; (void)i; (void)adata;
  project(aj, bi, xij);
}
static void ms_projac(int j, int i, double *aj, double *bi, double *Aij,
                      double *Bij, void *adata)
{
  int k;
  (void)j; (void)i; (void)adata;
  project_jac(aj, bi, Bij);
  for (k = 0; k < 6; ++k) Aij[k] = -Bij[k];
}

int main(void)
{
  double cams[3 * NCAMS], pts[3 * NPTS], x[2 * NPTS * NCAMS];
  double p[3 * NCAMS + 3 * NPTS], info[SBA_INFOSZ], opts[SBA_OPTSSZ];
  char vmask[NPTS * NCAMS];
  int i, j, k, nvis = 0, ret, failed = 0;
  double maxerr = 0.0;

  printf("sba %s\n", SBA_VERSION);
  for (j = 0; j < NCAMS; ++j) {
    cams[3 * j + 0] = urand(-1.0, 1.0);
    cams[3 * j + 1] = urand(-0.5, 0.5);
    cams[3 * j + 2] = urand(-0.3, 0.3);
  }
  for (i = 0; i < NPTS; ++i) {
    pts[3 * i + 0] = urand(-2.0, 2.0);
    pts[3 * i + 1] = urand(-2.0, 2.0);
    pts[3 * i + 2] = urand(6.0, 10.0);
  }
  /* every point in every camera but the last sees only 2/3 of them */
  for (i = 0; i < NPTS; ++i)
    for (j = 0; j < NCAMS; ++j) {
      vmask[i * NCAMS + j] = (char)(j < NCAMS - 1 || i % 3 != 0);
      if (vmask[i * NCAMS + j]) {
        project(cams + 3 * j, pts + 3 * i, x + 2 * nvis);
        ++nvis;
      }
    }

  opts[0] = SBA_INIT_MU;
  opts[1] = opts[2] = opts[3] = 1e-15;
  opts[4] = 0.0;

  /* 1. structure only */
  for (k = 0; k < 3 * NPTS; ++k) p[k] = pts[k] + urand(-0.3, 0.3);
  ret = sba_str_levmar(NPTS, 0, NCAMS, vmask, p, 3, x, NULL, 2, str_proj,
                       str_projac, cams, 100, 0, opts, info);
  for (k = 0; k < 3 * NPTS; ++k)
    if (fabs(p[k] - pts[k]) > maxerr) maxerr = fabs(p[k] - pts[k]);
  printf("str:    ret %d, error %g -> %g, %g iterations, reason %g, "
         "max point error %g\n", ret, info[0], info[1], info[5], info[6],
         maxerr);
  if (ret < 0 || !(info[0] > 1.0) || !(info[1] < 1e-12) || !(maxerr < 1e-6)) {
    fprintf(stderr, "FAIL: structure-only adjustment did not converge\n");
    failed = 1;
  }

  /* 2. motion and structure, camera 0 fixed */
  for (j = 0; j < NCAMS; ++j)
    for (k = 0; k < 3; ++k)
      p[3 * j + k] = cams[3 * j + k] + (j ? urand(-0.05, 0.05) : 0.0);
  for (k = 0; k < 3 * NPTS; ++k)
    p[3 * NCAMS + k] = pts[k] + urand(-0.1, 0.1);
  ret = sba_motstr_levmar(NPTS, 0, NCAMS, 1, vmask, p, 3, 3, x, NULL, 2,
                          ms_proj, ms_projac, NULL, 200, 0, opts, info);
  printf("motstr: ret %d, error %g -> %g, %g iterations, reason %g\n", ret,
         info[0], info[1], info[5], info[6]);
  if (ret < 0 || !(info[0] > 1.0) || !(info[1] < 1e-8 * info[0]) ||
      memcmp(p, cams, 3 * sizeof(double)) != 0) {
    fprintf(stderr, "FAIL: motion+structure adjustment did not converge "
                    "(or moved the fixed camera)\n");
    failed = 1;
  }
  if (!failed) printf("ok\n");
  return failed;
}
