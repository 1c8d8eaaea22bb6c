#!/usr/bin/env python3
"""The tables of the fair-entrance studies (issue 29, docs/results.md "The fair entrance"), from
the merged results.csv of their sweeps (scripts/sweep merge; committed as results/entrance/*.csv).

usage: entrance_tables.py OUT.md [--rules RULES.csv --baseline BASELINE.csv]
                                 [--study STUDY.csv] [--front FRONT.csv]
                                 [--capacity CAPACITY.csv] [--time TIME.csv]

Counts are per hour of simulated time (a shard's count x 3600 / its simulated time), mean +- sd
over the seeds; "served" is the smallest share of the arrivals that entered over the seeds.
Zones: "entr." is the entrance zone (x < metrics.entrance_zone_m, 50 m), "road" the rest
(docs/highway.md, the zone split). Every table says which rows it has; a CSV without the zone
columns (a run from before the split) shows "-" there.
"""

import argparse
import csv
import math
import statistics
import sys
from collections import defaultdict

PLANNER_NAMES = {
    "mcts": "MCTS (front only)",
    "mcts-nudging": "MCTS (nudging)",
    "nn-mcts": "NN-MCTS",
    "nn": "NN alone",
}
PLANNER_ORDER = ["mcts", "mcts-nudging", "nn-mcts", "nn"]


def read(path):
    with open(path, newline="") as f:
        return list(csv.DictReader(f))


def value(row, key):
    v = row.get(key, "")
    if v in ("", None):
        return None
    try:
        return float(v)
    except ValueError:
        return None


def per_hour(row, key):
    v = value(row, key)
    t = value(row, "simulated_time_s")
    if v is None or not t:
        return None
    return v * 3600.0 / t


def mean_sd(values, digits=1):
    values = [v for v in values if v is not None]
    if not values:
        return "-"
    m = statistics.fmean(values)
    if len(values) == 1:
        return f"{m:.{digits}f}"
    return f"{m:.{digits}f} ± {statistics.stdev(values):.{digits}f}"


def mean(values, digits=2):
    values = [v for v in values if v is not None]
    return f"{statistics.fmean(values):.{digits}f}" if values else "-"


def smallest(values, digits=3):
    values = [v for v in values if v is not None]
    return f"{min(values):.{digits}f}" if values else "-"


def rate_cell(rows, key):
    return mean_sd([per_hour(r, key) for r in rows])


def zone_pair(rows, key):
    return (rate_cell(rows, f"safety.zones.entrance.{key}") + " / " +
            rate_cell(rows, f"safety.zones.road.{key}"))


def jam_note(rows):
    full = [r for r in rows if value(r, "road_full_at_s") is not None]
    return f" (road full in {len(full)} of {len(rows)})" if full else ""


def group(rows, keys):
    g = defaultdict(list)
    for r in rows:
        g[tuple(r.get(k, "") for k in keys)].append(r)
    return g


def num_key(v):
    try:
        return (0, float(v.split()[0]) if isinstance(v, str) and v else float(v))
    except (ValueError, IndexError):
        return (1, v)


def rules_tables(out, rules, baseline):
    out.append("### Choosing the entrance's defaults (entrance-rules.json, entrance-baseline.json)\n")
    out.append("MCTS (nudging), 3 seeds x 300 s per row. Gap collisions and TTC events per hour, "
               "entrance zone / rest of the road; overlaps per hour; served = the smallest share "
               "of arrivals that entered; slowed = vehicles entered below 25 m/s (sum over "
               "seeds).\n")
    out.append("| veh/h | iterations | entrance rule | overlaps / h | gap collisions / h, entrance / "
               "road | TTC events / h, entrance / road | conflicts at birth | served | most "
               "waiting | slowed | speed (m/s) |")
    out.append("|---|---|---|---|---|---|---|---|---|---|---|")
    groups = {}
    for r in baseline:
        groups.setdefault((r["flow_veh_per_h"], r["iterations"], "gap (earlier)"), []).append(r)
    for r in rules:
        name = (f"safe, {r['demand.entry_speed']}, {r['demand.lateral_choice']}, "
                f"tau {float(r['demand.reaction_time_s']):g} s")
        groups.setdefault((r["flow_veh_per_h"], r["iterations"], name), []).append(r)

    def order(k):
        return (float(k[0]), int(k[1]), 0 if k[2].startswith("gap") else 1, k[2])

    for k in sorted(groups, key=order):
        rows = groups[k]
        slowed = sum(value(r, "slowed_entries") or 0 for r in rows)
        waiting = max(int(value(r, "max_insertion_backlog") or 0) for r in rows)
        out.append(
            f"| {float(k[0]):g} | {k[1]} | {k[2]} | {rate_cell(rows, 'collisions')} | "
            f"{zone_pair(rows, 'gap_collisions')} | {zone_pair(rows, 'ttc_events')} | "
            f"{mean_sd([value(r, 'safety.conflicts_at_birth') for r in rows])} | "
            f"{smallest([value(r, 'served_share') for r in rows])} | {waiting} | {slowed:g} | "
            f"{mean([value(r, 'mean_speed_mps') for r in rows])} |")
    out.append("")


def budget_of(r):
    if r.get("iterations"):
        return r["iterations"]
    if r.get("time_budget_s"):
        return f"{float(r['time_budget_s']) * 1e6:g} us"
    return ""


def study_tables(out, rows, title):
    out.append(f"### {title}\n")
    out.append("5 seeds x 600 s per row (unless the table says otherwise). Per hour: overlaps; "
               "gap collisions and TTC events, entrance zone / rest of the road; TET (s per "
               "hour), entrance / road. Speed and delay: means over the seeds; served: the "
               "smallest share of arrivals entered; decision: the mean decision time (us).\n")
    for flow in sorted({r["flow_veh_per_h"] for r in rows}, key=float):
        out.append(f"#### {float(flow):g} veh/h\n")
        out.append("| planner | iterations | seeds | overlaps / h | gap collisions / h, entrance / "
                   "road | TTC events / h, entrance / road | TET s/h, entrance / road | min gap (m) "
                   "| speed (m/s) | delay (s) | served | decision (us) |")
        out.append("|---|---|---|---|---|---|---|---|---|---|---|---|")
        g = group([r for r in rows if r["flow_veh_per_h"] == flow], ["planner"])
        for (planner,) in sorted(g, key=lambda k: PLANNER_ORDER.index(k[0])
                                 if k[0] in PLANNER_ORDER else 99):
            by_budget = defaultdict(list)
            for r in g[(planner,)]:
                by_budget[budget_of(r)].append(r)
            for b in sorted(by_budget, key=num_key):
                rs = by_budget[b]
                out.append(
                    f"| {PLANNER_NAMES.get(planner, planner)} | {b or '-'} | {len(rs)} | "
                    f"{rate_cell(rs, 'collisions')}{jam_note(rs)} | "
                    f"{zone_pair(rs, 'gap_collisions')} | {zone_pair(rs, 'ttc_events')} | "
                    f"{zone_pair(rs, 'tet_s')} | "
                    f"{smallest([value(r, 'safety.min_gap_m') for r in rs], 2)} | "
                    f"{mean([value(r, 'mean_speed_mps') for r in rs])} | "
                    f"{mean([value(r, 'mean_delay_s') for r in rs], 3)} | "
                    f"{smallest([value(r, 'served_share') for r in rs])} | "
                    f"{mean([value(r, 'mean_decision_us') for r in rs], 1)} |")
        out.append("")


def capacity_tables(out, rows):
    out.append("### The collision-free capacity (entrance-capacity.json)\n")
    out.append("3 seeds x 600 s per cell. A flow is collision-free for a planner and budget when "
               "no seed has an overlap and the mean gap collisions are below 1 per hour. The "
               "capacity is the highest such flow below which every measured flow is "
               "collision-free too; speed and served share at that flow.\n")
    out.append("| planner | iterations | collision-free capacity (veh/h) | speed there (m/s) | "
               "served there | flows measured: overlaps / h (gap collisions / h) |")
    out.append("|---|---|---|---|---|---|")
    g = defaultdict(lambda: defaultdict(list))
    for r in rows:
        g[(r["planner"], budget_of(r))][float(r["flow_veh_per_h"])].append(r)
    for key in sorted(g, key=lambda k: (PLANNER_ORDER.index(k[0]) if k[0] in PLANNER_ORDER
                                        else 99, num_key(k[1]))):
        flows = g[key]
        capacity = None
        all_free = True
        cells = []
        for f in sorted(flows):
            rs = flows[f]
            overlaps = [per_hour(r, "collisions") for r in rs]
            gaps = [per_hour(r, "safety.gap_collisions") for r in rs]
            free = all(o == 0 for o in overlaps) and statistics.fmean(gaps) < 1.0
            cells.append(f"{f:g}: {mean_sd(overlaps)} ({mean_sd(gaps)}){'' if len(rs) == 3 else f' n={len(rs)}'}")
            all_free = all_free and free
            if all_free:
                capacity = f
        if capacity is None:
            cap, spd, served = "below " + f"{min(flows):g}", "-", "-"
        else:
            rs = flows[capacity]
            cap = f"{capacity:g}"
            spd = mean([value(r, "mean_speed_mps") for r in rs])
            served = smallest([value(r, "served_share") for r in rs])
        out.append(f"| {PLANNER_NAMES.get(key[0], key[0])} | {key[1] or '-'} | {cap} | {spd} | "
                   f"{served} | {'; '.join(cells)} |")
    out.append("")


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("out")
    ap.add_argument("--rules")
    ap.add_argument("--baseline")
    ap.add_argument("--study")
    ap.add_argument("--front")
    ap.add_argument("--capacity")
    ap.add_argument("--time")
    a = ap.parse_args()
    out = ["# The fair entrance: tables (made by scripts/entrance_tables.py)", ""]
    if a.rules and a.baseline:
        rules_tables(out, read(a.rules), read(a.baseline))
    if a.study:
        study_tables(out, read(a.study), "The studies under the fair entrance (entrance-study.json)")
    if a.front:
        study_tables(out, read(a.front), "Front-only MCTS under the fair entrance (entrance-front.json)")
    if a.time:
        study_tables(out, read(a.time), "Equal wall time per decision (entrance-time.json; "
                     "the iterations column is the time budget)")
    if a.capacity:
        capacity_tables(out, read(a.capacity))
    with open(a.out, "w") as f:
        f.write("\n".join(out) + "\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())
