#!/usr/bin/python3
"""Tabulates highway runs laid out as DIR/<planner>/<flow>/<iterations>/seed<k>/summary.json.

usage: scripts/tabulate.py DIR
Writes DIR/results.csv (one row per planner, flow and iteration count: runs, then mean and
standard deviation over the seeds of collisions, mean speed and mean delay, and the mean
decision time) and DIR/results.md (the same as a Markdown table), and prints the table.
Standard library only.
"""
import csv
import json
import statistics
import sys
from pathlib import Path


def mean_sd(values):
    if not values:
        return float("nan"), float("nan")
    if len(values) == 1:
        return values[0], 0.0
    return statistics.mean(values), statistics.stdev(values)


def main():
    if len(sys.argv) != 2:
        sys.exit("usage: tabulate.py DIR")
    root = Path(sys.argv[1])
    groups = {}
    for summary in sorted(root.glob("*/*/*/seed*/summary.json")):
        planner, flow, iterations = summary.parts[-5], summary.parts[-4], summary.parts[-3]
        s = json.loads(summary.read_text())
        groups.setdefault((planner, int(flow), int(iterations)), []).append(s)
    if not groups:
        sys.exit(f"tabulate.py: no DIR/<planner>/<flow>/<iterations>/seed*/summary.json in {root}")
    order = {"mcts": 0, "mcts-nudging": 1, "nn-mcts": 2, "nn": 3}
    keys = sorted(groups, key=lambda k: (k[1], order.get(k[0], 9), k[0], k[2]))
    rows = []
    for planner, flow, iterations in keys:
        runs = groups[(planner, flow, iterations)]
        col = mean_sd([float(r["collisions"]) for r in runs])
        spd = mean_sd([float(r["mean_speed_mps"]) for r in runs])
        dly = mean_sd([float(r["mean_delay_s"]) for r in runs if r["mean_delay_s"] is not None])
        dec = statistics.mean(float(r["mean_decision_us"]) for r in runs)
        dur = runs[0]["config"]["simulation"]["duration_s"]
        rows.append([planner, flow, "-" if planner == "nn" else iterations, len(runs), dur,
                     col[0], col[1], spd[0], spd[1], dly[0], dly[1], dec])
    header = ["planner", "flow_veh_per_h", "iterations", "seeds", "duration_s", "collisions_mean",
              "collisions_sd", "speed_mean_mps", "speed_sd_mps", "delay_mean_s", "delay_sd_s",
              "decision_mean_us"]
    with open(root / "results.csv", "w", newline="") as f:
        w = csv.writer(f)
        w.writerow(header)
        w.writerows(rows)
    lines = ["| planner | veh/h | iterations | seeds x s | collisions | mean speed (m/s) | "
             "mean delay (s) | decision (us) |", "|---|---|---|---|---|---|---|---|"]
    for r in rows:
        lines.append(f"| {r[0]} | {r[1]} | {r[2]} | {r[3]} x {r[4]:g} | {r[5]:.1f} +- {r[6]:.1f} | "
                     f"{r[7]:.2f} +- {r[8]:.2f} | {r[9]:.3f} +- {r[10]:.3f} | {r[11]:.0f} |")
    (root / "results.md").write_text("\n".join(lines) + "\n")
    print("\n".join(lines))


if __name__ == "__main__":
    main()
