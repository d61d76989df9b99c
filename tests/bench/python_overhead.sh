#!/usr/bin/env bash
# The Python package's overhead on Ladybug (issue 18; results in
# docs/performance.md, "The Python package"): eucsbademo --bal and a
# Python program doing the same with sba.read_bal and sba.adjust, run
# alternately, each in a fresh process.
#
#   tests/bench/python_overhead.sh [--reps N] [--threads T] [--data DIR]
#                                  [--python PY] BUILD_DIR
#
# Measured in each run: the adjustment (eucsbademo's "Elapsed time", the
# time of its sba_model_adjust call; for Python the wall time of the
# sba.adjust call: checks, sorting and copying of the arrays, and the same
# sba_model_adjust; and the part of it outside sba_ext_levmar, the
# call's wall time less the library's own time_total), and the whole process (tests/bench/rusage.c's wall
# time: for Python also the interpreter's start and numpy's import).
# Prints the medians and the ratios Python / C, and checks that both print
# the same final error.  --threads (default 1) for both, so that the
# automatic thread count's trial does not add its noise.
# Exit: 0, 1 when the results differ or a run fails, 77 without Ladybug.
set -euo pipefail
here=$(cd "$(dirname "$0")" && pwd)
src=$(cd "$here/../.." && pwd)
reps=11 threads=1 build="" py=/usr/bin/python3
data="${SBA_SHARED_DATA:-$src/../shared/data}"
die() { echo "python_overhead.sh: $*" >&2; exit 2; }
while [ $# -gt 0 ]; do
  case "$1" in
    --reps) reps=$2; shift 2 ;;
    --threads) threads=$2; shift 2 ;;
    --data) data=$2; shift 2 ;;
    --python) py=$2; shift 2 ;;
    -h|--help) sed -n '2,/^set -euo/{/^set -euo/d;s/^# \{0,1\}//;p}' "$0"; exit 0 ;;
    -*) die "unknown option '$1'" ;;
    *) build=$1; shift ;;
  esac
done
[ -n "$build" ] || die "usage: python_overhead.sh [options] BUILD_DIR"
build=$(cd "$build" && pwd)
demo="$build/demo/eucsbademo"
lady="$data/bal/problem-49-7776-pre.txt"
[ -x "$demo" ] || die "no $demo (build it first)"
[ -e "$build/python/sba/__init__.py" ] || die "no Python package in $build/python"
[ -e "$lady" ] || { echo "python_overhead.sh: no $lady: skipped"; exit 77; }
work=$(mktemp -d "${TMPDIR:-/tmp}/sba-pybench.XXXXXX")
trap 'rm -rf "$work"' EXIT
cc -O2 -o "$work/rusage" "$here/rusage.c"

cat >"$work/adjust.py" <<PYEOF
import sys, time
import sba
data = sba.read_bal(sys.argv[1])
t0 = time.perf_counter()
cams, pts, res = sba.adjust(*data, threads=$threads)
t1 = time.perf_counter()
print("iterations %d error %.6g" % (res.iterations, res.final_error / res.measurements))
print("adjust %.6f" % (t1 - t0))
print("outside %.6f" % (t1 - t0 - res.time_total))
PYEOF

echo "python_overhead: $reps alternate runs on Ladybug, $threads thread(s); load: $(uptime | sed 's/.*load average/load average/')"
: >"$work/c.txt"; : >"$work/p.txt"
for r in $(seq "$reps"); do
  "$work/rusage" "$work/c.rus" "$demo" --bal "$lady" --threads "$threads" >"$work/c.out"
  c_adj=$(sed -n 's/^Elapsed time: [0-9.]* seconds, \([0-9.]*\) msecs/\1/p' "$work/c.out")
  c_err=$(sed -n 's/.* in \([0-9]*\) iter, reason [0-9]*, error \([^ ]*\) .*/iterations \1 error \2/p' "$work/c.out")
  c_wall=$(cut -d' ' -f1 "$work/c.rus")
  PYTHONPATH="$build/python" "$work/rusage" "$work/p.rus" "$py" "$work/adjust.py" "$lady" >"$work/p.out"
  p_adj=$(sed -n 's/^adjust //p' "$work/p.out")
  p_err=$(sed -n 's/^iterations/iterations/p' "$work/p.out")
  p_out=$(sed -n 's/^outside //p' "$work/p.out")
  p_wall=$(cut -d' ' -f1 "$work/p.rus")
  [ "$c_err" = "$p_err" ] || { echo "results differ: C '$c_err', Python '$p_err'" >&2; exit 1; }
  echo "$c_adj $c_wall" >>"$work/c.txt"
  echo "$p_adj $p_wall $p_out" >>"$work/p.txt"
  printf '  run %2d: C %7.1f ms (process %.3f s)  Python %7.1f ms (process %.3f s)\n' \
    "$r" "$c_adj" "$c_wall" "$(awk "BEGIN {print $p_adj * 1000}")" "$p_wall"
done
echo "  results: $c_err (both)"
median() { sort -g | awk '{a[NR]=$1} END {print (NR%2) ? a[(NR+1)/2] : (a[NR/2]+a[NR/2+1])/2}'; }
c_adj=$(cut -d' ' -f1 "$work/c.txt" | median)
p_adj=$(cut -d' ' -f1 "$work/p.txt" | awk '{print $1*1000}' | median)
c_wall=$(cut -d' ' -f2 "$work/c.txt" | median)
p_wall=$(cut -d' ' -f2 "$work/p.txt" | median)
# the ratio of each pair (C and Python run next to each other), median
ratio=$(paste -d' ' "$work/c.txt" "$work/p.txt" | awk '{print $3*1000/$1}' | median)
printf 'median adjustment: C %.1f ms, Python %.1f ms: Python/C %.3f (median of the pairs %.3f)\n' \
  "$c_adj" "$p_adj" "$(awk "BEGIN {print $p_adj / $c_adj}")" "$ratio"
p_out=$(cut -d' ' -f3 "$work/p.txt" | awk '{print $1*1000}' | median)
printf 'median time of sba.adjust outside the library (sba_ext_levmar'"'"'s time_total): %.2f ms, %.4f of C'"'"'s adjustment\n' \
  "$p_out" "$(awk "BEGIN {print $p_out / $c_adj}")"
printf 'median process:    C %.3f s, Python %.3f s: Python/C %.3f\n' \
  "$c_wall" "$p_wall" "$(awk "BEGIN {print $p_wall / $c_wall}")"
echo "load after: $(uptime | sed 's/.*load average/load average/')"
