// ceres_compare: the adjustments of eucsbademo solved with Ceres Solver,
// for the benchmark of tests/bench/run.sh (docs/performance.md).
//
//   ceres_compare [options] CAMS PTS CALIB   sba demo files, fixed intrinsics
//   ceres_compare [options] --bal FILE       a "Bundle Adjustment in the
//                                            Large" problem
//
// It uses only Ceres' public API.  Demo files are read with the project's
// own readers (include/sba_euc_io.h), so both programs see the same numbers.
//
// Demo model (../shared/docs/demo-spec.md): Xc = R X + t, x' = Xc.x/Xc.z,
// y' = Xc.y/Xc.z, u = fu x' + s y' + u0, v = fu ar y' + v0, K fixed.  By
// default the rotation is refined locally as eucsbademo does: the camera
// block is (qx qy qz tx ty tz), the vector part of a correcting unit
// quaternion qs = (sqrt(1 - |v|^2), v) applied as qs * q0 to the file's
// quaternion q0; --manifold uses a 7-number block (qw qx qy qz tx ty tz)
// with Ceres' QuaternionManifold x EuclideanManifold<3> instead.
//
// BAL model (../shared/data/README.md): P = R(aa) X + t, p = -P.xy / P.z,
// r = 1 + k1 |p|^2 + k2 |p|^4, pixel = f r p; 9 numbers per camera.
//
// Solver: Levenberg-Marquardt trust region, DENSE_SCHUR (points eliminated
// first), one thread, automatic differentiation.  --iterative uses
// ITERATIVE_SCHUR with the SCHUR_JACOBI preconditioner instead (Ceres'
// default inexact-Newton forcing: eta 0.1, its default CG iteration
// limits), for the city-scale problems of issue 7 (tests/bench/city.sh);
// --analytic gives Ceres the project's analytic Jacobians: sba_bal_project() of
// include/sba_bal_camera.h through a SizedCostFunction<2, 9, 3>, or the demo's
// sba_euc_projac_motstr() (include/sba_euc_camera.h) through a <2, 6, 3>.
// After the summary line come the time per iteration (iterations counting
// the unsuccessful steps too) and the peak memory (getrusage's ru_maxrss).  The summary line has the
// shape of eucsbademo's, with the same error measure: the sum of squared
// pixel residuals over the number of observations (2 cost / nobs, Ceres'
// cost being half the sum of squares).
//
// Copyright (c) 2026 The sba developers.  BSD-2-Clause, see LICENSE.

#include "ceres_bal.h"

#include <cerrno>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <memory>
#include <string>
#include <vector>

#include <ceres/ceres.h>
#include <ceres/rotation.h>
#include <ceres/version.h>
#include <sys/resource.h>

#include "sba_bal_camera.h"
#include "sba_euc_camera.h"
#include "sba_euc_io.h"

namespace {

const char *progname = "ceres_compare";

// ---- demo model ----

// Pinhole with shared K; the rotation of the 6-number camera block is
// qs * q0 with qs = (sqrt(max(0, 1 - |v|^2)), v).
struct DemoLocalResidual {
  DemoLocalResidual(const double K[5], const double q0[4], double u, double v)
      : u_(u), v_(v) {
    std::memcpy(K_, K, sizeof K_);
    std::memcpy(q0_, q0, sizeof q0_);
  }

  template <typename T>
  bool operator()(const T *cam, const T *X, T *r) const {
    const T nv = cam[0] * cam[0] + cam[1] * cam[1] + cam[2] * cam[2];
    const T w = nv < T(1.0) ? sqrt(T(1.0) - nv) : T(0.0);
    // Hamilton product qs * q0, scalar first.
    T q[4];
    q[0] = w * q0_[0] - cam[0] * q0_[1] - cam[1] * q0_[2] - cam[2] * q0_[3];
    q[1] = w * q0_[1] + cam[0] * q0_[0] + cam[1] * q0_[3] - cam[2] * q0_[2];
    q[2] = w * q0_[2] - cam[0] * q0_[3] + cam[1] * q0_[0] + cam[2] * q0_[1];
    q[3] = w * q0_[3] + cam[0] * q0_[2] - cam[1] * q0_[1] + cam[2] * q0_[0];
    T P[3];
    ceres::QuaternionRotatePoint(q, X, P);  // normalizes q
    return Project(P, cam + 3, r);
  }

  template <typename T>
  bool Project(T P[3], const T *t, T *r) const {
    P[0] += t[0];
    P[1] += t[1];
    P[2] += t[2];
    const T x = P[0] / P[2], y = P[1] / P[2];
    r[0] = K_[0] * x + K_[4] * y + K_[1] - u_;
    r[1] = K_[0] * K_[3] * y + K_[2] - v_;
    return true;
  }

  double K_[5];  // fu u0 v0 ar s
  double q0_[4];
  double u_, v_;
};

// The same with a 7-number block (quaternion, translation) on Ceres'
// quaternion manifold.
struct DemoQuatResidual {
  DemoQuatResidual(const double K[5], double u, double v) : u_(u), v_(v) {
    std::memcpy(K_, K, sizeof K_);
  }

  template <typename T>
  bool operator()(const T *cam, const T *X, T *r) const {
    T P[3];
    ceres::UnitQuaternionRotatePoint(cam, X, P);
    P[0] += cam[4];
    P[1] += cam[5];
    P[2] += cam[6];
    const T x = P[0] / P[2], y = P[1] / P[2];
    r[0] = K_[0] * x + K_[4] * y + K_[1] - u_;
    r[1] = K_[0] * K_[3] * y + K_[2] - v_;
    return true;
  }

  double K_[5];
  double u_, v_;
};

// The same residual with the analytic Jacobians of models/euc_camera.c
// (sba_euc_projac_motstr: 2x6 and 2x3 row-major, as Ceres wants them), on the
// demo's own camera records (q0 of each camera in *g).
class DemoAnalyticCost : public ceres::SizedCostFunction<2, 6, 3> {
 public:
  DemoAnalyticCost(struct sba_euc_globs *g, int j, int i, double u, double v)
      : g_(g), j_(j), i_(i), u_(u), v_(v) {}

  bool Evaluate(double const *const *parameters, double *residuals,
                double **jacobians) const override {
    double *a = const_cast<double *>(parameters[0]);
    double *b = const_cast<double *>(parameters[1]);
    double pix[2];
    sba_euc_proj_motstr(j_, i_, a, b, pix, g_);
    residuals[0] = pix[0] - u_;
    residuals[1] = pix[1] - v_;
    if (jacobians && (jacobians[0] || jacobians[1])) {
      double A[12], B[6];
      sba_euc_projac_motstr(j_, i_, a, b, jacobians[0] ? jacobians[0] : A,
                        jacobians[1] ? jacobians[1] : B, g_);
    }
    return std::isfinite(residuals[0]) && std::isfinite(residuals[1]);
  }

 private:
  struct sba_euc_globs *g_;
  int j_, i_;
  double u_, v_;
};

// ---- BAL model ----

using sba_bench::BalResidual;

// The same residual with the analytic Jacobians of models/bal_camera.c:
// sba_bal_project() returns the pixel and d pixel / d a (2x9), d pixel / d X
// (2x3), both row-major as Ceres wants them.
class BalAnalyticCost : public ceres::SizedCostFunction<2, 9, 3> {
 public:
  BalAnalyticCost(double u, double v) : u_(u), v_(v) {}

  bool Evaluate(double const *const *parameters, double *residuals,
                double **jacobians) const override {
    double pix[2], A[18], B[6];
    const bool jac = jacobians != nullptr &&
                     (jacobians[0] != nullptr || jacobians[1] != nullptr);
    double *Aout = A, *Bout = B;
    if (jac) {
      if (jacobians[0]) Aout = jacobians[0];
      if (jacobians[1]) Bout = jacobians[1];
    }
    sba_bal_project(parameters[0], parameters[1], pix, jac ? Aout : nullptr,
                jac ? Bout : nullptr);
    residuals[0] = pix[0] - u_;
    residuals[1] = pix[1] - v_;
    return std::isfinite(residuals[0]) && std::isfinite(residuals[1]);
  }

 private:
  double u_, v_;
};

// --shared-intrinsics: the pose (6), one (f, k1, k2) block for all cameras
// (3), the point (3), as sba_ext.h's shared blocks (issue 14)
struct BalSharedResidual {
  BalSharedResidual(double u, double v) : u_(u), v_(v) {}

  template <typename T>
  bool operator()(const T *pose, const T *K, const T *X, T *r) const {
    T P[3];
    ceres::AngleAxisRotatePoint(pose, X, P);
    P[0] += pose[3];
    P[1] += pose[4];
    P[2] += pose[5];
    const T px = -P[0] / P[2], py = -P[1] / P[2];
    const T r2 = px * px + py * py;
    const T d = T(1.0) + r2 * (K[1] + K[2] * r2);
    r[0] = K[0] * d * px - u_;
    r[1] = K[0] * d * py - v_;
    return true;
  }

  double u_, v_;
};

class BalSharedAnalyticCost : public ceres::SizedCostFunction<2, 6, 3, 3> {
 public:
  BalSharedAnalyticCost(double u, double v) : u_(u), v_(v) {}

  bool Evaluate(double const *const *parameters, double *residuals,
                double **jacobians) const override {
    double a[9], pix[2], A[18], B[6];
    const bool jac = jacobians != nullptr;
    for (int c = 0; c < 6; ++c) a[c] = parameters[0][c];
    for (int c = 0; c < 3; ++c) a[6 + c] = parameters[1][c];
    sba_bal_project(a, parameters[2], pix, jac ? A : nullptr, jac ? B : nullptr);
    residuals[0] = pix[0] - u_;
    residuals[1] = pix[1] - v_;
    if (jac) {
      for (int r = 0; r < 2; ++r) {
        if (jacobians[0])
          for (int c = 0; c < 6; ++c) jacobians[0][r * 6 + c] = A[r * 9 + c];
        if (jacobians[1])
          for (int c = 0; c < 3; ++c) jacobians[1][r * 3 + c] = A[r * 9 + 6 + c];
        if (jacobians[2])
          for (int c = 0; c < 3; ++c) jacobians[2][r * 3 + c] = B[r * 3 + c];
      }
    }
    return std::isfinite(residuals[0]) && std::isfinite(residuals[1]);
  }

 private:
  double u_, v_;
};

// ---- BAL reader ----

struct BalProblem {
  int m = 0, n = 0, nobs = 0;
  std::vector<int> cam, pt;
  std::vector<double> obs;     // 2*nobs
  std::vector<double> params;  // 9*m cameras then 3*n points
};

bool read_bal(const char *path, BalProblem *b) {
  FILE *f = std::fopen(path, "r");
  if (!f) {
    std::fprintf(stderr, "%s: %s: %s\n", progname, path, std::strerror(errno));
    return false;
  }
  bool ok = std::fscanf(f, "%d %d %d", &b->m, &b->n, &b->nobs) == 3 &&
            b->m > 0 && b->n > 0 && b->nobs > 0;
  if (ok) {
    b->cam.resize(b->nobs);
    b->pt.resize(b->nobs);
    b->obs.resize(2 * static_cast<size_t>(b->nobs));
    for (int k = 0; ok && k < b->nobs; ++k) {
      ok = std::fscanf(f, "%d %d %lf %lf", &b->cam[k], &b->pt[k],
                       &b->obs[2 * k], &b->obs[2 * k + 1]) == 4 &&
           b->cam[k] >= 0 && b->cam[k] < b->m && b->pt[k] >= 0 &&
           b->pt[k] < b->n;
    }
  }
  if (ok) {
    const size_t np = 9 * static_cast<size_t>(b->m) + 3 * b->n;
    b->params.resize(np);
    for (size_t k = 0; ok && k < np; ++k)
      ok = std::fscanf(f, "%lf", &b->params[k]) == 1;
  }
  std::fclose(f);
  if (!ok)
    std::fprintf(stderr, "%s: %s: not a BAL problem file\n", progname, path);
  return ok;
}

// ---- options ----

struct Options {
  const char *files[3] = {nullptr, nullptr, nullptr};
  int nfiles = 0;
  const char *bal = nullptr;
  bool shared = false; // --shared-intrinsics
  bool sparse = false; // --sparse: SPARSE_SCHUR
  double ftol = 1e-6, gtol = 1e-10, ptol = 1e-8;
  int itmax = 150;
  int threads = 1;
  bool manifold = false;
  bool lapack = false;
  bool iterative = false;
  bool analytic = false;
  bool verbose = false;
  // --robust KIND:C: 0 none, 1 Huber, 2 Cauchy (eucsbademo's rho, whose sum
  // is twice Ceres' cost; the scale C in pixels)
  int robust = 0;
  double robust_scale = 1.0;
  // --preconditioner for --iterative
  ceres::PreconditionerType preconditioner = ceres::SCHUR_JACOBI;
  const char *trace = nullptr; // --trace FILE
};

void usage(FILE *f) {
  std::fprintf(
      f,
      "Usage: %s [options] CAMS PTS CALIB\n"
      "       %s [options] --bal FILE\n"
      "Solves eucsbademo's problem (sba demo files with fixed intrinsics) or\n"
      "a BAL problem with Ceres Solver: Levenberg-Marquardt, DENSE_SCHUR,\n"
      "automatic differentiation; prints a summary line like eucsbademo's,\n"
      "the time per iteration and the peak memory.\n"
      "\n"
      "Options:\n"
      "      --bal FILE       solve the BAL problem in FILE\n"
      "      --ftol X         function_tolerance (default 1e-6)\n"
      "      --gtol X         gradient_tolerance (default 1e-10)\n"
      "      --ptol X         parameter_tolerance (default 1e-8)\n"
      "      --itmax N        max_num_iterations (default 150)\n"
      "      --threads N      num_threads (default 1)\n"
      "      --manifold       demo files: quaternion blocks on Ceres'\n"
      "                       QuaternionManifold instead of eucsbademo's\n"
      "                       local rotation\n"
      "      --lapack         dense linear algebra by LAPACK (default Eigen)\n"
      "      --iterative      ITERATIVE_SCHUR with SCHUR_JACOBI instead of\n"
      "                       DENSE_SCHUR\n"
      "      --sparse         SPARSE_SCHUR (SuiteSparse) instead of\n"
      "                       DENSE_SCHUR\n"
      "      --shared-intrinsics  BAL: one (f, k1, k2) block for all cameras,\n"
      "                       started at the mean of the file's (as\n"
      "                       eucsbademo --shared-intrinsics)\n"
      "      --analytic       analytic Jacobians (sba_bal_project(), or the demo's\n"
      "                       sba_euc_projac_motstr()) instead\n"
      "                       of automatic differentiation\n"
      "      --robust KIND[:C] robust loss huber or cauchy with scale C in\n"
      "                       pixels (default 1): Ceres' HuberLoss(C) or\n"
      "                       CauchyLoss(C), the rho of eucsbademo --robust\n"
      "      --preconditioner P  with --iterative: schur_jacobi (default),\n"
      "                       cluster_jacobi or cluster_tridiagonal\n"
      "      --trace FILE     write one CSV row per iteration to FILE, the\n"
      "                       columns of eucsbademo --trace that Ceres has\n"
      "                       (cost as eucsbademo's: twice Ceres'; the\n"
      "                       others empty), for demo/plot_trace.py\n"
      "  -v, --verbose        print Ceres' progress and full report\n"
      "  -h, --help           print this help and exit\n",
      progname, progname);
}

[[noreturn]] void bad_usage(const std::string &msg) {
  std::fprintf(stderr, "%s: %s\nTry '%s --help'.\n", progname, msg.c_str(),
               progname);
  std::exit(1);
}

double parse_double(const char *s, const char *opt) {
  char *end;
  errno = 0;
  const double v = std::strtod(s, &end);
  if (errno || end == s || *end != '\0' || !(v >= 0.0))
    bad_usage(std::string(opt) + ": bad value '" + s + "'");
  return v;
}

int parse_int(const char *s, const char *opt) {
  char *end;
  errno = 0;
  const long v = std::strtol(s, &end, 10);
  if (errno || end == s || *end != '\0' || v < 0 || v > 1000000000)
    bad_usage(std::string(opt) + ": bad value '" + s + "'");
  return static_cast<int>(v);
}

// KIND[:C], KIND one of none, huber, cauchy
void parse_robust(const char *val, Options *o) {
  const std::string v = val;
  const size_t colon = v.find(':');
  const std::string kind = v.substr(0, colon);
  if (kind == "none")
    o->robust = 0;
  else if (kind == "huber")
    o->robust = 1;
  else if (kind == "cauchy")
    o->robust = 2;
  else
    bad_usage("--robust: unknown kind '" + kind + "'");
  if (colon != std::string::npos) {
    o->robust_scale = parse_double(v.c_str() + colon + 1, "--robust");
    if (!(o->robust_scale > 0.0)) bad_usage("--robust: the scale must be > 0");
  }
}

void parse_args(int argc, char **argv, Options *o) {
  for (int a = 1; a < argc; ++a) {
    const std::string arg = argv[a];
    if (arg == "-h" || arg == "--help") {
      usage(stdout);
      std::exit(0);
    } else if (arg == "-v" || arg == "--verbose") {
      o->verbose = true;
    } else if (arg == "--manifold") {
      o->manifold = true;
    } else if (arg == "--lapack") {
      o->lapack = true;
    } else if (arg == "--sparse") {
      o->sparse = true;
    } else if (arg == "--iterative") {
      o->iterative = true;
    } else if (arg == "--shared-intrinsics") {
      o->shared = true;
    } else if (arg == "--analytic") {
      o->analytic = true;
    } else if (arg == "--bal" || arg == "--ftol" || arg == "--gtol" ||
               arg == "--ptol" || arg == "--itmax" || arg == "--threads" ||
               arg == "--robust" || arg == "--preconditioner" ||
               arg == "--trace") {
      if (a + 1 >= argc) bad_usage("option '" + arg + "' needs a value");
      const char *val = argv[++a];
      if (arg == "--bal")
        o->bal = val;
      else if (arg == "--trace")
        o->trace = val;
      else if (arg == "--robust")
        parse_robust(val, o);
      else if (arg == "--preconditioner") {
        const std::string v = val;
        if (v == "schur_jacobi")
          o->preconditioner = ceres::SCHUR_JACOBI;
        else if (v == "cluster_jacobi")
          o->preconditioner = ceres::CLUSTER_JACOBI;
        else if (v == "cluster_tridiagonal")
          o->preconditioner = ceres::CLUSTER_TRIDIAGONAL;
        else
          bad_usage("--preconditioner: unknown '" + v + "'");
      }
      else if (arg == "--ftol")
        o->ftol = parse_double(val, "--ftol");
      else if (arg == "--gtol")
        o->gtol = parse_double(val, "--gtol");
      else if (arg == "--ptol")
        o->ptol = parse_double(val, "--ptol");
      else if (arg == "--itmax")
        o->itmax = parse_int(val, "--itmax");
      else
        o->threads = parse_int(val, "--threads");
    } else if (arg.size() > 1 && arg[0] == '-') {
      bad_usage("unknown option '" + arg + "'");
    } else {
      if (o->nfiles == 3) bad_usage("too many file arguments ('" + arg + "')");
      o->files[o->nfiles++] = argv[a];
    }
  }
  if (o->bal ? o->nfiles != 0 : o->nfiles != 3)
    bad_usage(o->bal ? "--bal takes no other file"
                     : "needs CAMS PTS CALIB (or --bal FILE)");
  if (o->analytic && o->manifold)
    bad_usage("--analytic goes without --manifold");
  if (o->threads < 1) o->threads = 1;
}

// ---- problems ----

// The demo's camera records for --analytic (q0 and K of each camera), kept
// for the life of the program.
struct sba_euc_globs g_demo;

// --robust: the loss of every residual block (nullptr: squared error), owned
// by main, not by the problem
ceres::LossFunction *g_loss = nullptr;

// Builds the demo problem into *problem; the parameter storage lives in
// *params and must outlive the problem.  Returns the number of
// observations, or -1.
int build_demo(const Options &o, ceres::Manifold *camera_manifold,
               ceres::Problem *problem, std::vector<double> *params,
               int *m_out, int *n_out, int *cnp_out) {
  char err[512];
  double Kmat[9], K[5];
  sba_eucio_cameras cams;
  sba_eucio_points pts;
  std::memset(&cams, 0, sizeof cams);
  std::memset(&pts, 0, sizeof pts);
  if (sba_eucio_read_calib(o.files[2], Kmat, err, sizeof err) != 0 ||
      sba_eucio_read_cameras(o.files[0], SBA_EUCIO_CAM_FIXED, &cams, err,
                         sizeof err) != 0 ||
      sba_eucio_read_points(o.files[1], cams.m, &pts, err, sizeof err) != 0) {
    std::fprintf(stderr, "%s: %s\n", progname, err);
    sba_eucio_free_cameras(&cams);
    return -1;
  }
  if (pts.covx) {
    std::fprintf(stderr, "%s: %s: measurement covariances are not supported\n",
                 progname, o.files[1]);
    sba_eucio_free_cameras(&cams);
    sba_eucio_free_points(&pts);
    return -1;
  }
  K[0] = Kmat[0];
  K[1] = Kmat[2];
  K[2] = Kmat[5];
  K[3] = Kmat[4] / Kmat[0];
  K[4] = Kmat[1];
  const int m = cams.m, n = pts.n, cnp = o.manifold ? 7 : 6;
  params->assign(static_cast<size_t>(m) * cnp + 3 * static_cast<size_t>(n),
                 0.0);
  double *camp = params->data(), *ptp = camp + static_cast<size_t>(m) * cnp;
  struct sba_euc_globs *globs = nullptr;
  if (o.analytic) {
    if (sba_euc_globs_init(&g_demo, SBA_EUC_FIXED_K, m, n, 0, 0, K) != 0) {
      std::fprintf(stderr, "%s: out of memory\n", progname);
      sba_eucio_free_cameras(&cams);
      sba_eucio_free_points(&pts);
      return -1;
    }
    globs = &g_demo;
  }
  for (int j = 0; j < m; ++j) {
    const double *c = cams.params + 7 * static_cast<size_t>(j);
    double *a = camp + static_cast<size_t>(j) * cnp;
    if (o.analytic) {  // the demo's own start: local rotation 0, q0 unit
      if (sba_euc_cam_from_file(SBA_EUC_FIXED_K, c, a, g_demo.q0 + 4 * j) != 0) {
        std::fprintf(stderr, "%s: camera %d: zero quaternion\n", progname, j);
        sba_eucio_free_cameras(&cams);
        sba_eucio_free_points(&pts);
        return -1;
      }
    } else if (o.manifold) {
      std::memcpy(a, c, 7 * sizeof(double));
    } else {  // local rotation starts at zero; q0 goes into the functors
      std::memcpy(a + 3, c + 4, 3 * sizeof(double));
    }
  }
  std::memcpy(ptp, pts.X, 3 * sizeof(double) * n);

  size_t k = 0;
  for (int i = 0; i < n; ++i) {
    for (int j = 0; j < m; ++j) {
      if (!pts.vmask[static_cast<size_t>(i) * m + j]) continue;
      const double u = pts.x[2 * k], v = pts.x[2 * k + 1];
      ceres::CostFunction *cf;
      if (o.manifold)
        cf = new ceres::AutoDiffCostFunction<DemoQuatResidual, 2, 7, 3>(
            new DemoQuatResidual(K, u, v));
      else if (o.analytic)
        cf = new DemoAnalyticCost(globs, j, i, u, v);
      else
        cf = new ceres::AutoDiffCostFunction<DemoLocalResidual, 2, 6, 3>(
            new DemoLocalResidual(K, cams.params + 7 * static_cast<size_t>(j),
                                  u, v));
      problem->AddResidualBlock(cf, g_loss,
                                camp + static_cast<size_t>(j) * cnp,
                                ptp + 3 * static_cast<size_t>(i));
      ++k;
    }
  }
  if (o.manifold) {
    for (int j = 0; j < m; ++j) {
      double *a = camp + static_cast<size_t>(j) * cnp;
      if (problem->HasParameterBlock(a))
        problem->SetManifold(a, camera_manifold);
    }
  }
  *m_out = m;
  *n_out = n;
  *cnp_out = cnp;
  const int nvis = pts.nvis;
  sba_eucio_free_cameras(&cams);
  sba_eucio_free_points(&pts);
  return static_cast<int>(k) == nvis ? nvis : -1;
}

int build_bal(const Options &o, ceres::Problem *problem,
              std::vector<double> *params, int *m_out, int *n_out,
              int *cnp_out) {
  BalProblem b;
  if (!read_bal(o.bal, &b)) return -1;
  if (o.shared) { // poses, points, then one (f, k1, k2): their mean
    const size_t m = static_cast<size_t>(b.m), n = static_cast<size_t>(b.n);
    params->assign(6 * m + 3 * n + 3, 0.0);
    double *pose = params->data(), *ptp = pose + 6 * m, *K = ptp + 3 * n;
    for (size_t j = 0; j < m; ++j)
      for (int c = 0; c < 9; ++c) {
        const double v = b.params[9 * j + c];
        if (c < 6) pose[6 * j + c] = v;
        else K[c - 6] += v / static_cast<double>(m);
      }
    std::memcpy(ptp, b.params.data() + 9 * m, 3 * n * sizeof(double));
    for (int k = 0; k < b.nobs; ++k) {
      ceres::CostFunction *cf;
      if (o.analytic)
        cf = new BalSharedAnalyticCost(b.obs[2 * k], b.obs[2 * k + 1]);
      else
        cf = new ceres::AutoDiffCostFunction<BalSharedResidual, 2, 6, 3, 3>(
            new BalSharedResidual(b.obs[2 * k], b.obs[2 * k + 1]));
      problem->AddResidualBlock(cf, g_loss,
                                pose + 6 * static_cast<size_t>(b.cam[k]), K,
                                ptp + 3 * static_cast<size_t>(b.pt[k]));
    }
    *m_out = b.m;
    *n_out = b.n;
    *cnp_out = 6;
    return b.nobs;
  }
  params->swap(b.params);
  double *camp = params->data(), *ptp = camp + 9 * static_cast<size_t>(b.m);
  for (int k = 0; k < b.nobs; ++k) {
    ceres::CostFunction *cf;
    if (o.analytic)
      cf = new BalAnalyticCost(b.obs[2 * k], b.obs[2 * k + 1]);
    else
      cf = new ceres::AutoDiffCostFunction<BalResidual, 2, 9, 3>(
          new BalResidual(b.obs[2 * k], b.obs[2 * k + 1]));
    problem->AddResidualBlock(cf, g_loss,
                              camp + 9 * static_cast<size_t>(b.cam[k]),
                              ptp + 3 * static_cast<size_t>(b.pt[k]));
  }
  *m_out = b.m;
  *n_out = b.n;
  *cnp_out = 9;
  return b.nobs;
}

using sba_bench::now_seconds;

// --trace: eucsbademo's CSV columns (docs/formats.md) from Ceres' iteration
// summaries.  Row 0 is the start; cost is eucsbademo's (2 x Ceres' cost);
// sqerror (the plain sum of squares) and mu (Ceres' radius is 1/mu) stay
// empty; seconds are Ceres' cumulative time since Solve() began.
bool write_trace(const char *path, const ceres::Solver::Summary &s, int nobs) {
  FILE *f = std::fopen(path, "w");
  if (!f) {
    std::fprintf(stderr, "%s: --trace %s: %s\n", progname, path,
                 std::strerror(errno));
    return false;
  }
  std::fprintf(f, "iteration,seconds,cost,sqerror,cost_per_measurement,"
                  "grad_inf,dp_norm,mu,accepted,solves,cg_iterations,"
                  "stop_reason\n");
  for (const ceres::IterationSummary &it : s.iterations) {
    // Ceres reports the cost of the last accepted point on a rejected step
    const double cost = 2.0 * it.cost;
    std::fprintf(f, "%d,%.6f,%.17g,,%.17g,%.17g,%.17g,,%d,%d,%d,0\n",
                 it.iteration, it.cumulative_time_in_seconds, cost,
                 cost / nobs, it.gradient_max_norm, it.step_norm,
                 it.iteration == 0 ? 1 : (it.step_is_successful ? 1 : 0),
                 it.iteration == 0 ? 0 : 1, it.linear_solver_iterations);
  }
  const bool ok = std::fclose(f) == 0;
  if (!ok) std::fprintf(stderr, "%s: --trace %s: write error\n", progname, path);
  return ok;
}

}  // namespace

int main(int argc, char **argv) {
  Options o;
  parse_args(argc, argv, &o);

  ceres::Problem::Options popts;
  // One manifold object is shared by all camera blocks of the demo problem:
  // the problem must not delete it once per block.
  popts.manifold_ownership = ceres::DO_NOT_TAKE_OWNERSHIP;
  popts.loss_function_ownership = ceres::DO_NOT_TAKE_OWNERSHIP;
  std::unique_ptr<ceres::LossFunction> loss;
  if (o.robust == 1) loss.reset(new ceres::HuberLoss(o.robust_scale));
  if (o.robust == 2) loss.reset(new ceres::CauchyLoss(o.robust_scale));
  g_loss = loss.get();
  ceres::ProductManifold<ceres::QuaternionManifold, ceres::EuclideanManifold<3>>
      camera_manifold;
  ceres::Problem problem(popts);
  std::vector<double> params;
  int m = 0, n = 0, cnp = 0;
  const int nobs = o.bal ? build_bal(o, &problem, &params, &m, &n, &cnp)
                         : build_demo(o, &camera_manifold, &problem, &params,
                                      &m, &n, &cnp);
  if (nobs <= 0) return 1;

  // Points first: the Schur complement eliminates them.
  auto *ordering = new ceres::ParameterBlockOrdering;
  for (int i = 0; i < n; ++i)
    ordering->AddElementToGroup(
        params.data() + static_cast<size_t>(m) * cnp + 3 * static_cast<size_t>(i),
        0);
  for (int j = 0; j < m; ++j) {
    double *a = params.data() + static_cast<size_t>(j) * cnp;
    if (problem.HasParameterBlock(a)) ordering->AddElementToGroup(a, 1);
  }
  double *shared_K = nullptr; // --shared-intrinsics: eliminated with the cameras
  if (o.bal && o.shared) {
    shared_K = params.data() + static_cast<size_t>(m) * cnp + 3 * static_cast<size_t>(n);
    ordering->AddElementToGroup(shared_K, 1);
  }

  ceres::Solver::Options sopts;
  sopts.minimizer_type = ceres::TRUST_REGION;
  sopts.trust_region_strategy_type = ceres::LEVENBERG_MARQUARDT;
  sopts.linear_solver_type = o.iterative ? ceres::ITERATIVE_SCHUR
                              : o.sparse  ? ceres::SPARSE_SCHUR
                                          : ceres::DENSE_SCHUR;
  if (o.iterative) {
    sopts.preconditioner_type = o.preconditioner;
    // the cameras' visibility clusters for CLUSTER_*: Ceres' default
    sopts.visibility_clustering_type = ceres::CANONICAL_VIEWS;
  }
  sopts.dense_linear_algebra_library_type =
      o.lapack ? ceres::LAPACK : ceres::EIGEN;
  sopts.linear_solver_ordering.reset(ordering);
  sopts.num_threads = o.threads;
  sopts.function_tolerance = o.ftol;
  sopts.gradient_tolerance = o.gtol;
  sopts.parameter_tolerance = o.ptol;
  sopts.max_num_iterations = o.itmax;
  sopts.minimizer_progress_to_stdout = o.verbose;
  sopts.logging_type = o.verbose ? ceres::PER_MINIMIZER_ITERATION : ceres::SILENT;

  // the optimizer's unknowns (tangent sizes), as eucsbademo counts them
  std::vector<double *> blocks;
  problem.GetParameterBlocks(&blocks);
  int nvars = 0;
  for (double *b : blocks) nvars += problem.ParameterBlockTangentSize(b);
  std::printf("Ceres using %d 3D pts, %d frames and %d image projections, %d "
              "variables\n",
              n, m, nobs, nvars);
  std::string solver_name =
      o.sparse ? "SPARSE_SCHUR"
               : (o.lapack ? "DENSE_SCHUR (LAPACK)" : "DENSE_SCHUR (Eigen)");
  if (o.iterative)
    solver_name = std::string("ITERATIVE_SCHUR (") +
                  ceres::PreconditionerTypeToString(o.preconditioner) + ")";
  if (o.robust)
    solver_name += std::string(o.robust == 1 ? ", HuberLoss(" : ", CauchyLoss(") +
                   std::to_string(o.robust_scale) + ")";
  std::printf("Ceres Solver %s, %s, Levenberg-Marquardt, %s, "
              "%d thread%s, %s, function_tolerance %g, "
              "gradient_tolerance %g, parameter_tolerance %g\n",
              CERES_VERSION_STRING,
              o.bal ? "BAL problem"
                    : (o.manifold ? "fixed intrinsics, quaternion manifold"
                                  : "fixed intrinsics, local rotation"),
              solver_name.c_str(),
              o.threads, o.threads == 1 ? "" : "s",
              o.analytic ? "analytic Jacobians" : "autodiff", o.ftol, o.gtol,
              o.ptol);
  std::fflush(stdout);

  ceres::Solver::Summary summary;
  const double t0 = now_seconds();
  ceres::Solve(sopts, &problem, &summary);
  const double t1 = now_seconds();
  if (o.verbose) std::printf("%s\n", summary.FullReport().c_str());
  if (o.trace && !write_trace(o.trace, summary, nobs)) return 1;

  if (summary.termination_type == ceres::FAILURE) {
    std::fprintf(stderr, "%s: Ceres failed: %s\n", progname,
                 summary.message.c_str());
    return 1;
  }
  const int iters =
      summary.num_successful_steps + summary.num_unsuccessful_steps;
  std::printf("Ceres returned %d in %d iter, reason %s, error %g [initial %g], "
              "%d/%d func/fjac evals, %d lin. systems\n",
              summary.termination_type == ceres::CONVERGENCE ? 0 : 1, iters,
              ceres::TerminationTypeToString(summary.termination_type),
              2.0 * summary.final_cost / nobs,
              2.0 * summary.initial_cost / nobs,
              summary.num_residual_evaluations,
              summary.num_jacobian_evaluations, summary.num_linear_solves);
  std::printf("Elapsed time: %.2f seconds, %.2f msecs (Ceres: %.3f s, of "
              "which linear solver %.3f s, Jacobians %.3f s, residuals "
              "%.3f s)\n",
              t1 - t0, (t1 - t0) * 1000.0, summary.total_time_in_seconds,
              summary.linear_solver_time_in_seconds,
              summary.jacobian_evaluation_time_in_seconds,
              summary.residual_evaluation_time_in_seconds);
  // Iteration 0 of summary.iterations is the evaluation at the start
  // (Ceres counts it among the successful steps); the others are the
  // steps, successful or not, one linear solve each.
  double step_time = 0.0;
  long cg = 0;
  const int steps = static_cast<int>(summary.iterations.size()) - 1;
  for (int k = 1; k <= steps; ++k) {
    step_time += summary.iterations[k].iteration_time_in_seconds;
    cg += summary.iterations[k].linear_solver_iterations;
  }
  struct rusage ru;
  std::memset(&ru, 0, sizeof ru);
  getrusage(RUSAGE_SELF, &ru);
  const int nls = summary.num_linear_solves;
  std::printf("Per iteration: %.4f s (elapsed / %d iter), %.4f s (elapsed / "
              "%d lin. systems), %.4f s (Ceres' times of the %d steps), "
              "%.1f CG iterations per step\n",
              iters > 0 ? (t1 - t0) / iters : 0.0, iters,
              nls > 0 ? (t1 - t0) / nls : 0.0, nls,
              steps > 0 ? step_time / steps : 0.0, steps,
              steps > 0 ? static_cast<double>(cg) / steps : 0.0);
  if (shared_K)
    std::printf("Shared intrinsics 0 (%d cameras): f %.10g k1 %.10g k2 %.10g\n",
                m, shared_K[0], shared_K[1], shared_K[2]);
  std::printf("Peak memory: %ld kB (max RSS)\n", ru.ru_maxrss);
  return 0;
}
