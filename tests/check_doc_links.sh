#!/bin/sh
# Checks the relative links of Markdown documents: every [text](target)
# outside code must name an existing file and, with #anchor, a heading of
# the Markdown file it names (GitHub's anchors: lower case, punctuation
# dropped, spaces as hyphens).  Links with a scheme (https:, mailto:) are
# not followed.
#
# Usage: tests/check_doc_links.sh ROOT
#   checks ROOT/*.md, ROOT/docs/*.md, ROOT/data/*.md and ROOT/tests/*/*.md
#   (the source tree; the installed share/doc/sba has the same layout).
# Exit: 0 all links hold, 1 a broken link (each printed).
set -eu
root=${1:?usage: check_doc_links.sh ROOT}
cd "$root"

# The anchors of one Markdown file, one per line.
anchors() {
  awk '/^```/ { code = !code; next }
       !code && /^#+[ \t]/ {
         t = tolower($0); sub(/^#+[ \t]+/, "", t); sub(/[ \t]+$/, "", t)
         gsub(/[^a-z0-9 _-]/, "", t); gsub(/ /, "-", t); print t }' "$1"
}

bad=0 nfiles=0 nlinks=0
for f in *.md docs/*.md data/*.md tests/*/*.md; do
  [ -f "$f" ] || continue
  nfiles=$((nfiles + 1))
  dir=$(dirname "$f")
  # "line target" for each link: code blocks and `code` spans left out.
  links=$(awk '/^```/ { code = !code; next }
    !code { s = $0; gsub(/`[^`]*`/, "", s)
      while (match(s, /\]\([^) \t]+\)/)) {
        print NR, substr(s, RSTART + 2, RLENGTH - 3); s = substr(s, RSTART + RLENGTH) } }' "$f")
  [ -n "$links" ] || continue
  while read -r line target; do
    nlinks=$((nlinks + 1))
    case "$target" in [a-zA-Z]*:*) continue ;; esac
    path=${target%%#*}
    frag=
    case "$target" in *'#'*) frag=${target#*#} ;; esac
    if [ -n "$path" ]; then dest="$dir/$path"; else dest="$f"; fi
    if [ ! -e "$dest" ]; then
      echo "$f:$line: $target: no file $dest"; bad=$((bad + 1)); continue
    fi
    case "$dest" in *.md) ;; *) continue ;; esac
    if [ -n "$frag" ] && ! anchors "$dest" | grep -qxF -- "$frag"; then
      echo "$f:$line: $target: no heading #$frag in $dest"; bad=$((bad + 1))
    fi
  done <<LINKS
$links
LINKS
done
echo "doc links: $nlinks links in $nfiles files, $bad broken"
[ "$bad" = 0 ]
