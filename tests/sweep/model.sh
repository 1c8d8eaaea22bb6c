# The network planners' model is pinned at plan time: its absolute path goes into their
# configurations and its sha256 into plan.json, and a shard whose model file changed since the
# plan fails before it runs, naming the file and both hashes, while the others go on.
source "$(dirname "$0")/lib.sh"
default=$("$HIGHWAY" --planner nn --print-config | jq -r .planner.model)
[ -f "$default" ] || fail "the binary's default model $default is not a file"
grid() {  # $1 file, $2 planners (JSON array), $3 extra keys (JSON object)
  jq -n --argjson p "$2" --argjson extra "$3" \
    '{description: "model test", planners: $p, flows: [2000], iterations: [10], seeds: [1, 2],
      duration_s: 10} + $extra' >"$1"
}

# No model in the grid: the binary's default, pinned.
grid g1.json '["nn", "mcts-nudging"]' '{}'
"$SWEEP" plan g1.json --out p1 --highway "$HIGHWAY" >/dev/null
[ "$(jq -c .model p1/plan.json)" = "{\"path\":\"$default\",\"sha256\":\"$(sha256sum "$default" | cut -d' ' -f1)\"}" ] ||
  fail "plan.json model: $(jq -c .model p1/plan.json)"
ok
[ "$(jq -r .planner.model p1/shards/nn_f2000_s1/config.json)" = "$default" ] ||
  fail "nn config: $(cat p1/shards/nn_f2000_s1/config.json)"
[ "$(jq -r '.planner | has("model")' p1/shards/mcts-nudging_f2000_i10_s1/config.json)" = false ] ||
  fail "a search planner got a model: $(cat p1/shards/mcts-nudging_f2000_i10_s1/config.json)"
ok
# A grid without network planners pins nothing.
grid g2.json '["mcts-nudging"]' '{}'
"$SWEEP" plan g2.json --out p2 --highway "$HIGHWAY" >/dev/null
[ "$(jq 'has("model")' p2/plan.json)" = false ] || fail "plan.json of a search-only grid: $(jq -c .model p2/plan.json)"
ok

# A grid's own model (a copy, here), relative to the grid file, in "config" too.
mkdir -p sub
cp "$default" sub/m.json
grid sub/g3.json '["nn"]' '{"config": {"planner": {"model": "m.json"}}}'
"$SWEEP" plan sub/g3.json --out p3 --highway "$HIGHWAY" >/dev/null
[ "$(jq -r .model.path p3/plan.json)" = "$PWD/sub/m.json" ] || fail "config model: $(jq -c .model p3/plan.json)"
[ "$(jq -r .planner.model p3/shards/nn_f2000_s2/config.json)" = "$PWD/sub/m.json" ] ||
  fail "config model in the shard: $(cat p3/shards/nn_f2000_s2/config.json)"
ok

# The model changes after the plan: its shards fail before they run, naming both hashes.
planned=$(sha256sum sub/m.json | cut -d' ' -f1)
jq -c . "$default" >sub/m.json # the same network, other bytes
now=$(sha256sum sub/m.json | cut -d' ' -f1)
[ "$now" != "$planned" ] || fail "the rewritten model has the same bytes"
rc=0
"$SWEEP" run p3 -j 2 >run3.out 2>&1 || rc=$?
[ "$rc" -eq 1 ] || fail "run with a changed model: exit $rc, expected 1 ($(cat run3.out))"
[ -z "$(find p3/shards -name summary.json)" ] || fail "a shard ran with the changed model"
[ "$(cat p3/shards/nn_f2000_s1/stderr.txt)" = "sweep: model $PWD/sub/m.json changed since the plan: sha256 $now, planned $planned: allowed the planned file; restore it, or plan into a new folder" ] ||
  fail "message: $(cat p3/shards/nn_f2000_s1/stderr.txt)"
[ "$(head -n 1 <<<"$("$SWEEP" status p3)")" = "2 shards: 0 done, 0 running, 2 failed, 0 pending" ] ||
  fail "status: $("$SWEEP" status p3)"
ok
rm sub/m.json
rc=0
"$SWEEP" run p3 >/dev/null 2>&1 || rc=$?
[ "$rc" -eq 1 ] && grep -q "^sweep: model $PWD/sub/m.json is gone (planned sha256 $planned): " p3/shards/nn_f2000_s2/stderr.txt ||
  fail "a missing model: exit $rc, $(cat p3/shards/nn_f2000_s2/stderr.txt)"
ok
# A search planner that gets the same planner.model through "config" does not use it: it runs.
grid sub/g5.json '["nn", "mcts-nudging"]' "{\"config\": {\"planner\": {\"model\": \"$PWD/sub/m5.json\"}}}"
cp "$default" sub/m5.json
"$SWEEP" plan sub/g5.json --out p5 --highway "$HIGHWAY" >/dev/null
jq -c . "$default" >sub/m5.json
"$SWEEP" run p5 -j 2 >/dev/null 2>&1 || true
[ "$(head -n 1 <<<"$("$SWEEP" status p5)")" = "4 shards: 2 done, 0 running, 2 failed, 0 pending" ] ||
  fail "status with a changed model and search planners: $("$SWEEP" status p5)"
[ -f p5/shards/mcts-nudging_f2000_i10_s1/summary.json ] && [ -f p5/shards/nn_f2000_s1/failed ] ||
  fail "the search planner's shards should run and the network's fail"
ok
# A vary over planner.model is refused: one sweep, one pinned model.
grid g6.json '["nn"]' '{"vary": {"planner.model": ["a.json", "b.json"]}}'
rc=0
"$SWEEP" plan g6.json --out p6 --highway "$HIGHWAY" >/dev/null 2>err6 || rc=$?
[ "$rc" -eq 2 ] && grep -q '^sweep: g6.json: vary: planner.model: not allowed: ' err6 ||
  fail "vary over planner.model: exit $rc, $(cat err6)"
[ ! -e p6/plan.json ] || fail "vary over planner.model wrote a plan"
ok
# The planned file back: the shards run.
cp "$default" sub/m.json
"$SWEEP" run p3 -j 2 >/dev/null 2>&1 || fail "run with the planned model failed: $("$SWEEP" status p3)"
[ "$("$SWEEP" run p3)" = "all 2 shards are done" ] || fail "not done after the model was restored"
ok
# A grid model that does not exist is refused at plan time.
grid g4.json '["nn"]' '{"model": "nowhere.json"}'
rc=0
"$SWEEP" plan g4.json --out p4 --highway "$HIGHWAY" >/dev/null 2>err4 || rc=$?
[ "$rc" -eq 2 ] && grep -q "^sweep: g4.json: model = $PWD/nowhere.json: no such file" err4 || fail "missing grid model: exit $rc, $(cat err4)"
ok
finish
