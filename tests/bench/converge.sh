#!/usr/bin/env bash
# Time to a good answer at city scale (issue 15; results in
# docs/performance.md, "Converging at city scale").
#
#   tests/bench/converge.sh [options] [BUILD_DIR]
#
# Adjusts one BAL problem (a city made by gen_city, or --bal FILE) with a
# robust cost, one thread each, every program writing a trace (the CSV of
# eucsbademo --trace, docs/formats.md):
#
#   ours      eucsbademo --bal F --robust R --threads 1 --itmax N: the
#             defaults (--solver auto and what --bal implies)
#   ours-pcg  the same with --solver pcg (the previous automatic choice
#             at this size), for reference
#   ceres-sj  ceres_compare --iterative --preconditioner schur_jacobi
#             --analytic --robust R --threads 1 --itmax N: Ceres Solver's
#             ITERATIVE_SCHUR with the project's Jacobians (Ceres' default
#             function_tolerance 1e-6 may stop it before N iterations)
#   ceres-cj  the same with cluster_jacobi
#
# run in the order ours, ceres-sj, ours-pcg, ceres-cj (ours and Ceres
# alternated), each timed by sba_bench_rusage (wall, CPU, peak RSS) with
# the load average before and after, then converge_report.py: the best cost
# any run reached, the time each took to within --within of it, the ratios
# to the best Ceres preconditioner, a markdown table and a plot.  A run
# that never got there is reported with the time of its whole trace (so
# a ratio against it is an upper bound).
#
# BUILD_DIR (default build-ceres in the source tree) must have
# demo/eucsbademo, data/gen_city and tests/bench/ceres_compare (configured
# with -DSBA_BENCH_CERES=ON, docs/performance.md); ceres runs are left out
# when ceres_compare is missing.
#
# Options:
#   --cams M --points N  the city: gen_city M N (default 500 200000),
#                        its default noise and outliers, seed 1
#   --bal FILE           adjust FILE instead
#   --robust KIND:C      huber:2 (default) or cauchy:C
#   --itmax N            iterations of every run (default 100); the best
#                        cost is the best of these
#   --ceres-itmax M      let the Ceres runs go on to M iterations (default
#                        N), to see when they reach the threshold
#   --within F[,F2..]    the thresholds, relative to the best (default
#                        0.01,0.001: a table for each)
#   --only LIST          comma-separated programs (default all four)
#   --out DIR            keep traces, logs, table and plot in DIR (default:
#                        a temporary directory, deleted; the table is
#                        printed either way)
#   --plot FILE          write the plot (SVG or PNG) to FILE
#   --timeout S          cap of each run (default 3600 s)
set -euo pipefail

here=$(cd "$(dirname "$0")" && pwd)
src=$(cd "$here/../.." && pwd)
cams=500 points=200000 bal= robust=huber:2 itmax=100 within=0.01,0.001
only=ours,ours-pcg,ceres-sj,ceres-cj out= plot= timeout=3600 build=
citmax=
while [ $# -gt 0 ]; do
  case $1 in
    --cams) cams=$2; shift 2 ;;
    --points) points=$2; shift 2 ;;
    --bal) bal=$2; shift 2 ;;
    --robust) robust=$2; shift 2 ;;
    --itmax) itmax=$2; shift 2 ;;
    --ceres-itmax) citmax=$2; shift 2 ;;
    --within) within=$2; shift 2 ;;
    --only) only=$2; shift 2 ;;
    --out) out=$2; shift 2 ;;
    --plot) plot=$2; shift 2 ;;
    --timeout) timeout=$2; shift 2 ;;
    -h|--help) sed -n '2,45p' "$0"; exit 0 ;;
    -*) echo "converge.sh: unknown option '$1'" >&2; exit 2 ;;
    *) build=$1; shift ;;
  esac
done
build=$(cd "${build:-$src/build-ceres}" && pwd)
demo=$build/demo/eucsbademo ceres=$build/tests/bench/ceres_compare
for f in "$demo" "$build/data/gen_city"; do
  [ -x "$f" ] || { echo "converge.sh: $f is missing (build it first)" >&2; exit 2; }
done
if [ -n "$out" ]; then
  mkdir -p "$out"; dir=$(cd "$out" && pwd)
else
  dir=$(mktemp -d); trap 'rm -rf "$dir"' EXIT
fi
if [ -z "$bal" ]; then
  bal=$dir/city-$cams-$points.txt
  [ -s "$bal" ] || "$build/data/gen_city" "$cams" "$points" --out "$bal" \
    2> "$dir/gen_city.log"
fi
rus=$dir/sba_bench_rusage
${CC:-cc} -std=c99 -O2 -o "$rus" "$here/rusage.c" ||
  { echo "converge.sh: cannot compile $here/rusage.c" >&2; exit 2; }
export OMP_NUM_THREADS=1

run() { # NAME COMMAND...
  local name=$1; shift
  case ",$only," in *",$name,"*) ;; *) return 0 ;; esac
  echo "== $name: $* (load: $(cut -d' ' -f1-3 /proc/loadavg))" >> "$dir/runs.log"
  timeout "$timeout" "$rus" "$dir/$name.rusage" "$@" > "$dir/$name.log" 2>&1 \
    || echo "   $name: exit status $?" >> "$dir/runs.log"
  echo "   done (load: $(cut -d' ' -f1-3 /proc/loadavg)): $(cat "$dir/$name.rusage" 2>/dev/null)" >> "$dir/runs.log"
  traces+=("$dir/$name.csv=$name")
}
traces=()
: > "$dir/runs.log"
common=(--bal "$bal" --robust "$robust" --threads 1 --itmax "$itmax")
cmn=(--bal "$bal" --robust "$robust" --threads 1 --itmax "${citmax:-$itmax}")
run ours "$demo" "${common[@]}" -v --trace "$dir/ours.csv"
if [ -x "$ceres" ]; then
  run ceres-sj "$ceres" "${cmn[@]}" --iterative --analytic \
    --preconditioner schur_jacobi --trace "$dir/ceres-sj.csv"
fi
run ours-pcg "$demo" "${common[@]}" -v --solver pcg --trace "$dir/ours-pcg.csv"
if [ -x "$ceres" ]; then
  run ceres-cj "$ceres" "${cmn[@]}" --iterative --analytic \
    --preconditioner cluster_jacobi --trace "$dir/ceres-cj.csv"
fi
cat "$dir/runs.log"
py=/usr/bin/python3; [ -x "$py" ] || py=python3
"$py" "$here/converge_report.py" --within "$within" \
  --best-its "$itmax" --cpu-axis --title "$(basename "$bal"), $robust, one thread" \
  ${plot:+--plot "$plot"} "${traces[@]}"
