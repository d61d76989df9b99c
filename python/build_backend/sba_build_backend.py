"""The PEP 517 backend of pyproject.toml: setuptools.build_meta, with the
interpreter's own packages in reach inside pip's isolated build.

pip builds in an environment that hides the system's packages (and a
virtual environment's) and installs the build requirements there from the
package index, which is out of reach offline.  So pyproject.toml requires
nothing, and this module asks the same interpreter, outside the isolation
(without pip's PYTHONPATH), for its sys.path and appends the entries
missing here: setuptools and wheel (Debian: python3-setuptools,
python3-wheel) and numpy's headers (python3-numpy) then come from the
installation that the package is built for, as with
`pip install --no-build-isolation`.
"""
import json
import os
import subprocess
import sys

_env = {k: v for k, v in os.environ.items()
        if k not in ("PYTHONPATH", "PYTHONNOUSERSITE", "PYTHONHOME")}
_out = subprocess.run([sys.executable, "-c",
                       "import json, sys; print(json.dumps(sys.path))"],
                      env=_env, capture_output=True, text=True)
if _out.returncode == 0:
    for _p in json.loads(_out.stdout):
        if _p and _p not in sys.path:
            sys.path.append(_p)

try:
    from setuptools import build_meta as _meta
except ImportError as e:  # pragma: no cover
    raise ImportError("sba's build needs setuptools and wheel for %s "
                      "(Debian: apt-get install python3-setuptools "
                      "python3-wheel)" % sys.executable) from e

build_wheel = _meta.build_wheel
build_sdist = _meta.build_sdist
prepare_metadata_for_build_wheel = _meta.prepare_metadata_for_build_wheel


def get_requires_for_build_wheel(config_settings=None):
    """Nothing to install: setuptools, wheel and numpy are already here."""
    return []


def get_requires_for_build_sdist(config_settings=None):
    return []
