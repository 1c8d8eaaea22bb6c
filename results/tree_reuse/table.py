#!/usr/bin/env python3
"""Tree-reuse study: per-run CSV and the mean +- sd table from the runs' summary.json files.
Usage: table.py RUN_DIR (the folder of study.sh's r_i<iterations>_s<seed>_<mode> runs)."""
import csv, glob, json, os, re, statistics, sys

root = sys.argv[1] if len(sys.argv) > 1 else "."
rows = []
for f in sorted(glob.glob(os.path.join(root, "r_*/summary.json"))):
    m = re.match(r"r_i(\d+)_s(\d+)_(\w+)$", os.path.basename(os.path.dirname(f)))
    s = json.load(open(f))
    rows.append({"iterations": int(m[1]), "seed": int(m[2]), "reuse": m[3],
                 "decisions": s["decisions"], "reused_decisions": s["reused_decisions"],
                 "collisions": s["collisions"], "gap_collisions": s["safety"]["gap_collisions"],
                 "ttc_events": s["safety"]["ttc_events"], "mean_speed_mps": s["mean_speed_mps"],
                 "mean_delay_s": s["mean_delay_s"], "mean_decision_us": s["mean_decision_us"]})
with open(os.path.join(os.path.dirname(os.path.abspath(__file__)), "runs.csv"), "w", newline="") as out:
    w = csv.DictWriter(out, fieldnames=list(rows[0]))
    w.writeheader()
    w.writerows(rows)
order = ["off", "exact", "mild", "any"]
groups = {}
for r in rows:
    groups.setdefault((r["iterations"], r["reuse"]), []).append(r)
def ms(g, k, fmt):
    v = [r[k] for r in g]
    return (fmt % statistics.mean(v)) + " ± " + (fmt % statistics.stdev(v))
print("| iterations | reuse | runs | reused decisions | collisions | gap collisions | TTC events | mean speed (m/s) | mean delay (s) | mean decision (µs) |")
print("|---:|---|---:|---:|---:|---:|---:|---:|---:|---:|")
for (it, mode) in sorted(groups, key=lambda k: (k[0], order.index(k[1]))):
    g = groups[(it, mode)]
    share = 100 * sum(r["reused_decisions"] for r in g) / sum(r["decisions"] for r in g)
    print(f"| {it} | {mode} | {len(g)} | {share:.3f} % | {ms(g,'collisions','%.1f')} | {ms(g,'gap_collisions','%.1f')} | "
          f"{ms(g,'ttc_events','%.1f')} | {ms(g,'mean_speed_mps','%.3f')} | {ms(g,'mean_delay_s','%.3f')} | {ms(g,'mean_decision_us','%.1f')} |")
