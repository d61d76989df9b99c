/*
 * _sba.c: the C extension of the Python package sba (docs/python.md), on
 * numpy's C API: the BAL reader and writer, the one-call adjustment of libsba_models
 * (sba_model_adjust) and the generic driver sba_ext_levmar with a model
 * of Python functions.  The wrapper of __init__.py translates names to
 * the library's constants; here every array is checked (type, dtype,
 * shape, contiguity, finite values) and copied, the adjustment runs
 * without the GIL, and a Python exception raised in a callback, or a
 * signal (Ctrl-C) seen at an iteration, stops it and is raised again.
 *
 * Copyright (c) 2026 The sba developers.  BSD-2-Clause, see LICENSE.
 */
#define PY_SSIZE_T_CLEAN
#include <Python.h>
#define NPY_NO_DEPRECATED_API NPY_1_7_API_VERSION
#include <numpy/arrayobject.h>

#include <math.h>
#include <string.h>

#include "sba_models.h"

/* ---- array checks ---- */

/* o must be an ndarray of dtype float64 (integer, with is_int), C-
   contiguous, of ndim dimensions with shape dims (-1: any), finite.
   Returns o (borrowed), or NULL with TypeError or ValueError naming
   what is wrong. */
static PyArrayObject *check_array(PyObject *o, const char *name, int ndim,
                                  const npy_intp *dims, int is_int)
{
  PyArrayObject *a;
  int d;
  if (!PyArray_Check(o)) {
    PyErr_Format(PyExc_TypeError, "%s: expected a numpy array, got %s", name,
                 Py_TYPE(o)->tp_name);
    return NULL;
  }
  a = (PyArrayObject *)o;
  if (is_int ? !PyArray_ISINTEGER(a) : PyArray_TYPE(a) != NPY_DOUBLE) {
    PyObject *dt = PyObject_Str((PyObject *)PyArray_DESCR(a));
    PyErr_Format(PyExc_TypeError, "%s: dtype %s, expected %s", name,
                 dt ? PyUnicode_AsUTF8(dt) : "?",
                 is_int ? "an integer type" : "float64");
    Py_XDECREF(dt);
    return NULL;
  }
  if (PyArray_NDIM(a) != ndim) {
    PyErr_Format(PyExc_ValueError, "%s: %d dimensions, expected %d", name,
                 PyArray_NDIM(a), ndim);
    return NULL;
  }
  for (d = 0; d < ndim; ++d)
    if (dims[d] >= 0 && PyArray_DIM(a, d) != dims[d]) {
      PyErr_Format(PyExc_ValueError,
                   "%s: shape[%d] is %zd, expected %zd", name, d,
                   (Py_ssize_t)PyArray_DIM(a, d), (Py_ssize_t)dims[d]);
      return NULL;
    }
  if (!PyArray_IS_C_CONTIGUOUS(a)) {
    PyErr_Format(PyExc_ValueError,
                 "%s: not C-contiguous (np.ascontiguousarray makes a copy "
                 "that is)", name);
    return NULL;
  }
  if (!is_int) {
    const double *v = PyArray_DATA(a);
    const npy_intp k = PyArray_SIZE(a);
    npy_intp q;
    for (q = 0; q < k; ++q)
      if (!isfinite(v[q])) {
        PyErr_Format(PyExc_ValueError,
                     "%s: entry %zd (flat index) is %s, expected a finite "
                     "number", name, (Py_ssize_t)q,
                     isnan(v[q]) ? "nan" : v[q] > 0 ? "inf" : "-inf");
        return NULL;
      }
  }
  return a;
}

/* index array (any integer dtype, 1-D, length len) to int, or NULL */
static int *int_copy(PyObject *o, const char *name, npy_intp len)
{
  PyArrayObject *a = check_array(o, name, 1, &len, 1), *c;
  int *v;
  npy_intp k;
  if (!a) return NULL;
  c = (PyArrayObject *)PyArray_FROMANY(o, NPY_INT64, 1, 1,
                                       NPY_ARRAY_C_CONTIGUOUS);
  if (!c) return NULL;
  v = PyMem_Malloc((size_t)(len > 0 ? len : 1) * sizeof *v);
  if (!v) {
    Py_DECREF(c);
    PyErr_NoMemory();
    return NULL;
  }
  for (k = 0; k < len; ++k) {
    const npy_int64 x = ((const npy_int64 *)PyArray_DATA(c))[k];
    if (x < INT_MIN || x > INT_MAX) {
      PyErr_Format(PyExc_ValueError, "%s[%zd] = %lld: out of range", name,
                   (Py_ssize_t)k, (long long)x);
      Py_DECREF(c);
      PyMem_Free(v);
      return NULL;
    }
    v[k] = (int)x;
  }
  Py_DECREF(c);
  return v;
}

/* optional m flags (uint8 / bool array, or None) */
static int flags_arg(PyObject *o, const char *name, npy_intp len,
                     const char **out)
{
  PyArrayObject *a;
  *out = NULL;
  if (o == Py_None) return 0;
  if (!PyArray_Check(o) || PyArray_ITEMSIZE((PyArrayObject *)o) != 1 ||
      !(PyArray_ISBOOL((PyArrayObject *)o) ||
        PyArray_ISINTEGER((PyArrayObject *)o))) {
    PyErr_Format(PyExc_TypeError, "%s: expected a numpy array of bool",
                 name);
    return -1;
  }
  a = check_array(o, name, 1, &len, 1);
  if (!a) return -1;
  *out = PyArray_DATA(a);
  return 0;
}

static PyObject *new_array2(npy_intp r, npy_intp c, const double *src)
{
  npy_intp dims[2];
  PyObject *a;
  dims[0] = r, dims[1] = c;
  a = PyArray_SimpleNew(2, dims, NPY_DOUBLE);
  if (a && src)
    memcpy(PyArray_DATA((PyArrayObject *)a), src,
           (size_t)r * (size_t)c * sizeof(double));
  return a;
}

/* ---- the state shared with the library's callbacks ---- */
struct ctx {
  PyObject *callback;         /* iteration callback, or NULL */
  PyObject *project, *jacobian; /* the custom model */
  PyObject *cam_sorted, *pt_sorted; /* its observations' indices */
  int m, n, cnp, pnp, mnp;
  npy_intp nobs;
  int failed;                 /* a Python error is stored */
  PyObject *etype, *evalue, *etb;
  char errors[2048];          /* the library's error messages */
  size_t elen;
};

/* with the GIL: keep the pending Python error, stop from now on */
static void keep_error(struct ctx *c)
{
  if (!c->failed) PyErr_Fetch(&c->etype, &c->evalue, &c->etb);
  else PyErr_Clear();
  c->failed = 1;
}

static void on_message(int level, const char *text, void *data)
{
  struct ctx *c = data;
  if (level == SBA_MSG_ERROR) {
    size_t len = strlen(text);
    if (c->elen + len + 2 < sizeof c->errors) {
      if (c->elen) c->errors[c->elen++] = '\n';
      memcpy(c->errors + c->elen, text, len + 1);
      c->elen += len;
    }
  } else {
    fputs(text, stdout);
    fputc('\n', stdout);
    fflush(stdout);
  }
}

static PyObject *iteration_dict(const struct sba_iteration *it)
{
  return Py_BuildValue(
      "{s:i,s:d,s:d,s:d,s:O,s:d,s:d,s:d,s:i,s:l,s:i}", "iteration",
      it->iteration, "error", it->error, "mu", it->mu, "dp_norm2",
      it->dp_norm2, "accepted", it->accepted ? Py_True : Py_False,
      "sqerror", it->sqerror, "grad_inf", it->grad_inf, "elapsed",
      it->elapsed, "solves", it->solves, "cg_iterations", it->cg_iterations,
      "stop_reason", it->stop_reason);
}

/* every iteration: signals, then the user's callback (nonzero: stop) */
static int on_iteration(const struct sba_iteration *it, void *data)
{
  struct ctx *c = data;
  int stop = 0;
  PyGILState_STATE g = PyGILState_Ensure();
  if (c->failed) {
    stop = 1;
  } else if (PyErr_CheckSignals() < 0) {
    keep_error(c);
    stop = 1;
  } else if (c->callback) {
    PyObject *d = iteration_dict(it), *r = NULL;
    if (d) r = PyObject_CallOneArg(c->callback, d);
    Py_XDECREF(d);
    if (!r || (stop = PyObject_IsTrue(r)) < 0) {
      keep_error(c);
      stop = 1;
    }
    Py_XDECREF(r);
  }
  PyGILState_Release(g);
  return stop;
}

/* the custom model: cameras and points of p as new arrays */
static int split_p(const struct ctx *c, const double *p, PyObject **cams,
                   PyObject **pts)
{
  *cams = new_array2(c->m, c->cnp, p);
  *pts = new_array2(c->n, c->pnp, p + (size_t)c->m * c->cnp);
  if (*cams && *pts) return 0;
  Py_XDECREF(*cams);
  Py_XDECREF(*pts);
  return -1;
}

/* r must be a float64-convertible array of the given shape: copied to out */
static int take_result(PyObject *r, const char *what, int ndim,
                       const npy_intp *dims, double *out)
{
  PyArrayObject *a = (PyArrayObject *)PyArray_FROMANY(
      r, NPY_DOUBLE, 0, 0, NPY_ARRAY_C_CONTIGUOUS | NPY_ARRAY_FORCECAST);
  int d, ok;
  if (!a) return -1;
  ok = PyArray_NDIM(a) == ndim;
  for (d = 0; ok && d < ndim; ++d) ok = PyArray_DIM(a, d) == dims[d];
  if (!ok) {
    PyErr_Format(PyExc_ValueError,
                 "%s returned an array of %d dimensions (first %zd), expected "
                 "(%zd, %zd%s", what, PyArray_NDIM(a),
                 (Py_ssize_t)(PyArray_NDIM(a) ? PyArray_DIM(a, 0) : 0),
                 (Py_ssize_t)dims[0], (Py_ssize_t)dims[1],
                 ndim == 3 ? ", ...)" : ")");
    Py_DECREF(a);
    return -1;
  }
  memcpy(out, PyArray_DATA(a), (size_t)PyArray_SIZE(a) * sizeof(double));
  Py_DECREF(a);
  return 0;
}

static void custom_func(double *p, struct sba_crsm *idxij, int *rcidxs,
                        int *rcsubs, double *hx, void *adata)
{
  struct ctx *c = adata;
  const size_t len = (size_t)c->nobs * (size_t)c->mnp;
  PyGILState_STATE g = PyGILState_Ensure();
  (void)idxij, (void)rcidxs, (void)rcsubs;
  if (!c->failed) {
    PyObject *cams, *pts, *r = NULL;
    npy_intp dims[2];
    dims[0] = c->nobs, dims[1] = c->mnp;
    if (split_p(c, p, &cams, &pts) == 0) {
      r = PyObject_CallFunctionObjArgs(c->project, cams, pts, c->cam_sorted,
                                       c->pt_sorted, NULL);
      Py_DECREF(cams);
      Py_DECREF(pts);
    }
    if (!r || take_result(r, "project", 2, dims, hx) != 0) keep_error(c);
    Py_XDECREF(r);
  }
  if (c->failed) { /* a NaN prediction stops the adjustment (reason 7) */
    size_t k;
    for (k = 0; k < len; ++k) hx[k] = NAN;
  }
  PyGILState_Release(g);
}

static void custom_fjac(double *p, struct sba_crsm *idxij, int *rcidxs,
                        int *rcsubs, double *jac, void *adata)
{
  struct ctx *c = adata;
  const size_t na = (size_t)c->mnp * c->cnp, nb = (size_t)c->mnp * c->pnp;
  const size_t len = (size_t)c->nobs * (na + nb);
  double *A = NULL, *B = NULL;
  PyGILState_STATE g = PyGILState_Ensure();
  (void)idxij, (void)rcidxs, (void)rcsubs;
  if (!c->failed) {
    PyObject *cams, *pts, *r = NULL;
    npy_intp da[3], db[3];
    da[0] = db[0] = c->nobs, da[1] = db[1] = c->mnp;
    da[2] = c->cnp, db[2] = c->pnp;
    A = PyMem_Malloc((size_t)c->nobs * na * sizeof(double) + 1);
    B = PyMem_Malloc((size_t)c->nobs * nb * sizeof(double) + 1);
    if (!A || !B) PyErr_NoMemory();
    else if (split_p(c, p, &cams, &pts) == 0) {
      r = PyObject_CallFunctionObjArgs(c->jacobian, cams, pts,
                                       c->cam_sorted, c->pt_sorted, NULL);
      Py_DECREF(cams);
      Py_DECREF(pts);
    }
    if (r && !(PyTuple_Check(r) && PyTuple_GET_SIZE(r) == 2)) {
      PyErr_SetString(PyExc_ValueError,
                      "jacobian must return a tuple (A, B) of arrays of "
                      "shapes (nobs, mnp, cnp) and (nobs, mnp, pnp)");
      Py_CLEAR(r);
    }
    if (!r || take_result(PyTuple_GET_ITEM(r, 0), "jacobian (A)", 3, da,
                          A) != 0 ||
        take_result(PyTuple_GET_ITEM(r, 1), "jacobian (B)", 3, db, B) != 0)
      keep_error(c);
    else {
      npy_intp k;
      for (k = 0; k < c->nobs; ++k) {
        memcpy(jac + (size_t)k * (na + nb), A + (size_t)k * na,
               na * sizeof(double));
        memcpy(jac + (size_t)k * (na + nb) + na, B + (size_t)k * nb,
               nb * sizeof(double));
      }
    }
    Py_XDECREF(r);
  }
  if (c->failed) {
    size_t k;
    for (k = 0; k < len; ++k) jac[k] = NAN;
  }
  PyMem_Free(A);
  PyMem_Free(B);
  PyGILState_Release(g);
}

/* ---- the options ---- */
static int get_options(PyObject *d, struct sba_options *o)
{
  /* every key of the dict, with its type, into o; unknown keys refused */
  PyObject *k, *v;
  Py_ssize_t pos = 0;
  while (PyDict_Next(d, &pos, &k, &v)) {
    const char *s = PyUnicode_AsUTF8(k);
    double x = 0.0;
    long i = 0;
    int is_int;
    if (!s) return -1;
    is_int = !strcmp(s, "itmax") || !strcmp(s, "verbose") ||
             !strcmp(s, "damping") || !strcmp(s, "robust") ||
             !strcmp(s, "linear_solver") || !strcmp(s, "pcg_maxit") ||
             !strcmp(s, "nthreads") || !strcmp(s, "stall_window");
    if (is_int) {
      i = PyLong_AsLong(v);
      if (i == -1 && PyErr_Occurred()) return -1;
      if (i < INT_MIN || i > INT_MAX) {
        PyErr_Format(PyExc_ValueError, "%s = %ld: out of range", s, i);
        return -1;
      }
    } else {
      x = PyFloat_AsDouble(v);
      if (x == -1.0 && PyErr_Occurred()) return -1;
    }
#define DBL(f) else if (!strcmp(s, #f)) o->f = x
#define INT(f) else if (!strcmp(s, #f)) o->f = (int)i
    if (0) {}
    DBL(tau); DBL(eps1); DBL(eps2); DBL(eps3); DBL(eps4);
    DBL(robust_scale); DBL(pcg_eta); DBL(stall_tol);
    INT(itmax); INT(verbose); INT(damping); INT(robust);
    INT(linear_solver); INT(pcg_maxit); INT(nthreads); INT(stall_window);
    INT(backtrack);
    else {
      PyErr_Format(PyExc_TypeError, "unknown option '%s'", s);
      return -1;
    }
#undef DBL
#undef INT
  }
  return 0;
}

static PyObject *result_dict(const struct sba_result *r)
{
  char text[4096];
  PyObject *info = PyTuple_New(SBA_INFOSZ), *d;
  int k;
  if (!info) return NULL;
  for (k = 0; k < SBA_INFOSZ; ++k)
    PyTuple_SET_ITEM(info, k, PyFloat_FromDouble(r->info[k]));
  sba_report(r, 1, text, sizeof text);
  d = Py_BuildValue(
      "{s:N,s:d,s:d,s:d,s:d,s:i,s:i,s:s,s:i,s:l,s:d,s:d,s:d,s:d,s:d,s:i,s:i,"
      "s:l,s:l,s:i,s:i,s:i,s:s}",
      "info", info, "initial_error", r->initial_error, "final_error",
      r->final_error, "initial_sqerror", r->initial_sqerror,
      "final_sqerror", r->final_sqerror, "iterations", r->iterations,
      "stop_reason", r->stop_reason, "stop_text",
      sba_stop_text(r->stop_reason), "linear_solver", r->linear_solver,
      "cg_iterations", r->cg_iterations, "time_total", r->time_total,
      "time_func", r->time_func, "time_jac", r->time_jac, "time_normal",
      r->time_normal, "time_solve", r->time_solve, "cameras", r->cameras,
      "points", r->points, "measurements", r->measurements, "parameters",
      r->parameters, "accepted", r->accepted, "rejected", r->rejected,
      "threads", r->threads, "report", text);
  return d;
}

/* ---- the shared part of both adjustments ---- */
struct obs {
  int *cam, *pt;            /* as given */
  int *ptr, *ocam;          /* sba's lists */
  long *order;
  double *x, *covx;         /* in sba's order */
};

static void obs_free(struct obs *b)
{
  PyMem_Free(b->cam);
  PyMem_Free(b->pt);
  PyMem_Free(b->ptr);
  PyMem_Free(b->ocam);
  PyMem_Free(b->order);
  PyMem_Free(b->x);
  PyMem_Free(b->covx);
  memset(b, 0, sizeof *b);
}

/* checks the observations, sorts them into b; 0 or -1 (exception set) */
static int obs_init(struct obs *b, int m, int n, PyObject *cam_index,
                    PyObject *point_index, PyObject *observations,
                    PyObject *covariances, int mnp, npy_intp *nobs_out)
{
  npy_intp nobs, dims[3], k;
  PyArrayObject *xa, *ca = NULL;
  char err[256];
  int r;

  memset(b, 0, sizeof *b);
  dims[0] = -1, dims[1] = mnp;
  xa = check_array(observations, "observations", 2, dims, 0);
  if (!xa) return -1;
  nobs = PyArray_DIM(xa, 0);
  if (nobs < 1 || nobs > INT_MAX) {
    PyErr_Format(PyExc_ValueError, "observations: %zd rows, expected 1 to %d",
                 (Py_ssize_t)nobs, INT_MAX);
    return -1;
  }
  if (covariances != Py_None) {
    dims[0] = nobs, dims[1] = mnp, dims[2] = mnp;
    ca = check_array(covariances, "covariances", 3, dims, 0);
    if (!ca) return -1;
  }
  b->cam = int_copy(cam_index, "cam_index", nobs);
  b->pt = b->cam ? int_copy(point_index, "point_index", nobs) : NULL;
  if (!b->pt) goto fail;
  b->ptr = PyMem_Malloc(((size_t)n + 1) * sizeof(int));
  b->ocam = PyMem_Malloc((size_t)nobs * sizeof(int));
  b->order = PyMem_Malloc((size_t)nobs * sizeof(long));
  b->x = PyMem_Malloc((size_t)nobs * mnp * sizeof(double));
  if (ca) b->covx = PyMem_Malloc((size_t)nobs * mnp * mnp * sizeof(double));
  if (!b->ptr || !b->ocam || !b->order || !b->x || (ca && !b->covx)) {
    PyErr_NoMemory();
    goto fail;
  }
  Py_BEGIN_ALLOW_THREADS
  r = sba_obs_order(m, n, (long)nobs, b->cam, b->pt, b->ptr, b->ocam,
                    b->order, err, sizeof err);
  Py_END_ALLOW_THREADS
  if (r != 0) {
    PyErr_Format(PyExc_ValueError, "cam_index, point_index: %s", err);
    goto fail;
  }
  for (k = 0; k < nobs; ++k) {
    const double *src = (const double *)PyArray_DATA(xa) +
                        (size_t)b->order[k] * mnp;
    memcpy(b->x + (size_t)k * mnp, src, (size_t)mnp * sizeof(double));
    if (ca)
      memcpy(b->covx + (size_t)k * mnp * mnp,
             (const double *)PyArray_DATA(ca) +
                 (size_t)b->order[k] * mnp * mnp,
             (size_t)mnp * mnp * sizeof(double));
  }
  *nobs_out = nobs;
  return 0;
fail:
  obs_free(b);
  return -1;
}

/* after the adjustment: the stored Python error, or the library's */
static int finish(struct ctx *c, int ret)
{
  if (c->failed) {
    PyErr_Restore(c->etype, c->evalue, c->etb);
    c->etype = c->evalue = c->etb = NULL;
    return -1;
  }
  if (ret == SBA_ERROR) {
    PyErr_SetString(PyExc_ValueError,
                    c->elen ? c->errors : "the adjustment failed");
    return -1;
  }
  return 0;
}

/* ---- _adjust: a problem of libsba_models' cameras ---- */
static PyObject *py_adjust(PyObject *self, PyObject *args, PyObject *kw)
{
  static char *kwlist[] = {"model", "cameras", "points", "cam_index",
                           "point_index", "observations", "covariances",
                           "K", "nccalib", "ncdist", "mode", "numeric",
                           "fixed_cameras", "fixed_points", "options",
                           "callback", NULL};
  int model, nccalib = 2, ncdist = 3, mode = SBA_MODEL_MOTSTR, numeric = 0;
  PyObject *cameras, *points, *cam_index, *point_index, *observations;
  PyObject *covariances = Py_None, *Kobj = Py_None, *cfix = Py_None,
           *pfix = Py_None, *opts = NULL, *callback = Py_None;
  PyObject *ocams = NULL, *opts_out = NULL, *res_d = NULL;
  PyArrayObject *ca, *pa;
  struct sba_model_problem mp;
  struct sba_options so;
  struct sba_result res;
  struct ctx c;
  struct obs b;
  npy_intp dims[2], nobs;
  int fcnp, ret, m, n;
  (void)self;

  if (!PyArg_ParseTupleAndKeywords(
          args, kw, "iOOOOO|$OOiiipOOO!O", kwlist, &model, &cameras, &points,
          &cam_index, &point_index, &observations, &covariances, &Kobj,
          &nccalib, &ncdist, &mode, &numeric, &cfix, &pfix, &PyDict_Type,
          &opts, &callback))
    return NULL;
  fcnp = sba_model_cam_params(model);
  if (fcnp < 0) return PyErr_Format(PyExc_ValueError, "unknown model %d", model);
  dims[0] = -1, dims[1] = fcnp;
  if (!(ca = check_array(cameras, "cameras", 2, dims, 0))) return NULL;
  dims[1] = 3;
  if (!(pa = check_array(points, "points", 2, dims, 0))) return NULL;
  if (PyArray_DIM(ca, 0) < 1 || PyArray_DIM(ca, 0) > INT_MAX ||
      PyArray_DIM(pa, 0) < 1 || PyArray_DIM(pa, 0) > INT_MAX)
    return PyErr_Format(PyExc_ValueError,
                        "cameras, points: %zd and %zd rows, expected at least "
                        "one each", (Py_ssize_t)PyArray_DIM(ca, 0),
                        (Py_ssize_t)PyArray_DIM(pa, 0));
  m = (int)PyArray_DIM(ca, 0), n = (int)PyArray_DIM(pa, 0);

  sba_model_problem_init(&mp);
  mp.model = model, mp.mode = mode, mp.m = m, mp.n = n;
  mp.nccalib = nccalib, mp.ncdist = ncdist, mp.numeric = numeric;
  if (Kobj != Py_None) {
    npy_intp five = 5;
    PyArrayObject *ka = check_array(Kobj, "K", 1, &five, 0);
    if (!ka) return NULL;
    memcpy(mp.K, PyArray_DATA(ka), sizeof mp.K);
  } else if (model == SBA_MODEL_EUC_FIXED_K) {
    return PyErr_Format(PyExc_ValueError,
                        "model euc_fixed_k needs K (fu, u0, v0, ar, s)");
  }
  sba_model_options_default(model, &so);
  if (opts && get_options(opts, &so) != 0) return NULL;
  if (flags_arg(cfix, "fixed_cameras", m, &so.cam_fixed) != 0 ||
      flags_arg(pfix, "fixed_points", n, &so.pt_fixed) != 0)
    return NULL;
  if (callback != Py_None && !PyCallable_Check(callback))
    return PyErr_Format(PyExc_TypeError, "callback: not callable");
  if (obs_init(&b, m, n, cam_index, point_index, observations, covariances,
               2, &nobs) != 0)
    return NULL;

  memset(&c, 0, sizeof c);
  c.callback = callback == Py_None ? NULL : callback;
  so.callback = on_iteration, so.cbdata = &c;
  so.message = on_message, so.msgdata = &c;
  ocams = new_array2(m, fcnp, PyArray_DATA(ca));
  opts_out = new_array2(n, 3, PyArray_DATA(pa));
  if (!ocams || !opts_out) goto fail;
  mp.cams = PyArray_DATA((PyArrayObject *)ocams);
  mp.pts = PyArray_DATA((PyArrayObject *)opts_out);
  mp.obs_ptr = b.ptr, mp.obs_cam = b.ocam, mp.x = b.x, mp.covx = b.covx;

  Py_BEGIN_ALLOW_THREADS
  ret = sba_model_adjust(&mp, &so, &res);
  Py_END_ALLOW_THREADS
  if (finish(&c, ret) != 0) goto fail;
  res_d = result_dict(&res);
  if (!res_d) goto fail;
  obs_free(&b);
  return Py_BuildValue("NNN", ocams, opts_out, res_d);
fail:
  obs_free(&b);
  Py_XDECREF(ocams);
  Py_XDECREF(opts_out);
  return NULL;
}

/* ---- _adjust_custom: the generic driver with a model in Python ---- */
static PyObject *py_adjust_custom(PyObject *self, PyObject *args,
                                  PyObject *kw)
{
  static char *kwlist[] = {"cameras", "points", "cam_index", "point_index",
                           "observations", "project", "jacobian",
                           "covariances", "fixed_cameras", "fixed_points",
                           "options", "callback", NULL};
  PyObject *cameras, *points, *cam_index, *point_index, *observations;
  PyObject *project, *jacobian = Py_None, *covariances = Py_None,
           *cfix = Py_None, *pfix = Py_None, *opts = NULL,
           *callback = Py_None;
  PyObject *p_arr = NULL, *ocams = NULL, *opts_out = NULL, *res_d = NULL;
  PyArrayObject *ca, *pa, *xa;
  struct sba_problem pr;
  struct sba_options so;
  struct sba_result res;
  struct ctx c;
  struct obs b;
  npy_intp dims[2], nobs, k;
  double *p;
  int ret, m, n, cnp, pnp, mnp;
  (void)self;

  if (!PyArg_ParseTupleAndKeywords(
          args, kw, "OOOOOO|O$OOOO!O", kwlist, &cameras, &points, &cam_index,
          &point_index, &observations, &project, &jacobian, &covariances,
          &cfix, &pfix, &PyDict_Type, &opts, &callback))
    return NULL;
  if (!PyCallable_Check(project) ||
      (jacobian != Py_None && !PyCallable_Check(jacobian)) ||
      (callback != Py_None && !PyCallable_Check(callback)))
    return PyErr_Format(PyExc_TypeError,
                        "project, jacobian and callback must be callable "
                        "(jacobian and callback may be None)");
  dims[0] = dims[1] = -1;
  if (!(ca = check_array(cameras, "cameras", 2, dims, 0)) ||
      !(pa = check_array(points, "points", 2, dims, 0)) ||
      !(xa = check_array(observations, "observations", 2, dims, 0)))
    return NULL;
  if (PyArray_DIM(ca, 0) < 1 || PyArray_DIM(ca, 0) > INT_MAX ||
      PyArray_DIM(pa, 0) < 1 || PyArray_DIM(pa, 0) > INT_MAX ||
      PyArray_DIM(ca, 1) < 1 || PyArray_DIM(pa, 1) < 1 ||
      PyArray_DIM(xa, 1) < 1 || PyArray_DIM(ca, 1) > 1000 ||
      PyArray_DIM(pa, 1) > 1000 || PyArray_DIM(xa, 1) > 1000)
    return PyErr_Format(PyExc_ValueError,
                        "cameras, points, observations: shapes (%zd, %zd), "
                        "(%zd, %zd), (nobs, %zd): expected at least one row "
                        "and 1 to 1000 columns each",
                        (Py_ssize_t)PyArray_DIM(ca, 0),
                        (Py_ssize_t)PyArray_DIM(ca, 1),
                        (Py_ssize_t)PyArray_DIM(pa, 0),
                        (Py_ssize_t)PyArray_DIM(pa, 1),
                        (Py_ssize_t)PyArray_DIM(xa, 1));
  m = (int)PyArray_DIM(ca, 0), cnp = (int)PyArray_DIM(ca, 1);
  n = (int)PyArray_DIM(pa, 0), pnp = (int)PyArray_DIM(pa, 1);
  mnp = (int)PyArray_DIM(xa, 1);

  sba_options_default(&so);
  if (opts && get_options(opts, &so) != 0) return NULL;
  if (flags_arg(cfix, "fixed_cameras", m, &so.cam_fixed) != 0 ||
      flags_arg(pfix, "fixed_points", n, &so.pt_fixed) != 0)
    return NULL;
  if (obs_init(&b, m, n, cam_index, point_index, observations, covariances,
               mnp, &nobs) != 0)
    return NULL;

  memset(&c, 0, sizeof c);
  c.callback = callback == Py_None ? NULL : callback;
  c.project = project;
  c.jacobian = jacobian == Py_None ? NULL : jacobian;
  c.m = m, c.n = n, c.cnp = cnp, c.pnp = pnp, c.mnp = mnp, c.nobs = nobs;
  dims[0] = nobs;
  c.cam_sorted = PyArray_SimpleNew(1, dims, NPY_INT64);
  c.pt_sorted = PyArray_SimpleNew(1, dims, NPY_INT64);
  p_arr = new_array2(1, (npy_intp)m * cnp + (npy_intp)n * pnp, NULL);
  if (!c.cam_sorted || !c.pt_sorted || !p_arr) goto fail;
  for (k = 0; k < nobs; ++k) {
    ((npy_int64 *)PyArray_DATA((PyArrayObject *)c.cam_sorted))[k] =
        b.ocam[k];
    ((npy_int64 *)PyArray_DATA((PyArrayObject *)c.pt_sorted))[k] =
        b.pt[b.order[k]];
  }
  p = PyArray_DATA((PyArrayObject *)p_arr);
  memcpy(p, PyArray_DATA(ca), (size_t)m * cnp * sizeof(double));
  memcpy(p + (size_t)m * cnp, PyArray_DATA(pa),
         (size_t)n * pnp * sizeof(double));
  so.callback = on_iteration, so.cbdata = &c;
  so.message = on_message, so.msgdata = &c;
  memset(&pr, 0, sizeof pr);
  pr.n = n, pr.m = m, pr.cnp = cnp, pr.pnp = pnp, pr.mnp = mnp;
  pr.obs_ptr = b.ptr, pr.obs_cam = b.ocam, pr.x = b.x, pr.covx = b.covx;
  pr.func = custom_func, pr.fjac = c.jacobian ? custom_fjac : NULL;
  pr.adata = &c;

  Py_BEGIN_ALLOW_THREADS
  ret = sba_ext_levmar(&pr, p, &so, &res);
  Py_END_ALLOW_THREADS
  if (finish(&c, ret) != 0) goto fail;
  ocams = new_array2(m, cnp, p);
  opts_out = new_array2(n, pnp, p + (size_t)m * cnp);
  res_d = ocams && opts_out ? result_dict(&res) : NULL;
  if (!res_d) goto fail;
  obs_free(&b);
  Py_DECREF(p_arr);
  Py_DECREF(c.cam_sorted);
  Py_DECREF(c.pt_sorted);
  return Py_BuildValue("NNN", ocams, opts_out, res_d);
fail:
  obs_free(&b);
  Py_XDECREF(p_arr);
  Py_XDECREF(c.cam_sorted);
  Py_XDECREF(c.pt_sorted);
  Py_XDECREF(ocams);
  Py_XDECREF(opts_out);
  return NULL;
}

/* ---- read_bal: the file's arrays, observations in the file's order ---- */
static PyObject *py_read_bal(PyObject *self, PyObject *args)
{
  PyObject *path = NULL, *cams = NULL, *pts = NULL, *ci = NULL, *pi = NULL,
           *obs = NULL;
  struct sba_bal_problem bp;
  char err[512];
  npy_intp dims[1];
  int r, i, k;
  (void)self;

  if (!PyArg_ParseTuple(args, "O&", PyUnicode_FSConverter, &path))
    return NULL;
  Py_BEGIN_ALLOW_THREADS
  r = sba_bal_read(PyBytes_AS_STRING(path), SBA_BAL_NO_VMASK, &bp, err,
                   sizeof err);
  Py_END_ALLOW_THREADS
  Py_DECREF(path);
  if (r != 0) {
    PyErr_SetString(PyExc_ValueError, err);
    return NULL;
  }
  dims[0] = bp.nvis;
  cams = new_array2(bp.m, SBA_BAL_CNP, bp.cams);
  pts = new_array2(bp.n, 3, bp.pts);
  ci = PyArray_SimpleNew(1, dims, NPY_INT32);
  pi = PyArray_SimpleNew(1, dims, NPY_INT32);
  obs = new_array2(bp.nvis, 2, NULL);
  if (!cams || !pts || !ci || !pi || !obs) goto fail;
  {
    /* the point of each observation in sba's order; fileidx[f] = q: the
       f-th observation of the file is the q-th in sba's order */
    int *ptof = PyMem_Malloc((size_t)(bp.nvis > 0 ? bp.nvis : 1) *
                             sizeof(int));
    int f;
    if (!ptof) {
      PyErr_NoMemory();
      goto fail;
    }
    for (i = 0; i < bp.n; ++i)
      for (k = bp.rowptr[i]; k < bp.rowptr[i + 1]; ++k) ptof[k] = i;
    for (f = 0; f < bp.nvis; ++f) {
      const int q = bp.fileidx[f];
      ((npy_int32 *)PyArray_DATA((PyArrayObject *)ci))[f] = bp.colidx[q];
      ((npy_int32 *)PyArray_DATA((PyArrayObject *)pi))[f] = ptof[q];
      ((double *)PyArray_DATA((PyArrayObject *)obs))[2 * (size_t)f] =
          bp.x[2 * (size_t)q];
      ((double *)PyArray_DATA((PyArrayObject *)obs))[2 * (size_t)f + 1] =
          bp.x[2 * (size_t)q + 1];
    }
    PyMem_Free(ptof);
  }
  sba_bal_free(&bp);
  return Py_BuildValue("NNNNN", cams, pts, ci, pi, obs);
fail:
  sba_bal_free(&bp);
  Py_XDECREF(cams);
  Py_XDECREF(pts);
  Py_XDECREF(ci);
  Py_XDECREF(pi);
  Py_XDECREF(obs);
  return NULL;
}

/* ---- write_bal: a BAL file of the arrays, observations in their order ---- */
static PyObject *py_write_bal(PyObject *self, PyObject *args)
{
  PyObject *path = NULL, *cameras, *points, *cam_index, *point_index,
           *observations;
  PyArrayObject *ca, *pa;
  struct sba_bal_problem bp;
  struct obs b;
  npy_intp dims[2], nobs, k;
  char err[512];
  double *p = NULL;
  int *fileidx = NULL, r = -1, m, n;
  (void)self;

  if (!PyArg_ParseTuple(args, "O&OOOOO", PyUnicode_FSConverter, &path,
                        &cameras, &points, &cam_index, &point_index,
                        &observations))
    return NULL;
  dims[0] = -1, dims[1] = SBA_BAL_CNP;
  if (!(ca = check_array(cameras, "cameras", 2, dims, 0))) goto out;
  dims[1] = 3;
  if (!(pa = check_array(points, "points", 2, dims, 0))) goto out;
  if (PyArray_DIM(ca, 0) < 1 || PyArray_DIM(ca, 0) > INT_MAX ||
      PyArray_DIM(pa, 0) < 1 || PyArray_DIM(pa, 0) > INT_MAX) {
    PyErr_SetString(PyExc_ValueError,
                    "cameras, points: expected at least one row each");
    goto out;
  }
  m = (int)PyArray_DIM(ca, 0), n = (int)PyArray_DIM(pa, 0);
  if (obs_init(&b, m, n, cam_index, point_index, observations, Py_None, 2,
               &nobs) != 0)
    goto out;
  p = PyMem_Malloc(((size_t)m * SBA_BAL_CNP + (size_t)n * 3) * sizeof *p);
  fileidx = PyMem_Malloc((size_t)nobs * sizeof *fileidx);
  if (!p || !fileidx) {
    PyErr_NoMemory();
    obs_free(&b);
    goto out;
  }
  memcpy(p, PyArray_DATA(ca), (size_t)m * SBA_BAL_CNP * sizeof *p);
  memcpy(p + (size_t)m * SBA_BAL_CNP, PyArray_DATA(pa),
         (size_t)n * 3 * sizeof *p);
  for (k = 0; k < nobs; ++k) fileidx[b.order[k]] = (int)k;
  memset(&bp, 0, sizeof bp);
  bp.m = m, bp.n = n, bp.nvis = (int)nobs;
  bp.p = bp.cams = p, bp.pts = p + (size_t)m * SBA_BAL_CNP;
  bp.x = b.x, bp.rowptr = b.ptr, bp.colidx = b.ocam, bp.fileidx = fileidx;
  Py_BEGIN_ALLOW_THREADS
  r = sba_bal_write(PyBytes_AS_STRING(path), &bp, NULL, 0, err, sizeof err);
  Py_END_ALLOW_THREADS
  if (r != 0) PyErr_SetString(PyExc_OSError, err);
  obs_free(&b);
out:
  PyMem_Free(p);
  PyMem_Free(fileidx);
  Py_XDECREF(path);
  if (r != 0) return NULL;
  Py_RETURN_NONE;
}

static PyMethodDef methods[] = {
    {"read_bal", py_read_bal, METH_VARARGS,
     "read_bal(path) -> (cameras, points, cam_index, point_index, "
     "observations)"},
    {"write_bal", py_write_bal, METH_VARARGS,
     "write_bal(path, cameras, points, cam_index, point_index, "
     "observations)"},
    {"_adjust", (PyCFunction)(void (*)(void))py_adjust,
     METH_VARARGS | METH_KEYWORDS, "libsba_models' sba_model_adjust"},
    {"_adjust_custom", (PyCFunction)(void (*)(void))py_adjust_custom,
     METH_VARARGS | METH_KEYWORDS, "sba_ext_levmar with Python callbacks"},
    {NULL, NULL, 0, NULL}};

static struct PyModuleDef moddef = {PyModuleDef_HEAD_INIT, "_sba",
                                    "The C extension of the sba package.", -1,
                                    methods, NULL, NULL, NULL, NULL};

PyMODINIT_FUNC PyInit__sba(void)
{
  PyObject *mod;
  import_array();
  mod = PyModule_Create(&moddef);
  if (!mod) return NULL;
  if (PyModule_AddStringConstant(mod, "SBA_VERSION", SBA_VERSION) < 0) {
    Py_DECREF(mod);
    return NULL;
  }
  return mod;
}
