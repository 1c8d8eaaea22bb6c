#!/usr/bin/env bash
# The main job: installs what is missing, builds, and runs the highway simulator on a short
# default: 9400 veh/h for 120 simulated seconds, every vehicle an MCTS (nudging) agent, on all
# cores. Prints the summary and where the output files are (out/highway unless HIGHWAY_OUT is
# set), among them replay.html, a replay to open in a browser. Extra arguments go to the binary
# and override these (e.g. --flow 12000 --iterations 200).
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
cd "$root"
scripts/install-deps.sh
scripts/build.sh build/release -DCMAKE_BUILD_TYPE=Release >/dev/null
out=${HIGHWAY_OUT:-out/highway}
mkdir -p "$out"
build/release/apps/highway --flow 9400 --duration 120 --planner mcts-nudging \
  --threads "$(nproc)" --out "$out" --replay "$out/replay.html" "$@"
echo "watch: open file://$(cd "$out" && pwd)/replay.html in a browser (Chromium, Firefox)"
echo "plot: /usr/bin/python3 scripts/plot_trajectories.py $out/trajectories.csv --ids 40 42 43" \
  "(ids of your choice)"
