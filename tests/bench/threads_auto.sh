#!/usr/bin/env bash
# The automatic thread count against one thread (issue 12; results in
# docs/performance.md, "Threads by default"): the same eucsbademo run with
# OMP_NUM_THREADS unset (the library's automatic choice, src/tuner.h) and
# with OMP_NUM_THREADS=1, alternately, on an idle machine and with one core
# kept busy by a spinning shell.
#
#   tests/bench/threads_auto.sh [--reps N] [--only LIST] [--no-busy]
#                               [--city] [--data DIR] BUILD_DIR
#
# Runs (sba's default options, in the demo folder): 7cams, 54cams,
# 54camsvarKD, ladybug (--bal Ladybug); with --city also a generated city
# (gen_city 100 30000, --bal, --itmax 20), big enough for threads to pay.
# For each run and load, prints the median and minimum wall time of the
# whole process (tests/bench/rusage.c) of both settings and the ratios
# automatic / one thread, and checks that the two settings print the same
# results (every line but the timing).
# Exit: 0, 1 when results differ or a run fails, 77 without the data.
set -euo pipefail
here=$(cd "$(dirname "$0")" && pwd)
src=$(cd "$here/../.." && pwd)
reps=7 only="" busy=1 city=0 build=""
data="${SBA_SHARED_DATA:-$src/../shared/data}"
die() { echo "threads_auto.sh: $*" >&2; exit 2; }
while [ $# -gt 0 ]; do
  case "$1" in
    --reps) reps=$2; shift 2 ;;
    --only) only=$2; shift 2 ;;
    --no-busy) busy=0; shift ;;
    --city) city=1; shift ;;
    --data) data=$2; shift 2 ;;
    -h|--help) sed -n '2,/^set -euo/{/^set -euo/d;s/^# \{0,1\}//;p}' "$0"; exit 0 ;;
    -*) die "unknown option '$1'" ;;
    *) build=$1; shift ;;
  esac
done
[ -n "$build" ] || die "usage: threads_auto.sh [options] BUILD_DIR"
prog="$(cd "$build" && pwd)/demo/eucsbademo"
gen="$(cd "$build" && pwd)/data/gen_city"
[ -x "$prog" ] || die "no $prog (build it first)"
demo="$data/sba-demo"
bal="$(cd "$data/bal" 2>/dev/null && pwd)/problem-49-7776-pre.txt"
[ -f "$demo/54cams.txt" ] || { echo "threads_auto.sh: no data: skipped"; exit 77; }

work=$(mktemp -d)
spin=""
cleanup() { [ -n "$spin" ] && kill "$spin" 2>/dev/null; rm -rf "$work"; }
trap cleanup EXIT
wrap="$work/rusage"
${CC:-cc} -std=c99 -O2 -o "$wrap" "$here/rusage.c" || die "cannot compile rusage.c"

runs=("7cams|7cams.txt 7pts.txt calib.txt" "54cams|54cams.txt 54pts.txt calib.txt"
      "54camsvarKD|54camsvarKD.txt 54pts.txt" "ladybug|--bal $bal")
if [ "$city" = 1 ]; then
  [ -x "$gen" ] || die "no $gen"
  "$gen" 100 30000 --out "$work/city100.txt" > /dev/null
  runs+=("city100|--bal $work/city100.txt --itmax 20")
fi
selected() { [ -z "$only" ] || case ",$only," in *",$1,"*) return 0 ;; *) return 1 ;; esac; }

# one MODE OUT ARGS...: a timed run (MODE 1: OMP_NUM_THREADS=1; auto: unset)
one() {
  local mode=$1 out=$2; shift 2
  ( if [ "$mode" = auto ]; then unset OMP_NUM_THREADS; else export OMP_NUM_THREADS=1; fi
    cd "$demo" && exec "$wrap" "$out.t" "$@" > "$out.out" 2>&1 ) ||
    { cat "$out.out" >&2; echo "threads_auto.sh: failed: $*" >&2; exit 1; }
  grep -v '^Elapsed time:' "$out.out" > "$out.res"
}
# median and minimum of the first column of files
stats() { cat "$@" | awk '{print $1}' | sort -g | awk '{a[NR]=$1} END {printf "%.4f %.4f", a[int((NR+1)/2)], a[1]}'; }

loads="idle"
[ "$busy" = 1 ] && loads="idle busy"
echo "machine: $(sed -n 's/^model name[[:space:]]*: *//p' /proc/cpuinfo | head -1), $(nproc) cores; load at start: $(cut -d' ' -f1-3 /proc/loadavg)"
echo
echo "| run | load | one thread median (min) s | automatic median (min) s | ratio median | ratio min |"
echo "|---|---|---|---|---|---|"
status=0
for load in $loads; do
  if [ "$load" = busy ]; then
    timeout 1200 sh -c 'while :; do :; done' & spin=$!
  fi
  for r in "${runs[@]}"; do
    name=${r%%|*} args=${r#*|}
    selected "$name" || continue
    # shellcheck disable=SC2086
    for k in $(seq "$reps"); do
      one 1 "$work/$name-$load-1-$k" "$prog" $args
      one auto "$work/$name-$load-a-$k" "$prog" $args
    done
    if ! cmp -s "$work/$name-$load-1-1.res" "$work/$name-$load-a-1.res"; then
      echo "threads_auto.sh: $name: results differ between the settings" >&2
      diff "$work/$name-$load-1-1.res" "$work/$name-$load-a-1.res" >&2 || true
      status=1
    fi
    read -r m1 n1 <<<"$(stats "$work/$name-$load-1-"*.t)"
    read -r ma na <<<"$(stats "$work/$name-$load-a-"*.t)"
    awk -v n="$name" -v l="$load" -v m1="$m1" -v n1="$n1" -v ma="$ma" -v na="$na" \
      'BEGIN { printf "| %s | %s | %.3f (%.3f) | %.3f (%.3f) | %.2f | %.2f |\n", n, l, m1, n1, ma, na, ma / m1, na / n1 }'
  done
  if [ -n "$spin" ]; then kill "$spin" 2>/dev/null || true; wait "$spin" 2>/dev/null || true; spin=""; fi
done
echo
echo "load at end: $(cut -d' ' -f1-3 /proc/loadavg); reps $reps; build $build"
exit $status
