#!/usr/bin/env python3
"""Tables of the network-precision study (issue 32 item 4; docs/results.md, "bf16 hidden layers").

    scripts/precision_tables.py [--out results/precision/tables.md] CSV...

Reads merged sweep results (scripts/sweep merge) of grids that vary planner.network_precision
(scripts/grids/precision-*.json) and writes, per cell (scene if any, flow, iterations), float32
against bf16: overlaps per run (the seeds in brackets), gap collisions and mean speed over the
seeds, and the binary's mean decision time; then the sums over the scenes per flow. Only the
Python standard library.
"""
import argparse
import collections
import csv
import statistics
import sys

PRECISION = "planner.network_precision"


def cells(rows):
    by = collections.defaultdict(list)
    for r in rows:
        key = (r.get("scene", ""), int(r["flow_veh_per_h"]), int(r["iterations"]))
        by[key, r[PRECISION]].append(r)
    return by


def column(rows, name):
    return [float(r[name]) for r in sorted(rows, key=lambda r: int(r["seed"]))]


def describe(rows):
    overlaps = column(rows, "collisions")
    return (
        f"{statistics.mean(overlaps):.2f} ({', '.join(str(int(v)) for v in overlaps)})",
        f"{statistics.mean(column(rows, 'safety.gap_collisions')):.1f}",
        f"{statistics.mean(column(rows, 'mean_speed_mps')):.3f}",
        f"{statistics.mean(column(rows, 'mean_decision_us')):.1f}",
    )


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("csv", nargs="+")
    ap.add_argument("--out", default="-")
    args = ap.parse_args()
    rows = []
    for path in args.csv:
        with open(path, newline="") as f:
            got = list(csv.DictReader(f))
        if got and PRECISION not in got[0]:
            sys.exit(f"precision_tables.py: {path} has no column {PRECISION}: allowed the merged "
                     "results of a grid that varies it (scripts/grids/precision-*.json)")
        rows += got
    by = cells(rows)
    keys = sorted({k for k, _ in by})
    out = [
        "# float32 and bf16 hidden layers (planner.network_precision)",
        "",
        "Made by `scripts/precision_tables.py` from " + ", ".join(f"`{p}`" for p in args.csv) +
        ". Overlaps per run (the seeds in brackets), gap collisions per run, mean speed (m/s) and "
        "the binary's mean decision time (us; runs on a shared machine, not a benchmark).",
        "",
        "| scene | veh/h | iterations | overlaps float32 | overlaps bf16 | gap coll. float32 / bf16 "
        "| speed float32 / bf16 | decision us float32 / bf16 |",
        "|---|---:|---:|---:|---:|---:|---:|---:|",
    ]
    sums = collections.defaultdict(lambda: [0.0, 0.0, 0.0, 0.0])
    worse = better = level = 0
    for key in keys:
        scene, flow, iterations = key
        f32, b16 = by.get((key, "float32")), by.get((key, "bf16"))
        if not f32 or not b16:
            continue
        a, b = describe(f32), describe(b16)
        out.append(f"| {scene or 'open road'} | {flow} | {iterations} | {a[0]} | {b[0]} | "
                   f"{a[1]} / {b[1]} | {a[2]} / {b[2]} | {a[3]} / {b[3]} |")
        group = ("hold-out" if scene.startswith("holdout") else "study" if scene else "open road",
                 flow, iterations)
        mo32 = statistics.mean(column(f32, "collisions"))
        mo16 = statistics.mean(column(b16, "collisions"))
        s = sums[group]
        s[0] += mo32
        s[1] += mo16
        s[2] += statistics.mean(column(f32, "safety.gap_collisions"))
        s[3] += statistics.mean(column(b16, "safety.gap_collisions"))
        worse += mo16 > mo32
        better += mo16 < mo32
        level += mo16 == mo32
    out += [
        "",
        "Sums over the scenes of each group (overlaps and gap collisions per run):",
        "",
        "| scenes | veh/h | iterations | overlaps float32 | overlaps bf16 | gap coll. float32 | "
        "gap coll. bf16 |",
        "|---|---:|---:|---:|---:|---:|---:|",
    ]
    for group in sorted(sums):
        s = sums[group]
        out.append(f"| {group[0]} | {group[1]} | {group[2]} | {s[0]:.2f} | {s[1]:.2f} | "
                   f"{s[2]:.1f} | {s[3]:.1f} |")
    out += ["", f"Cells where bf16 has more overlaps in the mean: {worse}; fewer: {better}; "
            f"as many: {level}.", ""]
    text = "\n".join(out)
    if args.out == "-":
        sys.stdout.write(text)
    else:
        with open(args.out, "w") as f:
            f.write(text)


if __name__ == "__main__":
    main()
