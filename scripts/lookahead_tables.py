#!/usr/bin/python3
"""Tables of the look-ahead field probes (issue 33, docs/results.md "A look-ahead field that
search does not pay for"): per planner, budget and setting of the road field (where its window
is counted from, `reward.boundary_lookahead_from`, and its length, `reward.boundary_lookahead_s`),
the means over the seeds of overlaps, gap collisions, TTC events, boundary events, ramp vehicles
not merged (where there is a ramp) and speed. Settings a CSV does not vary are taken as the
defaults (state, 3 s).

usage: scripts/lookahead_tables.py [SETTING=]CSV...   (merged results.csv of scripts/sweep merge)
SETTING= names the setting of every row of a CSV that sets it in its configuration rather than
on a grid axis (for example off=results/scenarios/narrowing-search-nolookahead.csv).
Standard library only."""
import csv
import sys
from collections import defaultdict

if len(sys.argv) < 2:
    sys.exit("usage: scripts/lookahead_tables.py CSV [CSV...]")
cells = defaultdict(list)
ramp = False
for arg in sys.argv[1:]:
    forced, _, path = arg.rpartition("=") if "=" in arg else ("", "", arg)
    try:
        rows = list(csv.DictReader(open(path)))
    except OSError as e:
        sys.exit(f"lookahead_tables.py: {path}: {e.strerror}")
    for r in rows:
        frm = r.get("reward.boundary_lookahead_from") or "state"
        sec = float(r.get("reward.boundary_lookahead_s") or 3)
        setting = forced or ("off" if sec == 0 else f"{frm}, {sec:g} s")
        ramp = ramp or "entrances.ramp.not_merged" in r
        cells[(r["planner"], r["flow_veh_per_h"], int(r["iterations"]), setting)].append(r)
head = ["planner", "veh/h", "iterations", "field", "seeds", "overlaps", "gap coll.", "TTC events",
        "boundary"] + (["not merged"] if ramp else []) + ["speed m/s"]
print("| " + " | ".join(head) + " |")
print("|" + "---|" * len(head))
order = {"off": 0}
for key in sorted(cells, key=lambda k: (k[0], k[1], k[2], order.get(k[3], 1), k[3])):
    rs = cells[key]
    m = lambda c: sum(float(r[c]) for r in rs) / len(rs)
    name = {"mcts-nudging": "MCTS (nudging)", "nn-mcts": "NN-MCTS"}.get(key[0], key[0])
    vals = [name, key[1], str(key[2]), key[3], str(len(rs)), f"{m('collisions'):.1f}",
            f"{m('safety.gap_collisions'):.1f}", f"{m('safety.ttc_events'):.0f}",
            f"{m('boundary_events'):.1f}"]
    if ramp:
        vals.append(f"{m('entrances.ramp.not_merged'):.1f}")
    vals.append(f"{m('mean_speed_mps'):.2f}")
    print("| " + " | ".join(vals) + " |")
