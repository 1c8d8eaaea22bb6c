#!/usr/bin/python3
"""Gate tables of scripts/incident-training.sh: per scene and flow, the mean overlaps, gap
collisions and mean speed over the seeds of each model's gating run, and the totals with the
gate's verdict (make-model.sh's rule: no more gap collisions and overlaps than the first model,
a mean speed no more than 0.1 m/s lower).

usage: scripts/incident_tables.py NAME=RESULTS.csv [NAME=RESULTS.csv ...]
The first model is the reference of the verdict. Standard library only."""
import csv
import sys
from collections import defaultdict


def load(path):
    try:
        with open(path, newline="") as f:
            rows = list(csv.DictReader(f))
    except OSError as e:
        sys.exit(f"incident_tables.py: {path}: {e.strerror}; allowed a results.csv of scripts/sweep merge")
    need = {"scene", "flow_veh_per_h", "seed", "collisions", "safety.gap_collisions", "mean_speed_mps"}
    if not rows or not need <= set(rows[0]):
        sys.exit(f"incident_tables.py: {path}: no rows with the columns {sorted(need)}")
    return rows


def main(argv):
    if not argv or any("=" not in a for a in argv):
        sys.exit("usage: incident_tables.py NAME=RESULTS.csv [NAME=RESULTS.csv ...]")
    models = [(a.split("=", 1)[0], load(a.split("=", 1)[1])) for a in argv]
    cells = sorted({(r["scene"], int(r["flow_veh_per_h"])) for _, rows in models for r in rows})
    print("| scene | flow (veh/h) | " + " | ".join(f"{n}: overlaps / gap collisions / speed (m/s)" for n, _ in models) + " |")
    print("|---|---:|" + "---:|" * len(models))
    totals = []
    for name, rows in models:
        totals.append({"overlaps": sum(int(r["collisions"]) for r in rows),
                       "gaps": sum(int(r["safety.gap_collisions"]) for r in rows),
                       "speed": sum(float(r["mean_speed_mps"]) for r in rows) / len(rows),
                       "runs": len(rows)})
    for scene, flow in cells:
        line = f"| {scene} | {flow} |"
        for _, rows in models:
            rs = [r for r in rows if r["scene"] == scene and int(r["flow_veh_per_h"]) == flow]
            if not rs:
                line += " - |"
                continue
            n = len(rs)
            o = sum(int(r["collisions"]) for r in rs) / n
            g = sum(int(r["safety.gap_collisions"]) for r in rs) / n
            v = sum(float(r["mean_speed_mps"]) for r in rs) / n
            line += f" {o:.1f} / {g:.1f} / {v:.2f} |"
        print(line)
    line = "| **all runs (sums; mean speed)** | |"
    for t in totals:
        line += f" {t['overlaps']} / {t['gaps']} / {t['speed']:.3f} ({t['runs']} runs) |"
    print(line)
    ref = totals[0]
    print()
    for (name, _), t in zip(models[1:], totals[1:]):
        kept = t["gaps"] <= ref["gaps"] and t["overlaps"] <= ref["overlaps"] and t["speed"] >= ref["speed"] - 0.1
        print(f"- {name}: overlaps {t['overlaps']} against {ref['overlaps']}, gap collisions "
              f"{t['gaps']} against {ref['gaps']}, mean speed {t['speed']:.3f} against {ref['speed']:.3f} m/s: "
              f"{'kept' if kept else 'not kept'} by the gate")


if __name__ == "__main__":
    main(sys.argv[1:])
