#!/usr/bin/python3
"""Tables of scripts/boundary-training.sh (issue 33, the boundary inputs): for every planner,
scene and flow, each model's mean over the seeds of the overlaps, gap collisions, boundary
events and mean speed, and for the on-ramp the ramp vehicles not merged; then per planner the
sums over the trained scenes (narrowing, on-ramp), the hold-out scenes (holdout-*) and the open
road.

usage: scripts/boundary_tables.py NAME=RESULTS.csv [NAME=RESULTS.csv ...]
Each RESULTS.csv is a results.csv of scripts/sweep merge with a scene column. Standard library
only."""
import csv
import sys

NEED = {"planner", "scene", "flow_veh_per_h", "seed", "collisions", "safety.gap_collisions",
        "boundary_events", "mean_speed_mps"}
PLANNERS = {"nn-mcts": "NN-MCTS, 100 iterations", "nn": "NN alone"}


def load(path):
    try:
        with open(path, newline="") as f:
            rows = list(csv.DictReader(f))
    except OSError as e:
        sys.exit(f"boundary_tables.py: {path}: {e.strerror}; allowed a results.csv of scripts/sweep merge")
    if not rows or not NEED <= set(rows[0]):
        sys.exit(f"boundary_tables.py: {path}: no rows with the columns {sorted(NEED)}")
    return rows


def mean(rows, key):
    values = [float(r[key]) for r in rows if r.get(key, "") != ""]
    return sum(values) / len(values) if values else float("nan")


def group(scene):
    if scene == "open":
        return "open road"
    return "hold-out" if scene.startswith("holdout") else "trained"


def main(argv):
    if not argv or any("=" not in a for a in argv):
        sys.exit("usage: boundary_tables.py NAME=RESULTS.csv [NAME=RESULTS.csv ...]")
    models = [(a.split("=", 1)[0], load(a.split("=", 1)[1])) for a in argv]
    names = [n for n, _ in models]
    scenes = sorted({r["scene"] for _, rows in models for r in rows},
                    key=lambda s: (["open road", "trained", "hold-out"].index(group(s)), s))
    flows = sorted({int(r["flow_veh_per_h"]) for _, rows in models for r in rows})
    print("Means over the seeds, each cell overlaps / gap collisions / boundary events / mean "
          "speed (m/s); on the on-ramp also the ramp vehicles not merged by the end of the area.\n")
    for planner, title in PLANNERS.items():
        print(f"### {title}\n")
        print("| scene | flow (veh/h) | " + " | ".join(names) + " |")
        print("|---|---:|" + "---|" * len(names))
        sums = {n: {} for n in names}
        for scene in scenes:
            for flow in flows:
                line = f"| {scene} | {flow} |"
                for name, rows in models:
                    rs = [r for r in rows if r["planner"] == planner and r["scene"] == scene
                          and int(r["flow_veh_per_h"]) == flow]
                    if not rs:
                        line += " - |"
                        continue
                    o, g, b = (mean(rs, k) for k in ("collisions", "safety.gap_collisions",
                                                      "boundary_events"))
                    cell = f" {o:.1f} / {g:.1f} / {b:.1f} / {mean(rs, 'mean_speed_mps'):.2f}"
                    if "entrances.ramp.not_merged" in rs[0]:
                        nm = mean(rs, "entrances.ramp.not_merged")
                        if nm == nm:  # not nan: the scene has the ramp
                            cell += f", not merged {nm:.1f}"
                    line += cell + " |"
                    s = sums[name].setdefault(group(scene), [0.0, 0.0, 0.0])
                    s[0] += o
                    s[1] += g
                    s[2] += b
                print(line)
        print()
        print("| sums of the means | " + " | ".join(names) + " |")
        print("|---|" + "---|" * len(names))
        for g in ["open road", "trained", "hold-out"]:
            cells = []
            for n in names:
                s = sums[n].get(g)
                cells.append("-" if s is None else f"{s[0]:.1f} / {s[1]:.1f} / {s[2]:.1f}")
            print(f"| {g}: overlaps / gap collisions / boundary events | " + " | ".join(cells) + " |")
        print()


if __name__ == "__main__":
    main(sys.argv[1:])
