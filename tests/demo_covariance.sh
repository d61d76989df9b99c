#!/bin/sh
# eucsbademo --covariance, --outliers and --variance-factor (issue 13), on
# the bundled synthetic scene (sba's text files, fixed intrinsics) and a
# small generated BAL problem:
#  - the file has one line per free camera ("c J" and 36 numbers; with
#    --fix-cameras 1 camera 0 is left out) and per point ("p I" and 9),
#    every block symmetric with a positive diagonal (awk, independently of
#    the library);
#  - the report gives the gauge's nullity: 7 with nothing held, 1 with
#    one camera held (the scale about it), 0 with two;
#  - --variance-factor scales every block by the report's sigma^2 (to
#    its 6 printed digits);
#  - the outliers file has one "I J t" line per flagged measurement, as
#    many as the report counts, each t above chi^2(1)'s 0.999 quantile;
#  - --covariance with --simple or --itmax 0, or an unwritable file, is
#    refused with a message naming the option.
#   demo_covariance.sh EUCSBADEMO GEN_CITY DATA_DIR WORK_DIR
set -u
demo=$1 gen=$2 data=$3 work=$4
mkdir -p "$work" || exit 1
fail() { echo "demo_covariance.sh: $*" >&2; exit 1; }
scene="$data/synth-cams.txt $data/synth-pts.txt $data/synth-calib.txt"

# check FILE CNP NCAMS NPTS: the blocks' count, symmetry and diagonals
check() {
  awk -v cnp="$2" -v nc="$3" -v np="$4" '
    { k = ($1 == "c") ? cnp : 3
      if (NF != 2 + k * k) { print "line " NR ": " NF " fields"; bad = 1 }
      if ($1 == "c") c++; else if ($1 == "p") p++; else bad = 1
      for (a = 0; a < k; a++) {
        if (!($(3 + a * k + a) > 0)) { print "line " NR ": diagonal"; bad = 1 }
        for (b = 0; b < k; b++) {
          x = $(3 + a * k + b); y = $(3 + b * k + a)
          if (x != y) { print "line " NR ": not symmetric"; bad = 1 }
        }
      } }
    END { if (c != nc || p != np) { print c " cameras, " p " points"; bad = 1 }
          exit bad }' "$1"
}

ncams=$(sed -n '/^[^#]/p' "$data/synth-cams.txt" | grep -c .)
npts=$(sed -n '/^[^#]/p' "$data/synth-pts.txt" | grep -c .)

# shellcheck disable=SC2086
"$demo" --covariance "$work/c0.txt" --outliers "$work/o0.txt" $scene \
  > "$work/c0.out" || fail "--covariance: run failed"
check "$work/c0.txt" 6 "$ncams" "$npts" || fail "--covariance: bad file"
grep -q "gauge nullity 7," "$work/c0.out" || fail "nullity with nothing held"
nout=$(sed -n 's/^outliers: \([0-9]*\) of .*/\1/p' "$work/c0.out")
# a measurement is flagged above the chi^2 quantile of its degrees of
# freedom (2, or 1 for a point seen twice): at least chi^2(1)'s 10.83
thr=10.8275
[ "$(grep -c . "$work/o0.txt")" = "$nout" ] || fail "--outliers: count"
awk -v t="$thr" 'NF != 3 || !($3 > t) { exit 1 }' "$work/o0.txt" ||
  fail "--outliers: a line below the threshold"

# shellcheck disable=SC2086
"$demo" --fix-cameras 1 --covariance "$work/c1.txt" $scene > "$work/c1.out" ||
  fail "--fix-cameras 1: run failed"
check "$work/c1.txt" 6 $((ncams - 1)) "$npts" || fail "--fix-cameras 1: file"
grep -q "gauge nullity 1," "$work/c1.out" || fail "nullity with one held"
grep -q "^c 0 " "$work/c1.txt" && fail "the held camera 0 was written"

# shellcheck disable=SC2086
"$demo" --fix-cameras 2 --covariance "$work/c2.txt" $scene > "$work/c2.out" ||
  fail "--fix-cameras 2: run failed"
grep -q "gauge nullity 0," "$work/c2.out" || fail "nullity with two held"
# shellcheck disable=SC2086
"$demo" --fix-cameras 2 --variance-factor --covariance "$work/c2v.txt" \
  $scene > "$work/c2v.out" || fail "--variance-factor: run failed"
s2=$(sed -n 's/^sigma^2 a posteriori \([0-9.e+-]*\) .*/\1/p' "$work/c2v.out")
paste -d ' ' "$work/c2.txt" "$work/c2v.txt" | awk -v s="$s2" '
  { n = NF / 2; for (k = 3; k <= n; k++) {
      a = $k * s; b = $(n + k); d = a - b; if (d < 0) d = -d
      m = a < 0 ? -a : a; if (d > 1e-5 * m + 1e-300) exit 1 } }' ||
  fail "--variance-factor: blocks not scaled by sigma^2 $s2"

# a BAL problem
"$gen" 6 300 --outliers 0 --out "$work/city.txt" > /dev/null 2>&1 ||
  fail "gen_city failed"
"$demo" --bal "$work/city.txt" --covariance "$work/cb.txt" > "$work/cb.out" ||
  fail "--bal --covariance: run failed"
check "$work/cb.txt" 9 6 "$(head -1 "$work/city.txt" | cut -d' ' -f2)" ||
  fail "--bal --covariance: bad file"
grep -q "gauge nullity 7," "$work/cb.out" || fail "BAL nullity"

# refusals
# shellcheck disable=SC2086
"$demo" --simple --covariance "$work/x.txt" $scene 2> "$work/e1" &&
  fail "--simple --covariance accepted"
grep -q -- "--covariance" "$work/e1" || fail "--simple: no message"
# shellcheck disable=SC2086
"$demo" --itmax 0 --covariance "$work/x.txt" $scene 2> "$work/e2" > /dev/null &&
  fail "--itmax 0 --covariance accepted"
grep -q -- "--covariance" "$work/e2" || fail "--itmax 0: no message"
# shellcheck disable=SC2086
"$demo" --covariance /nonexistent/dir/c.txt $scene > /dev/null 2> "$work/e3" &&
  fail "an unwritable --covariance file accepted"
grep -q -- "--covariance /nonexistent" "$work/e3" || fail "unwritable: no message"
echo "demo_covariance.sh: all checks passed"
