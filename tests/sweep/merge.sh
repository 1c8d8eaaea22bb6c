# sweep merge on hand-made summaries: every numeric field (nested ones too, new ones included)
# in results.csv; mean and sample sd over the seeds as computed by hand; nulls left out.
source "$(dirname "$0")/lib.sh"
cat >grid.json <<'G'
{
  "description": "merge test",
  "planners": ["mcts-nudging", "nn"],
  "flows": [9400],
  "iterations": [100, 200],
  "seeds": [1, 2, 3],
  "duration_s": 600
}
G
"$SWEEP" plan grid.json --out m --highway "$HIGHWAY" >/dev/null
# summary SHARD COLLISIONS SPEED DELAY GAP_COLLISIONS MIN_TTC: a summary.json as the binary writes
# it, with a "safety" object and an array the merge has never seen (in the plan folder $into,
# default m).
summary() {
  jq -n --argjson c "$2" --argjson v "$3" --argjson d "$4" --argjson g "$5" --argjson t "$6" \
    '{collisions: $c, mean_speed_mps: $v, mean_delay_s: $d,
      safety: {gap_collisions: $g, min_ttc_s: $t, gap_percentiles_m: [1.5, $v]},
      planner: "x", version: "0.1.0", config: {simulation: {seed: 99, duration_s: 600}}}' \
    >"${into:-m}/shards/$1/summary.json"
}
summary mcts-nudging_f9400_i100_s1 1 29.0 0.5 4 1.25
summary mcts-nudging_f9400_i100_s2 2 29.5 null 6 null
summary mcts-nudging_f9400_i100_s3 4 31.0 1.5 11 0.75
summary mcts-nudging_f9400_i200_s1 0 30.0 0.25 0 2.0
summary nn_f9400_s1 10 28.0 2.0 20 0.5
summary nn_f9400_s2 14 28.5 2.5 30 0.25
# (mcts-nudging_f9400_i200_s2, _s3 and nn_f9400_s3 are not done.)
out=$("$SWEEP" merge m --no-figures)
[ "$out" = "merged 6 shards: m/results.csv, m/groups.csv, m/results.md" ] || fail "merge said: $out"
ok
# results.csv: the axes, the configuration's fingerprint, then every number or null of the
# summary outside "config".
[ "$(head -n 1 m/results.csv)" = "id,planner,flow_veh_per_h,iterations,seed,duration_s,config_sha256,collisions,mean_speed_mps,mean_delay_s,safety.gap_collisions,safety.min_ttc_s,safety.gap_percentiles_m.0,safety.gap_percentiles_m.1" ] ||
  fail "results.csv header: $(head -n 1 m/results.csv)"
# The fingerprint: sha256 of config.json without simulation.threads and output, with sorted
# keys, compact, no newline; the pinned model path replaced by "sha256:" and the plan's hash of
# the model file.
fp_s2=$(jq -S -c 'del(.simulation.threads, .output)' m/shards/mcts-nudging_f9400_i100_s2/config.json |
  tr -d '\n' | sha256sum | cut -c1-64)
model_sha=$(sha256sum "$(jq -r .model.path m/plan.json)" | cut -c1-64)
fp_nn=$(jq -S -c --arg m "$model_sha" 'del(.simulation.threads, .output) | .planner.model = "sha256:" + $m' \
  m/shards/nn_f9400_s1/config.json | tr -d '\n' | sha256sum | cut -c1-64)
# (The configuration is not trivially small: the seed, the duration and the threads are in it.)
jq -e '.simulation.threads and .simulation.seed' m/shards/nn_f9400_s1/config.json >/dev/null ||
  fail "config.json: $(cat m/shards/nn_f9400_s1/config.json)"
grep -qx "mcts-nudging_f9400_i100_s2,mcts-nudging,9400,100,2,600,$fp_s2,2,29.5,,6,,1.5,29.5" m/results.csv || fail "row s2: $(sed -n 3p m/results.csv)"
grep -qx "nn_f9400_s1,nn,9400,,1,600,$fp_nn,10,28,2,20,0.5,1.5,28" m/results.csv || fail "row nn: $(grep '^nn_f9400_s1' m/results.csv)"
# Every shard has its own configuration (the seed differs at least), so its own fingerprint.
[ "$(tail -n +2 m/results.csv | cut -d, -f7 | sort -u | wc -l)" -eq 6 ] || fail "fingerprints not distinct"
[ "$(wc -l <m/results.csv)" -eq 7 ] || fail "results.csv: $(wc -l <m/results.csv) lines, expected 7"
ok
# groups.csv by hand. collisions 1, 2, 4: mean 7/3 = 2.3333, sd sqrt(((4/3)^2 + (1/3)^2 + (5/3)^2) / 2)
# = sqrt(7/3) = 1.5275. speed 29, 29.5, 31: mean 29.8333, sd sqrt((0.8333^2 + 0.3333^2 + 1.1667^2)/2)
# = sqrt(1.0833) = 1.0408. delay 0.5, 1.5 (one null): mean 1, sd 0.7071, n 2. nn collisions
# 10, 14: mean 12, sd 2.8284. One seed: sd 0.
col() {  # col GROUPROW COLUMN-NAME: a value of groups.csv
  awk -F, -v r="$1" -v c="$2" 'NR == 1 { for (i = 1; i <= NF; i++) if ($i == c) k = i } NR == r + 1 { print $k }' m/groups.csv
}
near() {  # near VALUE EXPECTED WHAT
  awk -v a="$1" -v b="$2" 'BEGIN { exit !(a - b < 1e-9 && b - a < 1e-9) }' || fail "$3 = $1, expected $2"
}
[ "$(head -n 1 m/groups.csv | cut -d, -f1-5)" = "planner,flow_veh_per_h,iterations,duration_s,seeds" ] || fail "groups.csv header: $(head -n 1 m/groups.csv)"
near "$(col 1 seeds)" 3 "seeds of i100"
near "$(col 1 collisions.mean)" 2.3333333333333335 "collisions mean"
near "$(col 1 collisions.sd)" 1.5275252316519468 "collisions sd"
near "$(col 1 mean_speed_mps.mean)" 29.833333333333332 "speed mean"
near "$(col 1 mean_speed_mps.sd)" 1.0408329997330663 "speed sd"
near "$(col 1 mean_delay_s.mean)" 1 "delay mean"
near "$(col 1 mean_delay_s.sd)" 0.7071067811865476 "delay sd"
near "$(col 1 mean_delay_s.n)" 2 "delay n"
near "$(col 1 safety.gap_collisions.mean)" 7 "gap collisions mean"
near "$(col 1 safety.gap_collisions.sd)" 3.605551275463989 "gap collisions sd"
near "$(col 2 seeds)" 1 "seeds of i200"
near "$(col 2 collisions.sd)" 0 "sd of one seed"
near "$(col 3 collisions.mean)" 12 "nn collisions mean"
near "$(col 3 collisions.sd)" 2.8284271247461903 "nn collisions sd"
[ "$(col 3 iterations)" = "" ] || fail "nn has an iteration count in groups.csv"
ok
# results.md: the same, rounded; nulls show as n=k.
grep -qF "| mcts-nudging | 9400 | 100 | 600 | 3 | 2.3 +- 1.5 | 7.0 +- 3.6 | 29.83 +- 1.04 | 1.000 +- 0.707 (n=2) |" m/results.md ||
  fail "results.md headline row: $(grep '| 100 |' m/results.md | head -1)"
grep -qF "| nn | 9400 | - | 600 | 2 | 12.0 +- 2.8 | 25.0 +- 7.1 | 28.25 +- 0.35 | 2.250 +- 0.354 |" m/results.md ||
  fail "results.md nn row: $(grep '| nn |' m/results.md | head -1)"
grep -q "6 of 9 shards done" m/results.md || fail "results.md does not say how many shards are done"
grep -q "safety.gap_percentiles_m.1" m/results.md || fail "results.md lacks a new field"
# Summaries without the entrance split: the headline is the one of before.
grep -qx "| planner | veh/h | iterations | duration (s) | seeds | collisions | safety.gap_collisions | mean_speed_mps | mean_delay_s |" m/results.md ||
  fail "results.md headline header: $(grep -m 1 '^| planner' m/results.md)"
ok
# The entrance split: the zones' gap collisions, conflicts at birth and the served share come
# through as columns, and the headline appends them; shards whose summaries lack them (an older
# binary's, imported) are empty cells and n/a.
"$SWEEP" plan grid.json --out z --highway "$HIGHWAY" >/dev/null
zsummary() {  # zsummary SHARD ENTRANCE ROAD CONFLICTS SERVED: summary 1 29.0 0.5 4 1.25 plus the split
  into=z summary "$1" 1 29.0 0.5 4 1.25
  jq --argjson e "$2" --argjson r "$3" --argjson c "$4" --argjson s "$5" \
    '.served_share = $s | .vehicles_balance = true
     | .safety += {conflicts_at_birth: $c, zones: {entrance: {gap_collisions: $e}, road: {gap_collisions: $r}}}' \
    "z/shards/$1/summary.json" >z.tmp
  mv z.tmp "z/shards/$1/summary.json"
}
zsummary mcts-nudging_f9400_i100_s1 3 1 2 0.5
zsummary mcts-nudging_f9400_i100_s2 5 1 4 0.75
into=z summary mcts-nudging_f9400_i100_s3 1 29.0 0.5 4 1.25  # an older binary's summary
into=z summary mcts-nudging_f9400_i200_s1 1 29.0 0.5 4 1.25
zsummary nn_f9400_s1 0 2 0 1
"$SWEEP" merge z --no-figures >/dev/null || fail "merge of z failed"
[ "$(head -n 1 z/results.csv | cut -d, -f8-)" = "collisions,mean_speed_mps,mean_delay_s,safety.gap_collisions,safety.min_ttc_s,safety.gap_percentiles_m.0,safety.gap_percentiles_m.1,safety.conflicts_at_birth,safety.zones.entrance.gap_collisions,safety.zones.road.gap_collisions,served_share" ] ||
  fail "z/results.csv header: $(head -n 1 z/results.csv)"
grep -q "^mcts-nudging_f9400_i100_s2,.*,4,5,1,0.75$" z/results.csv || fail "z row s2: $(grep '^mcts-nudging_f9400_i100_s2' z/results.csv)"
grep -q "^mcts-nudging_f9400_i100_s3,.*,29,,,,$" z/results.csv || fail "z row s3 (older summary): $(grep '^mcts-nudging_f9400_i100_s3' z/results.csv)"
grep -q "vehicles_balance" z/results.csv && fail "a boolean became a column"
ok
grep -qx "| planner | veh/h | iterations | duration (s) | seeds | collisions | safety.gap_collisions | mean_speed_mps | mean_delay_s | safety.zones.entrance.gap_collisions | safety.zones.road.gap_collisions | safety.conflicts_at_birth | served_share |" z/results.md ||
  fail "z/results.md headline header: $(grep -m 1 '^| planner' z/results.md)"
grep -qxF "| mcts-nudging | 9400 | 100 | 600 | 3 | 1.0 +- 0.0 | 4.0 +- 0.0 | 29.0 +- 0.0 | 0.500 +- 0.000 | 4.0 +- 1.4 (n=2) | 1.0 +- 0.0 (n=2) | 3.0 +- 1.4 (n=2) | 0.625 +- 0.177 (n=2) |" z/results.md ||
  fail "z/results.md i100 row: $(grep -m 1 '| 100 |' z/results.md)"
grep -qxF "| mcts-nudging | 9400 | 200 | 600 | 1 | 1.0 +- 0.0 | 4.0 +- 0.0 | 29.0 +- 0.0 | 0.500 +- 0.000 | n/a | n/a | n/a | n/a |" z/results.md ||
  fail "z/results.md i200 row (older summary): $(grep -m 1 '| 200 |' z/results.md)"
ok
# scripts/paper_tables.py: the entrance's tables after the paper's four, "-" where a group has
# no value; a groups.csv without the columns gets none of them.
python3 "$TESTS/../../scripts/paper_tables.py" z/groups.csv --paper "$TESTS/../../docs/paper-values.csv" >z/tables.md ||
  fail "paper_tables.py on z/groups.csv failed"
tables=$(sed -n '/^### 9400 veh\/h$/,/^### 12000 veh\/h$/p' z/tables.md)  # the flow of the grid
for t in "gap collisions in the entrance zone, ours:" "gap collisions on the rest of the road, ours:" \
  "conflicts at birth (inserted into a gap or TTC conflict), ours:" "served share (entered / arrivals), ours:"; do
  grep -qxF "$t" <<<"$tables" || fail "paper_tables.py: no table \"$t\""
done
grep -qxF "| 100 | - | 4.0 ± 1.4 (n=2) | - |" <<<"$tables" || fail "paper_tables.py entrance row 100: $(grep -m 1 -A 4 'entrance zone, ours' <<<"$tables")"
[ "$(grep -A 12 -F "gap collisions in the entrance zone, ours:" <<<"$tables" | grep -c '^| 200 | - | - | - |$')" -eq 1 ] ||
  fail "paper_tables.py entrance row 200 (older summary): $(grep -A 12 -F 'entrance zone, ours' <<<"$tables")"
grep -qxF "nn (no search): 0.0 ± 0.0 (n=1)" <<<"$tables" || fail "paper_tables.py nn line: $(grep 'nn (no search)' <<<"$tables")"
[ "$(grep -A 12 -F "served share (entered / arrivals), ours:" <<<"$tables" | grep -c '^| 100 | - | 0.625 ± 0.177 (n=2) | - |$')" -eq 1 ] ||
  fail "paper_tables.py served share: $(grep -A 12 -F 'served share' <<<"$tables")"
old_tables=$(python3 "$TESTS/../../scripts/paper_tables.py" m/groups.csv --paper "$TESTS/../../docs/paper-values.csv") ||
  fail "paper_tables.py on m/groups.csv failed"
grep -q "mean delay (s), ours (paper):" <<<"$old_tables" || fail "paper_tables.py on m/groups.csv: no paper tables"
grep -q ", ours:$" <<<"$old_tables" && fail "paper_tables.py on a groups.csv without the split printed its tables"
ok
# The figures: one per metric and flow, from groups.csv and the paper's values.
"$SWEEP" merge m >figures.out 2>&1 || fail "merge with figures failed: $(cat figures.out)"
for f in collisions_f9400 safety.gap_collisions_f9400 mean_speed_mps_f9400 mean_delay_s_f9400; do
  [ -s "m/figures/$f.png" ] || fail "no figure m/figures/$f.png: $(cat figures.out)"
  [ "$(head -c 4 "m/figures/$f.png" | od -An -c | tr -d ' ')" = "211PNG" ] || fail "$f.png is not a PNG"
done
ok
# No shard done: an error, not empty files.
"$SWEEP" plan grid.json --out empty --highway "$HIGHWAY" >/dev/null
rc=0; "$SWEEP" merge empty --no-figures 2>e.err || rc=$?
[ "$rc" -eq 1 ] && grep -q "no shard of empty is done yet" e.err || fail "merge of nothing: exit $rc, $(cat e.err)"
[ ! -e empty/results.csv ] || fail "merge of nothing wrote results.csv"
ok
finish
