"""Builds the Python package sba (pyproject.toml): the C extension sba._sba
compiled from the library's sources, with the flags of CMake's Release
build (-std=c99 -O3 -DNDEBUG, OpenMP), the reference LAPACK/BLAS and, when
its headers are installed (libsuitesparse-dev), CHOLMOD.  The CMake build
(python/CMakeLists.txt) builds the same module; see docs/python.md."""
import glob
import os

import numpy
from setuptools import Extension, setup

here = os.path.dirname(os.path.abspath(__file__))




def c_files(folder):
    return sorted(os.path.relpath(p, here)
                  for p in glob.glob(os.path.join(here, folder, "*.c")))


sources = c_files("src") + c_files("models") + ["python/sba/_sba.c"]

macros = [("NDEBUG", None)]
libraries = ["lapack", "blas", "m"]
include_dirs = ["include", "src", "models", numpy.get_include()]
cholmod = "/usr/include/suitesparse"
if os.environ.get("SBA_CHOLMOD", "1") != "0" and \
        os.path.exists(os.path.join(cholmod, "cholmod.h")):
    macros.append(("SBA_HAVE_CHOLMOD", None))
    include_dirs.append(cholmod)
    libraries = ["cholmod", "suitesparseconfig"] + libraries

setup(
    packages=["sba"],
    package_dir={"": "python"},
    ext_modules=[Extension(
        "sba._sba", sources=sources, include_dirs=include_dirs,
        define_macros=macros, libraries=libraries,
        extra_compile_args=["-std=c99", "-O3", "-fopenmp",
                            "-fvisibility=hidden", "-Wno-pedantic"],
        extra_link_args=["-fopenmp"])],
    # setuptools' scratch outside the CMake build directory build/
    options={"build": {"build_base": "build-pip"}},
)
