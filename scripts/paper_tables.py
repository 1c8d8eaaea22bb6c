#!/usr/bin/python3
"""Our grid beside the paper's appendix D: markdown tables from a sweep's groups.csv.

usage: scripts/paper_tables.py GROUPS.csv [--paper docs/paper-values.csv]

For each flow, one table per metric (collisions, gap collisions, mean speed, mean delay), one
row per iteration count, one column per planner: "ours mean +- sd (paper mean +- sd)"; where
the paper gives one value per flow (speed, delay), a last row holds it. A cell
with fewer than 5 seeds says how many; "-" is a value nobody has (not run yet, or not in the
paper). A cell whose runs ended early because the road filled (road_full_at_s, the
highway's simulation.on_full = "stop") says in how many seeds and when, on average: its values
are over the shorter runs, and a count (collisions, gap collisions) adds its rate an hour of
simulated time, pooled over the seeds (mean count / mean simulated_time_s * 3600). The nn planner, which does not search, gets its own line per flow.

After the paper's four, the entrance's tables, ours only (the paper has no such values): gap
collisions in the entrance zone (safety.zones.entrance.gap_collisions, x below
metrics.entrance_zone_m) and on the rest of the road (safety.zones.road.gap_collisions),
conflicts at birth (safety.conflicts_at_birth: vehicles whose state at insertion already has a
gap below collision_gap_m or a TTC below ttc_threshold_s behind a vehicle in lateral overlap;
always 0 under demand.insertion = "safe", so a bad insertion rule shows in it at once) and the served share (served_share: entered / arrivals). A
groups.csv merged from summaries of a binary before the entrance split (results/paper-gap-entrance's) has
none of their columns: then these tables are left out and its tables read as before; a group
without a value (an older row in a newer CSV) shows "-".
Standard library only; prints to stdout.
"""
import argparse
import csv
import math
import sys

PLANNERS = ["mcts", "mcts-nudging", "nn-mcts"]
METRICS = [
    ("collisions", "collisions (overlaps)", 1),
    ("safety.gap_collisions", "gap collisions (gap < 2.5 m; ours only)", 1),
    ("mean_speed_mps", "mean speed (m/s)", 2),
    ("mean_delay_s", "mean delay (s)", 2),
]
# Ours only: the paper has no values for these; a table is printed when groups.csv has the
# column.
OURS_ONLY = [
    ("safety.zones.entrance.gap_collisions", "gap collisions in the entrance zone", 1),
    ("safety.zones.road.gap_collisions", "gap collisions on the rest of the road", 1),
    ("safety.conflicts_at_birth", "conflicts at birth (inserted into a gap or TTC conflict)", 1),
    ("served_share", "served share (entered / arrivals)", 3),
]
COUNTS = {"collisions", "safety.gap_collisions", "safety.zones.entrance.gap_collisions",
          "safety.zones.road.gap_collisions", "safety.conflicts_at_birth"}


def number(text):
    try:
        v = float(text)
    except (TypeError, ValueError):
        return None
    return v if math.isfinite(v) else None


def fmt(mean, sd, digits, n=None):
    if mean is None:
        return "-"
    text = f"{mean:.{digits}f}"
    if sd is not None:
        text += f" ± {sd:.{digits}f}"
    if n is not None and n < 5:
        text += f" (n={n})"
    return text


def ours_cell(g, metric, digits):
    """Our mean +- sd of `metric` in group g, with the seed count and early ends."""
    if g is None or number(g.get(metric + ".mean")) is None:
        return "-"
    n = number(g.get(metric + ".n"))
    text = fmt(number(g[metric + ".mean"]), number(g.get(metric + ".sd")), digits,
               int(n) if n is not None else None)
    full = number(g.get("road_full_at_s.n"))
    if full:
        text += (f" [road full at {number(g['road_full_at_s.mean']):.0f} s,"
                 f" {int(full)} of {g['seeds']} seeds")
        simulated = number(g.get("simulated_time_s.mean"))
        if metric in COUNTS and simulated:
            rate = number(g[metric + ".mean"]) / simulated * 3600
            text += f"; {rate:.0f} an hour"
        text += "]"
    return text


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("groups")
    ap.add_argument("--paper", default="docs/paper-values.csv")
    args = ap.parse_args()
    try:
        with open(args.groups, newline="") as f:
            reader = csv.DictReader(f)
            groups = list(reader)
            columns = set(reader.fieldnames or [])
        with open(args.paper, newline="") as f:
            paper = list(csv.DictReader(f))
    except OSError as e:
        sys.exit(f"paper_tables.py: {e}")
    ours = {}
    for g in groups:
        key = (g["planner"], int(float(g["flow_veh_per_h"])),
               int(float(g["iterations"])) if number(g.get("iterations")) is not None else None)
        ours[key] = g
    theirs = {}
    for p in paper:
        it = int(p["iterations"]) if p["iterations"] else None
        theirs[(p["metric"], p["planner"], int(p["flow_veh_per_h"]), it)] = (
            number(p["mean"]), number(p["sd"]))
    flows = sorted({k[1] for k in ours} | {k[2] for k in theirs})
    iterations = sorted({k[2] for k in ours if k[2] is not None}
                        | {k[3] for k in theirs if k[3] is not None})
    for flow in flows:
        print(f"### {flow} veh/h\n")
        for metric, title, digits in METRICS:
            print(f"{title}, ours (paper):\n")
            print("| iterations | " + " | ".join(PLANNERS) + " |")
            print("|---:|" + "---|" * len(PLANNERS))
            for it in iterations:
                cells = []
                for planner in PLANNERS:
                    mine = ours_cell(ours.get((planner, flow, it)), metric, digits)
                    p = theirs.get((metric, planner, flow, it))
                    cells.append(f"{mine} ({fmt(p[0], p[1], digits) if p else '-'})")
                print(f"| {it} | " + " | ".join(cells) + " |")
            per_flow = [theirs.get((metric, planner, flow, None)) for planner in PLANNERS]
            if any(per_flow):
                print("| paper, one value per flow | " +
                      " | ".join(fmt(p[0], p[1], digits) if p else "-" for p in per_flow) + " |")
            g = ours.get(("nn", flow, None))
            p = theirs.get((metric, "nn", flow, None))
            if g is not None or p is not None:
                mine = ours_cell(g, metric, digits)
                print(f"\nnn (no search): {mine} ({fmt(p[0], p[1], digits) if p else '-'})")
            print()
        for metric, title, digits in OURS_ONLY:
            if metric + ".mean" not in columns:
                continue
            print(f"{title}, ours:\n")
            print("| iterations | " + " | ".join(PLANNERS) + " |")
            print("|---:|" + "---|" * len(PLANNERS))
            for it in iterations:
                print(f"| {it} | " + " | ".join(
                    ours_cell(ours.get((planner, flow, it)), metric, digits)
                    for planner in PLANNERS) + " |")
            g = ours.get(("nn", flow, None))
            if g is not None:
                print(f"\nnn (no search): {ours_cell(g, metric, digits)}")
            print()


if __name__ == "__main__":
    main()
