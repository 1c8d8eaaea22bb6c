#!/usr/bin/env python3
"""The tables of issue 30's robustness study (docs/results.md, "Robust guidance") from the
merged results.csv of its sweeps (scripts/robustness.sh; committed as results/robust/*.csv).

usage: robust_tables.py OUT.md CSV...

Each CSV is named after its grid (scripts/grids/<grid>.json), which says what its planners
are: robust (MCTS (nudging), the default NN-MCTS, NN alone), robust-fpu (NN-MCTS under the
earlier first-play rules), robust-alphazero, robust-mix (the default with planner.prior_mix), robust-dead-ends (the default
with planner.avoid_dead_ends), robust-front, robust-holdout and
robust-holdout-before (the hold-out scenes), robust-seeds (seeds 4-13 of MCTS (nudging) and the
default at 100 iterations in three cells, merged into those cells with seeds 1-3), robust-proven
(the default with planner.avoid_proven_losses, those three cells, seeds 1-13), robust-widening
(the default with planner.full_widening_visits at 40 instead of 20). Counts are per run (300 s): overlaps (rectangles
that touch) with the seeds' values in brackets, gap collisions (bumper gap below 2.5 m in
lateral overlap) and the mean speed, means over the seeds.
"""

import csv
import os
import statistics
import sys
from collections import defaultdict

SCENES = ["stopped-mid", "stopped-right", "stopped-left", "slow5", "slow12", "two-slow", "truck",
          "hard-brake", "cut-across", "holdout-stopped", "holdout-two-stopped", "holdout-slow"]
ORDER = ["MCTS (nudging)", "NN-MCTS (default)", "NN-MCTS, earlier default",
         "NN-MCTS, unvisited first", "NN-MCTS, AlphaZero PUCT", "NN-MCTS, prior mix 0.1",
         "NN-MCTS, prior mix 0.25", "NN-MCTS, prior mix 0.5", "NN-MCTS, dead-end check",
         "NN-MCTS, proven-loss solver", "NN-MCTS, widening at 40 visits",
         "NN alone", "MCTS (front only)"]
REFERENCE = "MCTS (nudging)"
DEFAULT = "NN-MCTS (default)"


def label(grid, row):
    p = row["planner"]
    if p == "mcts-nudging":
        return "MCTS (nudging)"
    if p == "nn":
        return "NN alone"
    if p == "mcts":
        return "MCTS (front only)"
    if grid in ("robust-fpu", "robust-holdout-before"):
        if row.get("planner.fpu_mode", "relative") == "unvisited_first":
            return "NN-MCTS, unvisited first"
        return "NN-MCTS, earlier default"
    if grid == "robust-alphazero":
        return "NN-MCTS, AlphaZero PUCT"
    if grid == "robust-mix":
        return f"NN-MCTS, prior mix {row['planner.prior_mix']}"
    if grid == "robust-dead-ends":
        return "NN-MCTS, dead-end check"
    if grid == "robust-proven":
        return "NN-MCTS, proven-loss solver"
    if grid == "robust-widening":
        return "NN-MCTS, widening at %d visits" % int(float(row["planner.full_widening_visits"]))
    return DEFAULT


def num(row, key):
    v = row.get(key, "")
    try:
        return float(v)
    except ValueError:
        return None


def main(argv):
    if len(argv) < 3:
        sys.stderr.write(__doc__)
        return 2
    out, paths = argv[1], argv[2:]
    # cells[(scene, flow)][(label, iterations)] = list of (seed, overlaps, gap, speed)
    cells = defaultdict(lambda: defaultdict(list))
    for path in paths:
        grid = os.path.basename(path)[:-4]
        with open(path, newline="") as f:
            for row in csv.DictReader(f):
                it = row.get("iterations") or ""
                key = (label(grid, row), int(float(it)) if it else None)
                cells[(row["scene"], int(float(row["flow_veh_per_h"])))][key].append(
                    (int(float(row["seed"])), num(row, "collisions"),
                     num(row, "safety.gap_collisions"), num(row, "mean_speed_mps")))
    lines = ["# Robustness study (issue 30)", "",
             "Made by `scripts/robust_tables.py` from " + ", ".join(
                 "`" + os.path.basename(p) + "`" for p in paths) + ". Overlaps per 300 s run "
             "(the seeds' counts in brackets), gap collisions and mean speed (m/s), means over "
             "the seeds; `-`: not run yet. A cell lists as many seeds as ran (robust-seeds.csv adds seeds "
             "4-13 to a few cells at 100 iterations; a sum over scenes then mixes 13-seed and "
             "3-seed means).", ""]
    # Targets at 100 iterations against MCTS (nudging) at 100.
    lines += ["## The default NN-MCTS against MCTS (nudging), 100 iterations", "",
              "| scene | veh/h | MCTS (nudging) | NN-MCTS (default) | NN-MCTS, earlier default | "
              "mean no worse | no seed worse by > 2 | 1000 it no worse than 30 |",
              "|---|---:|---:|---:|---:|---|---|---|"]

    def seeds(rows):
        return {s: o for s, o, _, _ in rows}

    def fmt(rows):
        if not rows:
            return "-"
        rows = sorted(rows)
        return "%.2f (%s)" % (statistics.fmean(o for _, o, _, _ in rows),
                              ", ".join("%d" % o for _, o, _, _ in rows))

    for scene in SCENES:
        for flow in (5400, 9400):
            c = cells.get((scene, flow))
            if not c:
                continue
            ref, new, old = c.get((REFERENCE, 100), []), c.get((DEFAULT, 100), []), c.get(
                ("NN-MCTS, earlier default", 100), [])
            verdict = worst = more = "-"
            if ref and new:
                rm = statistics.fmean(o for _, o, _, _ in ref)
                nm = statistics.fmean(o for _, o, _, _ in new)
                verdict = "yes" if nm <= rm else "**no**"
                rs, ns = seeds(ref), seeds(new)
                common = [s for s in ns if s in rs]
                worst = "yes" if all(ns[s] - rs[s] <= 2 for s in common) else "**no**"
            lo, hi = c.get((DEFAULT, 30), []), c.get((DEFAULT, 1000), [])
            if lo and hi:
                more = "yes" if statistics.fmean(o for _, o, _, _ in hi) <= statistics.fmean(
                    o for _, o, _, _ in lo) else "**no**"
            lines.append("| %s | %d | %s | %s | %s | %s | %s | %s |" % (
                scene, flow, fmt(ref), fmt(new), fmt(old), verdict, worst, more))
    lines.append("")
    # Every planner, summed over the study scenes (not the hold-out ones), per flow and budget.
    study = [sc for sc in SCENES if not sc.startswith("holdout")]
    lines += ["## Every planner over the study scenes", "",
              "Overlaps per run summed over the %d study scenes (each scene's mean over the "
              "seeds), per flow; `-`: a scene not run yet at that budget." % len(study), "",
              "| planner | iterations | 5400 veh/h | 9400 veh/h |", "|---|---:|---:|---:|"]
    keys = set()
    for (scene, _), c in cells.items():
        if scene in study:
            keys |= set(c)
    for key in sorted(keys, key=lambda k: (ORDER.index(k[0]) if k[0] in ORDER else 99,
                                           k[1] or 0)):
        parts = []
        for flow in (5400, 9400):
            vals = []
            for scene in study:
                rows = cells.get((scene, flow), {}).get(key, [])
                vals.append(statistics.fmean(o for _, o, _, _ in rows) if rows else None)
            parts.append("-" if any(v is None for v in vals) else "%.1f" % sum(vals))
        lines.append("| %s | %s | %s |" % (key[0], key[1] if key[1] else "-", " | ".join(parts)))
    lines.append("")
    # Every cell, scene by scene.
    for scene in SCENES:
        flows = [f for f in (5400, 9400) if (scene, f) in cells]
        if not flows:
            continue
        lines += ["## " + scene, "",
                  "| planner | iterations | " + " | ".join(
                      "%d veh/h: overlaps | gap coll. | speed" % f for f in flows) + " |",
                  "|---|---:|" + "---:|---:|---:|" * len(flows)]
        keys = set()
        for f in flows:
            keys |= set(cells[(scene, f)])
        for key in sorted(keys, key=lambda k: (ORDER.index(k[0]) if k[0] in ORDER else 99,
                                               k[1] or 0)):
            parts = []
            for f in flows:
                rows = cells[(scene, f)].get(key, [])
                if not rows:
                    parts += ["-", "-", "-"]
                    continue
                parts += [fmt(rows), "%.1f" % statistics.fmean(g for _, _, g, _ in rows),
                          "%.1f" % statistics.fmean(v for _, _, _, v in rows)]
            lines.append("| %s | %s | %s |" % (key[0], key[1] if key[1] else "-",
                                                 " | ".join(parts)))
        lines.append("")
    tmp = out + ".tmp"
    with open(tmp, "w") as f:
        f.write("\n".join(lines))
    os.replace(tmp, out)
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
