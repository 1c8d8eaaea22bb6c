#!/usr/bin/env python3
"""Gap collisions per hour under the earlier entrance (demand.insertion "gap") beside the fair
one ("safe"), planner by planner and budget (docs/results.md, "The fair entrance").

usage: entrance_compare.py OUT.md SAFE.csv GAP.csv [GAP.csv ...]

SAFE.csv is the merged results.csv of entrance-study.json; each GAP.csv a merged results.csv of
an earlier sweep (results/guidance/iterations.csv, fpu.csv, results/paper-gap-entrance/results.csv). A cell
is the mean +- sd over the seeds of gap collisions x 3600 / simulated time; where several GAP
files have the same planner, flow and budget, the first one given wins (so list the 600 s
guidance grids before the 3600 s paper grid). NN-MCTS rows of the earlier sweeps count only
when they ran with relative first-play urgency (the default): fpu.csv's relative rows and the
paper grid, whose nn-mcts shards ran after the change (fpu.csv: its reduction-0.1 rows).
"""

import csv
import statistics
import sys
from collections import defaultdict

NAMES = {"mcts-nudging": "MCTS (nudging)", "nn-mcts": "NN-MCTS", "nn": "NN alone"}


def rate(r, key):
    try:
        return float(r[key]) * 3600.0 / float(r["simulated_time_s"])
    except (KeyError, ValueError, ZeroDivisionError):
        return None


def cell(values):
    values = [v for v in values if v is not None]
    if not values:
        return "-"
    m = statistics.fmean(values)
    return f"{m:.1f}" if len(values) == 1 else f"{m:.1f} ± {statistics.stdev(values):.1f}"


def groups(rows, source):
    g = defaultdict(list)
    for r in rows:
        p = r.get("planner", "")
        if p not in NAMES:
            continue
        # Earlier nn-mcts rows: only those with relative FPU (fpu.csv names its mode; the
        # iterations grid ran before relative FPU was the default).
        if p == "nn-mcts" and source.endswith("iterations.csv"):
            continue
        # fpu.csv varies the reduction: only the default's rows (0.1) count.
        if r.get("planner.fpu_reduction", "") not in ("", "0.1"):
            continue
        b = r.get("iterations", "") if p != "nn" else ""
        g[(p, r["flow_veh_per_h"], b)].append(r)
    return g


def main():
    if len(sys.argv) < 4:
        print(__doc__, file=sys.stderr)
        return 2
    out, safe_path, gap_paths = sys.argv[1], sys.argv[2], sys.argv[3:]
    safe = groups(list(csv.DictReader(open(safe_path, newline=""))), safe_path)
    gap = {}
    for path in gap_paths:
        for k, v in groups(list(csv.DictReader(open(path, newline=""))), path).items():
            gap.setdefault(k, (v, path))
    lines = ["| planner | veh/h | iterations | gap collisions / h, earlier entrance (source) | "
             "fair entrance: all / first 50 m | overlaps / h, earlier / fair |",
             "|---|---|---|---|---|---|"]

    def order(k):
        return (list(NAMES).index(k[0]), float(k[1]), float(k[2]) if k[2] else 0.0)

    for k in sorted(safe, key=order):
        rows = safe[k]
        before, src = gap.get(k, ([], ""))
        src_name = src.split("/")[-2] + "/" + src.split("/")[-1] if src else ""
        lines.append(
            f"| {NAMES[k[0]]} | {float(k[1]):g} | {k[2] or '-'} | "
            f"{cell([rate(r, 'safety.gap_collisions') for r in before])}"
            f"{f' ({src_name}, {len(before)} seeds)' if before else ''} | "
            f"{cell([rate(r, 'safety.gap_collisions') for r in rows])} / "
            f"{cell([rate(r, 'safety.zones.entrance.gap_collisions') for r in rows])} | "
            f"{cell([rate(r, 'collisions') for r in before])} / "
            f"{cell([rate(r, 'collisions') for r in rows])} |")
    with open(out, "w") as f:
        f.write("\n".join(lines) + "\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())
