#!/usr/bin/env bash
# City-scale benchmark of issue 7 (results in docs/performance.md, section
# "City-scale problems (issue 7)").
#
#   tests/bench/city.sh [options] [BUILD_DIR]
#
# Generates synthetic BAL problems with gen_city (data/README.md) in a
# temporary directory (deleted at the end: Venice-size is 202 MB) and
# prints three markdown tables:
#
#  (a) 500 cameras, 200000 points (896728 observations) and
#  (b) Venice-size, 1778 cameras, 1000000 points (4480025 observations):
#      eucsbademo --solver pcg with OMP_NUM_THREADS=1 and 2, and, when
#      ceres_compare is there, Ceres Solver with ITERATIVE_SCHUR +
#      SCHUR_JACOBI, analytic Jacobians, one thread; each with --itmax N.
#      Time per LM step: ours, the adjustment time of the "solver ..." line
#      of -v over the "lin. systems" of the summary line (a rejected step
#      solves a system too); Ceres, the time of Solve() over its iterations
#      (successful + unsuccessful steps) and over its linear solves.  Peak
#      memory: the max RSS of the whole process (tests/bench/rusage.c).
#  (c) the crossover of our three reduced-camera-system solvers: 50, 100,
#      200, 400 and 800 cameras with 400 points per camera, --solver dense,
#      sparse and pcg, --itmax N: adjustment time per linear system.  Dense
#      is skipped on the sizes after the first where it took more than
#      --dense-max seconds.
#
# Every run is capped by --timeout seconds (timeout(1)); a run that hits it
# shows "timeout" in its table.
#
# BUILD_DIR (default: build-ceres in the source tree, as configured by
# docs/performance.md's libceres-dev recipe) must have demo/eucsbademo and
# data/gen_city (built here unless --no-build);
# tests/bench/ceres_compare is used when it exists.
#
# Options:
#   --itmax N       LM iterations of every run (default 5)
#   --timeout S     cap of each run in seconds (default 300)
#   --dense-max S   skip dense beyond the size where it took > S s (default 60)
#   --only LIST     comma-separated parts: a, b, c (default a,b,c)
#   --ceres PROG    the ceres_compare program (default: BUILD_DIR's)
#   --no-ceres      leave out the Ceres runs
#   --no-build      use BUILD_DIR as it is
#   --keep DIR      keep every run's output (not the problems) in DIR
# Exit: 0, 1 on failure.
set -euo pipefail

here=$(cd "$(dirname "$0")" && pwd)
src=$(cd "$here/../.." && pwd)

itmax=5
tmo=300
dense_max=60
only="a,b,c"
ceres=""
use_ceres=1
build=1
keep=""
bdir=""

usage() { sed -n '2,/^set -euo/{/^set -euo/d;s/^# \{0,1\}//;p}' "$0"; }
die() { echo "city.sh: $*" >&2; exit 1; }

while [ $# -gt 0 ]; do
  case "$1" in
    --itmax) [ $# -ge 2 ] || die "--itmax needs a value"; itmax=$2; shift 2 ;;
    --timeout) [ $# -ge 2 ] || die "--timeout needs a value"; tmo=$2; shift 2 ;;
    --dense-max) [ $# -ge 2 ] || die "--dense-max needs a value"; dense_max=$2; shift 2 ;;
    --only) [ $# -ge 2 ] || die "--only needs a value"; only=$2; shift 2 ;;
    --ceres) [ $# -ge 2 ] || die "--ceres needs a value"; ceres=$2; shift 2 ;;
    --no-ceres) use_ceres=0; shift ;;
    --no-build) build=0; shift ;;
    --keep) [ $# -ge 2 ] || die "--keep needs a value"; keep=$2; shift 2 ;;
    -h|--help) usage; exit 0 ;;
    -*) die "unknown option '$1' (try --help)" ;;
    *) [ -z "$bdir" ] || die "too many arguments"; bdir=$1; shift ;;
  esac
done
bdir=${bdir:-$src/build-ceres}
want() { case ",$only," in *",$1,"*) return 0 ;; *) return 1 ;; esac; }

if [ "$build" = 1 ]; then
  if [ ! -f "$bdir/CMakeCache.txt" ]; then
    cmake -S "$src" -B "$bdir" -DCMAKE_BUILD_TYPE=Release -DBLA_VENDOR=Generic \
      >/dev/null || die "cannot configure $bdir"
  fi
  cmake --build "$bdir" --target eucsbademo gen_city >/dev/null ||
    die "cannot build $bdir"
fi
demo=$bdir/demo/eucsbademo
gen=$bdir/data/gen_city
[ -x "$demo" ] || die "no $demo"
[ -x "$gen" ] || die "no $gen"
if [ "$use_ceres" = 1 ] && [ -z "$ceres" ] &&
   [ -x "$bdir/tests/bench/ceres_compare" ]; then
  ceres=$bdir/tests/bench/ceres_compare
fi
[ "$use_ceres" = 1 ] || ceres=""
[ -z "$ceres" ] || [ -x "$ceres" ] || die "no $ceres"
[ -z "$keep" ] || mkdir -p "$keep"

work=$(mktemp -d "${TMPDIR:-/tmp}/sba-city.XXXXXX")
trap 'rm -rf "$work"' EXIT
wrap="$work/sba_bench_rusage"
${CC:-cc} -std=c99 -O2 -Wall -Wextra -pedantic -o "$wrap" "$here/rusage.c" ||
  die "cannot compile $here/rusage.c"

echo "city.sh: $(date -u '+%Y-%m-%d %H:%M UTC'), $(uname -n), $(nproc) CPUs," \
  "load $(cut -d' ' -f1-3 /proc/loadavg), commit" \
  "$(git -C "$src" rev-parse --short HEAD 2>/dev/null || echo '?')," \
  "itmax $itmax" >&2

# gen NAME NCAMS NPOINTS: the problem file $work/NAME.txt
gen() {
  "$gen" "$2" "$3" --out "$work/$1.txt" >"$work/$1.gen" 2>&1 ||
    die "gen_city $2 $3 failed: $(tail -1 "$work/$1.gen")"
}

# run LABEL CMD...: runs CMD under the wrapper and timeout; sets rc, wall,
# kb and out (the output file)
run() {
  local label=$1
  shift
  out="$work/$label.out"
  rm -f "$out.rusage"
  set +e
  timeout "$tmo" "$wrap" "$out.rusage" "$@" >"$out" 2>&1
  rc=$?
  set -e
  wall="" cpu="" kb=""
  [ -f "$out.rusage" ] && read -r wall cpu kb _ <"$out.rusage"
  [ -z "$wall" ] || wall=$(awk -v w="$wall" 'BEGIN { printf "%.2f", w }')
  [ -z "$keep" ] || cp "$out" "$keep/$label.out"
  [ -z "$cpu" ] || cpu=$(awk -v w="$cpu" 'BEGIN { printf "%.2f", w }')
  echo "city.sh: $label: rc $rc, ${wall:-?} s wall, ${cpu:-?} s CPU," \
    "${kb:-?} kB, load $(cut -d' ' -f1-3 /proc/loadavg)" >&2
}

mb() { awk -v k="$1" 'BEGIN { printf "%.0f", k / 1024 }'; }

# ours: fields of eucsbademo -v's output: adjustment time, lin. systems,
# iterations, CG iterations, the breakdown, the final error
ours_fields() {
  awk '
    /^solver / {
      for (i = 1; i <= NF; ++i) {
        if ($i == "(" || $i ~ /^\(/) cg = substr($i, 2)
        if ($(i + 1) == "s:") t = $i
      }
      line = $0; sub(/^[^:]*: /, "", line); brk = line
    }
    /returned/ {
      for (i = 1; i <= NF; ++i) {
        if ($i == "in" && $(i + 2) == "iter,") it = $(i + 1)
        if ($i == "error") err = $(i + 1)
        if ($i == "lin." && $(i + 1) ~ /^systems/) ls = $(i - 1)
      }
    }
    END { printf "%s|%s|%s|%s|%s|%s\n", t, ls, it, cg, err, brk }' "$1"
}

# ceres: time of Solve(), iterations, lin. systems, CG per step, final error
ceres_fields() {
  awk '
    /^Ceres returned/ {
      for (i = 1; i <= NF; ++i) {
        if ($i == "in" && $(i + 2) == "iter,") it = $(i + 1)
        if ($i == "error") err = $(i + 1)
        if ($i == "lin." && $(i + 1) ~ /^systems/) ls = $(i - 1)
      }
    }
    /^Elapsed time:/ { t = $3 }
    /^Per iteration:/ {
      for (i = 1; i <= NF; ++i) if ($i == "CG") cg = $(i - 1)
    }
    END { printf "%s|%s|%s|%s|%s\n", t, it, ls, cg, err }' "$1"
}

div() { awk -v a="$1" -v b="$2" 'BEGIN { if (a == "" || b == "" || b + 0 == 0) print "?"; else printf "%.3f", a / b }'; }

# part (a) / (b): one problem, our PCG with 1 and 2 threads, Ceres
versus() {
  local name=$1 m=$2 n=$3 f
  gen "$name" "$m" "$n"
  f="$work/$name.txt"
  echo
  echo "$m cameras, $n points ($(head -1 "$f" | cut -d' ' -f3) observations), --itmax $itmax:"
  echo
  echo "| program | threads | iterations | lin. systems | CG its. | time / LM step | time / lin. system | adjustment time | process wall / CPU | peak RSS | final error |"
  echo "|---|---|---|---|---|---|---|---|---|---|---|"
  local th t ls it cg err brk
  for th in 1 2; do
    run "$name-pcg-t$th" env OMP_NUM_THREADS="$th" "$demo" --bal "$f" \
      --solver pcg --itmax "$itmax" -v
    if [ "$rc" != 0 ] && ! grep -q returned "$out"; then
      echo "| eucsbademo --solver pcg | $th | $([ "$rc" = 124 ] && echo timeout || echo "failed ($rc)") | | | | | | ${wall:-} | $(mb "${kb:-0}") MB | |"
      continue
    fi
    IFS='|' read -r t ls it cg err brk < <(ours_fields "$out")
    echo "| eucsbademo --solver pcg | $th | $it | $ls | $cg | $(div "$t" "$it") s | $(div "$t" "$ls") s | $t s | $wall / $cpu s | $(mb "$kb") MB | $err |"
    echo "city.sh: $name-pcg-t$th: $brk" >&2
    breakdown+=("$name, $th thread(s): $brk")
  done
  if [ -n "$ceres" ]; then
    run "$name-ceres" "$ceres" --bal "$f" --iterative --analytic --threads 1 \
      --itmax "$itmax"
    if ! grep -q '^Ceres returned' "$out"; then
      echo "| Ceres ITERATIVE_SCHUR, analytic | 1 | $([ "$rc" = 124 ] && echo timeout || echo "failed ($rc)") | | | | | | ${wall:-} | $(mb "${kb:-0}") MB | |"
    else
      IFS='|' read -r t it ls cg err < <(ceres_fields "$out")
      echo "| Ceres ITERATIVE_SCHUR, analytic | 1 | $it | $ls | $cg / step | $(div "$t" "$it") s | $(div "$t" "$ls") s | $t s | $wall / $cpu s | $(mb "$kb") MB | $err |"
      breakdown+=("$name, $(grep '^Elapsed time:' "$out" | sed 's/^[^(]*(//; s/)$//')")
    fi
  fi
}

breakdown=()
if want a; then versus city500 500 200000; fi
if want b; then versus venice 1778 1000000; fi
rm -f "$work"/city500.txt "$work"/venice.txt

if want c; then
  echo
  echo "Crossover, 400 points per camera, --itmax $itmax: adjustment time per linear system (lin. systems; CG iterations for pcg; peak RSS):"
  echo
  echo "| cameras | S order | observations | dense | sparse | pcg |"
  echo "|---|---|---|---|---|---|"
  dense_ok=1
  for m in 50 100 200 400 800; do
    n=$((400 * m))
    gen "x$m" "$m" "$n"
    f="$work/x$m.txt"
    row="| $m | $((9 * m)) | $(head -1 "$f" | cut -d' ' -f3) |"
    for s in dense sparse pcg; do
      if [ "$s" = dense ] && [ "$dense_ok" = 0 ]; then
        row="$row skipped |"
        continue
      fi
      run "x$m-$s" env OMP_NUM_THREADS=1 "$demo" --bal "$f" --solver "$s" \
        --itmax "$itmax" -v
      if ! grep -q returned "$out"; then
        row="$row $([ "$rc" = 124 ] && echo "timeout (> $tmo s)" || echo "failed ($rc)") |"
        [ "$s" != dense ] || dense_ok=0
        continue
      fi
      IFS='|' read -r t ls it cg err brk < <(ours_fields "$out")
      cell="$(div "$t" "$ls") s ($ls"
      [ "$s" != pcg ] || cell="$cell; $cg CG"
      row="$row $cell; $(mb "$kb") MB) |"
      echo "city.sh: x$m-$s: $brk" >&2
      if [ "$s" = dense ] && awk -v w="$wall" -v x="$dense_max" 'BEGIN { exit !(w > x) }'; then
        dense_ok=0
      fi
    done
    echo "$row"
    rm -f "$f"
  done
fi

if [ "${#breakdown[@]}" -gt 0 ]; then
  echo
  echo "Where the time goes (eucsbademo -v; Ceres' Summary):"
  echo
  for b in "${breakdown[@]}"; do echo "- $b"; done
fi
