#!/bin/sh
# eucsbademo --sparsity: the SVG it writes is well-formed XML with the
# title line and at least one block of S, and the demo then adjusts as
# usual.  Usage: sparsity_svg_check.sh EUCSBADEMO OUT.svg ARGS...
# (run where ARGS' files are).  Skipped (77) without python3 or the data.
demo=$1 out=$2
shift 2
command -v python3 >/dev/null 2>&1 || { echo "no python3"; exit 77; }
for a in "$@"; do
  case $a in
    *.txt) [ -f "$a" ] || { echo "no data file $a"; exit 77; } ;;
  esac
done
rm -f "$out"
"$demo" --sparsity "$out" "$@" > "$out.log" || { cat "$out.log"; exit 1; }
cat "$out.log"
grep -q '^Sparsity of the reduced camera system: .* cameras, S [0-9]* blocks' \
  "$out.log" || { echo "no sparsity line"; exit 1; }
grep -q '^SBA returned [0-9]* in' "$out.log" || { echo "no adjustment"; exit 1; }
python3 - "$out" <<'PY' || exit 1
import sys, xml.dom.minidom
d = xml.dom.minidom.parse(sys.argv[1])
svg = d.documentElement
assert svg.tagName == "svg", "not an svg"
text = "".join(n.data for t in d.getElementsByTagName("text")
               for n in t.childNodes if n.nodeType == n.TEXT_NODE)
assert "cameras: S " in text and "blocks" in text, "no title line: " + text
s = [r for r in d.getElementsByTagName("rect") if r.getAttribute("class") == "s"]
assert s, "no block of S drawn"
print("%s: well-formed, %d runs of S, %d of fill" % (sys.argv[1], len(s),
      sum(r.getAttribute("class") == "f" for r in d.getElementsByTagName("rect"))))
PY
