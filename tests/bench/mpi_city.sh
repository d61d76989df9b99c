#!/usr/bin/env bash
# The distributed adjustment on the Venice-size city (issue 16; results in
# docs/performance.md, "Distributed on MPI (issue 16)").
#
#   tests/bench/mpi_city.sh [--itmax N] [--reps R] [--problem FILE] [BUILD_DIR]
#
# BUILD_DIR (default: build) must have demo/eucsbademo-mpi, demo/eucsbademo
# and data/gen_city; tests/bench/rusage.c is compiled for the serial run's
# peak memory.  The problem is gen_city 1778 1000000 (Venice-size:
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
rusage=
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
rusage=$tmp/sba_bench_rusage
${CC:-cc} -std=c99 -O2 -Wall -Wextra -pedantic -o "$rusage" "$here/rusage.c"
if [ -z "$problem" ]; then
  problem=$tmp/venice.bal
  "$build/data/gen_city" 1778 1000000 --out "$problem" 2> /dev/null
fi
echo "machine: $(nproc) cores, $(grep -m1 'model name' /proc/cpuinfo | cut -d: -f2)"

mpi() { # np, itmax, out
  OMP_NUM_THREADS=1 mpirun --allow-run-as-root --oversubscribe -np "$1" \
    "$mpidemo" --bal "$problem" --itmax "$2" -v > "$3" 2>&1
}
# "solves T" of the report over the lin. systems of the summary line, and
# over its CG iterations and observations
per_system() {
  awk '/^  solves / { t = $2 } /lin. systems/ { for (i = 1; i <= NF; i++) if ($i == "lin.") n = $(i - 1) }
       /^  total / && NF == 2 { tot = $2 } /^  CG iterations/ { cg = $3 }
       /^SBA using/ { nv = $9 }
       END { printf "%.3f s (%d systems, %d CG iterations: %.1f ns per CG iteration and observation) | %.2f s", t / n, n, cg, 1e9 * t / cg / nv, tot }' "$1"
}
ranks() { awk '/^rank [0-9]+: peak/ { printf "%s%s %s MiB, %s s CPU", sep, $2, $5, $8; sep = "; " }' "$1"; }

echo
echo "(a) time per linear system and peak memory, --itmax $itmax"
echo
echo "| run | load before | time per linear system | adjustment | per rank (peak memory, CPU) |"
echo "|---|---|---|---|---|"
for rep in $(seq "$reps"); do
  for np in 1 2; do
    load=$(cut -d' ' -f1-3 /proc/loadavg)
    mpi "$np" "$itmax" "$tmp/a$np.$rep"
    echo "| $np rank(s), #$rep | $load | $(per_system "$tmp/a$np.$rep") | $(ranks "$tmp/a$np.$rep") |"
  done
  load=$(cut -d' ' -f1-3 /proc/loadavg)
  OMP_NUM_THREADS=1 "$rusage" "$tmp/r.$rep" "$demo" --bal "$problem" \
    --solver pcg --itmax "$itmax" -v > "$tmp/s.$rep" 2>&1
  echo "| eucsbademo --solver pcg, #$rep | $load | $(per_system "$tmp/s.$rep") | $(awk '{ printf "%.1f MiB, %.2f s CPU", $3 / 1024, $2 }' "$tmp/r.$rep") |"
done

echo
echo "(b) communication per LM iteration, --itmax 1"
echo
# the design's estimate (docs/distributed.md section 3), G ghost copies,
# s CG iterations, v systems solved, J Jacobians, cnp 9: 2 cnp G per CG
# iteration, (cnp(cnp+1)/2 + 2 cnp) G per solve, (cnp(cnp+1)/2 + cnp) G
# per Jacobian
echo "| ranks | ghost cameras G | CG iterations s, systems v, Jacobians J | design's estimate (doubles) | halo doubles (libsba_mpi's count) | PETSc's MPI message bytes (-log_view) / 8 |"
echo "|---|---|---|---|---|---|"
for np in 1 2 4; do
  PETSC_OPTIONS=-log_view mpi "$np" 1 "$tmp/b$np"
  g=$(sed -n 's/.*ranks, \([0-9]*\) ghost cameras.*/\1/p' "$tmp/b$np")
  cg=$(sed -n 's/.*(of [0-9]*, \([0-9]*\) CG iterations.*/\1/p' "$tmp/b$np")
  h=$(sed -n 's/.*all ranks: \([0-9.e+]*\) doubles through camera halos.*/\1/p' "$tmp/b$np")
  b=$(awk '/^MPI Msg Len/ { print $NF }' "$tmp/b$np")
  v=$(sed -n 's/.*func\/fjac evals, \([0-9]*\) lin. systems.*/\1/p' "$tmp/b$np")
  j=$(sed -n 's/.*, [0-9]*\/\([0-9]*\) func\/fjac evals.*/\1/p' "$tmp/b$np")
  est=$(awk -v G="$g" -v s="$cg" -v v="$v" -v j="$j" 'BEGIN { c = 9
    printf "%.4g", G * (2 * c * s + (c * (c + 1) / 2 + 2 * c) * v + (c * (c + 1) / 2 + c) * j) }')
  echo "| $np | $g | $cg, $v, $j | $est | $h | $(awk -v b="${b:-0}" 'BEGIN { printf "%.4g", b / 8 }') |"
done
