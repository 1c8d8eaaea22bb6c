#!/usr/bin/env bash
# The robustness study of issue 30 (docs/results.md, "Robust guidance"): planners in scenes off
# the training distribution (scripts/grids/scenes/*.json), one sweep per grid
# scripts/grids/robust*.json, resumable from the committed results.
#
#   scripts/robustness.sh [--runs DIR] [--highway PATH] [-j N] [--only GLOB]... [GRID]...
#
# For each grid (default: every scripts/grids/robust*.json): plans it into DIR/<grid> (default
# DIR: runs/robust), imports results/robust/<grid>.csv when it exists (shards done in an earlier
# part are not run again), runs the shards not done (those matching --only, when given), merges
# and writes results/robust/<grid>.csv, then results/robust/tables.md from every CSV there.
# Shard ids are <planner>_<scene>_f<flow>_i<iterations>[_fpu_mode...]_s<seed>, so
# --only '*_i1000_*' runs one budget, --only 'nn-mcts_stopped-mid_*' one planner and scene.
# Give --highway a copy of the binary when the tree may be rebuilt while the study runs.
set -euo pipefail
root=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
runs=$root/runs/robust
highway=$root/build/release/apps/highway
jobs=""
only=()
grids=()
while [ $# -gt 0 ]; do
  case "$1" in
    --runs) runs=$2; shift 2 ;;
    --highway) highway=$2; shift 2 ;;
    -j) jobs=$2; shift 2 ;;
    --only) only+=(--only "$2"); shift 2 ;;
    -h | --help) sed -n 2,16p "$0" | sed 's/^# \{0,1\}//'; exit 0 ;;
    -*) echo "robustness.sh: unknown option $1: allowed --runs DIR, --highway PATH, -j N, --only GLOB" >&2; exit 2 ;;
    *) grids+=("$1"); shift ;;
  esac
done
[ ${#grids[@]} -gt 0 ] || grids=("$root"/scripts/grids/robust*.json)
[ -x "$highway" ] || { echo "robustness.sh: --highway $highway is not an executable file: allowed the highway binary (scripts/build.sh builds it)" >&2; exit 2; }
sweep=$root/scripts/sweep
mkdir -p "$root/results/robust"
for grid in "${grids[@]}"; do
  [ -f "$grid" ] || { echo "robustness.sh: grid $grid: no such file" >&2; exit 2; }
  name=$(basename "$grid" .json)
  dir=$runs/$name
  csv=$root/results/robust/$name.csv
  "$sweep" plan "$grid" --out "$dir" --highway "$highway"
  if [ -f "$csv" ]; then "$sweep" import "$dir" "$csv"; fi
  # The --only patterns that match a shard of this grid (the sweep refuses one that matches
  # none, and one study's pattern need not fit every grid); none left: nothing to run here.
  these=()
  if [ ${#only[@]} -gt 0 ]; then
    mapfile -t ids < <(jq -r '.shards[].id' "$dir/plan.json")
    for ((k = 1; k < ${#only[@]}; k += 2)); do
      for id in "${ids[@]}"; do
        # shellcheck disable=SC2053  # the pattern is meant to glob
        if [[ $id == ${only[k]} ]]; then these+=(--only "${only[k]}"); break; fi
      done
    done
  fi
  if [ ${#only[@]} -eq 0 ] || [ ${#these[@]} -gt 0 ]; then
    "$sweep" run "$dir" ${jobs:+-j "$jobs"} "${these[@]}"
  else
    echo "robustness.sh: $name: no shard matches ${only[*]}; nothing to run"
  fi
  if ls "$dir"/shards/*/summary.json >/dev/null 2>&1; then
    "$sweep" merge "$dir" --no-figures
    cp "$dir/results.csv" "$csv.tmp" && mv "$csv.tmp" "$csv"
  fi
done
"$root/scripts/robust_tables.py" "$root/results/robust/tables.md" "$root"/results/robust/robust*.csv
