#!/usr/bin/python3
"""The paper's figures from a merged sweep: a metric +- sd against the search budget, per flow.

usage: scripts/plot_sweep.py DIR/groups.csv [--paper docs/paper-values.csv] [--out-dir DIR]
                             [--metrics collisions safety.gap_collisions mean_speed_mps
                                        mean_delay_s]

Reads groups.csv of `sweep merge` (one row per group of shards that differ only in the seed, with
`<metric>.mean`, `.sd`, `.n` columns) and writes one PNG per metric and flow,
`<metric>_f<flow>.png`: each planner (and each combination of the grid's "vary" axes) as a line
with error bars over the iterations (or time budgets) on a log axis; planners that do not search
(no budget, e.g. nn) as a horizontal line with a +-sd band; the paper's values (docs/paper-values.csv,
appendix D) as dashed lines in the planner's colour. The paper counts collisions per 3600 s: for
runs of another duration its counts are scaled by duration / 3600 (said in the title). Counts
(collisions, gap collisions) are drawn on a symmetric-log axis, linear below 1, so that 0.2 and
300000 an hour both show; their error bars stop at 0. A group in which some runs ended early
because the road filled (road_full_at_s, simulation.on_full = "stop") gets an open square
around its point: its values are over the shorter runs.
python3 + matplotlib (Agg); plotting only, nothing in the pipeline needs it.
"""
import argparse
import csv
import math
import sys
from collections import defaultdict
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

COLOURS = {"mcts": "tab:blue", "mcts-nudging": "tab:orange", "nn-mcts": "tab:green",
           "nn": "tab:red"}
NAMES = {"mcts": "MCTS", "mcts-nudging": "MCTS (nudging)", "nn-mcts": "NN-MCTS", "nn": "NN"}
LABELS = {"collisions": "collisions", "safety.gap_collisions": "gap collisions (gap < 2.5 m)",
          "mean_speed_mps": "mean speed (m/s)", "mean_delay_s": "mean delay (s)"}
COUNTS = ("collisions", "safety.gap_collisions")
AXES = ("planner", "flow_veh_per_h", "iterations", "time_budget_s", "duration_s", "seeds")


def number(text):
    return float(text) if text not in ("", None) else None


def fmt(v):
    return f"{v:g}"


def read_paper(path):
    """{(metric, planner, flow): [(iterations or None, mean, sd or None)]}"""
    paper = defaultdict(list)
    if not path:
        return paper
    with open(path, newline="") as f:
        for r in csv.DictReader(f):
            paper[(r["metric"], r["planner"], float(r["flow_veh_per_h"]))].append(
                (number(r["iterations"]), float(r["mean"]), number(r["sd"])))
    return paper


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("groups", help="groups.csv written by sweep merge")
    ap.add_argument("--paper", help="the paper's values (docs/paper-values.csv)")
    ap.add_argument("--out-dir", help="folder for the PNG files (default: next to groups.csv)")
    ap.add_argument("--metrics", nargs="+",
                    default=["collisions", "safety.gap_collisions", "mean_speed_mps",
                             "mean_delay_s"])
    args = ap.parse_args()
    with open(args.groups, newline="") as f:
        rows = list(csv.DictReader(f))
    if not rows:
        sys.exit(f"plot_sweep.py: {args.groups} has no groups")
    out = Path(args.out_dir) if args.out_dir else Path(args.groups).parent
    out.mkdir(parents=True, exist_ok=True)
    paper = read_paper(args.paper)
    columns = rows[0].keys()
    budget = "iterations" if "iterations" in columns else "time_budget_s"
    vary = [c for c in columns if c not in AXES and not c.rsplit(".", 1)[-1] in ("mean", "sd", "n")]
    written = []
    for metric in args.metrics:
        if f"{metric}.mean" not in columns:
            print(f"plot_sweep.py: no {metric} in {args.groups}, skipped", file=sys.stderr)
            continue
        for flow in sorted({float(r["flow_veh_per_h"]) for r in rows}):
            here = [r for r in rows if float(r["flow_veh_per_h"]) == flow]
            durations = sorted({float(r["duration_s"]) for r in here})
            for duration in durations:
                sel = [r for r in here if float(r["duration_s"]) == duration]
                name = f"{metric}_f{fmt(flow)}" + (f"_d{fmt(duration)}" if len(durations) > 1 else "")
                plot(sel, metric, flow, duration, budget, vary, paper, out / f"{name}.png")
                written.append(out / f"{name}.png")
    print("figures: " + ", ".join(str(p) for p in written))


def plot(rows, metric, flow, duration, budget, vary, paper, path):
    fig, ax = plt.subplots(figsize=(9, 4.5))
    lines = defaultdict(list)
    for r in rows:
        key = (r["planner"],) + tuple(r[v] for v in vary)
        lines[key].append(r)
    xs = sorted({float(r[budget]) for r in rows if r.get(budget)})
    # Horizontal lines span our budgets and, for iterations, the paper's (30 to 1000).
    reach = xs + ([it for (m, _, f), v in paper.items() if m == metric and f == flow
                   for it, _, _ in v if it is not None] if budget == "iterations" else [])
    span = (min(reach), max(reach)) if reach else (30.0, 1000.0)
    scale = duration / 3600.0 if metric == "collisions" else 1.0
    count = metric in COUNTS
    planners = []
    filled = []  # the points of groups in which the road filled
    for key, rs in lines.items():
        planner = key[0]
        planners.append(planner)
        colour = COLOURS.get(planner)
        label = NAMES.get(planner, planner) + "".join(f", {v}={k}" for v, k in zip(vary, key[1:]))
        # (budget, mean, sd, whether the road filled in some run of the group)
        pts = [(number(r.get(budget)), number(r[f"{metric}.mean"]), number(r[f"{metric}.sd"]),
                (number(r.get("road_full_at_s.n")) or 0) > 0)
               for r in rs if number(r[f"{metric}.mean"]) is not None]
        searched = [p for p in pts if p[0] is not None]
        filled += [p[:2] for p in searched if p[3]]
        if searched:
            searched.sort()
            sd = [p[2] or 0.0 for p in searched]
            # A count is never negative: its bar stops at 0.
            below = [min(e, p[1]) for e, p in zip(sd, searched)] if count else sd
            ax.errorbar([p[0] for p in searched], [p[1] for p in searched],
                        yerr=[below, sd], marker="o", capsize=3, color=colour, label=label)
        for p in pts:
            if p[0] is None:  # a planner that does not search: one value for every budget
                ax.axhline(p[1], color=colour, label=label)
                if p[2]:
                    ax.axhspan(p[1] - p[2], p[1] + p[2], color=colour, alpha=0.15)
    for planner in dict.fromkeys(planners):
        values = paper.get((metric, planner, flow), [])
        per_budget = sorted((it, m * scale) for it, m, _ in values if it is not None)
        if per_budget and budget == "iterations":
            ax.plot([p[0] for p in per_budget], [p[1] for p in per_budget], "--", marker="x",
                    color=COLOURS.get(planner), alpha=0.8,
                    label=f"paper: {NAMES.get(planner, planner)}")
        for it, m, _ in values:
            if it is None:
                ax.plot(span, [m * scale] * 2, "--", color=COLOURS.get(planner), alpha=0.8,
                        label=f"paper: {NAMES.get(planner, planner)}")
    if filled:
        ax.plot([p[0] for p in filled], [p[1] for p in filled], "s", markersize=11,
                markerfacecolor="none", markeredgecolor="black",
                label="road filled: runs ended early")
    if xs:
        ax.set_xscale("log")
    if count:
        ax.set_yscale("symlog", linthresh=1.0)
        ax.set_ylim(bottom=0)
    ax.set_xlabel("MCTS iterations per decision" if budget == "iterations"
                  else "time budget per decision (s)")
    ax.set_ylabel(LABELS.get(metric, metric) + " (mean +- sd over seeds)")
    title = f"{LABELS.get(metric, metric)}, {fmt(flow)} veh/h, {fmt(duration)} s runs"
    if metric == "collisions" and not math.isclose(duration, 3600.0) and any(
            m == metric and f == flow for m, _, f in paper):
        title += f"\n(paper's counts per 3600 s scaled by {fmt(duration)}/3600)"
    ax.set_title(title)
    ax.grid(True, which="both", alpha=0.3)
    # Beside the axes, so that it hides no point.
    ax.legend(fontsize=8, loc="upper left", bbox_to_anchor=(1.01, 1.0), borderaxespad=0.0)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


if __name__ == "__main__":
    main()
