#!/usr/bin/env bash
# The covariance benchmark of docs/performance.md ("The covariance").
#
#   tests/bench/covariance.sh [--reps N] [--no-venice] [BUILD_DIR]
#
# BUILD_DIR (default build-ceres in the source tree) must have eucsbademo,
# tests/bench/covariance_city and, for the comparison with Ceres,
# tests/bench/ceres_covariance (configure with -DSBA_BENCH_CERES=ON).
#
# (a) Ladybug (../shared/data/bal/problem-49-7776-pre.txt) without the 35
#     points farther than 100 from the origin (at nearly infinite depth:
#     Ceres' SPARSE_QR finds the Jacobian rank deficient with them and
#     gives no covariance), adjusted with the first two cameras held
#     (the gauge fixed); then, alternated N times, every free camera
#     block and every point block by eucsbademo --covariance (after one
#     more iteration; the covariance's own time from its report line)
#     and by ceres::Covariance with SPARSE_QR (Compute's time); and the
#     largest difference between the two sets of blocks.
# (b) Venice-size (data/gen_city 1778 1000000): the camera blocks by
#     covariance_city (the similarity's gauge removed), time and peak
#     memory, alternated with eucsbademo --itmax 2 (the adjustment time of
#     two LM iterations, its default solver).
set -eu
reps=3
venice=1
while [ $# -gt 0 ]; do
  case $1 in
    --reps) reps=$2; shift 2 ;;
    --no-venice) venice=0; shift ;;
    -h|--help) sed -n '2,23p' "$0"; exit 0 ;;
    *) break ;;
  esac
done
here=$(cd "$(dirname "$0")" && pwd)
src=$(cd "$here/../.." && pwd)
bdir=${1:-$src/build-ceres}
data=$src/../shared/data/bal/problem-49-7776-pre.txt
demo=$bdir/demo/eucsbademo
city=$bdir/tests/bench/covariance_city
ceres=$bdir/tests/bench/ceres_covariance
py=/usr/bin/python3
[ -x "$demo" ] && [ -x "$city" ] || { echo "covariance.sh: build $bdir first" >&2; exit 1; }
work=$(mktemp -d "${TMPDIR:-/tmp}/sba-cov.XXXXXX")
trap 'rm -rf "$work"' EXIT
echo "covariance.sh: $(date -u '+%Y-%m-%d %H:%M UTC'), $(nproc) CPUs, load" \
  "$(cut -d' ' -f1-3 /proc/loadavg), commit" \
  "$(git -C "$src" rev-parse --short HEAD 2>/dev/null || echo '?')"

# (a) Ladybug
"$py" - "$data" "$work/near.txt" 100 <<'PY'
import sys
src, dst, lim = sys.argv[1], sys.argv[2], float(sys.argv[3])
t = open(src).read().split()
m, n, nv = int(t[0]), int(t[1]), int(t[2])
obs = [t[3 + 4 * k:7 + 4 * k] for k in range(nv)]
o = 3 + 4 * nv
cams = t[o:o + 9 * m]
o += 9 * m
pts = [t[o + 3 * i:o + 3 * i + 3] for i in range(n)]
keep = [sum(float(v) ** 2 for v in p) <= lim * lim for p in pts]
new, k = {}, 0
for i in range(n):
    if keep[i]:
        new[i] = k
        k += 1
obs = [b for b in obs if keep[int(b[1])]]
with open(dst, "w") as f:
    f.write("%d %d %d\n" % (m, k, len(obs)))
    for b in obs:
        f.write("%s %d %s %s\n" % (b[0], new[int(b[1])], b[2], b[3]))
    f.write("\n".join(cams) + "\n")
    for i in range(n):
        if keep[i]:
            f.write("\n".join(pts[i]) + "\n")
print("ladybug: %d of %d points, %d observations" % (k, n, len(obs)))
PY
"$demo" --bal "$work/near.txt" --fix-cameras 2 --out-bal "$work/adj.txt" \
  >/dev/null
for r in $(seq "$reps"); do
  ours=$("$demo" --bal "$work/adj.txt" --fix-cameras 2 --itmax 1 \
    --covariance "$work/ours.txt" | sed -n 's/^covariance: .*inverse, \([0-9.]*\) s$/\1/p')
  echo "ladybug run $r: ours $ours s"
  if [ -x "$ceres" ]; then
    "$ceres" --bal "$work/adj.txt" --fix 2 --out "$work/ceres.txt" 2>/dev/null |
      sed "s/^/ladybug run $r: /"
  fi
done
[ -x "$ceres" ] && "$py" "$here/covariance_compare.py" "$work/ours.txt" \
  "$work/ceres.txt" | sed 's/^/ladybug ours against ceres: /'

# (b) Venice-size
if [ "$venice" = 1 ]; then
  "$bdir/data/gen_city" 1778 1000000 --out "$work/venice.txt" >/dev/null
  for r in $(seq "$reps"); do
    "$city" "$work/venice.txt" | sed -n "s/^covariance: /venice run $r: covariance: /p"
    "$demo" --bal "$work/venice.txt" --itmax 2 |
      sed -n "s/^Elapsed time: \([0-9.]*\) seconds.*/venice run $r: two LM iterations: \1 s/p"
  done
fi
