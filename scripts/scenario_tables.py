#!/usr/bin/python3
"""Markdown tables of a scenario study (issue 33) from a merged sweep's results.csv: one row per
planner, scene, flow and budget, the mean over its seeds of the overlaps, gap collisions, TTC
events and boundary events, the mean speed and delay, and for every entrance besides the main
one its vehicles entered and waiting at the end, merged and not merged, and the overlaps and gap
collisions its vehicles took part in.

    /usr/bin/python3 scripts/scenario_tables.py results/scenarios/ramp.csv > table.md

Standard library only.
"""
import csv
import math
import sys
from collections import OrderedDict


def number(row, key):
    v = row.get(key, "")
    try:
        return float(v)
    except ValueError:
        return math.nan


def mean(xs):
    xs = [x for x in xs if not math.isnan(x)]
    return sum(xs) / len(xs) if xs else math.nan


def show(x, digits=1):
    return "n/a" if math.isnan(x) else f"{x:.{digits}f}"


def main():
    if len(sys.argv) != 2:
        sys.exit("usage: scenario_tables.py RESULTS.csv")
    try:
        with open(sys.argv[1], newline="") as f:
            rows = list(csv.DictReader(f))
    except OSError as e:
        sys.exit(f"scenario_tables.py: {e}")
    if not rows:
        sys.exit(f"scenario_tables.py: {sys.argv[1]}: no rows")
    entrances = sorted({k.split(".")[1] for k in rows[0] if k.startswith("entrances.")} - {"main"})
    groups = OrderedDict()
    for r in rows:
        key = (r["planner"], r.get("scene", ""), r["flow_veh_per_h"], r.get("iterations", ""))
        groups.setdefault(key, []).append(r)
    columns = ["overlaps", "gap coll.", "TTC ev.", "boundary", "speed m/s", "delay s"]
    for e in entrances:
        columns += [f"{e} in", f"{e} waiting", f"{e} merged", f"{e} not merged",
                    f"{e} overlaps", f"{e} gap coll."]
    print("| planner | scene | flow veh/h | iterations | seeds | " + " | ".join(columns) + " |")
    print("|" + "---|" * (5 + len(columns)))
    for (planner, scene, flow, iterations), rs in sorted(
            groups.items(), key=lambda kv: (kv[0][1], float(kv[0][2]), kv[0][0],
                                            float(kv[0][3] or 0))):
        cells = [planner, scene or "-", f"{float(flow):.0f}", iterations or "-", str(len(rs))]
        avg = lambda key: mean([number(r, key) for r in rs])  # noqa: E731
        cells += [show(avg("collisions")), show(avg("safety.gap_collisions")),
                  show(avg("safety.ttc_events")), show(avg("boundary_events")),
                  show(avg("mean_speed_mps"), 2), show(avg("mean_delay_s"), 2)]
        for e in entrances:
            p = f"entrances.{e}."
            cells += [show(avg(p + "vehicles_entered")), show(avg(p + "insertion_backlog")),
                      show(avg(p + "merged")), show(avg(p + "not_merged")),
                      show(avg(p + "involved.collisions")),
                      show(avg(p + "involved.gap_collisions"))]
        print("| " + " | ".join(cells) + " |")


if __name__ == "__main__":
    main()
