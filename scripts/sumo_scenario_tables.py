#!/usr/bin/python3
"""Tables of scripts/sumo-scenarios.sh: one row per bridge run (runs.csv) and the means over
seeds per cell (tables.md).

usage: scripts/sumo_scenario_tables.py RUNS_DIR --csv FILE --md FILE
"""
import argparse
import csv
import json
import pathlib
import re
import statistics
import sys

NAME = re.compile(r"^(sumo|mcts-nudging)_(ramp600|ramp2000|narrowing|open|netconvert)_f(\d+)_s(\d+)$")
COLUMNS = ["driver", "scene", "flow_veh_per_h", "ramp_flow_veh_per_h", "seed", "overlaps",
           "sumo_collisions", "gap_collisions", "ttc_events", "boundary_events",
           "inserted_outside", "entered", "exited", "ramp_entered", "ramp_merged",
           "ramp_not_merged", "mean_speed_mps", "mean_delay_s", "insertion_backlog",
           "wall_time_s"]


def row_of(path):
    m = NAME.match(path.parent.name)
    if not m:
        return None
    s = json.loads(path.read_text())
    ramp = s.get("entrances", {}).get("ramp", {})
    scene = m.group(2)
    return {
        "driver": "SUMO (SL2015)" if m.group(1) == "sumo" else "MCTS (nudging) 200",
        "scene": scene,
        "flow_veh_per_h": int(m.group(3)),
        "ramp_flow_veh_per_h": int(scene[4:]) if scene.startswith("ramp") else 0,
        "seed": int(m.group(4)),
        "overlaps": s["collisions_from_positions"],
        "sumo_collisions": s["collisions"],
        "gap_collisions": s["safety"]["gap_collisions"],
        "ttc_events": s["safety"]["ttc_events"],
        "boundary_events": s["boundary_events"],
        "inserted_outside": sum(s["inserted_outside"].values()),
        "entered": s["vehicles_entered"],
        "exited": s["vehicles_exited"],
        "ramp_entered": ramp.get("vehicles_entered", ""),
        "ramp_merged": ramp.get("merged", ""),
        "ramp_not_merged": ramp.get("not_merged", ""),
        "mean_speed_mps": round(s["mean_speed_mps"], 3),
        "mean_delay_s": round(s["mean_delay_s"], 3),
        "insertion_backlog": s["insertion_backlog"],
        "wall_time_s": round(s["wall_time_s"], 2),
    }


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("runs")
    ap.add_argument("--csv", required=True)
    ap.add_argument("--md", required=True)
    a = ap.parse_args()
    rows = [r for p in sorted(pathlib.Path(a.runs).glob("*/summary.json")) if (r := row_of(p))]
    if not rows:
        sys.exit(f"sumo_scenario_tables.py: no runs under {a.runs}")
    rows.sort(key=lambda r: (r["scene"], r["flow_veh_per_h"], r["driver"], r["seed"]))
    with open(a.csv, "w", newline="") as f:
        w = csv.DictWriter(f, COLUMNS)
        w.writeheader()
        w.writerows(rows)
    cells = {}
    for r in rows:
        cells.setdefault((r["scene"], r["flow_veh_per_h"], r["driver"]), []).append(r)
    mean = lambda rs, k: statistics.fmean(float(r[k]) for r in rs)
    out = ["# The scenarios in SUMO: SUMO's sublane drivers and MCTS (nudging) through the bridge",
           "",
           "Means over seeds of 300 s runs (scripts/sumo-scenarios.sh; one row per run in "
           "runs.csv). Overlaps and every other count are the bridge's own from positions; "
           "SUMO's own collision count is beside them. \"inserted outside\": vehicles SUMO "
           "inserted partly outside their entrance's range (lfmcts ones are moved inside).",
           ""]
    titles = {"ramp600": "on-ramp, ramp 600 veh/h", "ramp2000": "on-ramp, ramp 2000 veh/h",
              "narrowing": "narrowing",
              "netconvert": "the narrowing as netconvert builds a lane drop (closing on the "
                            "right; SUMO's drivers only)",
              "open": "the open road (one edge, one lane)"}
    for scene in titles:
        keys = sorted(k for k in cells if k[0] == scene)
        if not keys:
            continue
        ramp = scene.startswith("ramp")
        out += [f"## {titles[scene]}", ""]
        head = ["main veh/h", "driver", "seeds", "overlaps", "SUMO's collisions", "gap coll.",
                "TTC events", "boundary", "inserted outside"]
        if ramp:
            head += ["ramp entered", "merged", "not merged"]
        head += ["entered", "waiting at the end", "exited", "speed m/s", "delay s"]
        out += ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
        for k in keys:
            rs = cells[k]
            vals = [str(k[1]), k[2], str(len(rs))]
            vals += [f"{mean(rs, c):.1f}" for c in ("overlaps", "sumo_collisions",
                                                    "gap_collisions", "ttc_events",
                                                    "boundary_events", "inserted_outside")]
            if ramp:
                vals += [f"{mean(rs, c):.1f}" for c in ("ramp_entered", "ramp_merged",
                                                        "ramp_not_merged")]
            vals += [f"{mean(rs, c):.1f}" for c in ("entered", "insertion_backlog", "exited")]
            vals += [f"{mean(rs, 'mean_speed_mps'):.2f}",
                     f"{mean(rs, 'mean_delay_s'):.2f}"]
            out.append("| " + " | ".join(vals) + " |")
        out.append("")
    pathlib.Path(a.md).write_text("\n".join(out))


if __name__ == "__main__":
    main()
