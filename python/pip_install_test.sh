#!/bin/sh
# `pip install .` as docs/python.md gives it, offline: a copy of the
# checkout (without build directories) is installed with pip --no-index
# into a fresh virtual environment that sees the system's packages (Debian's
# numpy, setuptools, wheel, pytest), then python/tests run against the
# installed package, outside the source tree.
# Usage: pip_install_test.sh PYTHON SRCDIR WORKDIR
set -eu
py=$1 src=$2 work=$3
rm -rf "$work"
mkdir -p "$work/src"
(cd "$src" && tar --exclude='./build*' --exclude='./.git' -cf - .) |
  (cd "$work/src" && tar -xf -)
"$py" -m venv --system-site-packages "$work/venv"
# PIP_FIND_LINKS and the like of the machine are not the user's
env -u PIP_FIND_LINKS -u PIP_INDEX_URL "$work/venv/bin/pip" install --no-index \
  --disable-pip-version-check -q "$work/src"
cd "$work"
"$work/venv/bin/python" -c "import sba, sys; print('installed', sba.__file__)"
case $("$work/venv/bin/python" -c "import sba; print(sba.__file__)") in
  "$work/venv/"*) ;;
  *) echo "sba not imported from the virtual environment" >&2; exit 1 ;;
esac
"$work/venv/bin/python" -m pytest -q -p no:cacheprovider "$work/src/python/tests"
