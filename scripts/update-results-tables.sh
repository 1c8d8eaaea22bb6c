#!/usr/bin/env bash
# Rewrites the tables at the end of docs/results.md, from its line "#### 5400 veh/h" on, with
# the tables scripts/paper_tables.py makes from a merged groups.csv (its "### " headings become
# "#### "). Everything above that line stays as it is; the file is replaced only when the new
# text is complete.
#
# usage: scripts/update-results-tables.sh [GROUPS.csv] [DOC.md]
#        defaults: results/paper-gap-entrance/groups.csv docs/results.md
set -euo pipefail
here=$(cd "$(dirname "$0")" && pwd)
groups=${1:-results/paper-gap-entrance/groups.csv}
doc=${2:-docs/results.md}
marker='#### 5400 veh/h'
[[ -f $groups ]] || { echo "update-results-tables: GROUPS.csv = $groups: no such file" >&2; exit 2; }
[[ -f $doc ]] || { echo "update-results-tables: DOC.md = $doc: no such file" >&2; exit 2; }
start=$(grep -n -x -F "$marker" "$doc" | head -1 | cut -d: -f1 || true)
if [[ -z $start ]]; then
  echo "update-results-tables: $doc has no line \"$marker\"; the tables start there" >&2
  exit 2
fi
tmp=$(mktemp "$doc.XXXXXX")
trap 'rm -f "$tmp"' EXIT
head -n $((start - 1)) "$doc" > "$tmp"
python3 "$here/paper_tables.py" "$groups" | sed 's/^### /#### /' >> "$tmp"
# no blank lines at the end
sed -i -e :a -e '/^\n*$/{$d;N;ba' -e '}' "$tmp"
chmod --reference="$doc" "$tmp"
mv "$tmp" "$doc"
trap - EXIT
