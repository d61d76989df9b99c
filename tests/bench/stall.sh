#!/bin/sh
# The extended interface's default stagnation stop (docs/api.md,
# "stall_tol") against none, through eucsbademo: sba 1.6's demo sequences
# (9camsvarK too) with --stall 0 and --stall 1e-4 (the library's default,
# which the demo keeps off for sba's files), and the BAL Ladybug problem
# with --stall 0 and the demo's --bal default, alone and with two cameras
# fixed.  The two runs of a row alternate REPS times, in turn first (the
# host's speed drifts); the times are the medians of the demo's own "Elapsed time".
#
#   tests/bench/stall.sh EUCSBADEMO [REPS [DATA_DIR]]   (REPS default 5)
# Prints a markdown table; exits 77 when the data is absent.
set -u
demo=$1 reps=${2:-5}
data=${3:-$(cd "$(dirname "$0")/../../.." && pwd)/shared/data}
d=$data/sba-demo
[ -f "$d/7cams.txt" ] || { echo "stall.sh: no data in $data"; exit 77; }

median() { sort -n | awk '{ v[NR] = $1 } END { print v[int((NR + 1) / 2)] }'; }
# one run: "iter reason error msecs"
one() {
  "$demo" "$@" | awk '/^SBA returned/ { it = $5; r = $8; e = $10 }
    /^Elapsed time/ { ms = $5 } END { sub(",", "", r); sub(",", "", e);
    print it, r, e, ms }'
}
row() { # name, the option of the "after" run ("" for the demo's default), files...
  name=$1 after=$2
  shift 2
  : > /tmp/stall_a.$$
  : > /tmp/stall_b.$$
  i=0
  while [ "$i" -lt "$reps" ]; do # ABBA
    if [ $((i % 2)) -eq 0 ]; then
      one --stall 0 "$@" >> /tmp/stall_a.$$
    fi
    # shellcheck disable=SC2086
    one $after "$@" >> /tmp/stall_b.$$
    if [ $((i % 2)) -eq 1 ]; then
      one --stall 0 "$@" >> /tmp/stall_a.$$
    fi
    i=$((i + 1))
  done
  a=$(tail -1 /tmp/stall_a.$$) b=$(tail -1 /tmp/stall_b.$$)
  ta=$(awk '{ print $4 }' /tmp/stall_a.$$ | median)
  tb=$(awk '{ print $4 }' /tmp/stall_b.$$ | median)
  echo "$name $a $b $ta $tb" | awk '{ printf "| %s | %s, %s, %s | %s, %s, %s | %.1f | %.1f | %.2f |\n",
    $1, $2, $3, $4, $6, $7, $8, $10, $11, $11 / $10 }'
  rm -f /tmp/stall_a.$$ /tmp/stall_b.$$
}
echo "| run | off: iter, reason, error | default: iter, reason, error | off ms | default ms | time ratio |"
echo "|---|---|---|---|---|---|"
for r in "7cams 7pts calib" "9cams 9pts calib" "54cams 54pts calib" \
         "7camsvarK 7pts" "9camsvarK 9pts" "54camsvarK 54pts" \
         "54camsvarKD 54pts"; do
  # shellcheck disable=SC2086
  set -- $r
  if [ $# -eq 3 ]; then
    row "$1" "--stall 1e-4" "$d/$1.txt" "$d/$2.txt" "$d/$3.txt"
  else
    row "$1" "--stall 1e-4" "$d/$1.txt" "$d/$2.txt"
  fi
done
bal=$data/bal/problem-49-7776-pre.txt
if [ -f "$bal" ]; then
  row ladybug "" --bal "$bal"
  row ladybug-fix2 "" --bal "$bal" --fix-cameras 2
fi
