# sweep import DIR RESULTS.csv: a sweep resumes from its committed results.csv when its shard
# folders are gone. The imported shards count as done, merge gives back the same CSV, and
# rows that do not belong to the plan are refused before anything is written.
source "$(dirname "$0")/lib.sh"
cat >grid.json <<'G'
{
  "description": "import test",
  "planners": ["mcts-nudging", "nn"],
  "flows": [2000],
  "iterations": [10],
  "seeds": [1, 2],
  "duration_s": 20
}
G
"$SWEEP" plan grid.json --out a --highway "$HIGHWAY" >/dev/null
"$SWEEP" run a -j 2 >/dev/null 2>&1 || fail "run of a failed"
"$SWEEP" merge a --no-figures >/dev/null || fail "merge of a failed"
[ "$(wc -l <a/results.csv)" -eq 5 ] || fail "a/results.csv: $(cat a/results.csv)"
ok

# A new folder of the same grid, all of its rows imported: done, nothing runs, the same files.
"$SWEEP" plan grid.json --out b --highway "$HIGHWAY" >/dev/null
out=$("$SWEEP" import b a/results.csv) || fail "import into b failed: $out"
[ "$out" = "imported 4 shards from a/results.csv; 0 were done already and are kept" ] ||
  fail "import message: $out"
ok
[ "$(head -n 1 <<<"$("$SWEEP" status b)")" = "4 shards: 4 done, 0 running, 0 failed, 0 pending" ] ||
  fail "status after import: $("$SWEEP" status b)"
ok
[ "$("$SWEEP" run b)" = "all 4 shards are done" ] || fail "run after a full import ran something"
[ -z "$(find b/shards -name stderr.txt)" ] || fail "a shard of b ran"
ok
jq -e --arg f "$PWD/a/results.csv" '.imported_from == $f and .complete == true' \
  b/shards/nn_f2000_s1/summary.json >/dev/null || fail "imported summary: $(cat b/shards/nn_f2000_s1/summary.json)"
[ "$(jq '.safety.gap_samples' b/shards/nn_f2000_s1/summary.json)" = \
  "$(jq '.safety.gap_samples' a/shards/nn_f2000_s1/summary.json)" ] || fail "nested metric not restored"
ok
"$SWEEP" merge b --no-figures >/dev/null || fail "merge of b failed"
cmp a/results.csv b/results.csv || fail "results.csv after import differs: $(diff a/results.csv b/results.csv)"
cmp a/groups.csv b/groups.csv || fail "groups.csv after import differs"
ok

# Importing into a folder whose shards are done keeps them as they are.
before=$(cat a/shards/nn_f2000_s2/summary.json)
out=$("$SWEEP" import a b/results.csv) || fail "import into a failed"
[ "$out" = "imported 0 shards from b/results.csv; 4 were done already and are kept" ] ||
  fail "import into done shards: $out"
[ "$before" = "$(cat a/shards/nn_f2000_s2/summary.json)" ] || fail "a done shard was overwritten"
ok

# Part of the rows: the rest runs, the imported shard does not, and the merge equals a's in
# everything but the clock.
"$SWEEP" plan grid.json --out c --highway "$HIGHWAY" >/dev/null
head -n 2 a/results.csv >part.csv
first=$(sed -n '2s/,.*//p' part.csv)
"$SWEEP" import c part.csv >/dev/null || fail "partial import failed"
"$SWEEP" run c -j 2 >run_c.out 2>&1 || fail "run after a partial import failed: $(cat run_c.out)"
grep -q "running 3 of 4 shards, 2 at once" run_c.out || fail "run after a partial import: $(cat run_c.out)"
[ ! -e "c/shards/$first/stderr.txt" ] || fail "the imported shard $first ran again"
"$SWEEP" merge c --no-figures >/dev/null || fail "merge of c failed"
without_clock() {  # the CSV without the columns that depend on the clock
  awk -F, 'NR == 1 { for (i = 1; i <= NF; i++) skip[i] = ($i ~ /^(wall_time_s|realtime_factor|mean_decision_us|p99_decision_us)$/) }
           { line = ""; for (i = 1; i <= NF; i++) if (!skip[i]) line = line $i ","; print line }' "$1"
}
[ "$(without_clock a/results.csv)" = "$(without_clock c/results.csv)" ] ||
  fail "merge after a partial import: $(diff <(without_clock a/results.csv) <(without_clock c/results.csv))"
ok

# A CSV with CRLF line ends imports the same summaries.
sed 's/$/\r/' a/results.csv >crlf.csv
"$SWEEP" plan grid.json --out e --highway "$HIGHWAY" >/dev/null
"$SWEEP" import e crlf.csv >/dev/null || fail "import of a CRLF file failed"
"$SWEEP" merge e --no-figures >/dev/null || fail "merge of e failed"
cmp a/results.csv e/results.csv || fail "results.csv after a CRLF import differs: $(diff a/results.csv e/results.csv | cat -A | head)"
ok

# A boolean vary axis (false is a value, not a missing one) round-trips too.
cat >vary.json <<'G'
{
  "description": "import test, a boolean axis",
  "planners": ["mcts-nudging"],
  "flows": [2000],
  "iterations": [10],
  "vary": {"planner.normalize_q": [false, true]},
  "seeds": [1],
  "duration_s": 10
}
G
"$SWEEP" plan vary.json --out v1 --highway "$HIGHWAY" >/dev/null
"$SWEEP" run v1 -j 2 >/dev/null 2>&1 || fail "run of v1 failed"
"$SWEEP" merge v1 --no-figures >/dev/null || fail "merge of v1 failed"
"$SWEEP" plan vary.json --out v2 --highway "$HIGHWAY" >/dev/null
out=$("$SWEEP" import v2 v1/results.csv 2>&1) || fail "import of a boolean axis: $out"
"$SWEEP" merge v2 --no-figures >/dev/null || fail "merge of v2 failed"
cmp v1/results.csv v2/results.csv || fail "results.csv of a boolean axis differs after import"
ok

# Bad rows: exit 2, one line naming what is wrong, nothing written.
refused_into() {  # $1 grid, $2 csv, $3 the expected message (an extended regex); a fresh plan
  rm -rf d
  "$SWEEP" plan "$1" --out d --highway "$HIGHWAY" >/dev/null
  local rc=0
  "$SWEEP" import d "$2" >bad.out 2>bad.err || rc=$?
  [ "$rc" -eq 2 ] || fail "import of $2 into a plan of $1: exit $rc, expected 2 ($(cat bad.err))"
  grep -Eq "$3" bad.err || fail "import of $2 into a plan of $1: message $(cat bad.err), expected $3"
  [ -z "$(find d/shards -name 'summary.json*')" ] || fail "import of $2 into a plan of $1 wrote a summary"
}
refused() {  # $1 csv, $2 the expected message: into a plan of grid.json, in one line
  refused_into grid.json "$1" "$2"
  [ "$(wc -l <bad.err)" -eq 1 ] || fail "import of $1: more than one line: $(cat bad.err)"
}
sed 's/^nn_f2000_s2,/nn_f2000_s9,/' a/results.csv >unknown.csv
refused unknown.csv '^sweep: import: unknown.csv: line [0-9]+: shard nn_f2000_s9 is not in the plan'
ok
awk -F, -v OFS=, 'NR == 1 { for (i = 1; i <= NF; i++) if ($i == "duration_s") c = i }
                  NR == 3 { $c = 30 } { print }' a/results.csv >axis.csv
refused axis.csv '^sweep: import: axis.csv: line 3: shard [^ ]+ has duration_s = "30" in the CSV, 20 in the plan$'
ok
awk -F, -v OFS=, 'NR == 1 { for (i = 1; i <= NF; i++) if ($i == "collisions") c = i }
                  NR == 4 { $c = "many" } { print }' a/results.csv >word.csv
refused word.csv '^sweep: import: word.csv: line 4: a cell is not a number: many$'
ok
sed '3s/$/,1/' a/results.csv >cells.csv
refused cells.csv '^sweep: import: cells.csv: line 3 has [0-9]+ cells, the header [0-9]+$'
ok
sed '1s/^id,/shard,/' a/results.csv >header.csv
refused header.csv '^sweep: import: header.csv: the first column is "shard": allowed id'
ok
: >empty.csv
refused empty.csv '^sweep: import: empty.csv: the file is empty'
ok
refused missing.csv '^sweep: import: RESULTS.csv = missing.csv: no such file'
ok
# The same shard twice, the second row with other values.
{ cat a/results.csv; sed -n 3p a/results.csv | sed 's/,20,/,20,9,/; s/,9,[^,]*,/,9,/'; } >dup.csv
refused dup.csv "^sweep: import: dup.csv: shard $(sed -n '3s/,.*//p' a/results.csv) is on lines 3 and 6: allowed one row per shard$"
ok
# The same axes under another configuration (a grid "config" override the axes do not show):
# the fingerprints differ, refused. A CSV merged before config_sha256 existed has no such
# column: its rows are checked on the axes only.
jq '.config = {planner: {uct_c: 0.5}}' grid.json >other.json
refused_into other.json a/results.csv \
  '^sweep: import: a/results.csv: line 2: shard [^ ]+ ran with another configuration \(config_sha256 [0-9a-f]{12}\.\.\. in the CSV, [0-9a-f]{12}\.\.\. in the plan\): allowed the results.csv of the same grid, with the same model$'
ok
# What cannot change a result does not count: another thread count, 20.0 for 20.
jq '.threads = 2 | .duration_s = 20.0' grid.json >threads.json
rm -rf d
"$SWEEP" plan threads.json --out d --highway "$HIGHWAY" >/dev/null
[ "$(jq .simulation.threads d/shards/nn_f2000_s1/config.json)" = 2 ] || fail "threads.json: threads not 2"
out=$("$SWEEP" import d a/results.csv 2>&1) || fail "import into a plan with 2 threads: $out"
ok
c=$(head -n 1 a/results.csv | tr ',' '\n' | grep -nx config_sha256 | cut -d: -f1)
cut -d, -f"$c" --complement a/results.csv >old.csv
rm -rf d
"$SWEEP" plan other.json --out d --highway "$HIGHWAY" >/dev/null
out=$("$SWEEP" import d old.csv 2>&1) || fail "import of a CSV without config_sha256: $out"
[ "$out" = "imported 4 shards from old.csv; 0 were done already and are kept" ] || fail "import of old.csv: $out"
ok
# A changed model file under the same path: the fingerprint of the network planners' rows
# changes with it.
mkdir -p mdl
cp "$(jq -r .model.path a/plan.json)" mdl/m.json
jq --arg m "$PWD/mdl/m.json" '.config = {planner: {model: $m}}' grid.json >pinned.json
"$SWEEP" plan pinned.json --out p1 --highway "$HIGHWAY" >/dev/null
cp a/shards/nn_f2000_s1/summary.json p1/shards/nn_f2000_s1/summary.json  # one shard done
"$SWEEP" merge p1 --no-figures >/dev/null || fail "merge of p1 failed"
rm -rf p2  # the same grid and model file: accepted
"$SWEEP" plan pinned.json --out p2 --highway "$HIGHWAY" >/dev/null
out=$("$SWEEP" import p2 p1/results.csv 2>&1) || fail "import of p1 into a plan of the same model: $out"
ok
echo >>mdl/m.json  # the same network, another file: another sha256
refused_into pinned.json p1/results.csv \
  '^sweep: import: p1/results.csv: line 2: shard nn_f2000_s1 ran with another configuration'
ok

# A shard folder of the plan deleted by hand: refused before any summary is written.
rm -rf d
"$SWEEP" plan grid.json --out d --highway "$HIGHWAY" >/dev/null
rm -r d/shards/nn_f2000_s2
rc=0
"$SWEEP" import d a/results.csv >bad.out 2>bad.err || rc=$?
[ "$rc" -eq 2 ] && grep -q '^sweep: import: d/shards/nn_f2000_s2 is missing: ' bad.err ||
  fail "import with a shard folder missing: exit $rc, $(cat bad.err)"
[ -z "$(find d/shards -name 'summary.json*')" ] || fail "import with a shard folder missing wrote a summary"
ok

# The entrance rule. An old results.csv (of a plan made before demand.insertion existed, whose
# configurations lack the key and ran with gap) is simulated: a plan whose plan.json and
# configurations have the rule deleted, run and merged.
"$SWEEP" plan grid.json --out old --highway "$HIGHWAY" >/dev/null
jq 'del(.insertion)' old/plan.json >plan.tmp && mv plan.tmp old/plan.json
for f in old/shards/*/config.json; do jq 'del(.demand.insertion)' "$f" >c.tmp && mv c.tmp "$f"; done
"$SWEEP" run old -j 2 >/dev/null 2>&1 || fail "run of the legacy plan failed"
"$SWEEP" merge old --no-figures >/dev/null || fail "merge of the legacy plan failed"
[ "$(jq -r .config.demand.insertion old/shards/*/summary.json | sort -u)" = gap ] || fail "the legacy plan did not run with gap"
ok
# Into a new plan of the same grid (it pins safe): refused, the fingerprints differ.
refused_into grid.json old/results.csv \
  '^sweep: import: old/results.csv: line 2: shard [^ ]+ ran with another configuration \(config_sha256 '
ok
# Into a legacy plan made again (a re-planned old folder, or a new folder marked as planned
# before the rule by a plan.json without "insertion"): imported, and merged back byte for byte.
for how in replanned marked; do
  rm -rf lp
  if [ "$how" = replanned ]; then
    "$SWEEP" plan grid.json --out lp --highway "$HIGHWAY" >/dev/null
    jq 'del(.insertion)' lp/plan.json >plan.tmp && mv plan.tmp lp/plan.json
    for f in lp/shards/*/config.json; do jq 'del(.demand.insertion)' "$f" >c.tmp && mv c.tmp "$f"; done
  else
    mkdir lp && echo '{}' >lp/plan.json
  fi
  "$SWEEP" plan grid.json --out lp --highway "$HIGHWAY" >/dev/null
  jq -e '.insertion == "gap" and .insertion_legacy == true' lp/plan.json >/dev/null || fail "$how: lp/plan.json is not legacy"
  out=$("$SWEEP" import lp old/results.csv 2>&1) || fail "$how: import of an old CSV into a legacy plan: $out"
  [ "$out" = "imported 4 shards from old/results.csv; 0 were done already and are kept" ] || fail "$how: import said: $out"
  "$SWEEP" merge lp --no-figures >/dev/null || fail "$how: merge of lp failed"
  cmp old/results.csv lp/results.csv || fail "$how: results.csv after a legacy import differs"
done
ok
finish
