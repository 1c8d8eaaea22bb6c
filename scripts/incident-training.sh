#!/usr/bin/env bash
# Issue 30, item 5: does a network trained on incident scenes generalise to incident scenes it
# was not trained on? Two ways to make such a network, each gated against the shipped model
# (models/default.json, generation 0) on the hold-out scenes:
#   A. expert iteration: generation 1 of scripts/make-model.sh, NN-MCTS self-play guided by the
#      shipped model at 200 iterations, on the open road and six incident scenes;
#   B. the paper's pipeline on the same mixture: MCTS (nudging) self-play at 1000 iterations
#      (a generation 0), gated by hand with make-model.sh's gating grid.
# Training scenes: stopped-mid, stopped-left, slow5, truck, hard-brake, cut-across (one seed,
# three flows: 21 self-play runs of 300 s, about 1 M decisions, as many as generation 0 had).
# Gate: NN-MCTS at 100 iterations, 9400 and 12000 veh/h, seeds 101-103, 300 s, on the open road
# and the hold-out scenes (holdout-stopped, holdout-two-stopped, holdout-slow).
# Every step resumes: make-model.sh keeps done generations and shards, the sweep done shards.
#
# usage: scripts/incident-training.sh [--out DIR] [--jobs J] [--results DIR]
#   DIR (default build/incident-training) holds the runs; --results DIR copies the merged CSVs
#   and tables there (results/robust/incident-training in the repository).
# Environment: LFMCTS_BIN (the highway and nn_train binaries; default build/release/apps).
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
out=$root/build/incident-training
jobs=$(nproc)
results=""
while [ $# -gt 0 ]; do
  [ $# -ge 2 ] || { echo "incident-training.sh: $1 needs a value" >&2; exit 2; }
  case "$1" in
    --out) out=$2; shift 2 ;;
    --jobs) [[ "$2" =~ ^[1-9][0-9]*$ ]] || { echo "incident-training.sh: --jobs = $2: allowed an integer >= 1" >&2; exit 2; }
            jobs=$2; shift 2 ;;
    --results) results=$2; shift 2 ;;
    *) echo "incident-training.sh: unknown argument '$1' (allowed: --out DIR, --jobs J, --results DIR)" >&2; exit 2 ;;
  esac
done
mkdir -p "$out"
out=$(cd "$out" && pwd)
bin=${LFMCTS_BIN:-$root/build/release/apps}
scenes=$root/scripts/grids/scenes
train=()
for s in stopped-mid stopped-left slow5 truck hard-brake cut-across; do train+=(--scene "$scenes/$s.json"); done
gate=()
for s in holdout-stopped holdout-two-stopped holdout-slow; do gate+=(--gate-scene "$scenes/$s.json"); done

# Generation 0 of A is the shipped model, copied in as make-model.sh's kept generation 0.
g0=$out/expert/gen-0
if [ ! -f "$g0/gen.json" ]; then
  mkdir -p "$g0"
  cp "$root/models/default.json" "$g0/model.json"
  cp "$root/models/default.calibration.json" "$g0/model.calibration.json"
  jq -n --slurpfile m "$root/models/default.json" --slurpfile c "$root/models/default.calibration.json" \
    '{generation: 0, records: $m[0].metadata.records, validation_accuracy: $c[0].accuracy,
      ece: $c[0].expected_calibration_error, validation_kl: $m[0].metadata.final_validation_kl,
      validation_value_mse: $m[0].metadata.final_validation_value_mse, kept: true, bench: null,
      bench_previous: null, note: "models/default.json, copied in"}' >"$g0/gen.json"
fi
export LFMCTS_SKIP_BUILD=1 LFMCTS_BIN=$bin
echo "== A: expert iteration (generation 1 on incident scenes) =="
"$root/scripts/make-model.sh" --generations 1 --epochs 10 --seeds 1 --jobs "$jobs" \
  --out "$out/expert" "${train[@]}" "${gate[@]}"
echo "== B: MCTS (nudging) self-play on incident scenes (a generation 0) =="
"$root/scripts/make-model.sh" --generations 0 --epochs 10 --seeds 1 --jobs "$jobs" \
  --out "$out/nudging" "${train[@]}"
# B's gate: make-model.sh's gating grid of A with B's model.
jq --arg m "$out/nudging/gen-0/model.json" '.model = $m | .description = "gating benchmark: B"' \
  "$out/expert/gen-1/bench-new.grid.json" >"$out/nudging/bench.grid.json"
"$root/scripts/sweep" plan "$out/nudging/bench.grid.json" --out "$out/nudging/bench" \
  --highway "$bin/highway" >/dev/null
"$root/scripts/sweep" run "$out/nudging/bench" -j "$jobs" >/dev/null
for d in "$out/expert/gen-1/bench-old" "$out/expert/gen-1/bench-new" "$out/nudging/bench"; do
  "$root/scripts/sweep" merge "$d" --no-figures >/dev/null
done
table=$out/gate.md
python3 "$root/scripts/incident_tables.py" \
  "shipped model (generation 0)=$out/expert/gen-1/bench-old/results.csv" \
  "A: expert iteration on incidents=$out/expert/gen-1/bench-new/results.csv" \
  "B: MCTS (nudging) labels on incidents=$out/nudging/bench/results.csv" >"$table"
cat "$table"
if [ -n "$results" ]; then
  mkdir -p "$results"
  cp "$out/expert/gen-1/bench-old/results.csv" "$results/gate-shipped.csv"
  cp "$out/expert/gen-1/bench-new/results.csv" "$results/gate-expert.csv"
  cp "$out/nudging/bench/results.csv" "$results/gate-nudging.csv"
  cp "$out/expert/generations.md" "$results/expert-generations.md"
  cp "$out/nudging/generations.md" "$results/nudging-generations.md"
  cp "$table" "$results/gate.md"
fi
