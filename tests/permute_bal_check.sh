#!/bin/sh
# SPDX-License-Identifier: BSD-2-Clause
# permute_bal_check.sh: ctest permute_bal (data/permute_bal.c).
#
#   permute_bal_check.sh GEN_CITY PERMUTE_BAL EUCSBADEMO WORKDIR [BALFILE]
#
# A 30-camera gen_city problem (no outliers, so that it converges), and
# BALFILE when it exists (Ladybug), are renumbered by permute_bal; then:
#  - the same seed gives the same file, another seed another file;
#    --identity keeps every line and number (as doubles: bit-exact);
#  - the header is kept, and the observations are sorted by point, then
#    camera, as in published BAL files;
#  - eucsbademo --bal gives the same initial error (the same cost at the
#    same parameters: printed digits identical) and the same final error
#    (relative 1e-5: one unit of the 6 printed digits) on both files;
#  - bad input fails with status 1 and a FILE:LINE message, no crash.
#
# Copyright (c) 2026 The sba developers.  BSD-2-Clause, see LICENSE.
set -u
gen=$1 perm=$2 demo=$3 work=$4 bal=${5:-}
fail=0
bad() { echo "FAIL: $*"; fail=1; }
mkdir -p "$work" || exit 1
export OMP_NUM_THREADS=1

# errors FILE: "initial final iterations" of eucsbademo --bal FILE
errors() {
  "$demo" --bal "$1" 2>&1 |
    sed -n 's/.* in \([0-9]*\) iter, .*error \([^ ]*\) \[initial \([^]]*\)\].*/\3 \2 \1/p'
}

# check NAME FILE: permute FILE and compare the adjustments
check() {
  name=$1 f=$2 p="$work/$1-perm.txt"
  "$perm" "$f" "$p" 7 2>"$work/$name.log" || { bad "$name: permute_bal failed: $(cat "$work/$name.log")"; return; }
  "$perm" "$f" "$p.again" 7 2>/dev/null && cmp -s "$p" "$p.again" ||
    bad "$name: seed 7 twice gives different files"
  "$perm" "$f" "$p.other" 8 2>/dev/null && ! cmp -s "$p" "$p.other" ||
    bad "$name: seeds 7 and 8 give the same file"
  [ "$(head -n 1 "$f")" = "$(head -n 1 "$p")" ] || bad "$name: header changed"
  cmp -s "$f" "$p" && bad "$name: the permuted file is the original"
  "$perm" --identity "$f" "$p.id" 2>/dev/null || bad "$name: --identity failed"
  # every number the same double, line by line
  exact='{ for (i = 1; i <= NF; ++i) printf "%.17g ", $i; print "" }'
  awk "$exact" "$f" >"$p.a"
  awk "$exact" "$p.id" >"$p.b"
  cmp -s "$p.a" "$p.b" || bad "$name: --identity changed a number or a line"
  rm -f "$p.id" "$p.a" "$p.b"
  awk 'NR == 1 { o = $3; next }
       NR <= o + 1 { if (NR > 2 && ($2 < pp || ($2 == pp && $1 <= pc))) bad++
                     pp = $2; pc = $1 }
       END { exit bad ? 1 : 0 }' "$p" || bad "$name: observations not sorted by point, then camera"
  set -- $(errors "$f")
  i0=${1:-} e0=${2:-} n0=${3:-}
  set -- $(errors "$p")
  i1=${1:-} e1=${2:-} n1=${3:-}
  echo "$name: sequence order: initial $i0, final $e0 in $n0 iter; permuted: initial $i1, final $e1 in $n1 iter"
  [ -n "$i0" ] && [ -n "$e0" ] && [ -n "$i1" ] && [ -n "$e1" ] ||
    { bad "$name: no result line from eucsbademo"; return; }
  [ "$i0" = "$i1" ] || bad "$name: initial errors differ ($i0, $i1)"
  awk -v a="$e0" -v b="$e1" 'BEGIN { d = a - b; if (d < 0) d = -d
                                     exit d <= 1e-5 * (a < 0 ? -a : a) ? 0 : 1 }' ||
    bad "$name: final errors differ ($e0, $e1)"
  rm -f "$p" "$p.again" "$p.other"
}

"$gen" 30 1500 --outliers 0 --out "$work/city30.txt" 2>/dev/null ||
  { echo "FAIL: gen_city"; exit 1; }
check city30 "$work/city30.txt"
if [ -n "$bal" ] && [ -f "$bal" ]; then
  check ladybug "$bal"
else
  echo "no ${bal:-BAL file}: Ladybug left out"
fi

# bad input: status 1 and a message naming the file and line
head -c 2000 "$work/city30.txt" >"$work/trunc.txt"
"$perm" "$work/trunc.txt" "$work/out.txt" 2>"$work/err.txt"
st=$?
[ "$st" = 1 ] || bad "truncated file: status $st"
grep -q "trunc.txt:[0-9][0-9]*:" "$work/err.txt" || bad "truncated file: no FILE:LINE message: $(cat "$work/err.txt")"
printf '2 1 2\n0 0 1 2\n1 0 3 x\n' >"$work/junk.txt"
"$perm" "$work/junk.txt" "$work/out.txt" 2>"$work/err.txt"
st=$?
[ "$st" = 1 ] || bad "junk file: status $st"
grep -q "junk.txt:3:" "$work/err.txt" || bad "junk file: no FILE:LINE message: $(cat "$work/err.txt")"
"$perm" "$work/no-such-file.txt" "$work/out.txt" 2>/dev/null
[ $? = 1 ] || bad "missing file: status not 1"
"$perm" "$work/city30.txt" "$work/out.txt" 12x 2>/dev/null
[ $? = 1 ] || bad "bad seed: status not 1"
"$perm" "$work/city30.txt" 2>/dev/null
[ $? = 1 ] || bad "one argument: status not 1"
"$perm" "$work/city30.txt" "$work/no-such-dir/out.txt" 2>"$work/err.txt"
[ $? = 1 ] || bad "unwritable output: status not 1"
rm -f "$work"/trunc.txt "$work"/junk.txt "$work"/out.txt "$work"/err.txt "$work"/city30.txt

[ "$fail" = 0 ] && echo "ok"
exit "$fail"
