#!/bin/sh
# The section "Declarations" of docs/api.md is every struct of
# include/sba.h, sba_ext.h and sba_covariance.h, copied verbatim between the markers
# <!-- BEGIN DECLARATIONS ... --> and <!-- END DECLARATIONS -->.  This
# script copies them there again (run it after changing a struct of a
# header); with --check it changes nothing and fails if they differ (ctest
# api_declarations).
#
# Usage: sh tests/api_declarations.sh [--check] [SRCDIR]
# Exit: 0 up to date (or refreshed), 1 out of date (--check) or no markers.
set -eu
check=0
if [ "${1:-}" = --check ]; then check=1; shift; fi
src=${1:-$(cd "$(dirname "$0")/.." && pwd)}
doc="$src/docs/api.md"

# The declarations, one C block per header, in the headers' order.
gen() {
  for h in sba.h sba_ext.h sba_covariance.h; do
    printf 'From `include/%s`:\n\n```c\n' "$h"
    awk '/^struct sba_[a-z_]+ [{]/ { on = 1; if (n++) print "" }
         on { print }
         on && /^[}];/ { on = 0 }' "$src/include/$h"
    printf '```\n\n'
  done
}

grep -q '^<!-- BEGIN DECLARATIONS' "$doc" && grep -q '^<!-- END DECLARATIONS' "$doc" || {
  echo "api_declarations: no BEGIN/END DECLARATIONS markers in $doc" >&2; exit 1; }
tmp=$(mktemp "${TMPDIR:-/tmp}/api-md.XXXXXX")
decl=$(mktemp "${TMPDIR:-/tmp}/api-decl.XXXXXX")
trap 'rm -f "$tmp" "$decl"' EXIT
gen >"$decl"
awk -v decl="$decl" '
  /^<!-- BEGIN DECLARATIONS/ { print; print ""; while ((getline l < decl) > 0) print l; skip = 1; next }
  /^<!-- END DECLARATIONS/ { skip = 0 }
  !skip { print }' "$doc" >"$tmp"
if cmp -s "$tmp" "$doc"; then
  echo "api_declarations: docs/api.md has the headers' declarations"
  exit 0
fi
if [ "$check" = 1 ]; then
  diff -u "$doc" "$tmp" >&2 || true
  echo "api_declarations: docs/api.md's declarations differ from include/*.h:" \
       "run sh tests/api_declarations.sh" >&2
  exit 1
fi
cat "$tmp" >"$doc"
echo "api_declarations: docs/api.md refreshed"
