"""Tests of the Python package sba (docs/python.md).

The optimum is checked against eucsbademo --bal (a separate program of
the same library, fed the same file and options): the refined file it
writes must equal the arrays adjust() returns bit for bit (the BAL
writer prints each number with the digits that read back exactly).  The
custom-model path is checked against the C models (a numpy
re-implementation of the BAL camera with finite differences reaches the
same optimum) and against a noise-free toy problem.

Environment (set by ctest): SBA_EUCSBADEMO, SBA_GEN_CITY (programs of the
build), SBA_SHARED_DATA (Ladybug under bal/, optional).
"""
import os
import signal
import subprocess
import threading
import time

import numpy as np
import pytest

import sba

DEMO = os.environ.get("SBA_EUCSBADEMO")
GEN_CITY = os.environ.get("SBA_GEN_CITY")
LADYBUG = os.path.join(os.environ.get("SBA_SHARED_DATA", ""), "bal",
                       "problem-49-7776-pre.txt")

needs_demo = pytest.mark.skipif(not DEMO, reason="no eucsbademo")
needs_ladybug = pytest.mark.skipif(not os.path.exists(LADYBUG),
                                   reason="no Ladybug in SBA_SHARED_DATA")


@pytest.fixture(scope="module")
def city(tmp_path_factory):
    """A small synthetic city without outliers (gen_city)."""
    if not GEN_CITY:
        pytest.skip("no gen_city")
    path = str(tmp_path_factory.mktemp("city") / "city.txt")
    subprocess.run([GEN_CITY, "12", "400", "--seed", "7", "--outliers", "0",
                    "--out", path], check=True, capture_output=True)
    return path


def demo_bal(path, tmp_path, *args):
    """eucsbademo --bal path args: (iterations, stop reason, refined
    arrays)."""
    out = str(tmp_path / "demo-out.txt")
    run = subprocess.run([DEMO, "--bal", path, "--out-bal", out] + list(args),
                         check=True, capture_output=True, text=True)
    line = [l for l in run.stdout.splitlines() if "SBA returned" in l][0]
    iters = int(line.split(" in ")[1].split()[0])
    reason = int(line.split("reason ")[1].split(",")[0])
    return iters, reason, sba.read_bal(out)


def same_as_demo(path, tmp_path, demo_args, **kw):
    cams, pts, ci, pi, obs = sba.read_bal(path)
    c2, p2, res = sba.adjust(cams, pts, ci, pi, obs, model="bal", **kw)
    iters, reason, (dc, dp, dci, dpi, dobs) = demo_bal(path, tmp_path,
                                                       *demo_args)
    assert res.iterations == iters and res.stop_reason == reason
    assert np.array_equal(c2, dc), "cameras differ from eucsbademo's"
    assert np.array_equal(p2, dp), "points differ from eucsbademo's"
    # the file's observations are written back as read
    assert np.array_equal(dci, ci) and np.array_equal(dobs, obs)
    return res


# ---- the same optimum as eucsbademo --bal, bit for bit ----

@needs_demo
def test_city_same_as_demo(city, tmp_path):
    res = same_as_demo(city, tmp_path, [])
    assert res.final_error < res.initial_error


@needs_demo
@needs_ladybug
def test_ladybug_same_as_demo(tmp_path):
    res = same_as_demo(LADYBUG, tmp_path, [])
    # the final error of the demo's ctest eucsbademo_bal_ladybug
    assert abs(res.final_error / res.measurements - 0.8381) < 1e-3
    assert res.measurements == 31843 and res.cameras == 49


@needs_demo
@needs_ladybug
def test_ladybug_same_as_demo_with_options(tmp_path):
    same_as_demo(LADYBUG, tmp_path,
                 ["--robust", "huber:2", "--solver", "sparse",
                  "--fix-cameras", "3", "--damping", "additive",
                  "--opts", "1e-3", "--itmax", "40"],
                 robust=("huber", 2.0), solver="sparse",
                 fixed_cameras=[0, 1, 2], damping="additive", tau=1e-3,
                 itmax=40)


def test_inputs_unchanged_and_result(city):
    cams, pts, ci, pi, obs = sba.read_bal(city)
    copies = [a.copy() for a in (cams, pts, ci, pi, obs)]
    c2, p2, res = sba.adjust(cams, pts, ci, pi, obs)
    for a, b in zip((cams, pts, ci, pi, obs), copies):
        assert np.array_equal(a, b)
    assert res.measurements == len(obs) and res.cameras == len(cams)
    assert res.info[5] == res.iterations and res.info[1] == res.final_error
    assert "final" in str(res) and res.solver in sba.SOLVERS
    # the observations' order does not matter: shuffled, the same optimum
    perm = np.random.default_rng(1).permutation(len(obs))
    c3, p3, res3 = sba.adjust(cams, pts, ci[perm], pi[perm],
                              np.ascontiguousarray(obs[perm]))
    assert np.array_equal(c2, c3) and np.array_equal(p2, p3)


def test_threads_identical(city):
    data = sba.read_bal(city)
    runs = [sba.adjust(*data, threads=t, solver=s)
            for s in ("dense", "pcg") for t in (1, 2)]
    for a, b in ((runs[0], runs[1]), (runs[2], runs[3])):
        assert np.array_equal(a[0], b[0]) and np.array_equal(a[1], b[1])
        assert a[2].iterations == b[2].iterations


@needs_ladybug
def test_ladybug_threads_identical():
    data = sba.read_bal(LADYBUG)
    a = sba.adjust(*data, threads=1)
    b = sba.adjust(*data, threads=2)
    assert np.array_equal(a[0], b[0]) and np.array_equal(a[1], b[1])


def test_fixed_cameras_stay(city):
    cams, pts, ci, pi, obs = sba.read_bal(city)
    mask = np.zeros(len(cams), dtype=bool)
    mask[[0, 5]] = True
    c2, _, _ = sba.adjust(cams, pts, ci, pi, obs, fixed_cameras=mask)
    assert np.array_equal(c2[mask], cams[mask])
    assert not np.array_equal(c2[~mask], cams[~mask])


# ---- bad arrays raise, saying what is wrong ----

def test_bad_arrays(city):
    cams, pts, ci, pi, obs = sba.read_bal(city)

    def raises(exc, match, *args, **kw):
        a = [cams, pts, ci, pi, obs]
        for k, v in enumerate(args):
            if v is not None:
                a[k] = v
        with pytest.raises(exc, match=match):
            sba.adjust(*a, **kw)

    raises(TypeError, "cameras: expected a numpy array", cams.tolist())
    raises(TypeError, "cameras: dtype float32", cams.astype(np.float32))
    raises(ValueError, r"cameras: shape\[1\] is 8, expected 9", cams[:, :8].copy())
    raises(ValueError, "points: 1 dimensions", None, pts.ravel())
    raises(ValueError, "cameras: not C-contiguous", np.asfortranarray(cams))
    bad = obs.copy()
    bad[3, 1] = np.nan
    raises(ValueError, "observations: entry 7 .* is nan", None, None, None,
           None, bad)
    raises(TypeError, "cam_index: dtype float64", None, None,
           ci.astype(np.float64))
    raises(ValueError, r"point_index: shape\[0\]", None, None, None, pi[:-1])
    big = ci.copy()
    big[10] = len(cams)
    raises(ValueError, "camera 12 out of range", None, None, big)
    dup_c, dup_p = ci.copy(), pi.copy()
    dup_c[1], dup_p[1] = dup_c[0], dup_p[0]
    raises(ValueError, "twice", None, None, dup_c, dup_p)
    raises(ValueError, "model: 'pinhole'", model="pinhole")
    raises(ValueError, "solver: 'qr'", solver="qr")
    raises(ValueError, "fixed_cameras: index 99", fixed_cameras=[99])
    raises(TypeError, "unknown option 'tolerance'", tolerance=1e-3)
    raises(ValueError, "tau", tau=-1.0)   # refused by sba_ext_levmar


@needs_demo
def test_write_bal_as_eucsbademo(city, tmp_path):
    """The adjusted problem written by write_bal is eucsbademo --bal
    --out-bal's file, byte for byte, and reads back as written."""
    cams, pts, ci, pi, obs = sba.read_bal(city)
    c2, p2, _ = sba.adjust(cams, pts, ci, pi, obs)
    out = tmp_path / "py-out.txt"
    sba.write_bal(str(out), c2, p2, ci, pi, obs)
    demo_bal(city, tmp_path)
    assert out.read_bytes() == (tmp_path / "demo-out.txt").read_bytes()
    back = sba.read_bal(str(out))
    for a, b in zip(back, (c2, p2, ci, pi, obs)):
        assert np.array_equal(a, b)
    with pytest.raises(OSError, match="cannot open"):
        sba.write_bal(str(tmp_path / "no" / "such.txt"), c2, p2, ci, pi, obs)
    with pytest.raises(ValueError, match="cameras: shape"):
        sba.write_bal(str(out), c2[:, :7].copy(), p2, ci, pi, obs)


def test_read_bal_bad_file(tmp_path):
    p = tmp_path / "bad.txt"
    p.write_text("1 1 1\n0 0 1.0 x\n")
    with pytest.raises(ValueError, match="bad.txt:2"):
        sba.read_bal(str(p))
    with pytest.raises(ValueError, match="nosuch"):
        sba.read_bal(str(tmp_path / "nosuch.txt"))


# ---- callbacks: stop, exceptions, Ctrl-C ----

def test_callback_sees_iterations_and_stops(city):
    seen = []

    def cb(it):
        seen.append(it)
        return it.iteration == 3

    _, _, res = sba.adjust(*sba.read_bal(city), callback=cb)
    assert [it.iteration for it in seen] == [0, 1, 2, 3]
    assert res.stop_reason == 8 and res.iterations == 3
    assert seen[0].error == res.initial_error
    assert seen[-1].error == res.final_error


def test_callback_exception_propagates(city):
    def cb(it):
        if it.iteration == 2:
            raise RuntimeError("stop here")

    with pytest.raises(RuntimeError, match="stop here"):
        sba.adjust(*sba.read_bal(city), callback=cb)


def test_ctrl_c_stops(tmp_path):
    """SIGINT while the library runs without the GIL and without a
    callback: KeyboardInterrupt at the next iteration, since the
    package's own iteration callback checks for signals with the GIL.
    The city has outliers: 150 iterations, about half a second."""
    if not GEN_CITY:
        pytest.skip("no gen_city")
    path = str(tmp_path / "city.txt")
    subprocess.run([GEN_CITY, "30", "3000", "--seed", "3", "--out", path],
                   check=True, capture_output=True)
    data = sba.read_bal(path)
    timer = threading.Timer(0.05, os.kill, (os.getpid(), signal.SIGINT))
    t0 = time.monotonic()
    timer.start()
    try:
        with pytest.raises(KeyboardInterrupt):
            sba.adjust(*data, itmax=100000, eps4=0.0)
    finally:
        timer.cancel()
    assert time.monotonic() - t0 < 30
    # the package still works afterwards
    _, _, res = sba.adjust(*data, itmax=2)
    assert res.iterations == 2


# ---- the slow path: a model in Python ----

def rodrigues(w, X):
    th = np.linalg.norm(w, axis=1, keepdims=True)
    k = w / np.where(th > 0, th, 1)
    c, s = np.cos(th), np.sin(th)
    return (X * c + np.cross(k, X) * s
            + k * np.sum(k * X, axis=1, keepdims=True) * (1 - c))


def bal_project(cams, pts, ci, pi):
    c, X = cams[ci], pts[pi]
    P = rodrigues(c[:, 0:3], X) + c[:, 3:6]
    p = -P[:, :2] / P[:, 2:3]
    r2 = np.sum(p * p, axis=1, keepdims=True)
    return c[:, 6:7] * (1 + c[:, 7:8] * r2 + c[:, 8:9] * r2 * r2) * p


def test_custom_bal_model_same_optimum(city):
    cams, pts, ci, pi, obs = sba.read_bal(city)
    # the C model's defaults for BAL, finite differences in Python
    kw = dict(damping="marquardt", tau=1e-4, eps4=5e-7, itmax=150)
    c1, p1, r1 = sba.adjust(cams, pts, ci, pi, obs, **kw)
    c2, p2, r2 = sba.adjust_custom(cams, pts, ci, pi, obs, bal_project, **kw)
    assert r2.measurements == len(obs)
    assert abs(r2.final_error - r1.final_error) <= 1e-6 * r1.final_error
    assert r2.final_error < 0.01 * r2.initial_error


def test_custom_toy_model_with_jacobian():
    """Cameras that only translate, noise-free: the truth is found."""
    rng = np.random.default_rng(3)
    m, n = 4, 12
    t = np.array([[0.5 * j, 0.1 * j, 0.0] for j in range(m)])
    X = np.column_stack([np.cos(np.arange(n)), np.sin(2.0 * np.arange(n)),
                         5.0 + np.arange(n) % 3])
    ci, pi = np.meshgrid(np.arange(m), np.arange(n))
    ci, pi = ci.ravel(), pi.ravel()

    def project(cams, pts, ci, pi):
        P = pts[pi] + cams[ci]
        return P[:, :2] / P[:, 2:3]

    def jacobian(cams, pts, ci, pi):
        P = pts[pi] + cams[ci]
        z = P[:, 2]
        A = np.zeros((len(ci), 2, 3))
        A[:, 0, 0] = A[:, 1, 1] = 1 / z
        A[:, 0, 2] = -P[:, 0] / z**2
        A[:, 1, 2] = -P[:, 1] / z**2
        return A, A.copy()

    obs = project(t, X, ci, pi)
    t0 = t + 0.05 * rng.standard_normal(t.shape)
    X0 = X + 0.05 * rng.standard_normal(X.shape)
    t0[0], X0[0] = t[0], X[0]
    _, _, res = sba.adjust_custom(t0, X0, ci, pi, obs, project, jacobian,
                                  fixed_cameras=[0], fixed_points=[0])
    assert res.final_error < 1e-16 and res.initial_error > 1e-4


def test_custom_exception_propagates(city):
    cams, pts, ci, pi, obs = sba.read_bal(city)
    calls = []

    def project(*a):
        calls.append(1)
        if len(calls) == 5:
            raise ZeroDivisionError("in the model")
        return bal_project(*a)

    with pytest.raises(ZeroDivisionError, match="in the model"):
        sba.adjust_custom(cams, pts, ci, pi, obs, project)
    assert len(calls) == 5  # stopped at once

    with pytest.raises(ValueError, match="project returned"):
        sba.adjust_custom(cams, pts, ci, pi, obs,
                          lambda *a: np.zeros((3, 2)))


# ---- the quaternion cameras (euc_* models) ----

def quat_scene(model, seed=5, m=6, n=60):
    """Noise-free observations of n points by m cameras of the model."""
    rng = np.random.default_rng(seed)
    K = np.array([800.0, 320.0, 240.0, 1.0, 0.0])
    q = np.column_stack([np.ones(m), 0.05 * rng.standard_normal((m, 3))])
    q /= np.linalg.norm(q, axis=1, keepdims=True)
    t = np.column_stack([0.3 * np.arange(m), 0.1 * rng.standard_normal(m),
                         np.zeros(m)])
    X = rng.uniform([-1, -1, 4], [1, 1, 6], (n, 3))
    ci, pi = [a.ravel() for a in np.meshgrid(np.arange(m), np.arange(n))]
    w, v = q[ci, :1], q[ci, 1:]
    Y = X[pi]
    RX = (Y + 2 * w * np.cross(v, Y) + 2 * np.cross(v, np.cross(v, Y)))
    Xc = RX + t[ci]
    x, y = Xc[:, 0] / Xc[:, 2], Xc[:, 1] / Xc[:, 2]
    obs = np.column_stack([K[0] * x + K[4] * y + K[1], K[0] * K[3] * y + K[2]])
    if model == "euc_fixed_k":
        cams = np.column_stack([q, t])
    else:
        cams = np.column_stack([np.tile(K, (m, 1)), q, t])
    return cams, X, ci, pi, obs, K


@pytest.mark.parametrize("model", ["euc_fixed_k", "euc_var_k"])
def test_quaternion_cameras_recover_truth(model):
    cams, X, ci, pi, obs, K = quat_scene(model)
    rng = np.random.default_rng(9)
    X0 = X + 0.01 * rng.standard_normal(X.shape)
    c0 = cams.copy()
    c0[1:, -3:] += 0.01 * rng.standard_normal((len(cams) - 1, 3))
    kw = dict(model=model, K=K if model == "euc_fixed_k" else None,
              fixed_cameras=[0], solver="dense", eps4=0.0)
    c2, p2, res = sba.adjust(c0, X0, ci, pi, obs, **kw)
    assert res.initial_error > 1.0 and res.final_error < 1e-12
    # motion only: the points stay; structure only: the cameras stay
    c3, p3, _ = sba.adjust(c0, X0, ci, pi, obs, mode="mot", **kw)
    assert np.array_equal(p3, X0) and not np.array_equal(c3, c0)
    c4, p4, _ = sba.adjust(c0, X0, ci, pi, obs, mode="str", **kw)
    assert not np.array_equal(p4, X0)
    assert np.allclose(c4, c0, rtol=0, atol=1e-15)  # as given, q unit


def test_bal_cameras_motion_and_structure_only():
    cams, X, ci, pi, obs, K = quat_scene("euc_fixed_k")
    with pytest.raises(ValueError, match="BAL cameras take"):
        sba.adjust(np.ones((len(cams), 9)), X, ci, pi, obs, model="bal",
                   mode="mot")
    with pytest.raises(ValueError, match="euc_fixed_k needs K"):
        sba.adjust(cams, X, ci, pi, obs, model="euc_fixed_k")
