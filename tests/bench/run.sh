#!/usr/bin/env bash
# Benchmark of eucsbademo (issue 4; results in docs/performance.md).
#
#   tests/bench/run.sh [options] [BUILD_DIR]
#
# Runs eucsbademo on sba 1.6's six demo sequences and, when eucsbademo has
# --bal, on the BAL Ladybug problem, REPS times each, and prints a markdown
# table: median wall time of the whole process, iterations, final and
# initial error (mean squared pixel error per observation), peak memory
# (max RSS).  When BUILD_DIR has tests/bench/ceres_compare (CMake option
# SBA_BENCH_CERES=ON, needs libceres-dev) the same problems are solved with
# Ceres Solver in the same run, and a second table gives the ratios against
# Ceres and against sba 1.6's figures (../shared/data/README.md: sba 1.6 is
# GPL and not in Debian, so it cannot be run here).
#
# BUILD_DIR (default: build-bench in the source tree) is configured
# (Release) and built when it has no CMakeCache.txt, else brought up to date
# with cmake --build, unless --no-build.
#
# Options:
#   --reps N      repetitions of each run (default 5)
#   --quick       one repetition of each (what ctest's bench_quick runs)
#   --threads N   threads of both programs (default 1, as sba 1.6 and the
#                 Ceres figures of the README): OMP_NUM_THREADS for
#                 eucsbademo (an SBA_OPENMP build), --threads for Ceres
#   --only LIST   comma-separated run names (7cams,9cams,54cams,7camsvarK,
#                 54camsvarK,54camsvarKD,ladybug)
#   --data DIR    the shared data (default: $SBA_SHARED_DATA, else
#                 ../shared/data beside the source tree)
#   --ceres PROG  the ceres_compare program to use (default: the one in
#                 BUILD_DIR/tests/bench, when there)
#   --no-ceres    leave out the Ceres rows even when ceres_compare exists
#   --no-build    use BUILD_DIR as it is
#   --keep DIR    keep every run's output in DIR
# Exit: 0, 1 on failure, 77 when the data is absent.
set -euo pipefail

here=$(cd "$(dirname "$0")" && pwd)
src=$(cd "$here/../.." && pwd)

reps=5
threads=1
only=""
data="${SBA_SHARED_DATA:-$src/../shared/data}"
use_ceres=1
ceres=""
build=1
keep=""
bdir=""

usage() { sed -n '2,/^set -euo/{/^set -euo/d;s/^# \{0,1\}//;p}' "$0"; }
die() { echo "run.sh: $*" >&2; exit 1; }

while [ $# -gt 0 ]; do
  case "$1" in
    --reps) [ $# -ge 2 ] || die "--reps needs a value"; reps=$2; shift 2 ;;
    --reps=*) reps=${1#*=}; shift ;;
    --quick) reps=1; shift ;;
    --threads) [ $# -ge 2 ] || die "--threads needs a value"; threads=$2; shift 2 ;;
    --threads=*) threads=${1#*=}; shift ;;
    --only) [ $# -ge 2 ] || die "--only needs a value"; only=$2; shift 2 ;;
    --only=*) only=${1#*=}; shift ;;
    --data) [ $# -ge 2 ] || die "--data needs a value"; data=$2; shift 2 ;;
    --data=*) data=${1#*=}; shift ;;
    --keep) [ $# -ge 2 ] || die "--keep needs a value"; keep=$2; shift 2 ;;
    --keep=*) keep=${1#*=}; shift ;;
    --ceres) [ $# -ge 2 ] || die "--ceres needs a value"; ceres=$2; shift 2 ;;
    --ceres=*) ceres=${1#*=}; shift ;;
    --no-ceres) use_ceres=0; shift ;;
    --no-build) build=0; shift ;;
    -h|--help) usage; exit 0 ;;
    -*) die "unknown option '$1' (try --help)" ;;
    *) [ -z "$bdir" ] || die "more than one build dir"; bdir=$1; shift ;;
  esac
done
case "$reps" in ''|*[!0-9]*|0) die "--reps: a positive integer, not '$reps'" ;; esac
case "$threads" in ''|*[!0-9]*|0) die "--threads: a positive integer, not '$threads'" ;; esac
[ -n "$bdir" ] || bdir="$src/build-bench"
# (nproc heeds OMP_NUM_THREADS: count the cores before setting it)
cores=$(getconf _NPROCESSORS_ONLN 2>/dev/null || nproc 2>/dev/null || echo 2)
# eucsbademo's threads (the library's OpenMP regions, when built with them)
export OMP_NUM_THREADS="$threads"

demo="$data/sba-demo"
bal="$data/bal/problem-49-7776-pre.txt"
if [ ! -f "$demo/7cams.txt" ]; then
  echo "run.sh: no demo data in $demo: skipped"
  exit 77
fi

# ---- build ----
if [ "$build" = 1 ]; then
  if [ ! -f "$bdir/CMakeCache.txt" ]; then
    ceres_opt=""
    # the Ceres comparison when Ceres is installed (see docs/performance.md
    # for what installing it does to BLAS)
    for d in /usr/lib/x86_64-linux-gnu/cmake/Ceres /usr/lib/cmake/Ceres \
             /usr/local/lib/cmake/Ceres; do
      if [ -f "$d/CeresConfig.cmake" ]; then ceres_opt="-DSBA_BENCH_CERES=ON"; fi
    done
    # BLA_VENDOR=Generic: the libblas.so/liblapack.so that the system selects
    # (update-alternatives), and nothing else: without it CMake prefers ATLAS
    # whenever its -dev package is there (libceres-dev pulls it), and BLAS
    # calls would go to ATLAS whatever the alternatives say.
    cmake -S "$src" -B "$bdir" -DCMAKE_BUILD_TYPE=Release -DBLA_VENDOR=Generic \
      $ceres_opt >&2
  fi
  targets=(--target eucsbademo)
  if grep -q '^SBA_BENCH_CERES:BOOL=ON' "$bdir/CMakeCache.txt"; then
    targets+=(--target ceres_compare)
  fi
  cmake --build "$bdir" -j "$cores" "${targets[@]}" >&2
fi
eucsbademo="$bdir/demo/eucsbademo"
[ -x "$eucsbademo" ] || die "no $eucsbademo (build it, or drop --no-build)"
if [ -n "$ceres" ]; then
  [ -x "$ceres" ] || die "--ceres: no program $ceres"
  ceres=$(cd "$(dirname "$ceres")" && pwd)/$(basename "$ceres")
else
  ceres="$bdir/tests/bench/ceres_compare"
  [ -x "$ceres" ] || ceres=""
fi
[ "$use_ceres" = 1 ] || ceres=""

# ---- the timing wrapper (wall time and max RSS of the whole process) ----
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
wrap="$work/sba_bench_rusage"
${CC:-cc} -std=c99 -O2 -Wall -Wextra -pedantic -o "$wrap" "$here/rusage.c" ||
  die "cannot compile $here/rusage.c"

# ---- the runs ----
# name|eucsbademo arguments (run in the demo folder)|sba 1.6's time (README)|
# ceres_compare arguments, variants separated by ';' (the ratios take the
# fastest).  Ceres' function tolerance: 1e-6 everywhere; on the demo runs it
# already brings Ceres to eucsbademo's final error (the 6 digits printed;
# docs/performance.md), on BAL it is that of the README.  The demo runs are
# solved with eucsbademo's local rotation and with Ceres' own quaternion
# manifold (--manifold); with autodiff and with the project's analytic
# Jacobians (--analytic), Ceres at its best.
runs=(
  "7cams|7cams.txt 7pts.txt calib.txt|0.02|--ftol 1e-6 7cams.txt 7pts.txt calib.txt;--manifold --ftol 1e-6 7cams.txt 7pts.txt calib.txt;--analytic --ftol 1e-6 7cams.txt 7pts.txt calib.txt"
  "9cams|9cams.txt 9pts.txt calib.txt|0.02|--ftol 1e-6 9cams.txt 9pts.txt calib.txt;--manifold --ftol 1e-6 9cams.txt 9pts.txt calib.txt;--analytic --ftol 1e-6 9cams.txt 9pts.txt calib.txt"
  "54cams|54cams.txt 54pts.txt calib.txt|0.54|--ftol 1e-6 54cams.txt 54pts.txt calib.txt;--manifold --ftol 1e-6 54cams.txt 54pts.txt calib.txt;--analytic --ftol 1e-6 54cams.txt 54pts.txt calib.txt"
  "7camsvarK|7camsvarK.txt 7pts.txt|0.13|"
  "54camsvarK|54camsvarK.txt 54pts.txt|2.55|"
  "54camsvarKD|54camsvarKD.txt 54pts.txt|4.68|"
  "ladybug|--bal $bal|-|--ftol 1e-6 --bal $bal;--analytic --ftol 1e-6 --bal $bal"
)
cthreads="--threads $threads"
# eucsbademo's demo runs also with Ceres-like damping (what --bal does by
# default): Marquardt's scaling, mu0 = 1e-4 times the largest diagonal
# element, and a relative reduction threshold eps4 = 5e-7 (stop when the
# error falls by less than that fraction), when eucsbademo has --damping.
alt_opts=""
if "$eucsbademo" --help 2>/dev/null | grep -q -- '--damping'; then
  alt_opts="--damping marquardt --opts 1e-4,1e-12,1e-12,1e-12,5e-7"
fi
has_bal=0
if "$eucsbademo" --help 2>/dev/null | grep -q -- '--bal' && [ -f "$bal" ]; then
  has_bal=1
fi

selected() {
  [ -z "$only" ] && return 0
  case ",$only," in *",$1,"*) return 0 ;; esac
  return 1
}

median() {
  sort -g | awk '{ a[NR] = $1 }
    END { if (NR % 2) print a[(NR + 1) / 2];
          else printf "%.6f\n", (a[NR / 2] + a[NR / 2 + 1]) / 2 }'
}

# time_runs LABEL PROGRAM ARGS...: runs it $reps times in the demo folder;
# sets r_wall and r_cpu (medians, s), r_mem (max RSS, KB), r_iter, r_err,
# r_init (from the summary line, which must be the same every time)
time_runs() {
  local label=$1 prog=$2
  shift 2
  local k out wall cpu kb walls="" cpus="" mem=0 line sum prev=""
  for ((k = 1; k <= reps; ++k)); do
    out="$work/$label.$k"
    if ! (cd "$demo" && "$wrap" "$out.rusage" "$prog" "$@" \
            >"$out.out" 2>"$out.err"); then
      cat "$out.out" "$out.err" >&2
      die "$label: $prog $* failed"
    fi
    read -r wall cpu kb _ <"$out.rusage"
    walls="$walls$wall"$'\n'
    cpus="$cpus$cpu"$'\n'
    [ "$kb" -gt "$mem" ] && mem=$kb
    line=$(grep -E ' returned .* iter, reason .*error .*\[initial ' \
             "$out.out" | tail -n 1) ||
      die "$label: no summary line in the output of $prog"
    sum=$(sed -E 's/.* in ([0-9.e+-]+) iter, .*error ([^ ]+) \[initial ([^]]+)\].*/\1 \2 \3/' <<<"$line")
    if [ -n "$prev" ] && [ "$prev" != "$sum" ]; then
      echo "run.sh: $label: the repetitions differ ($prev / $sum)" >&2
    fi
    prev=$sum
    if [ -n "$keep" ]; then
      mkdir -p "$keep"
      cp "$out.out" "$keep/$label.$k.out"
      cp "$out.rusage" "$keep/$label.$k.rusage"
    fi
  done
  r_wall=$(printf '%s' "$walls" | median)
  r_cpu=$(printf '%s' "$cpus" | median)
  r_mem=$mem
  read -r r_iter r_err r_init <<<"$prev"
}

mb() { awk -v k="$1" 'BEGIN { printf "%.1f", k / 1024 }'; }
sec() { printf '%.3f' "$1"; }
# ratio A B: "A/B (N.Nx faster|slower)"
ratio() {
  awk -v a="$1" -v b="$2" 'BEGIN {
    if (a <= b) printf "%.2f (%.1fx faster)", a / b, b / a
    else printf "%.2f (%.1fx slower)", a / b, a / b }'
}

busy=""
# busy LABEL: notes a run whose CPU time is well below its wall time (the
# machine was busy: its wall time is inflated)
note_busy() {
  if awk -v c="$r_cpu" -v w="$r_wall" \
       'BEGIN { exit !(w - c > 0.15 * w && w - c > 0.01) }'; then
    busy="$busy $1"
  fi
}

load_before=$(cut -d' ' -f1-3 /proc/loadavg 2>/dev/null || echo "?")
rows=""
ratios=""
for spec in "${runs[@]}"; do
  IFS='|' read -r name args sbatime cargs <<<"$spec"
  selected "$name" || continue
  if [ "$name" = ladybug ] && [ "$has_bal" = 0 ]; then
    echo "run.sh: ladybug: eucsbademo has no --bal (or no $bal): left out" >&2
    continue
  fi
  # shellcheck disable=SC2086  # the argument lists split on blanks
  time_runs "$name" "$eucsbademo" $args
  o_wall=$r_wall o_mem=$r_mem
  note_busy "$name"
  rows="$rows| $name | eucsbademo | $(sec "$r_wall") | $(sec "$r_cpu") | $r_iter | $r_err | $r_init | $(mb "$r_mem") |"$'\n'
  rs="-" rc="-" rm="-" ct="-" at="-"
  [ "$sbatime" = "-" ] || rs=$(ratio "$o_wall" "$sbatime")
  if [ -n "$alt_opts" ] && [ "$name" != ladybug ]; then
    # shellcheck disable=SC2086
    time_runs "$name-marquardt" "$eucsbademo" $alt_opts $args
    note_busy "$name-marquardt"
    rows="$rows| $name | eucsbademo, Ceres-like damping | $(sec "$r_wall") | $(sec "$r_cpu") | $r_iter | $r_err | $r_init | $(mb "$r_mem") |"$'\n'
    at=$(sec "$r_wall")
  fi
  if [ -n "$ceres" ] && [ -n "$cargs" ]; then
    best_wall="" best_mem=""
    IFS=';' read -r -a variants <<<"$cargs"
    for v in "${variants[@]}"; do
      label="$name-ceres"
      what="Ceres"
      case " $v " in
        *" --manifold "*) label="$label-manifold"; what="$what, quaternion manifold" ;;
        *" --analytic "*) label="$label-analytic"; what="$what, analytic Jacobians" ;;
      esac
      # shellcheck disable=SC2086
      time_runs "$label" "$ceres" $cthreads $v
      note_busy "$label"
      tol=$(sed -E 's/.*--ftol ([^ ]+).*/\1/' <<<"$v")
      rows="$rows| $name | $what (ftol $tol) | $(sec "$r_wall") | $(sec "$r_cpu") | $r_iter | $r_err | $r_init | $(mb "$r_mem") |"$'\n'
      if [ -z "$best_wall" ] ||
         awk -v a="$r_wall" -v b="$best_wall" 'BEGIN { exit !(a < b) }'; then
        best_wall=$r_wall best_mem=$r_mem
      fi
    done
    ct=$(sec "$best_wall")
    rc=$(ratio "$o_wall" "$best_wall")
    rm=$(awk -v a="$o_mem" -v b="$best_mem" 'BEGIN { printf "%.2f", a / b }')
  fi
  ratios="$ratios| $name | $(sec "$o_wall") | $at | $sbatime | $rs | $ct | $rc | $rm |"$'\n'
done
load_after=$(cut -d' ' -f1-3 /proc/loadavg 2>/dev/null || echo "?")

# ---- the report ----
blas=$(readlink -f /etc/alternatives/libblas.so.3-x86_64-linux-gnu 2>/dev/null || echo "?")
lapack=$(readlink -f /etc/alternatives/liblapack.so.3-x86_64-linux-gnu 2>/dev/null || echo "?")
cpu=$(lscpu 2>/dev/null | sed -n 's/^Model name: *//p' | head -n 1)
commit=$(git -C "$src" rev-parse --short HEAD 2>/dev/null || echo "?")
if [ "$commit" != "?" ] &&
   [ -n "$(git -C "$src" status --porcelain --untracked-files=no 2>/dev/null)" ]; then
  commit="$commit (with uncommitted changes)"
fi
ccpath=$(sed -n 's/^CMAKE_C_COMPILER:[A-Z]*=//p' "$bdir/CMakeCache.txt" 2>/dev/null | head -n 1)
ccver=""
if [ -n "$ccpath" ]; then
  ccver=$("$ccpath" --version 2>/dev/null | head -n 1 || true)
fi
btype=$(sed -n 's/^CMAKE_BUILD_TYPE:[A-Z]*=//p' "$bdir/CMakeCache.txt" 2>/dev/null | head -n 1)
ceresver=""
[ -z "$ceres" ] || ceresver=$(grep -oh 'Ceres Solver [0-9.]*' "$work"/*-ceres.1.out 2>/dev/null | head -n 1 || true)

echo "## Benchmark: $(date -u '+%Y-%m-%d %H:%M UTC')"
echo
omp="no OpenMP"
if ldd "$eucsbademo" 2>/dev/null | grep -q 'libgomp\|libomp'; then
  omp="OpenMP build"
fi
echo "- machine: ${cpu:-?}, $cores cores; load average before $load_before, after $load_after"
echo "- threads: $threads (eucsbademo: $omp, OMP_NUM_THREADS=$threads; Ceres: num_threads $threads)"
echo "- BLAS: $blas; LAPACK: $lapack (the same for both programs)"
echo "- commit: $commit; build: ${btype:-?}, ${ccver:-?}${ceresver:+; $ceresver}"
echo "- $reps repetition(s) of each run; time: median wall time of the whole process; CPU: median user+system time; peak RSS: the largest max RSS"
if [ -n "$alt_opts" ]; then
  echo "- eucsbademo: sba 1.6's defaults; \"Ceres-like damping\": $alt_opts (the defaults of --bal)"
fi
if [ -n "$busy" ]; then
  echo "- CAUTION: the machine was busy: wall time over CPU time by more than 15% (and 10 ms) in:$busy (compare the CPU column)"
fi
echo
echo "| run | program | time (s) | CPU (s) | iter | error | initial | peak RSS (MB) |"
echo "|---|---|---|---|---|---|---|---|"
printf '%s' "$rows"
echo
echo "Ratios of the median wall times of eucsbademo with sba's defaults (and of peak RSS) against sba 1.6's figures"
echo "in ../shared/data/README.md (sba 1.6 is GPL and not in Debian: not run"
echo "here) and against the fastest Ceres variant in this run:"
echo
echo "| run | ours (s) | ours, Ceres-like damping (s) | sba 1.6 (s) | ours/sba | Ceres (s) | ours/Ceres | RSS ours/Ceres |"
echo "|---|---|---|---|---|---|---|---|"
printf '%s' "$ratios"
