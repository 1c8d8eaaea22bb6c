#!/usr/bin/python3
"""The compute of a sweep, planner by planner: shards done and the sum of their wall_time_s.

usage: scripts/grid_compute.py RESULTS.csv [--before RESULTS.csv] [--cores C]

RESULTS.csv is a merged sweep (scripts/sweep merge); --before another one (e.g. the same grid
run earlier) gets its own columns. The issue-32 measure of a grid is the sum of its shards'
wall_time_s (each shard alone on a core), in hours, and that sum over the machine's cores
(--cores, default 2). "done of N" counts against the paper grid's shards (105 per searching
planner, 15 for nn).
Standard library only; prints a markdown table to stdout.
"""
import argparse
import collections
import csv
import sys

ORDER = ["mcts", "mcts-nudging", "nn-mcts", "nn"]
NAMES = {"mcts": "MCTS (front only)", "mcts-nudging": "MCTS (nudging)", "nn-mcts": "NN-MCTS",
         "nn": "NN alone"}
PAPER_GRID = {"mcts": 105, "mcts-nudging": 105, "nn-mcts": 105, "nn": 15}


def load(path):
    counts, hours = collections.Counter(), collections.Counter()
    try:
        with open(path, newline="") as f:
            for row in csv.DictReader(f):
                if "wall_time_s" not in row or "planner" not in row:
                    sys.exit(f"grid_compute.py: {path} has no planner and wall_time_s columns: "
                             "allowed a results.csv of scripts/sweep merge")
                counts[row["planner"]] += 1
                hours[row["planner"]] += float(row["wall_time_s"]) / 3600.0
    except OSError as e:
        sys.exit(f"grid_compute.py: {path}: {e.strerror}")
    return counts, hours


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("results")
    ap.add_argument("--before")
    ap.add_argument("--cores", type=int, default=2)
    args = ap.parse_args()
    if args.cores < 1:
        sys.exit(f"grid_compute.py: --cores {args.cores}: allowed an integer >= 1")
    counts, hours = load(args.results)
    before = load(args.before) if args.before else None
    planners = [p for p in ORDER if p in counts or (before and p in before[0])]
    planners += sorted(p for p in counts if p not in planners)
    head = "| planner | shards done | shard time |"
    rule = "|---|---:|---:|"
    if before:
        head += " before: shards | shard time |"
        rule += "---:|---:|"
    print(head)
    print(rule)
    for p in planners + ["all"]:
        n = sum(counts.values()) if p == "all" else counts[p]
        h = sum(hours.values()) if p == "all" else hours[p]
        planned = sum(PAPER_GRID.values()) if p == "all" else PAPER_GRID.get(p)
        done = f"{n} of {planned}" if planned else str(n)
        line = f"| {NAMES.get(p, p) if p != 'all' else 'all'} | {done} | {h:.2f} h |"
        if before:
            bn = sum(before[0].values()) if p == "all" else before[0][p]
            bh = sum(before[1].values()) if p == "all" else before[1][p]
            line += f" {bn} | {bh:.2f} h |"
        print(line)
    total = sum(hours.values())
    print(f"\nShard time {total:.2f} h, {total / args.cores:.2f} h of a {args.cores}-core machine.")


if __name__ == "__main__":
    main()
