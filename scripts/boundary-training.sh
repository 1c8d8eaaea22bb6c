#!/usr/bin/env bash
# Issue 33, item 3: does a network that sees the road's boundaries, trained on a mixture of
# scenarios, drive roads of changing width better than the shipped one, trained on the straight
# road alone? And is it the inputs or the data?
#
# Three models, compared on the same scenes:
#   shipped:  models/default.json, the paper's 62 inputs, self-play on the straight road only;
#   mix-62:   the paper's 62 inputs, trained on the mixture below;
#   mix-68:   the boundary inputs (68, model format version 3), trained on the same mixture.
# Both mixture models learn from the same decisions: MCTS (nudging) self-play at 1000 iterations
# (make-model.sh generation 0, --features boundaries) on the open road, the narrowing and the
# on-ramp (scripts/grids/scenes/{narrowing,on-ramp}.json), 5400 / 9400 / 12000 veh/h, --seeds
# seeds, 300 s. mix-62 trains on those records with the 6 boundary columns cut off (the first 62
# are the paper's features, byte for byte).
# The study: NN alone and NN-MCTS (100 iterations, the defaults) with each model on the open
# road, the two training scenes and two hold-out narrowings (holdout-narrowing-right: the right
# side closes, earlier; holdout-narrowing-both: both sides close), 5400 and 9400 veh/h, seeds
# 1-3, 300 s. The tables: scripts/boundary_tables.py.
# Every step resumes: make-model.sh keeps a done generation and done shards, the sweeps done
# shards, and a model already trained is not trained again.
#
# usage: scripts/boundary-training.sh [--out DIR] [--jobs J] [--seeds N] [--results DIR]
#   DIR (default build/boundary-training) holds the runs; --results DIR copies mix-68 (the model
#   and its calibration), mix-62's calibration, the merged CSVs and the tables there
#   (results/boundaries in the repository).
# Environment: LFMCTS_BIN (the highway and nn_train binaries; default build/release/apps).
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
out=$root/build/boundary-training
jobs=$(nproc)
seeds=3
results=""
die2() {
  echo "boundary-training.sh: $*" >&2
  exit 2
}
while [ $# -gt 0 ]; do
  [ $# -ge 2 ] || die2 "$1 needs a value"
  case "$1" in
    --out) out=$2; shift 2 ;;
    --jobs) [[ "$2" =~ ^[1-9][0-9]*$ ]] || die2 "--jobs = $2: allowed an integer >= 1"
            jobs=$2; shift 2 ;;
    --seeds) [[ "$2" =~ ^[1-9][0-9]*$ ]] || die2 "--seeds = $2: allowed an integer >= 1"
             seeds=$2; shift 2 ;;
    --results) results=$2; shift 2 ;;
    *) die2 "unknown argument '$1' (allowed: --out DIR, --jobs J, --seeds N, --results DIR)" ;;
  esac
done
mkdir -p "$out"
out=$(cd "$out" && pwd)
bin=${LFMCTS_BIN:-$root/build/release/apps}
scenes=$root/scripts/grids/scenes
export LFMCTS_SKIP_BUILD=1 LFMCTS_BIN=$bin

echo "== self-play on the mixture, and mix-68 =="
"$root/scripts/make-model.sh" --generations 0 --epochs 10 --seeds "$seeds" --jobs "$jobs" \
  --features boundaries --out "$out/mix" --scene "$scenes/narrowing.json" \
  --scene "$scenes/on-ramp.json"
mix68=$out/mix/gen-0/model.json

echo "== mix-62: the same records without the boundary columns =="
cut62=$out/mix-62/data
mix62=$out/mix-62/model.json
if [ ! -f "$mix62" ]; then
  mkdir -p "$cut62"
  files=()
  while IFS= read -r f; do
    id=$(basename "$(dirname "$f")")
    /usr/bin/python3 "$root/scripts/dataset_columns.py" "$f" "$cut62/$id.csv" --features 62
    files+=(--data "$cut62/$id.csv")
  done < <(find "$out/mix/gen-0/selfplay/shards" -name dataset.csv | sort)
  # The same seed and options as make-model.sh's generation 0.
  "$bin/nn_train" "${files[@]}" --out "$mix62" --seed 1 --epochs 10 \
    --calibration "$out/mix-62/model.calibration.json" --quiet
  rm -rf "$cut62"
fi

echo "== the study =="
study() {  # study NAME MODEL
  local name=$1 model=$2
  jq -n --arg model "$model" --arg name "$name" --arg scenes "$scenes" '
    {description: ("issue 33 boundary inputs: NN alone and NN-MCTS with " + $name),
     planners: ["nn-mcts", "nn"], flows: [5400, 9400], iterations: [100], seeds: [1, 2, 3],
     duration_s: 300, model: $model,
     scenes: {open: {}, narrowing: ($scenes + "/narrowing.json"),
              "on-ramp": ($scenes + "/on-ramp.json"),
              "holdout-narrowing-right": ($scenes + "/holdout-narrowing-right.json"),
              "holdout-narrowing-both": ($scenes + "/holdout-narrowing-both.json")}}' \
    >"$out/study-$name.grid.json"
  "$root/scripts/sweep" plan "$out/study-$name.grid.json" --out "$out/study-$name" \
    --highway "$bin/highway" >/dev/null
  "$root/scripts/sweep" run "$out/study-$name" -j "$jobs" >/dev/null
  "$root/scripts/sweep" merge "$out/study-$name" --no-figures >/dev/null
}
study shipped "$root/models/default.json"
study mix-62 "$mix62"
study mix-68 "$mix68"

table=$out/tables.md
/usr/bin/python3 "$root/scripts/boundary_tables.py" \
  "shipped=$out/study-shipped/results.csv" "mix-62=$out/study-mix-62/results.csv" \
  "mix-68=$out/study-mix-68/results.csv" >"$table"
cat "$table"
if [ -n "$results" ]; then
  mkdir -p "$results"
  cp "$mix68" "$results/mix-68.json"
  cp "$out/mix/gen-0/model.calibration.json" "$results/mix-68.calibration.json"
  # mix-62 is its calibration only: the model is mix-68's records without 6 columns, 4 MB more.
  cp "$out/mix-62/model.calibration.json" "$results/mix-62.calibration.json"
  for m in shipped mix-62 mix-68; do cp "$out/study-$m/results.csv" "$results/study-$m.csv"; done
  cp "$table" "$results/tables.md"
  echo "copied to $results"
fi
