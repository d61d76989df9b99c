#!/usr/bin/env bash
# A long fuzzing session: every harness of tests/fuzz for SECONDS (default
# 600) each, two at a time, in build-fuzz-long/.  Not part of CI (which runs
# 20 s each through tests/fuzz/run.sh).
#
# Usage: tests/bench/fuzz-long.sh [SECONDS] [HARNESS...]
#
# The inputs the session found interesting stay in
# build-fuzz-long/tests/fuzz/corpus/<harness>/.  To keep the useful ones,
# merge them (minimised) into the checked-in corpus:
#   build-fuzz-long/tests/fuzz/<harness> -merge=1 -close_fd_mask=3 \
#     tests/fuzz/corpus/<harness> build-fuzz-long/tests/fuzz/corpus/<harness>
# A crash input, once fixed, goes into tests/fuzz/corpus/<harness>/ too, so
# that every later run replays it first (see tests/fuzz/FINDINGS.md).
set -euo pipefail
here="$(cd "$(dirname "$0")" && pwd)"
src="$(cd "$here/../.." && pwd)"
secs=${1:-600}
[ $# -gt 0 ] && shift
exec bash "$src/tests/fuzz/run.sh" -t "$secs" -b "$src/build-fuzz-long" "$@"
