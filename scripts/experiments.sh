#!/usr/bin/env bash
# Runs the paper's comparison grid with the highway binary and tabulates it: every planner x
# flow x iteration count x seed, one run each, then mean +- standard deviation over the seeds of
# collisions, mean speed and mean delay (scripts/tabulate.py).
#
# usage: scripts/experiments.sh [--planners "mcts mcts-nudging nn-mcts nn"]
#          [--flows "5400 9400 12000"] [--iterations "30 50 100 200 500 750 1000"]
#          [--seeds 5] [--duration 3600] [--threads N] [--out DIR]
# The paper's grid is the default (3600 s, 5 seeds: hours of CPU); pass smaller values to try.
# Each run's files go to DIR/<planner>/<flow>/<iterations>/seed<k>/; the table to
# DIR/results.md and DIR/results.csv. Runs already done (summary.json present) are kept.
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
planners="mcts mcts-nudging nn-mcts nn"
flows="5400 9400 12000"
iterations="30 50 100 200 500 750 1000"
seeds=5
duration=3600
threads=$(nproc)
out=$root/out/experiments
while [ $# -gt 0 ]; do
  case "$1" in
    --planners) planners=$2; shift 2 ;;
    --flows) flows=$2; shift 2 ;;
    --iterations) iterations=$2; shift 2 ;;
    --seeds) seeds=$2; shift 2 ;;
    --duration) duration=$2; shift 2 ;;
    --threads) threads=$2; shift 2 ;;
    --out) out=$2; shift 2 ;;
    *) echo "experiments.sh: unknown argument '$1' (allowed: --planners, --flows, --iterations," \
         "--seeds, --duration, --threads, --out)" >&2; exit 2 ;;
  esac
done
bin=${HIGHWAY_BIN:-$root/build/release/apps/highway}
if [ ! -x "$bin" ]; then
  "$root/scripts/install-deps.sh"
  "$root/scripts/build.sh" "$root/build/release" -DCMAKE_BUILD_TYPE=Release >/dev/null
fi
for planner in $planners; do
  # The network alone does not search: one iteration count stands for all.
  its=$iterations
  [ "$planner" = nn ] && its=1
  for flow in $flows; do
    for it in $its; do
      for seed in $(seq 1 "$seeds"); do
        dir=$out/$planner/$flow/$it/seed$seed
        [ -f "$dir/summary.json" ] && continue
        echo "== $planner, $flow veh/h, $it iterations, seed $seed, $duration s ==" >&2
        "$bin" --planner "$planner" --flow "$flow" --iterations "$it" --seed "$seed" \
          --duration "$duration" --threads "$threads" --quiet --out "$dir" >/dev/null
      done
    done
  done
done
/usr/bin/python3 "$root/scripts/tabulate.py" "$out"
