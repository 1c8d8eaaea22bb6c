#!/usr/bin/env bash
# The evaluation study of docs/evaluation.md: the four planners and the search / reward
# ablations on every safety measure, plus the agreement ceiling of each search configuration.
#
# usage: scripts/evaluation.sh [--out DIR] [--jobs N] [--seeds N] [--duration S]
#          [--flows "9400 12000"] [--iterations "30 50 100 200"] [--ablation-iterations "30 100"]
#          [--part runs|ceiling|tables|all]
#
# Runs (one highway run each, 1 thread, no trajectory files) go to
#   DIR/runs/<variant>/<planner>/<flow>/<iterations>/seed<k>/summary.json
# and are skipped when their summary.json exists, so an interrupted study resumes. Variants:
#   default       the library's defaults (every planner)
#   alpha0        reward.field_weight_alpha = 0 (no potential field)
#   field_half    the field's gap and time constants halved (s0 1 m, h 0.25 s, tc 0.5 s)
#   field_double  the same doubled (s0 4 m, h 1 s, tc 2 s)
#   discounted    reward.accumulation = discounted_path (discount 0.95)
#   neutral       planner.rollout_policy = neutral
#   normq         planner.normalize_q = true (UCT c = 1 on Q normalised to the tree's range)
#   normq_c05     normalize_q with uct_c = 0.5
#   disc_normq    discounted_path and normalize_q
# (the ablations with mcts-nudging, at --ablation-iterations). The agreement ceilings use 200 scenes recorded from a
# default mcts-nudging run at 12000 veh/h, 10 searches each, at 100 and 1000 iterations:
# DIR/ceiling/<variant>-<iterations>.json. The tables (scripts/evaluation_tables.py) go to
# DIR/tables.md, DIR/runs.csv and DIR/*.png.
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
out=$root/out/evaluation
jobs=$(nproc)
seeds=5
duration=600
flows="9400 12000"
iterations="30 50 100 200"
ablation_iterations="30 100"
part=all
while [ $# -gt 0 ]; do
  case "$1" in
    --out) out=$2; shift 2 ;;
    --jobs) jobs=$2; shift 2 ;;
    --seeds) seeds=$2; shift 2 ;;
    --duration) duration=$2; shift 2 ;;
    --flows) flows=$2; shift 2 ;;
    --iterations) iterations=$2; shift 2 ;;
    --ablation-iterations) ablation_iterations=$2; shift 2 ;;
    --part) part=$2; shift 2 ;;
    *) echo "evaluation.sh: unknown argument '$1' (allowed: --out, --jobs, --seeds, --duration," \
         "--flows, --iterations, --ablation-iterations, --part runs|ceiling|tables|all)" >&2; exit 2 ;;
  esac
done
case "$part" in runs|ceiling|tables|all) ;; *)
  echo "evaluation.sh: --part = '$part': allowed runs, ceiling, tables, all" >&2; exit 2 ;;
esac
bin=${HIGHWAY_BIN:-$root/build/release/apps/highway}
agreement=${AGREEMENT_BIN:-$root/build/release/apps/agreement}
if [ ! -x "$bin" ] || [ ! -x "$agreement" ]; then
  "$root/scripts/install-deps.sh"
  "$root/scripts/build.sh" "$root/build/release" -DCMAKE_BUILD_TYPE=Release >/dev/null
fi

variant_args() {
  case "$1" in
    default) echo "" ;;
    alpha0) echo "--set reward.field_weight_alpha=0" ;;
    field_half) echo "--set reward.field_standstill_gap_m=1 --set reward.field_time_headway_s=0.25 --set reward.field_closing_time_s=0.5" ;;
    field_double) echo "--set reward.field_standstill_gap_m=4 --set reward.field_time_headway_s=1 --set reward.field_closing_time_s=2" ;;
    discounted) echo "--set reward.accumulation=discounted_path" ;;
    neutral) echo "--set planner.rollout_policy=neutral" ;;
    normq) echo "--set planner.normalize_q=true" ;;
    normq_c05) echo "--set planner.normalize_q=true --set planner.uct_c=0.5" ;;
    disc_normq) echo "--set reward.accumulation=discounted_path --set planner.normalize_q=true" ;;
    *) echo "evaluation.sh: unknown variant $1" >&2; exit 2 ;;
  esac
}
ablations="alpha0 field_half field_double discounted neutral normq normq_c05 disc_normq"

if [ "$part" = runs ] || [ "$part" = all ]; then
  list=$(mktemp)
  trap 'rm -f "$list"' EXIT
  add() {  # variant planner flow iterations seed
    local dir=$out/runs/$1/$2/$3/$4/seed$5
    [ -f "$dir/summary.json" ] && ! grep -q '"complete": false' "$dir/summary.json" && return 0
    printf '%s\t%s\n' "$dir" "--planner $2 --flow $3 --iterations $4 --seed $5 --duration $duration --threads 1 --quiet --set output.trajectories=false --set output.fcd=false $(variant_args "$1")" >>"$list"
  }
  for flow in $flows; do
    for seed in $(seq 1 "$seeds"); do
      add default nn "$flow" 1 "$seed"
      for it in $iterations; do
        for planner in mcts mcts-nudging nn-mcts; do
          # Front-only MCTS collapses into a standing jam at 12000 veh/h from 100 iterations
          # (hundreds of vehicles at 4-10 m/s, 10 minutes of CPU per run): two seeds show it.
          if [ "$planner" = mcts ] && [ "$flow" -ge 12000 ] && [ "$it" -ge 100 ] && [ "$seed" -gt 2 ]; then
            continue
          fi
          add default "$planner" "$flow" "$it" "$seed"
        done
      done
      for it in $ablation_iterations; do
        for v in $ablations; do add "$v" mcts-nudging "$flow" "$it" "$seed"; done
      done
    done
  done
  n=$(wc -l <"$list")
  echo "evaluation: $n runs to do, $jobs at a time" >&2
  # Each line: DIR<TAB>ARGS. A failed run keeps its stderr in DIR/stderr.txt and stops nothing.
  export bin
  tr '\n' '\0' <"$list" | xargs -0 -r -P "$jobs" -I{} bash -c '
    line="$1"; dir=${line%%	*}; args=${line#*	}
    mkdir -p "$dir"
    if ! "$bin" $args --out "$dir" >"$dir/stdout.txt" 2>"$dir/stderr.txt"; then
      echo "evaluation: failed: $dir ($(tail -n 1 "$dir/stderr.txt"))" >&2
    fi' _ {}
fi

if [ "$part" = ceiling ] || [ "$part" = all ]; then
  mkdir -p "$out/ceiling"
  scenes=$out/ceiling/scenes-12000.json
  [ -f "$scenes" ] || "$agreement" --planner mcts-nudging --sample-flow 12000 --scene-count 200 \
    --iterations 1000 --repeats 2 --seed 7 --threads "$jobs" --save-scenes "$scenes" >/dev/null
  for v in default $ablations; do
    for it in 100 1000; do
      f=$out/ceiling/$v-$it.json
      [ -f "$f" ] && continue
      # shellcheck disable=SC2046
      "$agreement" --planner mcts-nudging --iterations "$it" --scenes "$scenes" --repeats 10 \
        --seed 11 --threads "$jobs" $(variant_args "$v") --json "$f" >/dev/null
    done
  done
  for it in 100 1000; do
    f=$out/ceiling/nn-mcts-$it.json
    [ -f "$f" ] || "$agreement" --planner nn-mcts --iterations "$it" --scenes "$scenes" \
      --repeats 10 --seed 11 --threads "$jobs" --json "$f" >/dev/null
  done
  for v in default normq normq_c05 disc_normq; do
    f=$out/ceiling/lock-in-$v.json
    # shellcheck disable=SC2046
    [ -f "$f" ] || "$agreement" --planner mcts-nudging --iterations 1000 --random-scenes 500 \
      --repeats 4 --seed 5 --threads "$jobs" $(variant_args "$v") --json "$f" >/dev/null
  done
fi

if [ "$part" = tables ] || [ "$part" = all ]; then
  /usr/bin/python3 "$root/scripts/evaluation_tables.py" "$out"
fi
