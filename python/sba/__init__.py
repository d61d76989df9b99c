"""sba: sparse bundle adjustment on numpy arrays (docs/python.md).

The fast path, ``adjust``, runs libsba_models' one-call adjustment
(``sba_model_adjust``: the camera models and analytic Jacobians in C, the
extended driver ``sba_ext_levmar`` of libsba) without the GIL.  The slow
path, ``adjust_custom``, takes a camera model written in Python: the
library calls it back for every evaluation.

    cams, pts, ci, pi, obs = sba.read_bal("problem-49-7776-pre.txt")
    cams, pts, res = sba.adjust(cams, pts, ci, pi, obs, model="bal")
    print(res.final_error / res.measurements)
"""

import numpy as np

from . import _sba

__all__ = ["read_bal", "write_bal", "adjust", "adjust_custom", "Result", "Iteration",
           "MODELS", "SOLVERS", "__version__"]

__version__ = _sba.SBA_VERSION.split()[0]

# the models of libsba_models: name -> (enum sba_model, numbers a camera)
MODELS = {"bal": (0, 9), "euc_fixed_k": (1, 7), "euc_var_k": (2, 12),
          "euc_var_kd": (3, 17)}
_MODES = {"motstr": 0, "mot": 1, "str": 2}
SOLVERS = {"auto": 0, "dense": 1, "sparse": 2, "pcg": 3, "cholmod": 4}
_SOLVER_NAMES = {v: k for k, v in SOLVERS.items()}
_ROBUST = {"none": 0, "huber": 1, "cauchy": 2}
_DAMPING = {"additive": 0, "marquardt": 1}


class Iteration:
    """What the callback sees after each iteration (and at the start,
    iteration 0): the fields of struct sba_iteration (sba_ext.h)."""

    __slots__ = ("iteration", "error", "mu", "dp_norm2", "accepted",
                 "sqerror", "grad_inf", "elapsed", "solves",
                 "cg_iterations", "stop_reason")

    def __init__(self, d):
        for k in self.__slots__:
            setattr(self, k, d[k])

    def __repr__(self):
        return "Iteration(%s)" % ", ".join(
            "%s=%r" % (k, getattr(self, k)) for k in self.__slots__)


class Result:
    """The report of an adjustment: the fields of struct sba_result
    (sba_ext.h), the stop reason in words (stop_text), the solver's name
    (solver) and the full text report (report, also str(result))."""

    def __init__(self, d):
        self.__dict__.update(d)
        self.info = np.array(d["info"])
        self.solver = _SOLVER_NAMES.get(d["linear_solver"], "?")

    def __str__(self):
        return self.report

    def __repr__(self):
        return ("Result(iterations=%d, initial_error=%r, final_error=%r, "
                "stop_reason=%d %r)" % (self.iterations, self.initial_error,
                                        self.final_error, self.stop_reason,
                                        self.stop_text))


def read_bal(path):
    """Reads a "Bundle Adjustment in the Large" file.  Returns (cameras
    (m, 9), points (n, 3), cam_index (nobs,), point_index (nobs,),
    observations (nobs, 2)), the observations in the file's order.  A bad
    file raises ValueError naming the line and what is wrong."""
    return _sba.read_bal(path)


def write_bal(path, cameras, points, cam_index, point_index, observations):
    """Writes a BAL file: the observations in the order given, every
    number with the digits that read back exactly (read_bal gives the same
    arrays).  Arrays as adjust takes them for model "bal"; a file that
    cannot be written raises OSError."""
    _sba.write_bal(path, cameras, points, cam_index, point_index,
                   observations)


def _flags(fixed, count, name):
    """None, a boolean mask of count entries, or indices -> uint8 mask."""
    if fixed is None:
        return None
    a = np.asarray(fixed)
    if a.dtype == np.bool_:
        if a.shape != (count,):
            raise ValueError("%s: a boolean mask of shape %r, expected (%d,)"
                             % (name, a.shape, count))
        return np.ascontiguousarray(a, dtype=np.uint8)
    if a.size and not np.issubdtype(a.dtype, np.integer):
        raise TypeError("%s: indices (integers) or a boolean mask, got dtype "
                        "%s" % (name, a.dtype))
    a = a.ravel()
    bad = (a < 0) | (a >= count)
    if bad.any():
        raise ValueError("%s: index %d out of range 0..%d"
                         % (name, a[bad][0], count - 1))
    mask = np.zeros(count, dtype=np.uint8)
    mask[a] = 1
    return mask


def _options(robust, solver, damping, threads, options):
    o = dict(options or {})
    if robust is not None:
        kind, scale = (robust, 1.0) if isinstance(robust, str) else robust
        if kind not in _ROBUST:
            raise ValueError("robust: %r is none of %s" % (kind,
                                                           ", ".join(_ROBUST)))
        o["robust"] = _ROBUST[kind]
        o["robust_scale"] = float(scale)
    if solver not in SOLVERS:
        raise ValueError("solver: %r is none of %s" % (solver,
                                                       ", ".join(SOLVERS)))
    o["linear_solver"] = SOLVERS[solver]
    if damping is not None:
        if damping not in _DAMPING:
            raise ValueError("damping: %r is none of %s"
                             % (damping, ", ".join(_DAMPING)))
        o["damping"] = _DAMPING[damping]
    if threads is not None:
        o["nthreads"] = int(threads)
    return o


def _wrap_callback(callback):
    if callback is None:
        return None
    if not callable(callback):
        raise TypeError("callback: not callable")
    return lambda d: callback(Iteration(d))


def adjust(cameras, points, cam_index, point_index, observations,
           model="bal", robust=None, solver="auto", fixed_cameras=None,
           fixed_points=None, callback=None, *, damping=None, threads=None,
           covariances=None, K=None, nccalib=2, ncdist=3, mode="motstr",
           numeric=False, **options):
    """Adjusts cameras and points to the observations; the C fast path.

    cameras: float64 (m, c), c = 9 for model "bal" (angle-axis, t, f, k1,
      k2), 7 for "euc_fixed_k" (quaternion qw qx qy qz, t; K given), 12
      for "euc_var_k" (fu u0 v0 ar s, quaternion, t), 17 for "euc_var_kd"
      (also kc0..kc4).  points: float64 (n, 3).
    cam_index, point_index: integer (nobs,), observation k is point
      point_index[k] seen by camera cam_index[k], in any order, each pair
      once.  observations: float64 (nobs, 2), pixels.
    robust: None, "huber", "cauchy", or (kind, scale in pixels).
    solver: "auto", "dense", "sparse", "cholmod" or "pcg".
    fixed_cameras, fixed_points: indices or boolean masks held fixed.
    callback(Iteration): after each iteration; a true return stops the
      adjustment (stop_reason 8), an exception stops it and is raised.
    damping: None (the model's default), "additive" or "marquardt";
    threads: None (automatic) or a count; covariances: None or float64
      (nobs, 2, 2); K: (fu, u0, v0, ar, s) for "euc_fixed_k"; nccalib,
      ncdist: intrinsics held fixed (the last ones); mode: "motstr",
      "mot" (cameras only) or "str" (points only); numeric: finite-
      difference Jacobians.  Further keywords set fields of struct
      sba_options by name (tau, eps1 .. eps4, itmax, verbose, pcg_eta,
      pcg_maxit, stall_tol, stall_window, backtrack).
    The defaults are sba_model_options_default's: for "bal" those of
    eucsbademo --bal.  Returns (cameras, points, Result), new arrays; the
    inputs are not changed.  Ctrl-C stops at the next iteration and raises
    KeyboardInterrupt."""
    if model not in MODELS:
        raise ValueError("model: %r is none of %s" % (model,
                                                      ", ".join(MODELS)))
    if mode not in _MODES:
        raise ValueError("mode: %r is none of %s" % (mode, ", ".join(_MODES)))
    m = getattr(cameras, "shape", (0,))[0]
    n = getattr(points, "shape", (0,))[0]
    opts = _options(robust, solver, damping, threads, options)
    if K is not None:
        K = np.ascontiguousarray(K, dtype=np.float64)
    cams, pts, res = _sba._adjust(
        MODELS[model][0], cameras, points, cam_index, point_index,
        observations, covariances=covariances, K=K, nccalib=nccalib,
        ncdist=ncdist, mode=_MODES[mode], numeric=bool(numeric),
        fixed_cameras=_flags(fixed_cameras, m, "fixed_cameras"),
        fixed_points=_flags(fixed_points, n, "fixed_points"),
        options=opts, callback=_wrap_callback(callback))
    return cams, pts, Result(res)


def adjust_custom(cameras, points, cam_index, point_index, observations,
                  project, jacobian=None, robust=None, solver="auto",
                  fixed_cameras=None, fixed_points=None, callback=None, *,
                  damping=None, threads=None, covariances=None, **options):
    """The slow path: a camera model in Python, called back by the library.

    cameras (m, cnp), points (n, pnp), observations (nobs, mnp): float64,
    any sizes.  project(cameras, points, cam_index, point_index) returns
    the predicted observations, (nobs, mnp), for the observations in the
    order the library keeps them (point-major, cameras increasing: the
    index arrays it is given say which); jacobian(same arguments) returns
    (A, B), the derivatives of each prediction with respect to its camera,
    (nobs, mnp, cnp), and its point, (nobs, mnp, pnp); None: finite
    differences (2 (cnp + pnp) calls of project per Jacobian).  Every call
    takes the GIL and copies the parameters: use it for models that are not
    in MODELS, or to try one.  Other arguments as adjust's; the defaults
    are sba_options_default's (sba_ext.h).  An exception in project or
    jacobian stops the adjustment and is raised."""
    m = getattr(cameras, "shape", (0,))[0]
    n = getattr(points, "shape", (0,))[0]
    opts = _options(robust, solver, damping, threads, options)
    cams, pts, res = _sba._adjust_custom(
        cameras, points, cam_index, point_index, observations, project,
        jacobian, covariances=covariances,
        fixed_cameras=_flags(fixed_cameras, m, "fixed_cameras"),
        fixed_points=_flags(fixed_points, n, "fixed_points"),
        options=opts, callback=_wrap_callback(callback))
    return cams, pts, Result(res)
