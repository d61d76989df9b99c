#!/usr/bin/env bash
# The distributed adjustment on the Venice-size city (issue 16; results in
# docs/performance.md, "Distributed on MPI (issue 16)").
#
#   tests/bench/mpi_city.sh [--itmax N] [--reps R] [--problem FILE] [BUILD_DIR]
#
# BUILD_DIR (default: build) must have demo/eucsbademo-mpi, demo/eucsbademo
# and data/gen_city.  The problem is gen_city 1778 1000000 (Venice-size:
# 1778 cameras, 1M points, 4.48M observations, 202 MB), generated into a
# temporary directory unless --problem gives it.  Every run has one OpenMP
# thread per rank (OMP_NUM_THREADS=1) and -v.
#
# (a) 1 rank against 2 ranks, alternated R times (default 2; the host's
#     speed drifts and other sessions load it), --itmax N (default 2):
#     time per linear system (rank 0's solve time over the systems
#     solved), the whole adjustment, each rank's peak memory (max RSS)
#     and CPU seconds, and the load (uptime) before each run.  The serial
#     eucsbademo --solver pcg is run beside them as the baseline.
# (b) communication at 1, 2 and 4 ranks, --itmax 1: the ghost cameras
#     and the doubles per LM iteration through the camera halos, as
#     libsba_mpi counts them, and the bytes of PETSc's own log
#     (PETSC_OPTIONS=-log_view: "MPI Msg Len", all ranks) beside them.
set -euo pipefail
here=$(cd "$(dirname "$0")" && pwd)
src=$(cd "$here/../.." && pwd)
itmax=2 reps=2 problem="" build="$src/build"
while [ $# -gt 0 ]; do
  case $1 in
    --itmax) itmax=$2; shift 2 ;;
    --reps) reps=$2; shift 2 ;;
    --problem) problem=$2; shift 2 ;;
    -*) echo "unknown option $1" >&2; exit 1 ;;
    *) build=$1; shift ;;
  esac
done
mpidemo=$build/demo/eucsbademo-mpi demo=$build/demo/eucsbademo
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
if [ -z "$problem" ]; then
  problem=$tmp/venice.bal
  "$build/data/gen_city" 1778 1000000 --out "$problem" 2> /dev/null
fi
echo "machine: $(nproc) cores, $(grep -m1 'model name' /proc/cpuinfo | cut -d: -f2)"

mpi() { # np, itmax, out
  OMP_NUM_THREADS=1 mpirun --allow-run-as-root --oversubscribe -np "$1" \
    "$mpidemo" --bal "$problem" --itmax "$2" -v > "$3" 2>&1
}
# "solves T" of the report over the lin. systems of the summary line
per_system() {
  awk '/^  solves / { t = $2 } /lin. systems/ { for (i = 1; i <= NF; i++) if ($i == "lin.") n = $(i - 1) }
       /^  total / && NF == 2 { tot = $2 }
       END { printf "%.3f s (%d systems), adjustment %.2f s", t / n, n, tot }' "$1"
}
ranks() { awk '/^rank [0-9]+: peak/ { printf "%s%s %s MiB, %s s CPU", sep, $2, $5, $8; sep = "; " }' "$1"; }

echo
echo "(a) time per linear system and peak memory, --itmax $itmax"
echo
echo "| run | load before | time per linear system | per rank (peak memory, CPU) |"
echo "|---|---|---|---|"
for rep in $(seq "$reps"); do
  for np in 1 2; do
    load=$(cut -d' ' -f1-3 /proc/loadavg)
    mpi "$np" "$itmax" "$tmp/a$np.$rep"
    echo "| $np rank(s), #$rep | $load | $(per_system "$tmp/a$np.$rep") | $(ranks "$tmp/a$np.$rep") |"
  done
  load=$(cut -d' ' -f1-3 /proc/loadavg)
  OMP_NUM_THREADS=1 "$demo" --bal "$problem" --solver pcg --itmax "$itmax" -v \
    > "$tmp/s.$rep" 2>&1
  echo "| eucsbademo --solver pcg, #$rep | $load | $(per_system "$tmp/s.$rep") | |"
done

echo
echo "(b) communication per LM iteration, --itmax 1"
echo
echo "| ranks | ghost cameras | CG iterations | halo doubles per LM iteration (libsba_mpi) | PETSc's MPI bytes per LM iteration (-log_view) |"
echo "|---|---|---|---|---|"
for np in 1 2 4; do
  PETSC_OPTIONS=-log_view mpi "$np" 1 "$tmp/b$np"
  g=$(sed -n 's/.*ranks, \([0-9]*\) ghost cameras.*/\1/p' "$tmp/b$np")
  cg=$(sed -n 's/.*(of [0-9]*, \([0-9]*\) CG iterations.*/\1/p' "$tmp/b$np")
  h=$(sed -n 's/.*all ranks: \([0-9.e+]*\) doubles through camera halos.*/\1/p' "$tmp/b$np")
  b=$(awk '/^MPI Msg Len/ { print $NF }' "$tmp/b$np")
  echo "| $np | $g | $cg | $h | ${b:-0} |"
done
