#!/usr/bin/env bash
# Makes the network model with the project's own pipeline (paper appendix A), and improves it by
# expert iteration (AlphaGo Zero / ExIt; beyond the paper).
#
# Generation 0 (the paper's pipeline):
#   1. self-play: MCTS (nudging) at 1000 iterations with the default search configuration, at
#      5400, 9400 and 12000 veh/h, --seeds seeds of --duration s each, through scripts/sweep
#      (every shard writes its decisions as dataset.csv, nn dataset v2: features, chosen action,
#      visit distribution, root Q and value);
#   2. training: nn_train (62 -> 512 -> 256 -> 128 -> 15, soft targets, value head, Adam,
#      dropout 0.3, batch 64, --epochs, lr 1e-3 decaying);
#   3. calibration of the validation split (JSON next to the model).
# Generation g >= 1 (--generations G runs 1 .. G):
#   1. self-play with NN-MCTS guided by the last kept model, at --selfplay-iterations;
#   2. training of model g on that data (same options);
#   3. gating: model g and the last kept model both drive NN-MCTS on a fixed benchmark
#      (--bench-iterations, 9400 and 12000 veh/h, seeds 101-103, --bench-duration s, default
#      300); g is kept only if it
#      has no more gap collisions and overlaps and a mean speed no more than 0.1 m/s lower.
# Scenes (issue 30): --scene FILE (repeatable) adds a highway configuration overlay (a scene of
# scripts/grids/scenes/, say: a stopped car, a slow truck) to the self-play mixture, beside the
# open road: every flow and seed then runs on the open road and in each scene. --gate-scene FILE
# does the same for the gating benchmark, whose sums then cover the open road and every gate
# scene. A scene's name in the shard ids is its file name without .json.
# Inputs (issue 33): --features boundaries records the 68 inputs of lanefree::FeatureSet::boundaries
# (the paper's 62 and the distances to the road's boundaries ahead, docs/nn.md) in self-play,
# so the models are model format version 3 and see a road whose width changes; the default,
# paper, is the 62.
# Every generation lives in OUT/gen-<g>/ and is done when its gen.json exists; a rerun skips done
# generations and resumes the sweeps of an interrupted one (done shards are kept), so the
# pipeline resumes after an interruption. OUT/generations.md is the per-generation table.
#
# usage: scripts/make-model.sh [--generations G] [--duration S] [--seeds N] [--epochs E]
#                              [--selfplay-iterations N] [--bench-iterations N]
#                              [--bench-duration S] [--leaf-evaluation E] [--out DIR]
#                              [--jobs J] [--scene FILE]... [--gate-scene FILE]...
#                              [--features paper|boundaries] [--install]
# Defaults: G 0, 300 s, 7 seeds (about 1 M decisions per generation), 20 epochs, 200 and 100
# iterations, leaf evaluation "rollout" (NN-MCTS of generations >= 1 and of the gate: rollout,
# network or mixed, planner.leaf_evaluation), OUT build/selfplay, J the cores. --install copies the last kept model to
# models/default.json (and its calibration to models/default.calibration.json).
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
caller=$PWD
generations=0
duration=300
seeds=7
epochs=20
selfplay_iterations=200
bench_iterations=100
bench_duration=300
leaf_evaluation=rollout
features=paper
out=$root/build/selfplay
jobs=$(nproc)
install=0
scenes='{}'       # self-play scenes: name -> absolute file (the sweep's "scenes" grid key)
gate_scenes='{}'  # gating benchmark scenes
die2() {
  echo "make-model.sh: $*" >&2
  exit 2
}
int_arg() {  # $1 option, $2 value, $3 minimum
  [[ "$2" =~ ^[0-9]+$ ]] && [ "$2" -ge "$3" ] || die2 "$1 = $2: allowed an integer >= $3"
}
while [ $# -gt 0 ]; do
  [ $# -ge 2 ] || [ "$1" = --install ] || die2 "$1 needs a value"
  case "$1" in
    --generations) int_arg "$1" "$2" 0; generations=$2; shift 2 ;;
    --duration) int_arg "$1" "$2" 1; duration=$2; shift 2 ;;
    --seeds) int_arg "$1" "$2" 1; seeds=$2; shift 2 ;;
    --epochs) int_arg "$1" "$2" 1; epochs=$2; shift 2 ;;
    --selfplay-iterations) int_arg "$1" "$2" 1; selfplay_iterations=$2; shift 2 ;;
    --bench-iterations) int_arg "$1" "$2" 1; bench_iterations=$2; shift 2 ;;
    --bench-duration) int_arg "$1" "$2" 1; bench_duration=$2; shift 2 ;;
    --leaf-evaluation)
      case "$2" in rollout | network | mixed) leaf_evaluation=$2 ;; *) die2 "--leaf-evaluation = $2: allowed rollout, network, mixed" ;; esac
      shift 2 ;;
    --features)
      case "$2" in paper | boundaries) features=$2 ;; *) die2 "--features = $2: allowed paper, boundaries" ;; esac
      shift 2 ;;
    --out) out=$2; [[ "$out" = /* ]] || out=$caller/$out; shift 2 ;;
    --jobs) int_arg "$1" "$2" 1; jobs=$2; shift 2 ;;
    --scene | --gate-scene)
      f=$2; [[ "$f" = /* ]] || f=$caller/$f
      [ -f "$f" ] || die2 "$1 = $2: no such file; allowed a highway configuration file (scripts/grids/scenes/*.json)"
      jq -e 'type == "object"' "$f" >/dev/null 2>&1 || die2 "$1 = $2: not a JSON object; allowed a highway configuration file"
      name=$(basename "$f" .json)
      [[ "$name" =~ ^[A-Za-z0-9.+-]+$ ]] && [ "$name" != open ] ||
        die2 "$1 = $2: the file name $name.json: allowed names of letters, digits and . + - other than open.json"
      if [ "$1" = --scene ]; then
        scenes=$(jq -c --arg n "$name" --arg f "$f" '. + {($n): $f}' <<<"$scenes")
      else
        gate_scenes=$(jq -c --arg n "$name" --arg f "$f" '. + {($n): $f}' <<<"$gate_scenes")
      fi
      shift 2 ;;
    --install) install=1; shift ;;
    *) die2 "unknown argument '$1' (allowed: --generations G, --duration S, --seeds N, --epochs E, --selfplay-iterations N, --bench-iterations N, --bench-duration S, --leaf-evaluation E, --out DIR, --jobs J, --scene FILE, --gate-scene FILE, --features F, --install)" ;;
  esac
done

cd "$root"
if [ -z "${LFMCTS_SKIP_BUILD:-}" ]; then
  scripts/install-deps.sh
  cmake -S . -B build/release -G Ninja -DCMAKE_BUILD_TYPE=Release >/dev/null
  cmake --build build/release -j "$(nproc)" --target highway nn_train
fi
bin=${LFMCTS_BIN:-$root/build/release/apps}
mkdir -p "$out"
out=$(cd "$out" && pwd)
seed_list=$(seq -s, 1 "$seeds")

# selfplay G PLANNER ITERATIONS MODEL: the sweep of generation G's self-play, resumable.
selfplay() {
  local g=$1 planner=$2 iterations=$3 model=$4 dir=$out/gen-$1
  mkdir -p "$dir"
  jq -n --arg planner "$planner" --argjson it "$iterations" --argjson seeds "[$seed_list]" \
    --argjson duration "$duration" --arg model "$model" --arg leaf "$leaf_evaluation" \
    --argjson scenes "$scenes" --arg features "$features" '
    {description: "self-play of make-model.sh", planners: [$planner],
     flows: [5400, 9400, 12000], iterations: [$it], seeds: $seeds, duration_s: $duration,
     config: ({output: {dataset: true, features: $features}} +
              (if $model == "" then {} else {planner: {leaf_evaluation: $leaf}} end))} +
    (if $model == "" then {} else {model: $model} end) +
    (if $scenes == {} then {} else {scenes: ({open: {}} + $scenes)} end)' \
    >"$dir/selfplay.grid.json"
  scripts/sweep plan "$dir/selfplay.grid.json" --out "$dir/selfplay" --highway "$bin/highway" >/dev/null
  scripts/sweep run "$dir/selfplay" -j "$jobs" >/dev/null
}

# train G: model G from generation G's self-play.
train() {
  local g=$1 dir=$out/gen-$1 files=()
  while IFS= read -r f; do files+=(--data "$f"); done < <(find "$dir/selfplay/shards" -name dataset.csv | sort)
  [ ${#files[@]} -gt 0 ] || { echo "make-model.sh: no self-play data in $dir" >&2; exit 1; }
  "$bin/nn_train" "${files[@]}" --out "$dir/model.json" --seed "$((g + 1))" --epochs "$epochs" \
    --calibration "$dir/model.calibration.json" --quiet
}

# bench G MODEL NAME: NN-MCTS with MODEL on the fixed benchmark; prints its summary as JSON.
bench() {
  local g=$1 model=$2 name=$3 dir=$out/gen-$1/bench-$3
  jq -n --argjson it "$bench_iterations" --arg model "$model" --argjson d "$bench_duration" \
    --arg leaf "$leaf_evaluation" --argjson scenes "$gate_scenes" '
    {description: "gating benchmark of make-model.sh", planners: ["nn-mcts"],
     flows: [9400, 12000], iterations: [$it], seeds: [101, 102, 103], duration_s: $d,
     model: $model, config: {planner: {leaf_evaluation: $leaf}}} +
    (if $scenes == {} then {} else {scenes: ({open: {}} + $scenes)} end)' >"$dir.grid.json"
  scripts/sweep plan "$dir.grid.json" --out "$dir" --highway "$bin/highway" >/dev/null
  scripts/sweep run "$dir" -j "$jobs" >/dev/null
  find "$dir/shards" -name summary.json -print0 | xargs -0 jq -s '{
    overlaps: (map(.collisions) | add),
    gap_collisions: (map(.safety.gap_collisions) | add),
    mean_speed_mps: (map(.mean_speed_mps) | add / length),
    decision_us: (map(.mean_decision_us) | add / length)}'
}

kept_model=""
for g in $(seq 0 "$generations"); do
  dir=$out/gen-$g
  if [ -f "$dir/gen.json" ]; then
    [ "$(jq -r .kept "$dir/gen.json")" = true ] && kept_model=$dir/model.json
    echo "generation $g: done ($(jq -r 'if .kept then "kept" else "rejected" end' "$dir/gen.json"))"
    continue
  fi
  echo "== generation $g: self-play =="
  if [ "$g" -eq 0 ]; then
    selfplay 0 mcts-nudging 1000 ""
  else
    selfplay "$g" nn-mcts "$selfplay_iterations" "$kept_model"
  fi
  records=$(find "$dir/selfplay/shards" -name dataset.csv -exec sh -c 'tail -n +4 "$1" | wc -l' _ {} \; | awk '{s += $1} END {print s}')
  echo "== generation $g: training on $records decisions =="
  [ -f "$dir/model.json" ] || train "$g"
  accuracy=$(jq .accuracy "$dir/model.calibration.json")
  ece=$(jq .expected_calibration_error "$dir/model.calibration.json")
  kl=$(jq .metadata.final_validation_kl "$dir/model.json")
  mse=$(jq .metadata.final_validation_value_mse "$dir/model.json")
  kept=true
  new='null'
  old='null'
  if [ "$g" -ge 1 ]; then
    echo "== generation $g: gating against the last kept model =="
    new=$(bench "$g" "$dir/model.json" new)
    old=$(bench "$g" "$kept_model" old)
    kept=$(jq -n --argjson a "$new" --argjson b "$old" \
      '$a.gap_collisions <= $b.gap_collisions and $a.overlaps <= $b.overlaps and
       $a.mean_speed_mps >= $b.mean_speed_mps - 0.1')
  fi
  jq -n --argjson g "$g" --argjson records "$records" --argjson acc "$accuracy" \
    --argjson ece "$ece" --argjson kl "$kl" --argjson mse "$mse" --argjson kept "$kept" \
    --argjson new "$new" --argjson old "$old" \
    '{generation: $g, records: $records, validation_accuracy: $acc, ece: $ece,
      validation_kl: $kl, validation_value_mse: $mse, kept: $kept, bench: $new,
      bench_previous: $old}' >"$dir/gen.json.tmp"
  mv "$dir/gen.json.tmp" "$dir/gen.json"
  [ "$kept" = true ] && kept_model=$dir/model.json
  echo "generation $g: $([ "$kept" = true ] && echo kept || echo rejected)"
done

# The per-generation table.
{
  echo "| generation | self-play decisions | val. accuracy | ECE | val. KL | val. value MSE | gate: gap collisions (new / previous) | overlaps | mean speed (m/s) | kept |"
  echo "|---|---|---|---|---|---|---|---|---|---|"
  for f in "$out"/gen-*/gen.json; do
    jq -r '"| \(.generation) | \(.records) | \(.validation_accuracy * 1000 | round / 1000) | \(.ece * 10000 | round / 10000) | \(.validation_kl * 1000 | round / 1000) | \(.validation_value_mse * 1000 | round / 1000) | " +
      (if .bench then "\(.bench.gap_collisions) / \(.bench_previous.gap_collisions) | \(.bench.overlaps) / \(.bench_previous.overlaps) | \(.bench.mean_speed_mps * 100 | round / 100) / \(.bench_previous.mean_speed_mps * 100 | round / 100)" else "- | - | -" end) +
      " | \(.kept) |"' "$f"
  done
} >"$out/generations.md"
cat "$out/generations.md"
[ -n "$kept_model" ] || { echo "make-model.sh: no model kept" >&2; exit 1; }
echo "last kept model: $kept_model"
if [ "$install" = 1 ]; then
  cp "$kept_model" models/default.json
  cp "${kept_model%.json}.calibration.json" models/default.calibration.json
  echo "installed as models/default.json"
fi
