#!/bin/sh
# The automatic thread count switches teams between iterations (src/tuner.h:
# a problem above its work threshold runs iteration 1 on one thread,
# 2 and 3 on all, 4 on one, ...), and the results are the same bytes as on
# one thread throughout, for every solver: a generated city of 50 cameras
# and 12000 points (1.2e8 flops an iteration), OMP_NUM_THREADS=2 (so that
# two threads may be chosen on any machine).
#   threads_switch.sh EUCSBADEMO GEN_CITY WORK_DIR
set -u
demo=$1 gen=$2 work=$3
mkdir -p "$work" || exit 1
fail() { echo "threads_switch.sh: $*" >&2; exit 1; }
"$gen" 50 12000 --out "$work/city.txt" > /dev/null || fail "gen_city"
for s in sparse dense cholmod pcg; do
  OMP_NUM_THREADS=2 "$demo" -vv --solver $s --bal "$work/city.txt" --itmax 8 \
    --out-bal "$work/auto-$s.txt" > "$work/auto-$s.out" || fail "$s: auto run"
  grep -q "^sba: iteration 2 on 2 threads" "$work/auto-$s.out" ||
    fail "$s: no trial on two threads (the test needs one)"
  grep -q "^sba: iteration [34] on 1 thread" "$work/auto-$s.out" ||
    fail "$s: no switch back to one thread"
  OMP_NUM_THREADS=2 "$demo" --threads 1 --solver $s --bal "$work/city.txt" \
    --itmax 8 --out-bal "$work/one-$s.txt" > /dev/null || fail "$s: one thread"
  cmp -s "$work/auto-$s.txt" "$work/one-$s.txt" ||
    fail "$s: the results differ from one thread's"
done
echo "threads_switch.sh: ok (teams switched, results the same bytes)"
