#!/bin/sh
# eucsbademo's flags of issue 12, on the bundled synthetic scene and a
# small generated BAL problem:
#  - --version prints the library's version;
#  - -v prints each progress line once, -vv (= -v -v) adds the steps tried
#    and still prints each iteration's line once, and both end with the
#    report (its "Stop:" line);
#  - --trace writes a header and one row per iteration plus the start,
#    whose last row's cost per measurement is the summary line's error;
#  - --opts with fewer than five numbers keeps the remaining defaults: with
#    --bal, "--opts 1e-4" (the BAL default tau) runs exactly as no --opts
#    (the BAL eps4 kept);
#  - --stall 0 (off, the default for sba's text files) prints the
#    compatible driver's summary line;
#  - --trace with --itmax 0 (no iterations) is refused, so are bad
#    --stall values, --backtrack other than yes or no, an unwritable
#    --trace file and --version=VALUE, each
#    with a message naming the option;
#  - a BAL file given without --bal fails with a hint naming --bal.
#   demo_flags.sh EUCSBADEMO GEN_CITY DATA_DIR WORK_DIR
set -u
demo=$1 gen=$2 data=$3 work=$4
mkdir -p "$work" || exit 1
fail() { echo "demo_flags.sh: $*" >&2; exit 1; }
scene="$data/synth-cams.txt $data/synth-pts.txt $data/synth-calib.txt"

"$demo" --version | grep -q "sba library [0-9]" || fail "--version"

for v in -v -vv "-v -v"; do
  # shellcheck disable=SC2086
  "$demo" $v $scene > "$work/v.out" || fail "$v: run failed"
  its=$(grep -c "^sba: iteration [0-9]*: cost" "$work/v.out")
  uniq_its=$(grep "^sba: iteration [0-9]*: cost" "$work/v.out" |
             sed 's/: cost.*//' | sort -u | wc -l)
  [ "$its" -gt 0 ] && [ "$its" = "$uniq_its" ] ||
    fail "$v: $its iteration lines, $uniq_its distinct"
  grep -q "^Stop: " "$work/v.out" || fail "$v: no report"
  tries=$(grep -c "^sba:   try mu" "$work/v.out")
  case "$v" in
    -v) [ "$tries" = 0 ] || fail "-v prints the steps tried" ;;
    *) [ "$tries" -gt 0 ] || fail "$v prints no step tried" ;;
  esac
done

# shellcheck disable=SC2086
"$demo" --trace "$work/t.csv" $scene > "$work/t.out" || fail "--trace run"
iters=$(sed -n 's/^SBA returned [0-9]* in \([0-9]*\) iter.*/\1/p' "$work/t.out")
rows=$(($(wc -l < "$work/t.csv") - 1))
[ "$rows" = "$((iters + 1))" ] || fail "--trace: $rows rows for $iters iterations"
head -1 "$work/t.csv" | grep -q "^iteration,seconds,cost,sqerror," ||
  fail "--trace: header"
err=$(sed -n 's/.*, error \([^ ]*\) \[.*/\1/p' "$work/t.out")
last=$(tail -1 "$work/t.csv" | cut -d, -f5)
awk -v a="$err" -v b="$last" 'BEGIN { exit !(a > 0 && (a - b) ^ 2 <= 1e-10 * a * a) }' ||
  fail "--trace: last cost per measurement $last, summary error $err"

"$gen" 20 2000 --out "$work/city.txt" > /dev/null || fail "gen_city"
"$demo" --bal "$work/city.txt" | grep "^SBA returned" > "$work/a" || fail "bal"
"$demo" --bal "$work/city.txt" --opts 1e-4 | grep "^SBA returned" > "$work/b" ||
  fail "bal --opts"
cmp -s "$work/a" "$work/b" ||
  fail "--bal --opts 1e-4 differs from the BAL defaults: $(cat "$work/a") / $(cat "$work/b")"
# another tau, the rest left out, is that tau with the BAL eps1..eps4
"$demo" --bal "$work/city.txt" --opts 1e-2 | grep "^SBA returned" > "$work/c" ||
  fail "bal --opts 1e-2"
"$demo" --bal "$work/city.txt" --opts 1e-2,1e-12,1e-12,1e-12,5e-7 |
  grep "^SBA returned" > "$work/d" || fail "bal --opts (five)"
cmp -s "$work/c" "$work/d" ||
  fail "--bal --opts 1e-2 is not 1e-2 with the BAL thresholds: $(cat "$work/c") / $(cat "$work/d")"
cmp -s "$work/a" "$work/c" && fail "--bal --opts 1e-2: tau not applied"
if "$demo" --trace "$work/x.csv" --itmax 0 $scene > /dev/null 2>&1; then
  fail "--trace with --itmax 0 accepted"
fi

# bad values refused with a message naming the option
for bad in "--stall -1" "--stall 2" "--stall 1e-4:0" "--stall x" \
           "--backtrack maybe" "--trace $work/no/such/dir/t.csv" "--version=1"; do
  # shellcheck disable=SC2086
  if "$demo" $bad $scene > /dev/null 2> "$work/bad"; then
    fail "'$bad' accepted"
  fi
  opt=${bad%% *}; opt=${opt%%=*}
  grep -q -- "$opt" "$work/bad" || fail "'$bad': no message naming $opt: $(cat "$work/bad")"
done
# shellcheck disable=SC2086
"$demo" --stall 1e-4:3 $scene | grep -q "^SBA returned" || fail "--stall 1e-4:3"
# sba's text files: the stagnation stop off unless asked, so --stall 0 (the
# extended driver without it) prints the compatible driver's summary line
# shellcheck disable=SC2086
"$demo" $scene | grep "^SBA returned" > "$work/s1"
# shellcheck disable=SC2086
"$demo" --stall 0 $scene | grep "^SBA returned" > "$work/s2"
cmp -s "$work/s1" "$work/s2" || fail "--stall 0: $(cat "$work/s2"), not $(cat "$work/s1")"
# and --backtrack no is what sba's text files get anyway
# shellcheck disable=SC2086
"$demo" --stall 0 --backtrack no $scene | grep "^SBA returned" > "$work/s3"
cmp -s "$work/s1" "$work/s3" || fail "--backtrack no: $(cat "$work/s3"), not $(cat "$work/s1")"

if "$demo" "$work/city.txt" > /dev/null 2> "$work/hint"; then
  fail "a BAL file without --bal succeeded"
fi
grep -q "use --bal" "$work/hint" || fail "no --bal hint: $(cat "$work/hint")"
echo "demo_flags.sh: ok"
