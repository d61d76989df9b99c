#!/usr/bin/env bash
# Two builds of eucsbademo against each other: same results, same speed?
# (the guard of a refactor that must change no result and cost no speed;
# docs/performance.md, "Comparing two builds").
#
#   tests/bench/compare_builds.sh [options] BASE_BUILD NEW_BUILD
#
# BASE_BUILD and NEW_BUILD are build directories (their demo/eucsbademo is
# used; an eucsbademo program itself is accepted too).  Nothing is built.
#
# The runs, with the command lines of tests/bench/run.sh (sba's default
# options; run in the demo folder):
#   54cams       54cams.txt 54pts.txt calib.txt     (the maquette)
#   54camsvarKD  54camsvarKD.txt 54pts.txt
#   7cams        7cams.txt 7pts.txt calib.txt
#   ladybug      --bal ../bal/problem-49-7776-pre.txt (BAL)
#
# Results: per run and thread setting, each build is first run once untimed
# (also a warm-up) with --out-cams/--out-pts (--out-bal for BAL) added, and
# the refined parameters it writes (17 significant digits) are compared;
# then the timed runs' stdout and stderr (every line: iterations, errors,
# evaluation counts, all printed digits; only the "Elapsed time:" line,
# which is a timing, is left out) must be the same for every repetition of
# a build and the same for both builds.  Each run prints `results
# identical` or the differences.
#
# Speed: for each run the two programs run alternately, base, new, base,
# new, ..., REPS times each; the table gives the median and the minimum
# wall time of the whole process (tests/bench/rusage.c: fork to exit), their
# ratios new/base, and the ratio of the median CPU times.
#
# Options:
#   --reps N       timed repetitions of each program (default 7)
#   --threads T    1 (OMP_NUM_THREADS=1), default (OMP_NUM_THREADS unset:
#                  the library's default, one thread per core), both (the
#                  default: 1, then default), or a number N
#                  (OMP_NUM_THREADS=N)
#   --busy         keep one core busy with a spinning background shell
#                  (bounded to 20 minutes, killed at the end) while
#                  measuring: how the two builds fare on a loaded machine
#   --only LIST    comma-separated run names (54cams,54camsvarKD,7cams,ladybug)
#   --data DIR     the shared data (default: $SBA_SHARED_DATA, else
#                  ../shared/data beside the source tree)
#   --keep DIR     keep every output (stdout, stderr, times, parameters)
#   -h, --help     this text
# Exit: 0 when the results are identical (whatever the ratios), 1 when they
# differ (or a program fails), 2 on a usage error, 77 when the data is
# absent.
set -euo pipefail

here=$(cd "$(dirname "$0")" && pwd)
src=$(cd "$here/../.." && pwd)

reps=7
threads=both
busy=0
only=""
data="${SBA_SHARED_DATA:-$src/../shared/data}"
keep=""
base=""
new=""

usage() { sed -n '2,/^set -euo/{/^set -euo/d;s/^# \{0,1\}//;p}' "$0"; }
die() { echo "compare_builds.sh: $*" >&2; exit 2; }
fail() { echo "compare_builds.sh: $*" >&2; exit 1; }

while [ $# -gt 0 ]; do
  case "$1" in
    --reps) [ $# -ge 2 ] || die "--reps needs a value"; reps=$2; shift 2 ;;
    --reps=*) reps=${1#*=}; shift ;;
    --threads) [ $# -ge 2 ] || die "--threads needs a value"; threads=$2; shift 2 ;;
    --threads=*) threads=${1#*=}; shift ;;
    --busy) busy=1; shift ;;
    --only) [ $# -ge 2 ] || die "--only needs a value"; only=$2; shift 2 ;;
    --only=*) only=${1#*=}; shift ;;
    --data) [ $# -ge 2 ] || die "--data needs a value"; data=$2; shift 2 ;;
    --data=*) data=${1#*=}; shift ;;
    --keep) [ $# -ge 2 ] || die "--keep needs a value"; keep=$2; shift 2 ;;
    --keep=*) keep=${1#*=}; shift ;;
    -h|--help) usage; exit 0 ;;
    -*) die "unknown option '$1' (try --help)" ;;
    *) if [ -z "$base" ]; then base=$1
       elif [ -z "$new" ]; then new=$1
       else die "more than two builds given"; fi
       shift ;;
  esac
done
[ -n "$new" ] || die "usage: compare_builds.sh [options] BASE_BUILD NEW_BUILD (try --help)"
case "$reps" in ''|*[!0-9]*|0) die "--reps: a positive integer, not '$reps'" ;; esac
case "$threads" in
  both) modes="1 default" ;;
  default) modes="default" ;;
  ''|*[!0-9]*|0) die "--threads: 1, default, both or a positive integer, not '$threads'" ;;
  *) modes="$threads" ;;
esac
if [ -n "$only" ]; then
  for r in ${only//,/ }; do
    case "$r" in 54cams|54camsvarKD|7cams|ladybug) ;;
      *) die "--only: no run '$r' (54cams,54camsvarKD,7cams,ladybug)" ;; esac
  done
fi

demo="$data/sba-demo"
bal="$data/bal/problem-49-7776-pre.txt"
if [ ! -f "$demo/54cams.txt" ] || [ ! -f "$demo/7cams.txt" ]; then
  echo "compare_builds.sh: no demo data in $demo: skipped"
  exit 77
fi
demo=$(cd "$demo" && pwd)

# the program of a build directory (or the program given), absolute
program() {
  local p=$1
  [ -d "$p" ] && p="$p/demo/eucsbademo"
  if [ ! -f "$p" ] || [ ! -x "$p" ]; then die "no eucsbademo in $1 (build it first)"; fi
  echo "$(cd "$(dirname "$p")" && pwd)/$(basename "$p")"
}
prog_base=$(program "$base")
prog_new=$(program "$new")
[ "$prog_base" != "$prog_new" ] ||
  echo "compare_builds.sh: warning: BASE and NEW are the same program" >&2

# (nproc heeds OMP_NUM_THREADS and OMP_THREAD_LIMIT: count without them)
cores=$(env -u OMP_NUM_THREADS -u OMP_THREAD_LIMIT nproc 2>/dev/null ||
        getconf _NPROCESSORS_ONLN 2>/dev/null || echo "?")
model=$(sed -n 's/^model name[[:space:]]*: *//p' /proc/cpuinfo 2>/dev/null | head -n 1)
load_start=$(uptime 2>/dev/null || cat /proc/loadavg 2>/dev/null || echo "?")

# ---- temporary files, the busy core, cleanup ----
work=$(mktemp -d)
spin_pid=""
# shellcheck disable=SC2317  # called by the traps
cleanup() {
  if [ -n "$spin_pid" ]; then
    kill "$spin_pid" 2>/dev/null || true
    wait "$spin_pid" 2>/dev/null || true
    spin_pid=""
  fi
  rm -rf "$work"
}
trap cleanup EXIT
trap 'cleanup; trap - EXIT; exit 130' INT
trap 'cleanup; trap - EXIT; exit 143' TERM

wrap="$work/sba_bench_rusage"
${CC:-cc} -std=c99 -O2 -Wall -Wextra -pedantic -o "$wrap" "$here/rusage.c" ||
  die "cannot compile $here/rusage.c"

# ---- the runs: name|arguments|how the refined parameters are written ----
runs=(
  "54cams|54cams.txt 54pts.txt calib.txt|demo"
  "54camsvarKD|54camsvarKD.txt 54pts.txt|demo"
  "7cams|7cams.txt 7pts.txt calib.txt|demo"
  "ladybug|--bal $bal|bal"
)
selected() {
  [ -z "$only" ] && return 0
  case ",$only," in *",$1,"*) return 0 ;; esac
  return 1
}
# (the output in a variable first: with pipefail, grep -q leaving early
# could fail the pipeline by SIGPIPE)
has_opt() {
  local h
  h=$("$1" --help 2>/dev/null || true)
  grep -q -- "$2" <<<"$h"
}
has_bal=1
for p in "$prog_base" "$prog_new"; do has_opt "$p" '--bal' || has_bal=0; done
[ -f "$bal" ] || has_bal=0
out_params=1
for p in "$prog_base" "$prog_new"; do
  has_opt "$p" '--out-cams' && has_opt "$p" '--out-bal' || out_params=0
done

# run_one MODE OUTPREFIX PROGRAM ARGS...: in the demo folder, with the
# threads of MODE; writes OUTPREFIX.out, .err, .rusage
run_one() {
  local mode=$1 out=$2
  shift 2
  if ! (
      if [ "$mode" = default ]; then unset OMP_NUM_THREADS
      else export OMP_NUM_THREADS="$mode"; fi
      cd "$demo" && exec "$wrap" "$out.rusage" "$@" >"$out.out" 2>"$out.err"
    ); then
    cat "$out.out" "$out.err" >&2 || true
    fail "failed (threads $mode): $*"
  fi
}
# results FILE: FILE.res, FILE without its timing line
results() { grep -v '^Elapsed time:' "$1" >"$1.res" || true; }
# show_diff A B [N]: diff's lines (the first N), indented; status 0
show_diff() {
  { diff "$1" "$2" || true; } | head -n "${3:-100000}" | sed 's/^/    /'
}

# differ_params A B WHAT: the differences of two parameter files, summarized
differ_params() {
  local n
  n=$({ diff "$1" "$2" || true; } | grep -c '^<' || true)
  echo "  refined parameters differ: $3: $n line(s); largest differences:"
  awk 'NR == FNR { a[FNR] = $0; na0 = FNR; next }
    {
      if (!(FNR in a)) { extra++; next }
      na = split(a[FNR], x); nb = split($0, y)
      if (na != nb) { shape++; next }
      for (i = 1; i <= na; i++) {
        if (x[i] == y[i]) continue
        d = x[i] - y[i]; if (d < 0) d = -d
        s = (x[i] < 0 ? -x[i] : x[i]); t = (y[i] < 0 ? -y[i] : y[i])
        if (t > s) s = t
        r = s > 0 ? d / s : 0
        if (d > dmax) dmax = d
        if (r > rmax) rmax = r
      }
    }
    END { if (FNR < na0) extra += na0 - FNR
          printf "  absolute %.3g, relative %.3g%s%s\n", dmax, rmax,
            shape ? sprintf("; %d line(s) with another number of fields", shape) : "",
            extra ? sprintf("; %d line(s) in one file only", extra) : "" }' \
    "$1" "$2"
  show_diff "$1" "$2" 4
}

median() {
  sort -g | awk '{ a[NR] = $1 }
    END { if (NR % 2) print a[(NR + 1) / 2];
          else printf "%.6f\n", (a[NR / 2] + a[NR / 2 + 1]) / 2 }'
}
minimum() { sort -g | head -n 1; }
ratio() { awk -v a="$1" -v b="$2" 'BEGIN { if (b > 0) printf "%.3f", a / b; else print "-" }'; }
sec() { printf '%.3f' "$1"; }
# times_of PREFIX: t_med, t_min (wall) and t_cpu (median CPU) of PREFIX.k.rusage
times_of() {
  local k wall cpu walls="" cpus=""
  for ((k = 1; k <= reps; ++k)); do
    read -r wall cpu _ <"$1.$k.rusage"
    walls="$walls$wall"$'\n'
    cpus="$cpus$cpu"$'\n'
  done
  t_med=$(printf '%s' "$walls" | median)
  t_min=$(printf '%s' "$walls" | minimum)
  t_cpu=$(printf '%s' "$cpus" | median)
}

# ---- the busy core ----
if [ "$busy" = 1 ]; then
  # a shell spinning for at most 20 minutes, killed by cleanup
  bash -c 'end=$((SECONDS + 1200)); while [ "$SECONDS" -lt "$end" ]; do :; done' \
    </dev/null >/dev/null 2>&1 &
  spin_pid=$!
  sleep 0.5
fi

# ---- measure ----
rows=""
verdicts=""
differ=0
for mode in $modes; do
  if [ "$mode" = default ]; then tlabel="default"; else tlabel="$mode"; fi
  for spec in "${runs[@]}"; do
    IFS='|' read -r name args kind <<<"$spec"
    selected "$name" || continue
    if [ "$name" = ladybug ] && [ "$has_bal" = 0 ]; then
      echo "compare_builds.sh: ladybug: a program has no --bal (or no $bal): left out" >&2
      continue
    fi
    echo "compare_builds.sh: $name, threads $tlabel ..." >&2
    d="$work/$name.t$tlabel"
    mkdir -p "$d"
    # shellcheck disable=SC2206  # the argument list splits on blanks
    argv=($args)
    what=""
    # the untimed runs: refined parameters (and a warm-up)
    if [ "$out_params" = 1 ]; then
      for b in base new; do
        if [ "$b" = base ]; then p=$prog_base; else p=$prog_new; fi
        if [ "$kind" = bal ]; then
          run_one "$mode" "$d/$b.params" "$p" --out-bal "$d/$b.bal" "${argv[@]}"
        else
          run_one "$mode" "$d/$b.params" "$p" --out-cams "$d/$b.cams" \
            --out-pts "$d/$b.pts" "${argv[@]}"
        fi
      done
    else
      for b in base new; do
        if [ "$b" = base ]; then p=$prog_base; else p=$prog_new; fi
        run_one "$mode" "$d/$b.warm" "$p" "${argv[@]}"
      done
    fi
    # the timed runs, alternately
    for ((k = 1; k <= reps; ++k)); do
      run_one "$mode" "$d/base.$k" "$prog_base" "${argv[@]}"
      run_one "$mode" "$d/new.$k" "$prog_new" "${argv[@]}"
    done
    # the times
    times_of "$d/base"; base_med=$t_med base_min=$t_min base_cpu=$t_cpu
    times_of "$d/new"; new_med=$t_med new_min=$t_min new_cpu=$t_cpu
    # the results
    report=""
    for b in base new; do
      for ((k = 1; k <= reps; ++k)); do
        results "$d/$b.$k.out"
        results "$d/$b.$k.err"
      done
      for ((k = 2; k <= reps; ++k)); do
        for s in out err; do
          if ! cmp -s "$d/$b.1.$s.res" "$d/$b.$k.$s.res"; then
            report="$report  $b's repetitions 1 and $k differ (std$s):"$'\n'
            report="$report$(show_diff "$d/$b.1.$s.res" "$d/$b.$k.$s.res" 8)"$'\n'
            break 2
          fi
        done
      done
    done
    for s in out err; do
      if ! cmp -s "$d/base.1.$s.res" "$d/new.1.$s.res"; then
        report="$report  std$s differs (< base, > new):"$'\n'
        report="$report$(show_diff "$d/base.1.$s.res" "$d/new.1.$s.res")"$'\n'
      fi
    done
    if [ "$out_params" = 1 ]; then
      if [ "$kind" = bal ]; then files="bal"; else files="cams pts"; fi
      for f in $files; do
        case $f in cams) w="cameras (--out-cams)" ;; pts) w="points (--out-pts)" ;;
          *) w="BAL file (--out-bal)" ;; esac
        if ! cmp -s "$d/base.$f" "$d/new.$f"; then
          report="$report$(differ_params "$d/base.$f" "$d/new.$f" "$w")"$'\n'
        fi
      done
      what=" (stdout, stderr, refined parameters)"
    else
      what=" (stdout, stderr; a program has no --out-cams/--out-bal: parameters not compared)"
    fi
    if [ -z "$report" ]; then
      verdict="identical"
      verdicts="$verdicts- $name, threads $tlabel: results identical$what"$'\n'
    else
      verdict="**DIFFER**"
      differ=1
      verdicts="$verdicts- $name, threads $tlabel: results DIFFER$what"$'\n'"$report"
    fi
    rows="$rows| $name | $tlabel | $(sec "$base_med") | $(sec "$new_med") | $(ratio "$new_med" "$base_med") | $(sec "$base_min") | $(sec "$new_min") | $(ratio "$new_min" "$base_min") | $(ratio "$new_cpu" "$base_cpu") | $verdict |"$'\n'
    if [ -n "$keep" ]; then
      mkdir -p "$keep/$name.t$tlabel"
      cp "$d"/* "$keep/$name.t$tlabel/"
    fi
  done
done
busy_note="idle (no load added)"
if [ -n "$spin_pid" ]; then
  kill "$spin_pid" 2>/dev/null || true
  wait "$spin_pid" 2>/dev/null || true
  spin_pid=""
  busy_note="--busy: one core kept busy by a spinning shell"
fi
load_end=$(uptime 2>/dev/null || cat /proc/loadavg 2>/dev/null || echo "?")

# ---- the report ----
build_info() {
  local p=$1 bdir srcdir commit btype chol omp libs
  bdir=$(cd "$(dirname "$p")/.." && pwd)
  srcdir=$(sed -n 's/^CMAKE_HOME_DIRECTORY:[A-Z]*=//p' "$bdir/CMakeCache.txt" 2>/dev/null | head -n 1)
  commit="?"
  if [ -n "$srcdir" ]; then
    commit=$(git -C "$srcdir" rev-parse --short HEAD 2>/dev/null || echo "?")
    if [ "$commit" != "?" ] &&
       [ -n "$(git -C "$srcdir" status --porcelain --untracked-files=no 2>/dev/null)" ]; then
      commit="$commit+changes"
    fi
  fi
  btype=$(sed -n 's/^CMAKE_BUILD_TYPE:[A-Z]*=//p' "$bdir/CMakeCache.txt" 2>/dev/null | head -n 1)
  chol="no"; omp="no"
  libs=$(ldd "$p" 2>/dev/null || true)
  if grep -q 'libcholmod' <<<"$libs"; then chol="yes"; fi
  if grep -q 'libgomp\|libomp' <<<"$libs"; then omp="yes"; fi
  echo "$p (source tree ${srcdir:-?}, now at $commit; ${btype:-build type ?}; CHOLMOD $chol; OpenMP $omp)"
}
info_base=$(build_info "$prog_base")
info_new=$(build_info "$prog_new")

echo "## compare_builds: $(date -u '+%Y-%m-%d %H:%M UTC')"
echo
echo "- machine: ${model:-?}, nproc $cores"
echo "- load at the start: $load_start"
echo "- base: $info_base"
echo "- new: $info_new"
# (what follows "at COMMIT; ": build type, CHOLMOD, OpenMP)
cfg_base=${info_base#*; }; cfg_base=${cfg_base%)}
cfg_new=${info_new#*; }; cfg_new=${cfg_new%)}
if [ "$cfg_base" != "$cfg_new" ]; then
  echo "- CAUTION: the builds differ in build type, CHOLMOD or OpenMP: base $cfg_base, new $cfg_new"
fi
echo "- $reps timed repetitions of each program, alternately base, new; $busy_note"
echo "- times: wall time of the whole process (s), median and minimum; CPU: ratio of the median user+system times"
echo
echo "| run | threads | base median | new median | new/base | base min | new min | new/base (min) | CPU new/base | results |"
echo "|---|---|---|---|---|---|---|---|---|---|"
printf '%s' "$rows"
echo
printf '%s' "$verdicts"
echo
echo "- load at the end: $load_end"
exit "$differ"
