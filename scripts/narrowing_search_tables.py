#!/usr/bin/python3
"""The narrowing probe's table (issue 33, docs/results.md "Why more search hurts on the
narrowing"): per planner and budget, the means over the seeds of each setting's run, with the
conflicts split at x = 200 m (the grids set metrics.entrance_zone_m = 200, so the "entrance"
zone is the road before the taper).

usage: scripts/narrowing_search_tables.py [RESULTS_DIR]
RESULTS_DIR (default results/scenarios) holds narrowing-search.csv,
narrowing-search-nolookahead.csv and narrowing-search-nowiden.csv (scripts/sweep merge of
scripts/grids/narrowing-search*.json). Standard library only."""
import csv
import os
import sys
from collections import defaultdict

base = sys.argv[1] if len(sys.argv) > 1 else "results/scenarios"
def cells(path):
    c = defaultdict(list)
    for r in csv.DictReader(open(path)): c[(r["planner"],int(r["iterations"]))].append(r)
    return c
runs = [("default", "narrowing-search.csv"), ("look-ahead 0", "narrowing-search-nolookahead.csv"),
        ("no widening", "narrowing-search-nowiden.csv")]
runs = [(name, os.path.join(base, f)) for name, f in runs]
for _, path in runs:
    if not os.path.isfile(path):
        sys.exit(f"narrowing_search_tables.py: {path}: no such file; allowed a folder with the "
                 "three merged CSVs of scripts/grids/narrowing-search*.json")
print("| planner | iterations | setting | overlaps | gap coll. (x < 200 m / beyond) | TTC events (x < 200 m / beyond) | boundary | speed m/s | tree depth | decision us |")
print("|---|---:|---|---:|---|---|---:|---:|---:|---:|")
for p in ["mcts-nudging","nn-mcts"]:
    for it in [30,200,1000]:
        for name,path in runs:
            rs=cells(path).get((p,it))
            if not rs: continue
            m=lambda k: sum(float(r[k]) for r in rs)/len(rs)
            print(f"| {'MCTS (nudging)' if p=='mcts-nudging' else 'NN-MCTS'} | {it} | {name} | {m('collisions'):.1f} | {m('safety.gap_collisions'):.1f} ({m('safety.zones.entrance.gap_collisions'):.1f} / {m('safety.zones.road.gap_collisions'):.1f}) | {m('safety.ttc_events'):.0f} ({m('safety.zones.entrance.ttc_events'):.0f} / {m('safety.zones.road.ttc_events'):.0f}) | {m('boundary_events'):.1f} | {m('mean_speed_mps'):.2f} | {m('trees.mean_max_depth'):.1f} | {m('mean_decision_us'):.0f} |")
