#!/usr/bin/env python3
"""Counts gap-collision onsets from a highway run's trajectories.csv, independently of the
simulator's own counters, and says where they begin.

A pair of vehicles is in a gap collision at a step when they overlap laterally
(|dy| < (w_a + w_b) / 2) and their bumper gap |dx| - (l_a + l_b) / 2 is below the threshold; an
onset is a step at which a pair is in that state and was not at the previous step. Each onset
is put in the zone of its rear vehicle's centre (x < ZONE metres: the entrance zone), and the
age of the younger vehicle of the pair (steps since its first row) is noted.

trajectories.csv holds the state at the start of each step, which the simulator's own counters
(summary.json, measured after each step's motion) see one step later; the counts can differ by
the pairs of the last step and by pairs whose vehicles exit in the step they meet.

usage: entrance_onsets.py RUN_DIR [RUN_DIR ...] [--zone 50] [--gap 2.5] [--young 10]
Vehicle sizes come from the run's summary.json (config.demand.vehicle_length_m and
vehicle_width_m, and config.vehicles for scripted ones); every vehicle without an entry there
has the demand's size.
"""

import argparse
import csv
import gzip
import json
import os
import sys


def open_text(path):
    return gzip.open(path, "rt") if path.endswith(".gz") else open(path, newline="")


def sizes_of(summary):
    config = summary.get("config", {})
    demand = config.get("demand", {})
    default = (demand.get("vehicle_length_m", 3.5), demand.get("vehicle_width_m", 1.6))
    scripted = {
        int(v["id"]): (v.get("length_m", 3.5), v.get("width_m", 1.6))
        for v in config.get("vehicles", [])
    }
    return default, scripted


def count(run_dir, zone_m, gap_m, young_steps):
    with open(os.path.join(run_dir, "summary.json")) as f:
        summary = json.load(f)
    default, scripted = sizes_of(summary)
    path = os.path.join(run_dir, "trajectories.csv")
    if not os.path.exists(path):
        path += ".gz"
    if not os.path.exists(path):
        raise SystemExit(f"entrance_onsets: {run_dir}: no trajectories.csv(.gz): allowed a run "
                         "written with output.trajectories = true and output.every = 1")
    longest = max([default[0]] + [l for l, _ in scripted.values()])
    first_step = {}
    before = set()
    onsets = in_zone = young = 0
    rows = []
    current = None

    def flush(step, rows):
        nonlocal before, onsets, in_zone, young
        rows.sort(key=lambda r: r[1])
        now = set()
        for i in range(len(rows)):
            vid_a, xa, ya = rows[i]
            la, wa = scripted.get(vid_a, default)
            for j in range(i + 1, len(rows)):
                vid_b, xb, yb = rows[j]
                lb, wb = scripted.get(vid_b, default)
                dx = xb - xa
                if dx - 0.5 * (la + longest) >= gap_m:
                    break
                if not abs(yb - ya) < 0.5 * (wa + wb):
                    continue
                if not dx - 0.5 * (la + lb) < gap_m:
                    continue
                key = (min(vid_a, vid_b), max(vid_a, vid_b))
                now.add(key)
                if key in before:
                    continue
                onsets += 1
                if xa < zone_m:  # rows are sorted by x: a is the rear vehicle
                    in_zone += 1
                age = step - max(first_step[vid_a], first_step[vid_b])
                if age < young_steps:
                    young += 1
        before = now

    with open_text(path) as f:
        reader = csv.DictReader(f)
        for r in reader:
            step = int(r["step"])
            vid = int(r["id"])
            if current is not None and step != current:
                flush(current, rows)
                rows = []
            current = step
            first_step.setdefault(vid, step)
            rows.append((vid, float(r["x_m"]), float(r["y_m"])))
    if rows:
        flush(current, rows)
    return onsets, in_zone, young, summary


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("runs", nargs="+", help="run folders (each with summary.json, trajectories.csv)")
    ap.add_argument("--zone", type=float, default=50.0, help="entrance zone length (m), default 50")
    ap.add_argument("--gap", type=float, default=2.5, help="gap-collision threshold (m), default 2.5")
    ap.add_argument("--young", type=int, default=10,
                    help="a vehicle younger than this many steps is 'young', default 10")
    a = ap.parse_args()
    print("run,onsets,in_entrance_zone,younger_under_%d_steps,arrivals,entered,served_share" % a.young)
    total = [0, 0, 0]
    for run in a.runs:
        onsets, in_zone, young, s = count(run, a.zone, a.gap, a.young)
        m = s
        arrivals = m.get("arrivals", 0)
        entered = m.get("vehicles_entered", 0)
        share = entered / arrivals if arrivals else float("nan")
        print(f"{run},{onsets},{in_zone},{young},{arrivals},{entered},{share:.4f}")
        total = [t + v for t, v in zip(total, (onsets, in_zone, young))]
    if len(a.runs) > 1:
        print(f"total,{total[0]},{total[1]},{total[2]},,,")
    return 0


if __name__ == "__main__":
    sys.exit(main())
