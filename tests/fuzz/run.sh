#!/usr/bin/env bash
# Builds the libFuzzer harnesses (clang, -DSBA_FUZZ=ON: ASan + UBSan +
# coverage over the library and the readers) and runs each for a while,
# starting from its corpus tests/fuzz/corpus/<harness>/ (seeds and the
# inputs of past crashes, all of which must pass first).
#
# Usage: tests/fuzz/run.sh [-t SECONDS] [-s SEED] [-b BUILDDIR] [-j PARALLEL]
#                          [HARNESS...]
#   -t  seconds of fuzzing per harness (default 20; 0: only replay the corpus)
#   -s  libFuzzer's random seed (default 0: a new one each run); CI fixes it
#       so that a run explores the same inputs each time
#   -b  build directory (default build-fuzz at the top of the checkout)
#   -j  harnesses run at once (default: the number of cores)
#   HARNESS  some of fuzz_drivers fuzz_euc_calib fuzz_euc_cameras
#            fuzz_euc_points fuzz_bal (default: all that were built)
# New interesting inputs go to BUILDDIR/tests/fuzz/corpus/<harness>/ (the
# checked-in corpus is only read); a crash, leak, timeout or out-of-memory
# leaves its input in BUILDDIR/tests/fuzz/artifacts/ and fails the run,
# with the command that reproduces it.
# Exit: 0 passed, 1 a harness failed, 77 clang or libFuzzer not available.
set -euo pipefail

here="$(cd "$(dirname "$0")" && pwd)"
src="$(cd "$here/../.." && pwd)"
secs=20
seed=0
build="$src/build-fuzz"
par=$(nproc 2>/dev/null || echo 2)
while getopts "t:s:b:j:h" opt; do
  case $opt in
    t) secs=$OPTARG ;;
    s) seed=$OPTARG ;;
    b) build=$OPTARG ;;
    j) par=$OPTARG ;;
    h) sed -n '2,22p' "$0"; exit 0 ;;
    *) exit 2 ;;
  esac
done
shift $((OPTIND - 1))

cc="${FUZZ_CC:-clang}"
if ! command -v "$cc" >/dev/null 2>&1; then
  echo "fuzz: SKIP, $cc not found (Debian: apt-get install clang libclang-rt-14-dev)"
  exit 77
fi
probe="$(mktemp -d)"
trap 'rm -rf "$probe"' EXIT
printf '#include <stddef.h>\n#include <stdint.h>\nint LLVMFuzzerTestOneInput(const uint8_t *d, size_t n) { (void)d; (void)n; return 0; }\n' \
  >"$probe/p.c"
if ! "$cc" -fsanitize=fuzzer,address,undefined -o "$probe/p" "$probe/p.c" \
     >"$probe/log" 2>&1; then
  cat "$probe/log"
  echo "fuzz: SKIP, $cc cannot link libFuzzer (Debian: apt-get install libclang-rt-14-dev)"
  exit 77
fi

jobs=$(nproc 2>/dev/null || echo 2)
echo "fuzz: building the harnesses in $build"
cmake -S "$src" -B "$build" -DCMAKE_C_COMPILER="$cc" \
  -DCMAKE_BUILD_TYPE=RelWithDebInfo -DSBA_FUZZ=ON -DSBA_WERROR=ON \
  -DSBA_BUILD_TESTS=OFF -DSBA_BUILD_DEMO=OFF >"$build.configure.log" 2>&1 ||
  { cat "$build.configure.log"; exit 1; }
rm -f "$build.configure.log"
cmake --build "$build" -j "$jobs" >"$probe/build.log" 2>&1 ||
  { cat "$probe/build.log"; exit 1; }

bin="$build/tests/fuzz"
if [ $# -gt 0 ]; then
  harnesses=("$@")
else
  mapfile -t harnesses <"$bin/fuzzers.txt"
fi

mkdir -p "$bin/artifacts" "$bin/logs"
run_one() { # harness -> exit status of libFuzzer; log in logs/<h>.log
  local h=$1 seeds="$here/corpus/$1" work="$bin/corpus/$1"
  mkdir -p "$work" "$seeds"
  # -close_fd_mask=3: the library's messages on bad input and verbose
  # output would only slow the fuzzer (its own reports still get out).
  local args=(-close_fd_mask=3 -timeout=10 -rss_limit_mb=2048
              -max_len=4096 -print_final_stats=1 "-seed=$seed"
              "-artifact_prefix=$bin/artifacts/$h-")
  if [ "$secs" -gt 0 ]; then
    args+=("-max_total_time=$secs")
  else
    args+=(-runs=0)
  fi
  ASAN_OPTIONS=detect_leaks=1:allocator_may_return_null=1 \
  UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1 \
    "$bin/$h" "${args[@]}" "$work" "$seeds" >"$bin/logs/$h.log" 2>&1
}

echo "fuzz: ${#harnesses[@]} harnesses, ${secs}s each, $par at a time"
status=0
pids=()
names=()
i=0
for h in "${harnesses[@]}"; do
  [ -x "$bin/$h" ] || { echo "fuzz: no harness $h in $bin"; exit 1; }
  run_one "$h" &
  pids+=($!)
  names+=("$h")
  i=$((i + 1))
  # keep at most $par running
  while [ "$(jobs -rp | wc -l)" -ge "$par" ]; do sleep 0.2; done
done
for k in "${!pids[@]}"; do
  h=${names[$k]}
  if wait "${pids[$k]}"; then
    stats=$(grep -E "stat::number_of_executed_units|cov: " "$bin/logs/$h.log" |
            tail -2 | tr '\n' ' ')
    echo "fuzz: $h passed ($stats)"
  else
    status=1
    echo "fuzz: $h FAILED; its log ($bin/logs/$h.log) ends:"
    tail -n 60 "$bin/logs/$h.log" | sed 's/^/    /'
    for a in "$bin"/artifacts/"$h"-*; do
      [ -e "$a" ] || continue
      echo "fuzz: reproduce with: $bin/$h $a"
    done
  fi
done
if [ $status = 0 ]; then
  echo "fuzz: ${#harnesses[@]} passed, 0 failed"
fi
exit $status
