# sweep plan: deterministic, stable ids, shard count = the grid's product, re-plan keeps shards;
# the entrance rule (demand.insertion) is pinned, and a legacy plan keeps, and runs, "gap".
source "$(dirname "$0")/lib.sh"
cat >grid.json <<'G'
{
  "description": "plan test",
  "planners": ["mcts", "mcts-nudging", "nn-mcts", "nn"],
  "flows": [5400, 9400],
  "iterations": [30, 100, 1000],
  "seeds": [1, 2, 3],
  "duration_s": 120,
  "vary": {"planner.uct_c": [0.5, 1]},
  "config": {"demand": {"arrival": "poisson"}}
}
G
"$SWEEP" plan grid.json --out p1 --highway "$HIGHWAY" >/dev/null
"$SWEEP" plan grid.json --out p2 --highway "$HIGHWAY" >/dev/null
diff -r p1 p2 >/dev/null || fail "two plans of one grid differ: $(diff -r p1 p2 | head -3)"
ok
# 3 searching planners x 2 flows x 3 budgets x 2 uct_c x 3 seeds, and nn (search-free) once
# per flow, uct_c and seed.
n=$(ls p1/shards | wc -l)
[ "$n" -eq $((3 * 2 * 3 * 2 * 3 + 1 * 2 * 2 * 3)) ] || fail "shard folders: $n, expected 120"
[ "$(jq '.shards | length' p1/plan.json)" -eq 120 ] || fail "plan.json does not list 120 shards"
ok
[ "$(jq -r '.shards | map(.id) | unique | length' p1/plan.json)" -eq 120 ] || fail "ids not unique"
ok
# Readable ids, and the configuration each one stands for.
c=p1/shards/mcts-nudging_f9400_i100_uct_c0.5_s3/config.json
[ -f "$c" ] || fail "no shard mcts-nudging_f9400_i100_uct_c0.5_s3: $(ls p1/shards | head -3)"
[ "$(jq -c '[.planner.kind, .demand.flow_veh_per_h, .planner.iterations, .planner.uct_c, .simulation.seed, .simulation.duration_s, .demand.arrival, .output.trajectories]' "$c")" = \
  '["mcts-nudging",9400,100,0.5,3,120,"poisson",false]' ] || fail "config of the shard: $(jq -c . "$c")"
ok
[ -f p1/shards/nn_f5400_uct_c1_s2/config.json ] || fail "no search-free shard nn_f5400_uct_c1_s2"
ok
# The ids do not depend on where or when the grid is planned.
mkdir -p elsewhere && cp grid.json elsewhere/g.json
(cd elsewhere && "$SWEEP" plan g.json --out ../p3 --highway "$HIGHWAY" >/dev/null)
diff <(jq -r '.shards[].id' p1/plan.json) <(jq -r '.shards[].id' p3/plan.json) >/dev/null || fail "ids changed with the folder"
ok
# Planning again keeps unchanged shards (and their files).
touch p1/shards/mcts_f5400_i30_uct_c0.5_s1/summary.json
out=$("$SWEEP" plan grid.json --out p1 --highway "$HIGHWAY")
[ "$out" = "planned 120 shards in p1 (120 unchanged from an earlier plan)" ] || fail "re-plan said: $out"
[ -f p1/shards/mcts_f5400_i30_uct_c0.5_s1/summary.json ] || fail "re-plan removed a result"
ok
# A changed configuration over a shard with results is refused; one with more seeds extends.
jq '.config.demand.arrival = "equally_spaced"' grid.json >changed.json
if "$SWEEP" plan changed.json --out p1 --highway "$HIGHWAY" 2>err.txt; then fail "re-plan over results with another config passed"; fi
grep -q "shard mcts_f5400_i30_uct_c0.5_s1 in p1 has results from a different configuration" err.txt || fail "message: $(cat err.txt)"
ok
jq '.seeds += [4]' grid.json >more.json
out=$("$SWEEP" plan more.json --out p1 --highway "$HIGHWAY")
[ "$out" = "planned 160 shards in p1 (120 unchanged from an earlier plan)" ] || fail "extended plan said: $out"
ok
# A time-budget grid.
cat >budget.json <<'G'
{"planners": ["mcts-nudging"], "flows": [9400], "time_budgets_s": [0.001, 0.01], "seeds": [7], "duration_s": 60}
G
"$SWEEP" plan budget.json --out p4 --highway "$HIGHWAY" >/dev/null
[ "$(jq -c '[.planner.time_budget_s, .planner.iterations]' p4/shards/mcts-nudging_f9400_t0.001_s7/config.json)" = "[0.001,0]" ] ||
  fail "time budget shard: $(ls p4/shards)"
ok

# The entrance rule is pinned: a new plan writes the binary's default ("safe") into every
# configuration and into plan.json.
[ "$("$HIGHWAY" --print-config | jq -r .demand.insertion)" = safe ] || fail "the binary's default rule is not safe"
bad=$(jq -r 'select(.demand.insertion != "safe") | input_filename' p1/shards/*/config.json | head -n 3)
[ -z "$bad" ] || fail "configs without demand.insertion = safe: $bad"
jq -e '.insertion == "safe" and has("insertion_legacy") == false' p1/plan.json >/dev/null ||
  fail "plan.json insertion: $(jq -c '{insertion, insertion_legacy}' p1/plan.json)"
ok
# A grid that names the default gets the same bytes (the key goes last in "demand" either way).
jq '.seeds += [4] | .config.demand.insertion = "safe"' grid.json >safe.json
out=$("$SWEEP" plan safe.json --out p1 --highway "$HIGHWAY")
[ "$out" = "planned 160 shards in p1 (160 unchanged from an earlier plan)" ] || fail "re-plan naming safe said: $out"
ok
# A grid's own rule is pinned instead.
jq '.config.demand.insertion = "gap"' budget.json >gap.json
"$SWEEP" plan gap.json --out g --highway "$HIGHWAY" >/dev/null
[ "$(jq -r .demand.insertion g/shards/*/config.json | sort -u)" = gap ] || fail "gap grid configs: $(jq -c .demand g/shards/*/config.json)"
jq -e '.insertion == "gap" and has("insertion_legacy") == false' g/plan.json >/dev/null ||
  fail "gap grid plan.json: $(jq -c '{insertion, insertion_legacy}' g/plan.json)"
ok
# A vary axis over the rule: each shard its own, plan.json lists them.
jq '.vary = {"demand.insertion": ["gap", "safe"]}' budget.json >vary.json
"$SWEEP" plan vary.json --out v --highway "$HIGHWAY" >/dev/null
[ "$(jq -r .demand.insertion v/shards/mcts-nudging_f9400_t0.01_insertiongap_s7/config.json)" = gap ] &&
  [ "$(jq -r .demand.insertion v/shards/mcts-nudging_f9400_t0.01_insertionsafe_s7/config.json)" = safe ] ||
  fail "vary over demand.insertion: $(jq -c .demand v/shards/*/config.json)"
[ "$(jq -c .insertion v/plan.json)" = '["gap","safe"]' ] || fail "vary plan.json insertion: $(jq -c .insertion v/plan.json)"
ok

# Planning again into a pinned plan keeps its rule, not the binary's default of the day: a plan
# made when the default was gap (simulated) gets gap in its new shards too.
cat >tiny.json <<'G'
{"planners": ["mcts-nudging", "nn"], "flows": [3000], "iterations": [5], "seeds": [1, 2], "duration_s": 3}
G
"$SWEEP" plan tiny.json --out k --highway "$HIGHWAY" >/dev/null
jq '.insertion = "gap"' k/plan.json >plan.tmp && mv plan.tmp k/plan.json
for c in k/shards/*/config.json; do jq '.demand.insertion = "gap"' "$c" >c.tmp && mv c.tmp "$c"; done
jq '.seeds += [3]' tiny.json >tiny3.json
out=$("$SWEEP" plan tiny3.json --out k --highway "$HIGHWAY")
[ "$out" = "planned 6 shards in k (4 unchanged from an earlier plan)" ] || fail "re-plan of a gap plan said: $out"
[ "$(jq -r .demand.insertion k/shards/*/config.json | sort -u)" = gap ] && [ "$(jq -r .insertion k/plan.json)" = gap ] ||
  fail "re-plan of a gap plan: $(jq -c .demand.insertion k/shards/*/config.json | tr '\n' ' ')"
ok

# A legacy plan (planned before the rule existed: plan.json without "insertion", configurations
# without demand.insertion) is simulated from a new plan. Planning again into it keeps every
# configuration byte for byte and records the earlier rule, gap, as legacy.
"$SWEEP" plan tiny.json --out l --highway "$HIGHWAY" >/dev/null
jq 'del(.insertion)' l/plan.json >plan.tmp && mv plan.tmp l/plan.json
for c in l/shards/*/config.json; do jq 'del(.demand.insertion)' "$c" >c.tmp && mv c.tmp "$c"; done
(cd l/shards && md5sum -- */config.json) >legacy.md5
out=$("$SWEEP" plan tiny.json --out l --highway "$HIGHWAY")
[ "$out" = "planned 4 shards in l (4 unchanged from an earlier plan)" ] || fail "legacy re-plan said: $out"
(cd l/shards && md5sum --quiet -c ../../legacy.md5) || fail "legacy re-plan changed a configuration"
jq -e '.insertion == "gap" and .insertion_legacy == true' l/plan.json >/dev/null ||
  fail "legacy plan.json: $(jq -c '{insertion, insertion_legacy}' l/plan.json)"
ok
# ... and the next plan into it still treats it as legacy; new shards (another seed) get no key.
out=$("$SWEEP" plan tiny3.json --out l --highway "$HIGHWAY")
[ "$out" = "planned 6 shards in l (4 unchanged from an earlier plan)" ] || fail "second legacy re-plan said: $out"
(cd l/shards && md5sum --quiet -c ../../legacy.md5) || fail "second legacy re-plan changed a configuration"
jq -e '.demand | has("insertion") | not' l/shards/nn_f3000_s3/config.json >/dev/null ||
  fail "a new shard of a legacy plan names the rule: $(jq -c .demand l/shards/nn_f3000_s3/config.json)"
jq -e '.insertion == "gap" and .insertion_legacy == true' l/plan.json >/dev/null ||
  fail "legacy plan.json after the second re-plan: $(jq -c '{insertion, insertion_legacy}' l/plan.json)"
ok
# Its shards run with gap, not with the binary's default; so does a shard resumed after an
# interrupted run (its summary incomplete); a new plan's run with safe.
"$SWEEP" run l -j 2 >l.out 2>&1 || fail "run of the legacy plan: $(cat l.out)"
[ "$(jq -r .config.demand.insertion l/shards/*/summary.json | sort -u)" = gap ] ||
  fail "legacy shards ran with: $(jq -r .config.demand.insertion l/shards/*/summary.json | sort | uniq -c)"
ok
jq '.complete = false' l/shards/mcts-nudging_f3000_i5_s2/summary.json >s.tmp && mv s.tmp l/shards/mcts-nudging_f3000_i5_s2/summary.json
out=$("$SWEEP" run l 2>&1) || fail "resume of the legacy plan: $out"
grep -q "running 1 of 6 shards" <<<"$out" || fail "resume of the legacy plan ran: $out"
jq -e '.complete == true and .config.demand.insertion == "gap"' l/shards/mcts-nudging_f3000_i5_s2/summary.json >/dev/null ||
  fail "resumed legacy shard: $(jq -c '{complete, r: .config.demand.insertion}' l/shards/mcts-nudging_f3000_i5_s2/summary.json)"
ok
"$SWEEP" plan tiny.json --out n --highway "$HIGHWAY" >/dev/null
"$SWEEP" run n --only 'nn_*' >n.out 2>&1 || fail "run of a new plan: $(cat n.out)"
[ "$(jq -r .config.demand.insertion n/shards/nn_*/summary.json | sort -u)" = safe ] || fail "a new plan's shards did not run with safe"
ok
# A grid that names the rule over a legacy plan with results: the configurations would change,
# refused as any other change; over a legacy plan without results: pinned, no longer legacy.
jq '.config.demand.insertion = "safe"' tiny3.json >tinysafe.json
rc=0
"$SWEEP" plan tinysafe.json --out l --highway "$HIGHWAY" >/dev/null 2>err.txt || rc=$?
[ "$rc" -eq 2 ] && grep -q "in l has results from a different configuration" err.txt ||
  fail "a rule over a legacy plan with results: exit $rc, $(cat err.txt)"
jq 'del(.seeds[2]) | .config.demand.insertion = "gap"' tiny3.json >tinygap.json
mkdir -p e && echo '{}' >e/plan.json  # a legacy folder with no shards
"$SWEEP" plan tinygap.json --out e --highway "$HIGHWAY" >/dev/null
[ "$(jq -r .demand.insertion e/shards/*/config.json | sort -u)" = gap ] &&
  jq -e '.insertion == "gap" and has("insertion_legacy") == false' e/plan.json >/dev/null ||
  fail "a rule over an empty legacy folder: $(jq -c '{insertion, insertion_legacy}' e/plan.json)"
ok
mkdir -p bad && echo 'not json' >bad/plan.json
rc=0
"$SWEEP" plan tiny.json --out bad --highway "$HIGHWAY" >/dev/null 2>err.txt || rc=$?
[ "$rc" -eq 2 ] && grep -q "bad/plan.json is not valid JSON" err.txt || fail "plan over a bad plan.json: exit $rc, $(cat err.txt)"
ok
# Scenes: an axis of configuration overlays, inline or from a file (relative to the grid), in
# the ids after the planner; the file's content, not its path, is in the shards, and the axes win
# over what a scene sets itself (its flow and duration here).
mkdir -p scenes
cat >scenes/stopped.json <<'S'
{"description": "a stopped car", "demand": {"flow_veh_per_h": 1},
 "simulation": {"duration_s": 5},
 "vehicles": [{"id": 1, "x_m": 250, "y_m": 5.1, "vx_mps": 0, "controller": "constant"}]}
S
cat >scenes.json <<'G'
{"planners": ["mcts-nudging", "nn"], "flows": [5400], "iterations": [30], "seeds": [1, 2],
 "duration_s": 60,
 "scenes": {"stopped": "scenes/stopped.json",
            "slow": {"vehicles": [{"id": 7, "x_m": 100, "y_m": 3, "vx_mps": 5,
                                   "controller": "constant"}]}},
 "config": {"demand": {"arrival": "poisson"}}}
G
"$SWEEP" plan scenes.json --out sc --highway "$HIGHWAY" >/dev/null
[ "$(jq -r '.shards[].id' sc/plan.json | tr '\n' ' ')" = \
  "mcts-nudging_stopped_f5400_i30_s1 mcts-nudging_stopped_f5400_i30_s2 mcts-nudging_slow_f5400_i30_s1 mcts-nudging_slow_f5400_i30_s2 nn_stopped_f5400_s1 nn_stopped_f5400_s2 nn_slow_f5400_s1 nn_slow_f5400_s2 " ] ||
  fail "scene ids: $(jq -r '.shards[].id' sc/plan.json | tr '\n' ' ')"
ok
c=sc/shards/mcts-nudging_stopped_f5400_i30_s2/config.json
[ "$(jq -c '[.vehicles[0].x_m, .vehicles[0].vx_mps, .demand.flow_veh_per_h, .simulation.duration_s, .demand.arrival, has("description")]' "$c")" = \
  '[250,0,5400,60,"poisson",false]' ] || fail "the stopped scene's shard: $(jq -c . "$c")"
[ "$(jq -c '.vehicles[0].id' sc/shards/nn_slow_f5400_s1/config.json)" = 7 ] &&
  jq -e '.shards[0].axes.scene == "stopped"' sc/plan.json >/dev/null || fail "the slow scene's shard or the scene axis"
ok
finish
