// ceres_covariance.cc: the covariance of a BAL problem by Ceres Solver's
// ceres::Covariance (SPARSE_QR), for the comparison of docs/performance.md
// with sba_covariance() (tests/bench/covariance.sh).
//
//   ceres_covariance --bal FILE [--fix N] [--cameras-only] [--out FILE]
//
// Holds the first N cameras constant (the gauge fixed, default 2), asks for
// the block of every free camera and (unless --cameras-only) every point,
// times Compute() and GetCovarianceBlock(), and writes the blocks in
// eucsbademo's --covariance format (docs/formats.md).  The residual is the
// BAL model with Ceres' automatic derivatives, so that the comparison also
// checks the library's analytic ones.
//
// Copyright (c) 2026 The sba developers.  BSD-2-Clause, see LICENSE.
#include <ceres/ceres.h>

#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <string>
#include <utility>
#include <vector>

#include <sys/resource.h>

#include "ceres_bal.h"
#include "sba_bal_io.h"

namespace {

const char *progname = "ceres_covariance";



}  // namespace

int main(int argc, char **argv) {
  const char *bal = nullptr, *out = nullptr;
  int fix = 2;
  bool cameras_only = false;
  for (int a = 1; a < argc; ++a) {
    const std::string arg = argv[a];
    if (arg == "--cameras-only") {
      cameras_only = true;
    } else if ((arg == "--bal" || arg == "--fix" || arg == "--out") &&
               a + 1 < argc) {
      const char *v = argv[++a];
      if (arg == "--bal") bal = v;
      else if (arg == "--out") out = v;
      else fix = std::atoi(v);
    } else {
      std::fprintf(stderr,
                   "Usage: %s --bal FILE [--fix N] [--cameras-only] "
                   "[--out FILE]\n",
                   progname);
      return 1;
    }
  }
  if (!bal) {
    std::fprintf(stderr, "%s: --bal FILE needed\n", progname);
    return 1;
  }
  struct sba_bal_problem bp;
  char err[512];
  if (sba_bal_read(bal, SBA_BAL_NO_VMASK, &bp, err, sizeof err) != 0) {
    std::fprintf(stderr, "%s: %s\n", progname, err);
    return 1;
  }
  ceres::Problem problem;
  double *cams = bp.p, *pts = bp.p + 9 * static_cast<size_t>(bp.m);
  for (int i = 0; i < bp.n; ++i)
    for (int k = bp.rowptr[i]; k < bp.rowptr[i + 1]; ++k)
      problem.AddResidualBlock(
          new ceres::AutoDiffCostFunction<sba_bench::BalResidual, 2, 9, 3>(
              new sba_bench::BalResidual(bp.x[2 * k], bp.x[2 * k + 1])),
          nullptr, cams + 9 * static_cast<size_t>(bp.colidx[k]),
          pts + 3 * static_cast<size_t>(i));
  for (int j = 0; j < fix && j < bp.m; ++j)
    problem.SetParameterBlockConstant(cams + 9 * static_cast<size_t>(j));

  std::vector<std::pair<const double *, const double *>> pairs;
  for (int j = fix; j < bp.m; ++j) {
    const double *c = cams + 9 * static_cast<size_t>(j);
    pairs.emplace_back(c, c);
  }
  for (int i = 0; !cameras_only && i < bp.n; ++i) {
    const double *X = pts + 3 * static_cast<size_t>(i);
    pairs.emplace_back(X, X);
  }
  ceres::Covariance::Options copts;
  copts.algorithm_type = ceres::SPARSE_QR;
  copts.num_threads = 1;
  ceres::Covariance covariance(copts);
  const double t0 = sba_bench::now_seconds();
  const bool ok = covariance.Compute(pairs, &problem);
  const double t1 = sba_bench::now_seconds();
  if (!ok) {
    std::fprintf(stderr, "%s: Covariance::Compute failed\n", progname);
    return 1;
  }
  std::vector<double> blk(81);
  FILE *f = out ? std::fopen(out, "w") : nullptr;
  for (int j = fix; j < bp.m; ++j) {
    const double *c = cams + 9 * static_cast<size_t>(j);
    covariance.GetCovarianceBlock(c, c, blk.data());
    if (f) {
      std::fprintf(f, "c %d", j);
      for (int t = 0; t < 81; ++t) std::fprintf(f, " %.10e", blk[t]);
      std::fputc('\n', f);
    }
  }
  for (int i = 0; !cameras_only && i < bp.n; ++i) {
    const double *X = pts + 3 * static_cast<size_t>(i);
    covariance.GetCovarianceBlock(X, X, blk.data());
    if (f) {
      std::fprintf(f, "p %d", i);
      for (int t = 0; t < 9; ++t) std::fprintf(f, " %.10e", blk[t]);
      std::fputc('\n', f);
    }
  }
  const double t2 = sba_bench::now_seconds();
  if (f) std::fclose(f);
  struct rusage ru;
  std::memset(&ru, 0, sizeof ru);
  getrusage(RUSAGE_SELF, &ru);
  std::printf("ceres covariance: %zu blocks, Compute %.3f s, blocks %.3f s, "
              "total %.3f s, peak memory %ld kB\n",
              pairs.size(), t1 - t0, t2 - t1, t2 - t0, ru.ru_maxrss);
  sba_bal_free(&bp);
  return 0;
}
