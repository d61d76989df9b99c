#!/usr/bin/env bash
# SPDX-License-Identifier: BSD-2-Clause
# The reduced camera solvers on cameras in sequence order and in a random
# order (real numberings are arbitrary: image ids, photo collections).
#
#   tests/bench/permuted.sh [options] [BUILD_DIR]
#
# For each problem, the sequence-order file and the same problem with its
# cameras renumbered by data/permute_bal (seed 1) are both written by
# permute_bal (the first with --identity), so that they are formatted alike
# and parsing costs the same.  Then eucsbademo --bal --threads 1 runs with
# each Cholesky solver on both, alternating sequence / permuted, REPS times,
# and a markdown table gives: median wall time of the whole process, peak
# RSS (the largest max RSS of the repetitions, tests/bench/rusage.c),
# iterations, final error, and the permuted / sequence ratios of time and
# memory.  The load average (uptime) before and after is printed.
#
# Problems:
#   ladybug   ../shared/data/bal/problem-49-7776-pre.txt (49 cameras),
#             run to convergence unless --itmax-bal
#   city500   data/gen_city 500 200000 (tests/bench/city.sh's (a)),
#             --itmax-city iterations
# Solvers: sparse (the envelope Cholesky), cholmod, dense; dense only where
# the reduced camera system has at most --dense-max rows (9 per camera:
# Ladybug 441; the city's 4500 take ~17 s a solve here, minutes a run).
#
# Every run is capped by --timeout seconds (timeout(1)): "timeout" in the
# table.
#
# BUILD_DIR (default: build in the source tree) must have demo/eucsbademo,
# data/gen_city and data/permute_bal (built here unless --no-build; a new
# BUILD_DIR is configured Release with BLA_VENDOR=Generic).
#
# Options:
#   --reps N         repetitions of each (problem, solver, order) (default 3)
#   --itmax-city N   LM iterations on the city (default 10)
#   --itmax-bal N    LM iterations on Ladybug (default: eucsbademo's, 150)
#   --solvers LIST   comma-separated, of sparse, cholmod, dense (default all)
#   --dense-max N    largest reduced system (rows) for dense (default 2000)
#   --only LIST      comma-separated problems: ladybug, city500 (default both)
#   --seed S         permute_bal's seed (default 1)
#   --timeout S      cap of each run in seconds (default 900)
#   --data DIR       the shared data (default: $SBA_SHARED_DATA, else
#                    ../shared/data beside the source tree)
#   --no-build       use BUILD_DIR as it is
#   --keep DIR       keep every run's output (not the problems) in DIR
# Exit: 0, 1 on failure.
set -euo pipefail

here=$(cd "$(dirname "$0")" && pwd)
src=$(cd "$here/../.." && pwd)

reps=3
itmax_city=10
itmax_bal=""
solvers="sparse,cholmod,dense"
dense_max=2000
only="ladybug,city500"
seed=1
tmo=900
data="${SBA_SHARED_DATA:-$src/../shared/data}"
build=1
keep=""
bdir=""

usage() { sed -n '3,/^set -euo/{/^set -euo/d;s/^# \{0,1\}//;p}' "$0"; }
die() { echo "permuted.sh: $*" >&2; exit 1; }
posint() { case "$2" in ''|*[!0-9]*|0) die "$1: a positive integer, not '$2'" ;; esac; }

while [ $# -gt 0 ]; do
  case "$1" in
    --reps|--itmax-city|--itmax-bal|--solvers|--dense-max|--only|--seed|--timeout|--data|--keep)
      [ $# -ge 2 ] || die "$1 needs a value"
      case "$1" in
        --reps) reps=$2 ;;
        --itmax-city) itmax_city=$2 ;;
        --itmax-bal) itmax_bal=$2 ;;
        --solvers) solvers=$2 ;;
        --dense-max) dense_max=$2 ;;
        --only) only=$2 ;;
        --seed) seed=$2 ;;
        --timeout) tmo=$2 ;;
        --data) data=$2 ;;
        --keep) keep=$2 ;;
      esac
      shift 2 ;;
    --no-build) build=0; shift ;;
    -h|--help) usage; exit 0 ;;
    -*) die "unknown option '$1' (try --help)" ;;
    *) [ -z "$bdir" ] || die "more than one build dir"; bdir=$1; shift ;;
  esac
done
posint --reps "$reps"
posint --itmax-city "$itmax_city"
[ -z "$itmax_bal" ] || posint --itmax-bal "$itmax_bal"
posint --dense-max "$dense_max"
posint --timeout "$tmo"
case "$seed" in ''|*[!0-9]*) die "--seed: a non-negative integer, not '$seed'" ;; esac
for s in ${solvers//,/ }; do
  case "$s" in sparse|cholmod|dense) ;; *) die "--solvers: unknown solver '$s'" ;; esac
done
for p in ${only//,/ }; do
  case "$p" in ladybug|city500) ;; *) die "--only: unknown problem '$p'" ;; esac
done
bdir=${bdir:-$src/build}
want() { case ",$only," in *",$1,"*) return 0 ;; *) return 1 ;; esac; }

if [ "$build" = 1 ]; then
  if [ ! -f "$bdir/CMakeCache.txt" ]; then
    cmake -S "$src" -B "$bdir" -DCMAKE_BUILD_TYPE=Release -DBLA_VENDOR=Generic \
      >/dev/null || die "cannot configure $bdir"
  fi
  cmake --build "$bdir" --target eucsbademo gen_city permute_bal >/dev/null ||
    die "cannot build $bdir"
fi
demo=$bdir/demo/eucsbademo
gen=$bdir/data/gen_city
perm=$bdir/data/permute_bal
for x in "$demo" "$gen" "$perm"; do [ -x "$x" ] || die "no $x"; done
[ -z "$keep" ] || mkdir -p "$keep"

work=$(mktemp -d "${TMPDIR:-/tmp}/sba-permuted.XXXXXX")
trap 'rm -rf "$work"' EXIT
wrap="$work/sba_bench_rusage"
${CC:-cc} -std=c99 -O2 -Wall -Wextra -pedantic -o "$wrap" "$here/rusage.c" ||
  die "cannot compile $here/rusage.c"

export OMP_NUM_THREADS=1
load() { cut -d' ' -f1-3 /proc/loadavg 2>/dev/null || uptime; }
load_before=$(load)
echo "permuted.sh: $(date -u '+%Y-%m-%d %H:%M UTC'), load $load_before" >&2

# one run: sets rc, wall, kb, iter, err (empty when absent)
run() {
  local label=$1
  shift
  local out="$work/$label.out"
  rm -f "$out.rusage"
  set +e
  timeout "$tmo" "$wrap" "$out.rusage" "$@" >"$out" 2>&1
  rc=$?
  set -e
  wall="" kb="" iter="" err=""
  [ -f "$out.rusage" ] && read -r wall _ kb _ <"$out.rusage"
  read -r iter err < <(sed -n 's/.* in \([0-9]*\) iter, .*error \([^ ]*\) \[initial.*/\1 \2/p' "$out" | tail -n 1) || true
  [ -z "$keep" ] || cp "$out" "$keep/$label.out"
  echo "permuted.sh: $label: rc $rc, ${wall:-?} s, ${kb:-?} kB, ${iter:-?} iter, error ${err:-?}, load $(load)" >&2
}

median() {
  sort -g | awk '{ a[NR] = $1 }
    END { if (NR == 0) print ""; else if (NR % 2) print a[(NR + 1) / 2];
          else printf "%.6f\n", (a[NR / 2] + a[NR / 2 + 1]) / 2 }'
}
sec() { [ -z "$1" ] && echo "-" || awk -v w="$1" 'BEGIN { printf "%.2f", w }'; }
mb() { [ -z "$1" ] && echo "-" || awk -v k="$1" 'BEGIN { printf "%.1f", k / 1024 }'; }
ratio() {
  if [ -z "$1" ] || [ -z "$2" ]; then echo "-"; else
    awk -v a="$1" -v b="$2" 'BEGIN { if (b + 0 == 0) print "-"; else printf "%.2f", a / b }'
  fi
}

rows=""
notes=""
# bench NAME CAMERAS ITMAX: $work/NAME-seq.txt and $work/NAME-perm.txt
bench() {
  local name=$1 ncams=$2 itmax=$3 s o r
  local -A walls kbmax iters errs bad
  local itopt=()
  [ -z "$itmax" ] || itopt=(--itmax "$itmax")
  for s in ${solvers//,/ }; do
    if [ "$s" = dense ] && [ $((9 * ncams)) -gt "$dense_max" ]; then
      rows="$rows| $name | dense | both | skipped: S has $((9 * ncams)) rows > --dense-max $dense_max | | | | | |"$'\n'
      continue
    fi
    for o in seq perm; do walls[$o]="" kbmax[$o]=0 iters[$o]="" errs[$o]="" bad[$o]=""; done
    for ((r = 1; r <= reps; ++r)); do
      for o in seq perm; do
        [ -z "${bad[$o]}" ] || continue
        run "$name-$s-$o-$r" "$demo" --bal "$work/$name-$o.txt" --solver "$s" \
          --threads 1 "${itopt[@]}"
        if [ "$rc" != 0 ] || [ -z "$iter" ]; then
          bad[$o]=$([ "$rc" = 124 ] && echo "timeout (> $tmo s)" || echo "failed ($rc)")
          continue
        fi
        walls[$o]="${walls[$o]}$wall"$'\n'
        [ "$kb" -gt "${kbmax[$o]}" ] && kbmax[$o]=$kb
        if [ -n "${iters[$o]}" ] && [ "${iters[$o]} ${errs[$o]}" != "$iter $err" ]; then
          notes="$notes- $name $s $o: the repetitions differ (${iters[$o]} iter, ${errs[$o]}; $iter iter, $err)"$'\n'
        fi
        iters[$o]=$iter errs[$o]=$err
      done
    done
    local mseq mperm
    mseq=$(printf '%s' "${walls[seq]}" | median)
    mperm=$(printf '%s' "${walls[perm]}" | median)
    for o in seq perm; do
      local label=sequence m=$mseq tr="" mr=""
      [ "$o" = seq ] || { label=permuted; m=$mperm; }
      if [ -n "${bad[$o]}" ]; then
        rows="$rows| $name | $s | $label | ${bad[$o]} | | | | | |"$'\n'
        continue
      fi
      if [ "$o" = perm ] && [ -z "${bad[seq]}" ]; then
        tr=$(ratio "$mperm" "$mseq")
        mr=$(ratio "${kbmax[perm]}" "${kbmax[seq]}")
      fi
      rows="$rows| $name | $s | $label | $(sec "$m") | $(mb "${kbmax[$o]}") | ${iters[$o]} | ${errs[$o]} | ${tr:--} | ${mr:--} |"$'\n'
    done
    if [ -z "${bad[seq]}${bad[perm]}" ] && [ "${errs[seq]}" != "${errs[perm]}" ]; then
      notes="$notes- $name $s: final errors differ between the orders (${errs[seq]}, ${errs[perm]})"$'\n'
    fi
  done
}

# prepare NAME FILE: the two orders of FILE
prepare() {
  "$perm" --identity "$2" "$work/$1-seq.txt" 2>"$work/$1.prep" &&
    "$perm" "$2" "$work/$1-perm.txt" "$seed" 2>>"$work/$1.prep" ||
    die "$1: permute_bal failed: $(cat "$work/$1.prep")"
}

problems=""
if want ladybug; then
  lb="$data/bal/problem-49-7776-pre.txt"
  if [ -f "$lb" ]; then
    prepare ladybug "$lb"
    bench ladybug 49 "$itmax_bal"
    problems="$problems- ladybug: $lb (49 cameras, 7776 points, 31843 observations)${itmax_bal:+, --itmax $itmax_bal}"$'\n'
    rm -f "$work"/ladybug-*.txt
  else
    echo "permuted.sh: no $lb: ladybug left out" >&2
  fi
fi
if want city500; then
  "$gen" 500 200000 --out "$work/city500.txt" >"$work/city500.gen" 2>&1 ||
    die "gen_city failed: $(tail -n 1 "$work/city500.gen")"
  prepare city500 "$work/city500.txt"
  rm -f "$work/city500.txt"
  bench city500 500 "$itmax_city"
  problems="$problems- city500: gen_city 500 200000 (seed 1; 896728 observations), --itmax $itmax_city"$'\n'
  rm -f "$work"/city500-*.txt
fi
load_after=$(load)

commit=$(git -C "$src" rev-parse --short HEAD 2>/dev/null || echo "?")
if [ "$commit" != "?" ] &&
   [ -n "$(git -C "$src" status --porcelain --untracked-files=no 2>/dev/null)" ]; then
  commit="$commit (with uncommitted changes)"
fi
cpu=$(lscpu 2>/dev/null | sed -n 's/^Model name: *//p' | head -n 1)
echo "## Sequence vs permuted camera order: $(date -u '+%Y-%m-%d %H:%M UTC')"
echo
echo "- machine: ${cpu:-?}, $(getconf _NPROCESSORS_ONLN 2>/dev/null || echo '?') cores; load average before $load_before, after $load_after"
echo "- commit: $commit; eucsbademo --bal --threads 1 (OMP_NUM_THREADS=1); permute_bal seed $seed"
echo "- $reps repetition(s), sequence and permuted alternating; time: median wall time of the whole process; peak RSS: the largest max RSS"
printf '%s' "$problems"
echo
echo "| problem | solver | order | time (s) | peak RSS (MB) | iter | final error | time perm/seq | RSS perm/seq |"
echo "|---|---|---|---|---|---|---|---|---|"
printf '%s' "$rows"
if [ -n "$notes" ]; then
  echo
  printf '%s' "$notes"
fi
