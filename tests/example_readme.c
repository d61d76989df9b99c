/* A toy bundle adjustment with sba's simple driver (the example of README.md). */
#include <math.h>
#include <stdio.h>
#include "sba.h"

enum { M = 4, N = 12, CNP = 3, PNP = 3, MNP = 2 }; /* cameras, points, sizes */

/* Toy camera j: a translation a = t (no rotation, unit focal length).
   Point i, b = X, is seen at x = ((X+t)_0, (X+t)_1) / (X+t)_2. */
static void proj(int j, int i, double *a, double *b, double *x, void *adata)
{
  double z = b[2] + a[2];
  (void)j, (void)i, (void)adata;
  x[0] = (b[0] + a[0]) / z;
  x[1] = (b[1] + a[1]) / z;
}

/* A = dx/da and B = dx/db, each MNP x CNP (or PNP) row-major; equal here. */
static void projac(int j, int i, double *a, double *b, double *A, double *B,
                   void *adata)
{
  double z = b[2] + a[2], u = (b[0] + a[0]) / z, v = (b[1] + a[1]) / z;
  int k;
  (void)j, (void)i, (void)adata;
  A[0] = 1 / z, A[1] = 0, A[2] = -u / z;
  A[3] = 0, A[4] = 1 / z, A[5] = -v / z;
  for (k = 0; k < 6; ++k) B[k] = A[k];
}

int main(void)
{
  double p[M * CNP + N * PNP], x[N * M * MNP], info[SBA_INFOSZ];
  char vmask[N * M];
  int i, j, k, nx = 0, ret;

  for (j = 0; j < M; ++j) /* true cameras a_j, then true points b_i */
    p[CNP * j] = 0.5 * j, p[CNP * j + 1] = 0.1 * j, p[CNP * j + 2] = 0.0;
  for (i = 0; i < N; ++i) {
    double *b = p + M * CNP + PNP * i;
    b[0] = cos(i), b[1] = sin(2.0 * i), b[2] = 5.0 + i % 3;
  }
  for (i = 0; i < N; ++i) /* every camera sees every point (vmask, point-major) */
    for (j = 0; j < M; ++j, nx += MNP) {
      vmask[i * M + j] = 1;
      proj(j, i, p + CNP * j, p + M * CNP + PNP * i, x + nx, NULL);
    }
  /* perturb all but camera 0 and point 0, which are held fixed
     (mcon = ncon = 1) and so fix the gauge: translation and scale */
  for (k = CNP; k < M * CNP + N * PNP; ++k)
    if (k < M * CNP || k >= M * CNP + PNP) p[k] += 0.05 * sin(7.0 * k);

  ret = sba_motstr_levmar(N, 1, M, 1, vmask, p, CNP, PNP, x, NULL, MNP, proj,
                          projac, NULL, 100, 0, NULL, info);
  printf("sba_motstr_levmar returned %d (reason %g): error %g -> %g\n", ret,
         info[6], info[0], info[1]);
  return ret >= 0 && info[1] < 1e-16 ? 0 : 1;
}
