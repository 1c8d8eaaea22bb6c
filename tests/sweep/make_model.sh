# scripts/make-model.sh: generation 0 and one expert-iteration generation at toy sizes, then the
# pipeline resumes after generation 1 is deleted mid-way (its model, its verdict and one
# self-play shard gone): generation 0 is not redone, generation 1's finished shards are kept.
source "$(dirname "$0")/lib.sh"
BIN=$(dirname "$HIGHWAY")
MAKE=$TESTS/../../scripts/make-model.sh
args=(--generations 1 --duration 6 --seeds 1 --epochs 1 --selfplay-iterations 10
  --bench-iterations 10 --bench-duration 4 --jobs 2 --out mm)
LFMCTS_SKIP_BUILD=1 LFMCTS_BIN=$BIN bash "$MAKE" "${args[@]}" >first.out 2>&1 || fail "first run: $(tail -5 first.out)"
for g in 0 1; do
  [ -f mm/gen-$g/gen.json ] || fail "no mm/gen-$g/gen.json"
  [ -f mm/gen-$g/model.json ] || fail "no mm/gen-$g/model.json"
done
ok
# Generation 0 is MCTS (nudging) self-play, 1 NN-MCTS guided by model 0, gated on the benchmark.
[ "$(jq -r '.planner' "$(find mm/gen-0/selfplay/shards -name summary.json | head -n 1)")" = mcts-nudging ] || fail "gen 0 is not mcts-nudging"
[ "$(jq -r '.planner' "$(find mm/gen-1/selfplay/shards -name summary.json | head -n 1)")" = nn-mcts ] || fail "gen 1 is not nn-mcts"
[ "$(jq -r '.config.planner.model' "$(find mm/gen-1/selfplay/shards -name summary.json | head -n 1)")" = "$PWD/mm/gen-0/model.json" ] || fail "gen 1 not guided by model 0"
[ "$(jq -r '.version' mm/gen-0/model.json)" = 2 ] || fail "model 0 has no value head"
[ "$(jq -r '.bench | type' mm/gen-1/gen.json)" = object ] || fail "gen 1 has no gate benchmark"
[ "$(jq -r '.kept | type' mm/gen-1/gen.json)" = boolean ] || fail "gen 1 has no verdict"
grep -q '^| 1 |' mm/generations.md || fail "generations.md has no row for generation 1"
ok
# Delete generation 1 mid-way: verdict, model and one self-play shard's results.
stamp0=$(find mm/gen-0/model.json -printf '%T@')
shard=$(dirname "$(find mm/gen-1/selfplay/shards -name summary.json | sort | head -n 1)")
kept_shard=$(find mm/gen-1/selfplay/shards -name summary.json | sort | tail -n 1)
kept_stamp=$(find "$kept_shard" -printf '%T@')
rm -f mm/gen-1/gen.json mm/gen-1/model.json "$shard/summary.json" "$shard/dataset.csv"
LFMCTS_SKIP_BUILD=1 LFMCTS_BIN=$BIN bash "$MAKE" "${args[@]}" >second.out 2>&1 || fail "resumed run: $(tail -5 second.out)"
grep -q "generation 0: done" second.out || fail "generation 0 was not skipped: $(cat second.out)"
[ "$(find mm/gen-0/model.json -printf '%T@')" = "$stamp0" ] || fail "model 0 was redone"
[ "$(find "$kept_shard" -printf '%T@')" = "$kept_stamp" ] || fail "a finished shard of generation 1 was redone"
[ -f "$shard/dataset.csv" ] && [ -f mm/gen-1/model.json ] && [ -f mm/gen-1/gen.json ] || fail "generation 1 not completed"
ok
# A third run has nothing to do.
LFMCTS_SKIP_BUILD=1 LFMCTS_BIN=$BIN bash "$MAKE" "${args[@]}" >third.out 2>&1 || fail "third run failed"
grep -q "generation 1: done" third.out || fail "third run redid generation 1"
ok
# Scenes in the self-play mixture and in the gate: every flow and seed runs on the open road
# and in the scene, and the gate sums both.
cat >stopped.json <<'S'
{"description": "a stopped car", "vehicles": [{"id": 1, "x_m": 60, "y_m": 5.1, "vx_mps": 0, "controller": "constant"}]}
S
LFMCTS_SKIP_BUILD=1 LFMCTS_BIN=$BIN bash "$MAKE" --generations 1 --duration 6 --seeds 1 --epochs 1 \
  --selfplay-iterations 10 --bench-iterations 10 --bench-duration 4 --jobs 2 --out sc \
  --scene stopped.json --gate-scene stopped.json >scenes.out 2>&1 || fail "scenes run: $(tail -5 scenes.out)"
for g in 0 1; do
  [ "$(find sc/gen-$g/selfplay/shards -name dataset.csv | wc -l)" -eq 6 ] || fail "gen $g: not 3 flows x 2 scenes of self-play"
  [ -d sc/gen-$g/selfplay/shards/$([ $g = 0 ] && echo mcts-nudging || echo nn-mcts)_stopped_f5400_i$([ $g = 0 ] && echo 1000 || echo 10)_s1 ] ||
    fail "gen $g: no stopped-car shard: $(ls sc/gen-$g/selfplay/shards)"
done
[ "$(jq -c '.vehicles[0].x_m' sc/gen-1/selfplay/shards/nn-mcts_stopped_f9400_i10_s1/config.json)" = 60 ] ||
  fail "the scene is not in the self-play configuration"
[ "$(ls sc/gen-1/bench-new/shards | grep -c _stopped_)" -eq 6 ] && [ "$(ls sc/gen-1/bench-new/shards | grep -c _open_)" -eq 6 ] ||
  fail "the gate does not cover the open road and the scene: $(ls sc/gen-1/bench-new/shards)"
ok
# The boundary inputs: self-play records 68 features, and the model is version 3 and says so.
LFMCTS_SKIP_BUILD=1 LFMCTS_BIN=$BIN bash "$MAKE" --duration 6 --seeds 1 --epochs 1 --jobs 2 \
  --out bd --features boundaries >features.out 2>&1 || fail "--features run: $(tail -5 features.out)"
head -n 1 "$(find bd/gen-0/selfplay/shards -name dataset.csv | head -n 1)" | grep -q '^# lfmcts-dataset v2 features=68 actions=15$' ||
  fail "self-play did not record the 68 inputs"
[ "$(jq -r '.version' bd/gen-0/model.json)" = 3 ] && [ "$(jq -r '.input_features' bd/gen-0/model.json)" = boundaries ] &&
  [ "$(jq -r '.layer_sizes[0]' bd/gen-0/model.json)" = 68 ] || fail "model 0 of --features boundaries is not a version 3 boundaries model"
ok
# Bad arguments: exit 2 naming the option.
set +e
out=$(LFMCTS_SKIP_BUILD=1 bash "$MAKE" --features lanes 2>&1); rc=$?
set -e
[ "$rc" = 2 ] && grep -q -- "--features = lanes: allowed paper, boundaries" <<<"$out" || fail "bad --features: $rc $out"
ok
set +e
out=$(LFMCTS_SKIP_BUILD=1 bash "$MAKE" --generations x 2>&1); rc=$?
set -e
[ "$rc" = 2 ] && grep -q -- "--generations = x: allowed an integer >= 0" <<<"$out" || fail "bad --generations: $rc $out"
ok
set +e
out=$(LFMCTS_SKIP_BUILD=1 bash "$MAKE" --scene nothere.json 2>&1); rc=$?
set -e
[ "$rc" = 2 ] && grep -q -- "--scene = nothere.json: no such file" <<<"$out" || fail "bad --scene: $rc $out"
ok
finish
