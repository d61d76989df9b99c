#!/bin/sh
# Faults of the distributed run (issue 16): a bad observation line, a
# non-finite parameter, a missing file and a truncated file, each placed
# in the byte range of the last rank: eucsbademo-mpi exits with status 1
# (no hang: ctest's timeout), the message naming the file and line
# printed once, by rank 0.
# Usage: faults.sh EUCSBADEMO_MPI MPIRUN NP FILE WORKDIR
set -eu
mpidemo=$1 mpirun=$2 np=$3 bal=$4 dir=$5
mkdir -p "$dir"
nobs=$(head -1 "$bal" | awk '{ print $3 }')
total=$(wc -l < "$bal")
expect() { # name, file, pattern
  if OMP_NUM_THREADS=1 "$mpirun" --allow-run-as-root --oversubscribe -np "$np" \
       "$mpidemo" --bal "$2" > "$dir/$1.out" 2> "$dir/$1.err"; then
    echo "FAIL: $1: exit status 0"; exit 1
  fi
  n=$(grep -c "$3" "$dir/$1.err" || true)
  [ "$n" = 1 ] || { echo "FAIL: $1: '$3' $n times in:"; cat "$dir/$1.err"; exit 1; }
  echo "ok: $1: $(grep "$3" "$dir/$1.err")"
}
# observation line nobs (the last ranks' part): its point index not a number
line=$((nobs + 1))
awk -v l=$line 'NR == l { $2 = "x7" } { print }' "$bal" > "$dir/badline.bal"
expect badline "$dir/badline.bal" "badline.bal:$line: expected the point index of observation $nobs"
# the last parameter (a point's Z) not finite
awk -v l=$total 'NR == l { $1 = "nan" } { print }' "$bal" > "$dir/nan.bal"
expect nonfinite "$dir/nan.bal" "nan.bal:$total: expected parameter 2 of point"
# a camera index out of range on the last observation line
awk -v l=$line 'NR == l { $1 = 100000 } { print }' "$bal" > "$dir/range.bal"
expect range "$dir/range.bal" "range.bal:$line: expected the camera index of observation $nobs, an integer in"
# the file ends early
head -n $((total - 5)) "$bal" > "$dir/short.bal"
expect short "$dir/short.bal" "short.bal: expected .* parameters"
expect missing "$dir/no-such-file.bal" "no-such-file.bal: cannot open"
