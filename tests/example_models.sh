#!/bin/sh
# The models' example of README.md (tests/example_models.c) against
# eucsbademo --bal on the same problem, a small synthetic city made by
# data/gen_city: sba_model_adjust with its default options must take the
# same iterations to the same optimum as the demo with --bal's defaults,
# and write the same refined file byte for byte.
# Usage: example_models.sh EXAMPLE EUCSBADEMO GEN_CITY WORKDIR
set -eu
example=$1 demo=$2 gen=$3 work=$4
mkdir -p "$work"
"$gen" 12 400 --seed 7 --outliers 0 --out "$work/city.txt" >/dev/null 2>&1
"$example" "$work/city.txt" "$work/example-out.txt" >"$work/example.log"
"$demo" --bal "$work/city.txt" --out-bal "$work/demo-out.txt" >"$work/demo.log"
cat "$work/example.log"
got=$(sed -n 's/^\([0-9]*\) iterations, \(error [^ ]* \[initial [^]]*\]\).*/\1 \2/p' "$work/example.log")
want=$(sed -n 's/.* in \([0-9]*\) iter, reason [0-9]*, \(error [^ ]* \[initial [^]]*\]\).*/\1 \2/p' "$work/demo.log")
[ -n "$want" ] || { echo "no summary line from eucsbademo" >&2; exit 1; }
[ "$got" = "$want" ] || { echo "example: '$got', eucsbademo --bal: '$want'" >&2; exit 1; }
cmp "$work/example-out.txt" "$work/demo-out.txt"
echo "ok: $got, the same refined file"
