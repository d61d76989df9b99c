// ceres_bal.h: what the Ceres benchmarks (ceres_compare.cc,
// ceres_covariance.cc) share: the BAL reprojection residual for Ceres'
// automatic differentiation (the model of models/bal_camera.c), and a
// monotonic clock.
//
// Copyright (c) 2026 The sba developers.  BSD-2-Clause, see LICENSE.
#ifndef SBA_BENCH_CERES_BAL_H
#define SBA_BENCH_CERES_BAL_H

#include <ceres/rotation.h>

#include <chrono>

namespace sba_bench {

// pixel - (u, v) for camera (w, t, f, k1, k2) and point X
struct BalResidual {
  BalResidual(double u, double v) : u_(u), v_(v) {}

  template <typename T>
  bool operator()(const T *cam, const T *X, T *r) const {
    T P[3];
    ceres::AngleAxisRotatePoint(cam, X, P);
    P[0] += cam[3];
    P[1] += cam[4];
    P[2] += cam[5];
    const T px = -P[0] / P[2], py = -P[1] / P[2];
    const T r2 = px * px + py * py;
    const T d = T(1.0) + r2 * (cam[7] + cam[8] * r2);
    r[0] = cam[6] * d * px - u_;
    r[1] = cam[6] * d * py - v_;
    return true;
  }

  double u_, v_;
};

// seconds of a monotonic clock
inline double now_seconds() {
  return std::chrono::duration<double>(
             std::chrono::steady_clock::now().time_since_epoch())
      .count();
}

}  // namespace sba_bench

#endif  // SBA_BENCH_CERES_BAL_H
