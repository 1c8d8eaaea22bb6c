#!/usr/bin/env bash
# Issue 33: the scenarios in SUMO. SUMO's own sublane drivers (Krauss and SL2015, every vehicle
# of the `sumo` type: --sumo-share 1) beside MCTS (nudging) at 200 iterations through the bridge,
# on the generated networks of the shipped on-ramp and narrowing (docs/sumo.md, "Roads whose
# width varies"):
#   on-ramp (examples/scenarios/on_ramp.json): main 5400 and 9400 veh/h, ramp 600 and 2000 veh/h;
#   narrowing (examples/scenarios/narrowing.json): 5400, 9400 and 12000 veh/h;
#   the open road of constant width (the default configuration), 5400, 9400 and 12000 veh/h,
#   the baseline: the same drivers on a network of one edge and one lane;
#   and a control for SUMO's drivers alone: the narrowing as SUMO's own netconvert builds a
#   lane drop (3 edges with internal junctions: [0, 200] m a 6.8 m and a 3.4 m lane, [200,
#   400] m one 6.8 m lane, then two again; netconvert aligns the left borders, so this one
#   closes on the right), run as a user's .sumocfg with --edge e0,e1,e2 --control none;
# seeds 1..N, 300 s each. The same cells of the highway simulator are in results/scenarios/.
# Every run resumes: a run directory with its summary.json is not run again.
#
# usage: scripts/sumo-scenarios.sh [--out DIR] [--jobs J] [--seeds N] [--duration S]
#                                  [--results DIR]
#   DIR (default build/sumo-scenarios) holds the runs; --results DIR writes runs.csv and
#   tables.md there (scripts/sumo_scenario_tables.py; results/sumo-scenarios in the repository).
# Environment: LFMCTS_BRIDGE (the sumo_bridge binary; default build/release/apps/sumo_bridge).
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
out=$root/build/sumo-scenarios
jobs=1
seeds=3
duration=300
results=""
die2() {
  echo "sumo-scenarios.sh: $*" >&2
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
    --duration) [[ "$2" =~ ^[1-9][0-9]*$ ]] || die2 "--duration = $2: allowed whole seconds >= 1"
                duration=$2; shift 2 ;;
    --results) results=$2; shift 2 ;;
    *) die2 "unknown argument '$1' (allowed: --out DIR, --jobs J, --seeds N, --duration S, --results DIR)" ;;
  esac
done
bridge=${LFMCTS_BRIDGE:-$root/build/release/apps/sumo_bridge}
[ -x "$bridge" ] || die2 "LFMCTS_BRIDGE = $bridge: not an executable; build it (scripts/build.sh) or set LFMCTS_BRIDGE"
mkdir -p "$out/scenes"
out=$(cd "$out" && pwd)
py=/usr/bin/python3

# The scenes: the shipped files, the ramp's flow set per scene.
for rf in 600 2000; do
  "$py" - "$root/examples/scenarios/on_ramp.json" "$out/scenes/ramp$rf.json" "$rf" <<'PY'
import json, sys
c = json.load(open(sys.argv[1]))
c["entrances"][0]["demand"]["flow_veh_per_h"] = int(sys.argv[3])
json.dump(c, open(sys.argv[2], "w"), indent=1)
PY
done
cp "$root/examples/scenarios/narrowing.json" "$out/scenes/narrowing.json"
echo '{}' > "$out/scenes/open.json"

# The netconvert control: its network once, its routes per flow and seed (equally spaced
# departures, desired speeds uniform [25, 35) m/s as speedFactor of a 35 m/s lane).
nc=$out/scenes/netconvert
mkdir -p "$nc"
if [ ! -f "$nc/narrowing.net.xml" ]; then
  cat > "$nc/narrowing.nod.xml" <<'XML'
<nodes>
  <node id="a" x="0" y="0"/><node id="b" x="200" y="0"/><node id="c" x="400" y="0"/>
  <node id="d" x="1500" y="0"/>
</nodes>
XML
  cat > "$nc/narrowing.edg.xml" <<'XML'
<edges>
  <edge id="e0" from="a" to="b" numLanes="2" speed="35"><lane index="0" width="6.8"/><lane index="1" width="3.4"/></edge>
  <edge id="e1" from="b" to="c" numLanes="1" speed="35" width="6.8"/>
  <edge id="e2" from="c" to="d" numLanes="2" speed="35"><lane index="0" width="6.8"/><lane index="1" width="3.4"/></edge>
</edges>
XML
  SUMO_HOME=${SUMO_HOME:-/usr/share/sumo} netconvert -n "$nc/narrowing.nod.xml" \
    -e "$nc/narrowing.edg.xml" -o "$nc/narrowing.net.xml" --no-turnarounds > "$nc/netconvert.log" 2>&1 ||
    die2 "netconvert failed: $(tail -1 "$nc/netconvert.log")"
fi
for flow in 5400 9400 12000; do
  for seed in $(seq 1 "$seeds"); do
    "$py" - "$nc" "$flow" "$seed" "$duration" <<'PY'
import random, sys
d, flow, seed, duration = sys.argv[1], int(sys.argv[2]), int(sys.argv[3]), int(sys.argv[4])
rng = random.Random(seed)
name = f"{d}/narrowing_f{flow}_s{seed}"
out = ['<routes>',
       '  <vType id="sumo" length="3.5" width="1.6" minGap="2.5" minGapLat="0.4" '
       'latAlignment="arbitrary" lcSpeedGainRight="1"/>',
       '  <route id="r" edges="e0 e1 e2"/>']
n = int(flow * duration / 3600) + 1
for i in range(n):
    t = i * 3600.0 / flow
    if t >= duration:
        break
    out.append(f'  <vehicle id="{i}" type="sumo" route="r" depart="{t:.2f}" departLane="random" '
               f'departPosLat="random_free" departSpeed="25" '
               f'speedFactor="{rng.uniform(25, 35) / 35:.6f}"/>')
out.append('</routes>')
open(name + ".rou.xml", "w").write("\n".join(out) + "\n")
open(name + ".sumocfg", "w").write(
    '<configuration>\n  <input><net-file value="narrowing.net.xml"/>'
    f'<route-files value="narrowing_f{flow}_s{seed}.rou.xml"/></input>\n'
    '  <processing><lateral-resolution value="0.8"/></processing>\n</configuration>\n')
PY
  done
done

cells=()
for seed in $(seq 1 "$seeds"); do
  for scene in ramp600 ramp2000; do
    for flow in 5400 9400; do cells+=("$scene $flow $seed"); done
  done
  for flow in 5400 9400 12000; do cells+=("narrowing $flow $seed" "open $flow $seed"); done
done

run_one() {  # scene flow seed driver
  local scene=$1 flow=$2 seed=$3 driver=$4 dir
  dir=$out/runs/${driver}_${scene}_f${flow}_s${seed}
  [ -f "$dir/summary.json" ] && return 0
  local args=(--config "$out/scenes/$scene.json" --flow "$flow" --seed "$seed"
              --duration "$duration" --no-trajectories --no-fcd --quiet --out "$dir")
  if [ "$scene" = netconvert ]; then
    args=(--sumocfg "$out/scenes/netconvert/narrowing_f${flow}_s${seed}.sumocfg" --edge e0,e1,e2
          --control none --seed "$seed" --duration "$duration" --no-trajectories --no-fcd
          --quiet --out "$dir")
  elif [ "$driver" = sumo ]; then
    args+=(--sumo-share 1)
  else
    args+=(--planner mcts-nudging --iterations 200)
  fi
  mkdir -p "$dir"
  if ! "$bridge" "${args[@]}" > "$dir.log" 2>&1; then
    echo "sumo-scenarios.sh: $driver $scene $flow veh/h seed $seed failed: $(tail -1 "$dir.log")" >&2
    return 1
  fi
  echo "done $driver $scene $flow $seed"
}
export -f run_one
export out duration bridge
{
  printf '%s\n' "${cells[@]}" | while read -r scene flow seed; do
    for driver in sumo mcts-nudging; do echo "$scene $flow $seed $driver"; done
  done
  for seed in $(seq 1 "$seeds"); do
    for flow in 5400 9400 12000; do echo "netconvert $flow $seed sumo"; done
  done
} | xargs -P "$jobs" -L 1 bash -c 'run_one "$@"' _

if [ -n "$results" ]; then
  mkdir -p "$results"
  "$py" "$root/scripts/sumo_scenario_tables.py" "$out/runs" --csv "$results/runs.csv" \
    --md "$results/tables.md"
fi
