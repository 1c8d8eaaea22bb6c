#!/usr/bin/env python3
"""Tables of issue 9's measurement (docs/results.md, "Does the network guide?").

usage: guidance_tables.py OUT.md SWEEP_DIR...

Reads each SWEEP_DIR/results.csv (written by `scripts/sweep merge`; one row per done shard) of
the grids scripts/grids/guidance-*.json and writes OUT.md: mean +- sd over seeds of overlaps
(strict collisions) and gap collisions per hour of simulated time, mean speed and mean decision
time, with the paper's collisions per hour beside them where it has a value. Rows are grouped by
planner, model, flow, budget and every vary axis of the grid. A tabulating aid only: every
number comes from the highway binary's summary.json.
"""
import csv
import math
import os
import statistics
import sys

# The paper's appendix D, collisions per hour (tables 9-12).
PAPER_ITERATIONS = [30, 50, 100, 200, 500, 750, 1000]
PAPER = {
    5400: {"nn-mcts": [113.8, 29.8, 0, 0, 0, 0, 0], "mcts-nudging": [90, 27.4, 7.6, 2.6, 0, 0, 0]},
    9400: {"nn-mcts": [120.8, 44.2, 6.4, 0, 0, 0, 0], "mcts-nudging": [112.4, 39.4, 11, 4.6, 0, 0, 0]},
    12000: {"nn-mcts": [400.8, 95.4, 10.4, 0, 0, 0, 0],
            "mcts-nudging": [384.8, 63.6, 16.8, 9.2, 0, 0, 0]},
}
PAPER_NN = {5400: 22, 9400: 35, 12000: 61}

FIXED = {"id", "planner", "flow_veh_per_h", "iterations", "time_budget_s", "seed", "duration_s"}


def paper_value(planner, flow, iterations):
    if planner == "nn":
        return PAPER_NN.get(flow)
    row = PAPER.get(flow, {}).get(planner)
    if row is None or iterations is None or iterations not in PAPER_ITERATIONS:
        return None
    return row[PAPER_ITERATIONS.index(iterations)]


def fmt(values, digits=1):
    values = [v for v in values if v is not None and not math.isnan(v)]
    if not values:
        return "-"
    m = statistics.fmean(values)
    sd = statistics.stdev(values) if len(values) > 1 else 0.0
    return f"{m:.{digits}f} +- {sd:.{digits}f}"


def number(text):
    try:
        return float(text)
    except (TypeError, ValueError):
        return None


def read(sweep_dir):
    path = os.path.join(sweep_dir, "results.csv")
    with open(path, newline="") as f:
        rows = list(csv.DictReader(f))
    if not rows:
        return [], []
    # Vary axes: the columns between the budget and the seed that are not summary fields.
    header = list(rows[0].keys())
    first = 4 if header[3] in ("iterations", "time_budget_s") else 3
    axes = [a for a in header[first:header.index("seed")] if a not in FIXED]
    return rows, axes


def table(name, rows, axes):
    groups = {}
    for r in rows:
        budget = r.get("iterations") or r.get("time_budget_s") or ""
        key = (r["planner"], int(float(r["flow_veh_per_h"])), budget) + tuple(r[a] for a in axes)
        groups.setdefault(key, []).append(r)
    budget_name = "time budget (us)" if "time_budget_s" in rows[0] else "iterations"
    lines = [f"### {name}", ""]
    head = ["planner", "veh/h", budget_name] + axes + [
        "seeds", "overlaps / h", "paper / h", "gap collisions / h", "mean speed (m/s)",
        "decision (us)"]
    lines.append("| " + " | ".join(head) + " |")
    lines.append("|" + "---|" * len(head))

    def order(k):
        b = number(k[2])
        return (k[1], k[0], b if b is not None else -1) + k[3:]

    for key in sorted(groups, key=order):
        g = groups[key]
        hours = [float(r["duration_s"]) / 3600.0 for r in g]
        overlaps = [float(r["collisions"]) / h for r, h in zip(g, hours)]
        gaps = [number(r.get("safety.gap_collisions")) for r in g]
        gaps = [v / h if v is not None else None for v, h in zip(gaps, hours)]
        speed = [number(r["mean_speed_mps"]) for r in g]
        us = [number(r["mean_decision_us"]) for r in g]
        planner, flow, budget = key[0], key[1], key[2]
        shown_budget = budget
        if budget_name.startswith("time") and budget:
            shown_budget = f"{float(budget) * 1e6:g}"
        iterations = int(float(budget)) if budget and budget_name == "iterations" else None
        paper = paper_value(planner, flow, iterations) if budget_name == "iterations" else None
        if planner == "nn":
            shown_budget = "-"
        cells = [planner, str(flow), shown_budget] + list(key[3:]) + [
            str(len(g)), fmt(overlaps), "-" if paper is None else f"{paper:g}", fmt(gaps),
            fmt(speed, 2), fmt(us, 1)]
        lines.append("| " + " | ".join(cells) + " |")
    lines.append("")
    return lines


def main(argv):
    if len(argv) < 3:
        sys.stderr.write(__doc__)
        return 2
    out = ["# Issue 9's measurement: tables", "",
           "Made by `scripts/guidance_tables.py` from the sweeps of `scripts/grids/guidance-*.json`"
           " (`scripts/sweep merge` first). Counts are per hour of simulated time; mean +- sd over"
           " the seeds. Overlaps are the paper's collisions (bounding boxes overlap); gap"
           " collisions are SUMO's (gap < 2.5 m, docs/evaluation.md).", ""]
    for d in argv[2:]:
        rows, axes = read(d)
        if rows:
            out += table(os.path.basename(os.path.normpath(d)), rows, axes)
    with open(argv[1] + ".tmp", "w") as f:
        f.write("\n".join(out))
    os.replace(argv[1] + ".tmp", argv[1])
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
