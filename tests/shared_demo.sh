#!/bin/sh
# eucsbademo's shared intrinsics (issue 14) on sba's 7camsvarK sequence:
#  - --shared-intrinsics: every camera of --out-cams has the same K (fu u0
#    v0 ar s), the one printed on the "Shared intrinsics 0 (7 cameras)"
#    line;
#  - motion only, analytic and finite-difference Jacobians reach the same
#    error (the held intrinsics held under differences too);
#  - --intrinsics-groups with groups 0 0 0 1 1 1 -1: cameras 0-2 share one
#    K, 3-5 another, and camera 6 (no group) keeps the K it was read with;
#  - --covariance, --outliers and --trace with shared intrinsics, and
#    structure only (below);
#  - a bad group number, too few numbers, fixed-intrinsics files and
#    --simple are refused with a message naming what is wrong.
# Skipped (77) without the shared data.
#   shared_demo.sh EUCSBADEMO SBA_DEMO_DIR REPO_DATA_DIR WORK_DIR
set -u
demo=$1 seq=$2 rdata=$3 work=$4
[ -f "$seq/7camsvarK.txt" ] || { echo "shared_demo.sh: no $seq/7camsvarK.txt: skipped"; exit 77; }
mkdir -p "$work" || exit 1
fail() { echo "shared_demo.sh: $*" >&2; exit 1; }
# the first five numbers of each camera line of a camera file, one line each
ks() { awk '!/^#/ && NF >= 12 { printf "%.6g %.6g %.6g %.6g %.6g\n", $1, $2, $3, $4, $5 }' "$1"; }

"$demo" "$seq/7camsvarK.txt" "$seq/7pts.txt" --shared-intrinsics \
  --out-cams "$work/one.txt" > "$work/one.out" || fail "--shared-intrinsics: run failed"
grep -q "^SBA returned [0-9]* in" "$work/one.out" || fail "--shared-intrinsics: no summary line"
[ "$(ks "$work/one.txt" | wc -l)" = 7 ] || fail "--out-cams: not 7 cameras"
[ "$(ks "$work/one.txt" | sort -u | wc -l)" = 1 ] || fail "--shared-intrinsics: the cameras' K differ"
printed=$(awk '/^Shared intrinsics 0 \(7 cameras\):/ { printf "%.6g %.6g %.6g %.6g %.6g\n", $7, $9, $11, $13, $15 }' "$work/one.out")
[ "$printed" = "$(ks "$work/one.txt" | head -n 1)" ] ||
  fail "printed K '$printed' is not the written one '$(ks "$work/one.txt" | head -n 1)'"

# motion only, analytic and finite-difference Jacobians: the same optimum
# (the held ar and s held under differences too)
for j in "" --fd; do
  # shellcheck disable=SC2086
  "$demo" "$seq/7camsvarK.txt" "$seq/7pts.txt" -m mot --shared-intrinsics $j |
    sed -n 's/.*\(error [0-9.]*\) .*/\1/p' > "$work/mot$j.err" || fail "-m mot $j: run failed"
done
[ -s "$work/mot.err" ] && cmp -s "$work/mot.err" "$work/mot--fd.err" ||
  fail "-m mot: analytic $(cat "$work/mot.err"), --fd $(cat "$work/mot--fd.err")"

printf '# cameras 0-2, 3-5, and 6 alone\n0 0 0\n1 1 1\n-1\n' > "$work/groups.txt"
"$demo" "$seq/7camsvarK.txt" "$seq/7pts.txt" --intrinsics-groups "$work/groups.txt" \
  --out-cams "$work/two.txt" > "$work/two.out" || fail "--intrinsics-groups: run failed"
grep -q "^Shared intrinsics 1 (3 cameras):" "$work/two.out" || fail "--intrinsics-groups: no group 1 line"
ks "$work/two.txt" > "$work/two.k"
[ "$(sed -n 1,3p "$work/two.k" | sort -u | wc -l)" = 1 ] || fail "group 0: the K differ"
[ "$(sed -n 4,6p "$work/two.k" | sort -u | wc -l)" = 1 ] || fail "group 1: the K differ"
[ "$(sed -n 1p "$work/two.k")" != "$(sed -n 4p "$work/two.k")" ] || fail "groups 0 and 1: the same K"
[ "$(sed -n 7p "$work/two.k")" = "$(ks "$seq/7camsvarK.txt" | sed -n 7p)" ] ||
  fail "camera 6 (no group): its K changed"

# --covariance and --outliers with shared intrinsics (sba_covariance's
# bordered system): one "c" line per camera (6 x 6), one "p" per point,
# one "s" for the shared block (5 x 5: fu u0 v0 ar s) and one "x" per
# camera (its 6 x 5 cross block with it); every block symmetric where
# square, with a positive diagonal where free (the held ar and s: 0);
# the gauge a similarity (nullity 7); motion only: no gauge, no "p".
# --trace: a header and one row per iteration and the start.
"$demo" "$seq/7camsvarK.txt" "$seq/7pts.txt" --shared-intrinsics \
  --covariance "$work/cov.txt" --outliers "$work/outl.txt" \
  --trace "$work/trace.csv" > "$work/cov.out" || fail "--covariance: run failed"
grep -q "gauge nullity 7," "$work/cov.out" || fail "--covariance: not nullity 7"
awk '
  { k = $1 == "c" ? 6 : $1 == "p" ? 3 : $1 == "s" ? 5 : 0
    n[$1]++
    if ($1 == "x") { if (NF != 3 + 30) bad = "x fields " NF; next }
    if (!k || NF != 2 + k * k) { bad = "line " NR ": " NF " fields"; next }
    for (a = 0; a < k; a++) {
      d = $(3 + a * k + a)
      if (!(d > 0) && !($1 == "s" && a >= 3 && d == 0)) bad = "line " NR ": diagonal " a
      for (b = 0; b < k; b++) if ($(3 + a * k + b) != $(3 + b * k + a)) bad = "line " NR ": not symmetric"
    } }
  END { if (n["c"] != 7 || n["p"] != 465 || n["s"] != 1 || n["x"] != 7)
          bad = n["c"] " c, " n["p"] " p, " n["s"] " s, " n["x"] " x lines"
        if (bad != "") { print bad; exit 1 } }' "$work/cov.txt" > "$work/cov.chk" ||
  fail "--covariance file: $(cat "$work/cov.chk")"
nout=$(sed -n 's/^outliers: \([0-9]*\) of .*/\1/p' "$work/cov.out")
[ "$(grep -c . "$work/outl.txt")" = "$nout" ] || fail "--outliers: not $nout lines"
its=$(sed -n 's/^SBA returned [0-9]* in \([0-9]*\) iter.*/\1/p' "$work/cov.out")
[ "$(sed -n 1p "$work/trace.csv" | cut -d, -f1)" = iteration ] &&
  [ "$(grep -c . "$work/trace.csv")" = $((its + 2)) ] ||
  fail "--trace: $(grep -c . "$work/trace.csv") lines for $its iterations"
"$demo" "$seq/7camsvarK.txt" "$seq/7pts.txt" -m mot --shared-intrinsics \
  --covariance "$work/covm.txt" > "$work/covm.out" || fail "-m mot --covariance: run failed"
grep -q "gauge nullity 0," "$work/covm.out" || fail "-m mot --covariance: a gauge"
[ "$(grep -c '^p ' "$work/covm.txt")" = 0 ] && [ "$(grep -c '^s 0 ' "$work/covm.txt")" = 1 ] ||
  fail "-m mot --covariance: the file's lines"

# structure only: the cameras and the shared K held, so every camera of
# --out-cams has the printed K and its pose as read (to the file's digits)
"$demo" "$seq/7camsvarK.txt" "$seq/7pts.txt" -m str --shared-intrinsics \
  --out-cams "$work/str.txt" > "$work/str.out" || fail "-m str: run failed"
printed=$(awk '/^Shared intrinsics 0 \(7 cameras\):/ { printf "%.6g %.6g %.6g %.6g %.6g\n", $7, $9, $11, $13, $15 }' "$work/str.out")
[ "$(ks "$work/str.txt" | sort -u)" = "$printed" ] || fail "-m str: the K written are not the printed one"
pose() { awk '!/^#/ && NF >= 12 { for (k = 6; k <= 12; k++) printf "%.6g ", $k; print "" }' "$1"; }
[ "$(pose "$work/str.txt")" = "$(pose "$seq/7camsvarK.txt")" ] || fail "-m str: a pose moved"

printf '0 0 x\n' > "$work/bad.txt"
"$demo" "$seq/7camsvarK.txt" "$seq/7pts.txt" --intrinsics-groups "$work/bad.txt" \
  > /dev/null 2> "$work/bad.err" && fail "a bad group number accepted"
grep -q "bad.txt:1: expected a group number >= -1, found 'x'" "$work/bad.err" ||
  fail "bad group number: message '$(cat "$work/bad.err")'"
printf '0 0\n' > "$work/short.txt"
"$demo" "$seq/7camsvarK.txt" "$seq/7pts.txt" --intrinsics-groups "$work/short.txt" \
  > /dev/null 2> "$work/short.err" && fail "too few group numbers accepted"
grep -q "short.txt: 2 group numbers for 7 cameras" "$work/short.err" ||
  fail "too few group numbers: message '$(cat "$work/short.err")'"
"$demo" "$rdata/synth-cams.txt" "$rdata/synth-pts.txt" "$rdata/synth-calib.txt" \
  --shared-intrinsics > /dev/null 2> "$work/fixed.err" && fail "fixed intrinsics accepted"
grep -q "12 or 17 numbers" "$work/fixed.err" || fail "fixed intrinsics: message '$(cat "$work/fixed.err")'"
"$demo" "$seq/7camsvarK.txt" "$seq/7pts.txt" --shared-intrinsics --simple \
  > /dev/null 2> "$work/simple.err" && fail "--simple accepted"
grep -q "simple" "$work/simple.err" || fail "--simple: message '$(cat "$work/simple.err")'"
echo "shared_demo.sh: all checks passed"
