#!/usr/bin/env bash
# Test of the installed package, as an outside user would meet it:
#   1. configures and builds sba (library + demo, no tests) and installs it
#      with `cmake --install` into a temporary prefix;
#   2. checks the layout (header, versioned libsba.so, libsba.a,
#      eucsbademo, CMake package, sba.pc, sba-static.pc, docs) and that
#      the installed documents' relative links name installed files;
#   3. moves the prefix elsewhere (the package must be relocatable);
#   4. builds c_find_package/ (C, find_package(sba CONFIG)) against
#      sba::sba and sba::sba_static, and cxx_pkgconfig/main.cpp (C++, g++
#      with `pkg-config --cflags --libs sba`, and the static variant with
#      `pkg-config --static`), and tests/example_readme.c (C, cc with
#      `pkg-config --libs sba-static`: libsba.a, shared LAPACK/BLAS), and
#      runs the five programs.
#
# Usage: tests/install/run.sh [WORKDIR]
#   WORKDIR (default: a fresh mktemp -d) is emptied first and removed at the
#   end unless SBA_KEEP_WORKDIR=1.  CMAKE_GENERATOR, CC and CXX are honoured.
# Exit: 0 passed, 1 failed, 77 skipped (no pkg-config or no C++ compiler).
set -euo pipefail

here="$(cd "$(dirname "$0")" && pwd)"
src="$(cd "$here/../.." && pwd)"

for tool in cmake pkg-config "${CXX:-g++}"; do
  if ! command -v "$tool" >/dev/null 2>&1; then
    echo "install test: SKIP, $tool not found"
    exit 77
  fi
done

if [ $# -ge 1 ]; then
  work="$1"
  rm -rf "$work"
  mkdir -p "$work"
else
  work="$(mktemp -d "${TMPDIR:-/tmp}/sba-install-test.XXXXXX")"
fi
work="$(cd "$work" && pwd)"
cleanup() { [ "${SBA_KEEP_WORKDIR:-0}" = 1 ] || rm -rf "$work"; }
trap cleanup EXIT

jobs=$(nproc 2>/dev/null || echo 2)
fail() { echo "install test: FAIL: $*" >&2; exit 1; }
step() { echo "install test: $*"; }
# Runs a command quietly; shows its output if it fails.
quiet() {
  local log="$work/log.txt"
  if ! "$@" >"$log" 2>&1; then
    cat "$log" >&2
    fail "command failed: $*"
  fi
}

stage="$work/stage"        # the --prefix given at install time
prefix="$work/relocated"   # where the tree is moved before use

step "building and installing sba into $stage"
# The prefix given when configuring is not the one installed to: the
# files must follow `cmake --install --prefix`.
quiet cmake -S "$src" -B "$work/build" -DCMAKE_BUILD_TYPE=Release \
  -DSBA_BUILD_TESTS=OFF -DSBA_BUILD_DEMO=ON \
  -DCMAKE_INSTALL_PREFIX="$work/not-this-prefix" -DCMAKE_INSTALL_LIBDIR=lib
quiet cmake --build "$work/build" -j "$jobs"
quiet cmake --install "$work/build" --prefix "$stage"
[ ! -e "$work/not-this-prefix" ] || fail "installed into the configured prefix"

step "checking the installed layout"
ver=$(sed -n 's/^project(sba VERSION \([0-9.]*\).*/\1/p' "$src/CMakeLists.txt")
major=${ver%%.*}
[ -n "$ver" ] || fail "cannot read the project version"
for f in include/sba.h "lib/libsba.so.$ver" "lib/libsba.so.$major" \
         lib/libsba.so lib/libsba.a bin/eucsbademo include/sba_models.h \
         "lib/libsba_models.so.$ver" lib/libsba_models.so lib/libsba_models.a \
         lib/pkgconfig/sba_models.pc \
         lib/cmake/sba/sbaConfig.cmake lib/cmake/sba/sbaConfigVersion.cmake \
         lib/cmake/sba/sbaTargets.cmake lib/pkgconfig/sba.pc \
         lib/pkgconfig/sba-static.pc share/doc/sba/LICENSE \
         share/doc/sba/README.md share/doc/sba/data/README.md; do
  [ -e "$stage/$f" ] || fail "$f not installed"
done
[ -L "$stage/lib/libsba.so" ] && [ -L "$stage/lib/libsba.so.$major" ] ||
  fail "libsba.so and libsba.so.$major should be symbolic links"
if command -v readelf >/dev/null 2>&1; then
  readelf -d "$stage/lib/libsba.so.$ver" | grep -q "SONAME.*\[libsba\.so\.$major\]" ||
    fail "SONAME of libsba.so.$ver is not libsba.so.$major"
fi
for h in "$src"/include/*.h; do
  [ -e "$stage/include/$(basename "$h")" ] ||
    fail "include/$(basename "$h") not installed"
done
if [ -d "$src/docs" ]; then
  for d in "$src"/docs/*; do
    [ -e "$d" ] || continue
    [ -e "$stage/share/doc/sba/docs/$(basename "$d")" ] ||
      fail "docs/$(basename "$d") not installed"
  done
fi
sh "$src/tests/check_doc_links.sh" "$stage/share/doc/sba" >"$work/log.txt" 2>&1 || {
  cat "$work/log.txt" >&2; fail "installed documents link to files not installed"; }
if grep -rq "$stage" "$stage/lib/cmake/sba"; then
  grep -rn "$stage" "$stage/lib/cmake/sba" >&2
  fail "the CMake package names its install prefix (not relocatable)"
fi
"$stage/bin/eucsbademo" --help >/dev/null || fail "eucsbademo --help failed"
grep -qx "prefix=$stage" "$stage/lib/pkgconfig/sba.pc" ||
  fail "sba.pc does not name the prefix installed to ($stage)"
if grep -rq "not-this-prefix" "$stage"; then
  grep -rln "not-this-prefix" "$stage" >&2
  fail "installed files name the configured prefix instead of $stage"
fi

step "moving the prefix to $prefix"
mv "$stage" "$prefix"

step "C program with find_package(sba CONFIG)"
quiet cmake -S "$here/c_find_package" -B "$work/c" -DCMAKE_BUILD_TYPE=Release \
  -DCMAKE_PREFIX_PATH="$prefix" -DSBA_MODELS_EXAMPLE="$src/tests/example_models.c"
grep -q "sba $ver from $prefix/lib/cmake/sba" "$work/log.txt" ||
  fail "find_package(sba) did not find the relocated package"
quiet cmake --build "$work/c" -j "$jobs"
if command -v readelf >/dev/null 2>&1; then
  readelf -d "$work/c/consumer_shared" | grep -q "NEEDED.*libsba\.so\.$major" ||
    fail "consumer_shared does not link libsba.so.$major"
  ! readelf -d "$work/c/consumer_static" | grep -q "NEEDED.*libsba" ||
    fail "consumer_static links libsba.so, not libsba.a"
fi
"$work/c/consumer_shared" || fail "consumer_shared"
"$work/c/consumer_static" || fail "consumer_static"

step "C++ program with pkg-config"
export PKG_CONFIG_PATH="$prefix/lib/pkgconfig"
pc() { pkg-config --define-variable=prefix="$prefix" "$@" sba; }
[ "$(pc --modversion)" = "$ver" ] || fail "pkg-config --modversion sba is not $ver"
cxx="${CXX:-g++}"
# shellcheck disable=SC2046  # word splitting of pkg-config's flags wanted
quiet "$cxx" -std=c++11 -Wall -Wextra -pedantic -o "$work/cxx_shared" \
  "$here/cxx_pkgconfig/main.cpp" $(pc --cflags --libs)
LD_LIBRARY_PATH="$prefix/lib${LD_LIBRARY_PATH:+:$LD_LIBRARY_PATH}" \
  "$work/cxx_shared" || fail "cxx_shared"
# Static: libsba.a itself (-Wl,-Bstatic -lsba -Wl,-Bdynamic, since -lsba
# finds the .so first), with the Libs.private of `pkg-config --static` for
# LAPACK/BLAS/libm, as docs/building.md says.
static_libs=$(pc --static --libs |
  sed 's/\(^\| \)-lsba\( \|$\)/\1-Wl,-Bstatic -lsba -Wl,-Bdynamic\2/')
case "$static_libs" in *-Bstatic\ -lsba*) ;; *) fail "no -lsba in: $static_libs" ;; esac
# shellcheck disable=SC2046,SC2086
quiet "$cxx" -std=c++11 -Wall -Wextra -pedantic -o "$work/cxx_static" \
  "$here/cxx_pkgconfig/main.cpp" $(pc --cflags) $static_libs
if command -v readelf >/dev/null 2>&1; then
  ! readelf -d "$work/cxx_static" | grep -q "NEEDED.*libsba" ||
    fail "cxx_static links libsba.so, not libsba.a"
fi
env -u LD_LIBRARY_PATH "$work/cxx_static" || fail "cxx_static"

step "C program with pkg-config sba-static"
# sba-static.pc names libsba.a itself, then LAPACK/BLAS/libm: no rewriting.
pcs() { pkg-config --define-variable=prefix="$prefix" "$@" sba-static; }
[ "$(pcs --modversion)" = "$ver" ] || fail "pkg-config --modversion sba-static is not $ver"
# shellcheck disable=SC2046
quiet "${CC:-cc}" -std=c99 -Wall -Wextra -pedantic -o "$work/c_pc_static" \
  "$src/tests/example_readme.c" $(pcs --cflags) $(pcs --libs)
if command -v readelf >/dev/null 2>&1; then
  ! readelf -d "$work/c_pc_static" | grep -q "NEEDED.*libsba" ||
    fail "c_pc_static links libsba.so, not libsba.a"
fi
env -u LD_LIBRARY_PATH "$work/c_pc_static" >/dev/null || fail "c_pc_static"

step "the models' example of README.md (sba::models, sba::models_static, sba_models.pc)"
# against the installed eucsbademo --bal on a small synthetic city
# (tests/example_models.sh): the same optimum, the same refined file
ex="$src/tests/example_models.sh"
city="$work/build/data/gen_city"
sh "$ex" "$work/c/models_shared" "$prefix/bin/eucsbademo" "$city" "$work/m1" \
  >"$work/log.txt" 2>&1 || { cat "$work/log.txt" >&2; fail "models_shared"; }
sh "$ex" "$work/c/models_static" "$prefix/bin/eucsbademo" "$city" "$work/m2" \
  >"$work/log.txt" 2>&1 || { cat "$work/log.txt" >&2; fail "models_static"; }
if command -v readelf >/dev/null 2>&1; then
  readelf -d "$work/c/models_shared" | grep -q "NEEDED.*libsba_models\.so\.$major" ||
    fail "models_shared does not link libsba_models.so.$major"
  ! readelf -d "$work/c/models_static" | grep -q "NEEDED.*libsba" ||
    fail "models_static links a shared libsba"
fi
pcm() { pkg-config --define-variable=prefix="$prefix" "$@" sba_models; }
[ "$(pcm --modversion)" = "$ver" ] || fail "pkg-config --modversion sba_models is not $ver"
# shellcheck disable=SC2046
quiet "${CC:-cc}" -std=c99 -Wall -Wextra -pedantic -o "$work/c_pc_models" \
  "$src/tests/example_models.c" $(pcm --cflags --libs)
LD_LIBRARY_PATH="$prefix/lib${LD_LIBRARY_PATH:+:$LD_LIBRARY_PATH}" \
  sh "$ex" "$work/c_pc_models" "$prefix/bin/eucsbademo" "$city" "$work/m3" \
  >"$work/log.txt" 2>&1 || { cat "$work/log.txt" >&2; fail "c_pc_models"; }

echo "install test: 1 passed, 0 failed"
