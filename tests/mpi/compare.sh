#!/bin/sh
# The distributed adjustment against the serial one (issue 16), on one
# problem with NP ranks:
# - after 10 iterations, the cost of eucsbademo-mpi (PETSc CG) equals
#   eucsbademo --solver pcg's (solver_pcg.c's CG, one process) to 1e-6
#   relative (on the way the iterates part by rounding: PETSc's vector
#   kernels are not solver_pcg.c's, and a CG of a few hundred iterations
#   amplifies the difference; on the 60-camera city it reaches ~1e-5 at
#   iteration 5 and falls to ~1e-8 by 10; on Ladybug ~1e-12 throughout);
# - run to its stop, eucsbademo-mpi's final error is eucsbademo --bal's
#   (its default solver: a Cholesky one on these sizes) within 0.1%;
# - the 10 iterations again give the same iterates and the same refined
#   file, byte for byte (the distributed result is deterministic for a
#   given rank count);
# - that refined file read back by eucsbademo starts at their error,
#   and its header and observation lines are those eucsbademo --out-bal
#   writes (the same problem, written once, in the file's order).
# Usage: compare.sh EUCSBADEMO EUCSBADEMO_MPI MPIRUN NP FILE WORKDIR [OPTION...]
# The OPTIONs (e.g. --robust cauchy:2) go to both programs; with them only
# the 10 iterations are compared and repeated.
set -eu
demo=$1 mpidemo=$2 mpirun=$3 np=$4 bal=$5 dir=$6
shift 6
mkdir -p "$dir"
run_mpi() {
  OMP_NUM_THREADS=1 "$mpirun" --allow-run-as-root --oversubscribe -np "$np" \
    "$mpidemo" --bal "$bal" "$@"
}
OMP_NUM_THREADS=1 "$demo" --bal "$bal" --solver pcg --itmax 10 "$@" \
  --trace "$dir/serial10.csv" > "$dir/serial10.out"
run_mpi --itmax 10 "$@" --trace "$dir/mpi_a.csv" --out-bal "$dir/mpi_a.bal" > "$dir/mpi10.out"
run_mpi --itmax 10 "$@" --trace "$dir/mpi_b.csv" --out-bal "$dir/mpi_b.bal" > /dev/null
awk -F, 'NR == FNR { if (FNR > 1) c[$1] = $3; next }
         FNR > 1 { n++; d = ($3 - c[$1]) / c[$1]; if (d < 0) d = -d
                   if (d > dmax) { dmax = d; at = $1 }
                   if ($1 == 10) { last = d; cost = $3 } }
         END { if (n != 11 || last > 1e-6) {
                 printf "FAIL: after 10 iterations cost %.17g, serial PCG %.17g (relative %.3g)\n", cost, c[10], last; exit 1 }
               printf "ok: after 10 iterations cost %.17g, serial PCG %.17g (relative %.2g; at most %.2g, iteration %d)\n", cost, c[10], last, dmax, at }' \
  "$dir/serial10.csv" "$dir/mpi_a.csv"

cut -d, -f1,3- "$dir/mpi_a.csv" > "$dir/a.csv"
cut -d, -f1,3- "$dir/mpi_b.csv" > "$dir/b.csv"
cmp "$dir/a.csv" "$dir/b.csv" && cmp "$dir/mpi_a.bal" "$dir/mpi_b.bal" ||
  { echo "FAIL: two runs on $np ranks differ"; exit 1; }
echo "ok: two runs on $np ranks, the same bits"
[ $# -eq 0 ] || exit 0

OMP_NUM_THREADS=1 "$demo" --bal "$bal" --out-bal "$dir/serial.bal" > "$dir/serial.out"
run_mpi > "$dir/mpi.out"
err() { sed -n 's/.*reason \([0-9]*\), error \([0-9.e+-]*\) .*/\2/p' "$1"; }
es=$(err "$dir/serial.out") em=$(err "$dir/mpi.out")
awk -v s="$es" -v m="$em" 'BEGIN { d = (m - s) / s; if (d < 0) d = -d
  if (s == "" || m == "" || d > 1e-3) { printf "FAIL: final error %s, eucsbademo %s\n", m, s; exit 1 }
  printf "ok: final error %s, eucsbademo %s (relative %.2g)\n", m, s, d }'
nobs=$(head -1 "$bal" | awk '{ print $3 }')
head -n $((nobs + 1)) "$dir/serial.bal" > "$dir/serial.obs"
head -n $((nobs + 1)) "$dir/mpi_a.bal" | cmp - "$dir/serial.obs" ||
  { echo "FAIL: the header or observation lines differ from eucsbademo's"; exit 1; }
[ "$(wc -l < "$dir/mpi_a.bal")" = "$(wc -l < "$dir/serial.bal")" ] ||
  { echo "FAIL: not as many lines as eucsbademo's file"; exit 1; }
OMP_NUM_THREADS=1 "$demo" --bal "$dir/mpi_a.bal" --itmax 1 > "$dir/reread.out"
init=$(sed -n 's/.*\[initial \([0-9.e+-]*\)\].*/\1/p' "$dir/reread.out")
e10=$(err "$dir/mpi10.out")
[ "$init" = "$e10" ] || { echo "FAIL: the refined file starts at $init, not $e10"; exit 1; }
echo "ok: the refined file, written once, reads back at error $init"
