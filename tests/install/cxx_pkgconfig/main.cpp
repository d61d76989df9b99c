// A C++ program outside the sba tree, built with pkg-config:
//   g++ main.cpp $(pkg-config --cflags --libs sba)
// It adjusts the points of a small synthetic scene through the expert
// structure-only driver (sba_str_levmar_x, whole-scene callbacks walking
// idxij), and checks that they come back to the true ones.
//
// Copyright (c) 2026 The sba developers.  BSD-2-Clause, see LICENSE.
#include <sba.h>

#include <cmath>
#include <cstdio>
#include <vector>

namespace {

const int kPts = 30, kCams = 5;
const double kF = 400.0;

struct Scene {
  std::vector<double> cams;  // 3 per camera: its centre, looking down +z
};

void project(const double *t, const double *X, double *x)
{
  const double d0 = X[0] - t[0], d1 = X[1] - t[1], d2 = X[2] - t[2];
  x[0] = kF * d0 / d2;
  x[1] = kF * d1 / d2;
}

// All predictions: measurement k = idxij->val[.] of point i in camera j.
extern "C" void func(double *p, struct sba_crsm *idxij, int *rcidxs,
                     int *rcsubs, double *hx, void *adata)
{
  (void)rcidxs; (void)rcsubs;
  const Scene *s = static_cast<const Scene *>(adata);
  for (int i = 0; i < idxij->nr; ++i)
    for (int k = idxij->rowptr[i]; k < idxij->rowptr[i + 1]; ++k)
      project(&s->cams[3 * idxij->colidx[k]], p + 3 * i,
              hx + 2 * idxij->val[k]);
}

// All Jacobian blocks d x_ij / d b_i (2x3 each, in measurement order).
extern "C" void fjac(double *p, struct sba_crsm *idxij, int *rcidxs,
                     int *rcsubs, double *jac, void *adata)
{
  (void)rcidxs; (void)rcsubs;
  const Scene *s = static_cast<const Scene *>(adata);
  for (int i = 0; i < idxij->nr; ++i)
    for (int k = idxij->rowptr[i]; k < idxij->rowptr[i + 1]; ++k) {
      const double *t = &s->cams[3 * idxij->colidx[k]], *X = p + 3 * i;
      const double d0 = X[0] - t[0], d1 = X[1] - t[1], d2 = X[2] - t[2];
      double *B = jac + 6 * idxij->val[k];
      B[0] = kF / d2; B[1] = 0.0;     B[2] = -kF * d0 / (d2 * d2);
      B[3] = 0.0;     B[4] = kF / d2; B[5] = -kF * d1 / (d2 * d2);
    }
}

}  // namespace

int main()
{
  unsigned seed = 12345u;
  auto urand = [&seed](double lo, double hi) {
    seed = seed * 1103515245u + 12345u;
    return lo + (hi - lo) * ((seed >> 8) & 0xffffffu) / 16777216.0;
  };

  Scene scene;
  for (int j = 0; j < kCams; ++j) {
    scene.cams.push_back(urand(-1.5, 1.5));
    scene.cams.push_back(urand(-0.5, 0.5));
    scene.cams.push_back(urand(-0.2, 0.2));
  }
  std::vector<double> truth, x;
  std::vector<char> vmask(kPts * kCams);
  for (int i = 0; i < kPts; ++i) {
    truth.push_back(urand(-2, 2));
    truth.push_back(urand(-2, 2));
    truth.push_back(urand(5, 9));
  }
  for (int i = 0; i < kPts; ++i)
    for (int j = 0; j < kCams; ++j)
      if ((vmask[i * kCams + j] = (i + j) % 4 != 0)) {
        double xij[2];
        project(&scene.cams[3 * j], &truth[3 * i], xij);
        x.push_back(xij[0]);
        x.push_back(xij[1]);
      }

  std::vector<double> p(truth);
  for (double &v : p) v += urand(-0.25, 0.25);
  double info[SBA_INFOSZ] = {0};
  const double opts[SBA_OPTSSZ] = {SBA_INIT_MU, 1e-15, 1e-15, 1e-15, 0.0};
  const int ret = sba_str_levmar_x(kPts, 0, kCams, vmask.data(), p.data(), 3,
                                   x.data(), nullptr, 2, func, fjac, &scene,
                                   100, 0, opts, info);
  double maxerr = 0;
  for (int k = 0; k < 3 * kPts; ++k)
    maxerr = std::fmax(maxerr, std::fabs(p[k] - truth[k]));
  std::printf("sba %s: str_levmar_x ret %d, error %g -> %g, %g iterations, "
              "reason %g, max point error %g\n", SBA_VERSION, ret, info[0],
              info[1], info[5], info[6], maxerr);

  // The dense solvers are public too: a 2x2 system through sba_Axb_Chol.
  double A[4] = {4, 1, 1, 3}, b[2] = {1, 2}, sol[2];
  const int chol = sba_Axb_Chol(A, b, sol, 2, 0);
  std::printf("Axb_Chol: %d, x = (%g, %g)\n", chol, sol[0], sol[1]);

  const bool ok = ret >= 0 && info[0] > 1.0 && info[1] < 1e-12 &&
                  maxerr < 1e-6 && chol == 1 &&
                  std::fabs(sol[0] - 1.0 / 11) < 1e-12 &&
                  std::fabs(sol[1] - 7.0 / 11) < 1e-12;
  std::puts(ok ? "ok" : "FAIL");
  return ok ? 0 : 1;
}
