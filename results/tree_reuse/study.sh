#!/bin/bash
# Tree-reuse study (docs/highway.md, "Tree reuse"): mcts-nudging at 9400 veh/h, 1800 s, seeds 1-3,
# 30 / 100 / 500 iterations, reuse off and with three tolerance settings. Resumable: a run whose
# summary.json exists is skipped. Then: results/tree_reuse/table.py OUT
# Usage: study.sh HIGHWAY_BINARY OUT_DIR
set -euo pipefail
highway=$(realpath "${1:?usage: study.sh HIGHWAY_BINARY OUT_DIR}")
out=${2:?usage: study.sh HIGHWAY_BINARY OUT_DIR}
mkdir -p "$out"
cd "$out"
for it in 30 100 500; do for seed in 1 2 3; do for mode in off exact mild any; do
  d=r_i${it}_s${seed}_${mode}
  [ -f "$d/summary.json" ] && continue
  case $mode in
    off) f=() ;;
    exact) f=(--tree-reuse) ;;  # the defaults: 0.05 m, 0.05 m/s
    mild) f=(--tree-reuse --set planner.tree_reuse_position_m=0.1 --set planner.tree_reuse_speed_mps=0.6) ;;
    any) f=(--tree-reuse --set planner.tree_reuse_position_m=2 --set planner.tree_reuse_speed_mps=3) ;;
  esac
  "$highway" --planner mcts-nudging --iterations "$it" --flow 9400 --duration 1800 --seed "$seed" \
    --no-trajectories --no-fcd --quiet "${f[@]}" --out "$d" > "$d.log" 2>&1
done; done; done
