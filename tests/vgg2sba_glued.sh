#!/usr/bin/env bash
# vgg2sba refuses a '*' glued to a number in an nview-corners file ("*0"),
# which it used to read as '*' followed by a shifted column (issue 11),
# naming the file and line; the untouched data set still converts.
# Usage: vgg2sba_glued.sh VGG2SBA DATA_DIR WORK_DIR   (77 without the data)
set -euo pipefail
prog=$1 data=$2 work=$3
[ -f "$data/2D/house.nview-corners" ] || exit 77
rm -rf "$work" && mkdir -p "$work"
cp -r "$data/2D" "$data/3D" "$work/"
nv="$work/2D/house.nview-corners"
# the first line holding "* " gets its first such '*' glued to a 0
line=$(grep -n -m1 '\* ' "$nv" | cut -d: -f1)
[ -n "$line" ] || { echo "no '*' in $nv"; exit 1; }
sed -i "${line}s/\* /*0 /" "$nv"
if "$prog" "$work" "$work/out" > "$work/log" 2>&1; then
  echo "vgg2sba accepted a glued '*0' (line $line)"; exit 1
fi
grep -q "house.nview-corners:$line: column .*'\*' followed by '0'" "$work/log" || {
  echo "unexpected message:"; cat "$work/log"; exit 1; }
"$prog" "$data" "$work/good" > "$work/log-good" 2>&1 || {
  echo "the untouched data set failed:"; cat "$work/log-good"; exit 1; }
echo "vgg2sba_glued: refused line $line as expected"
