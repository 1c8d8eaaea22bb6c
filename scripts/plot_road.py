#!/usr/bin/python3
"""Draws a highway configuration's road from above: its boundaries (road.width_m or
road.profile), the entrances besides the main one with their cross-section and merge_by_m, and
the scripted vehicles. With --run DIR (a highway --out folder of the same configuration) it adds
the paths of the vehicles from trajectories.csv, coloured by the entrance they came in by.

    /usr/bin/python3 scripts/plot_road.py examples/scenarios/on_ramp.json \
        --run out/ramp --out docs/img/road-on_ramp.png

Needs matplotlib (scripts/install-deps.sh installs python3-matplotlib); Agg backend.
"""
import argparse
import csv
import json
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402


def boundaries(road):
    """(xs, right, left) of the road drawn from x = 0 to its length."""
    length = road.get("length_m", 500.0)
    points = road.get("profile")
    if not points:
        w = road.get("width_m", 10.2)
        return [0.0, length], [0.0, 0.0], [w, w]
    xs = [0.0] + [p["x_m"] for p in points if 0.0 < p["x_m"] < length] + [length]

    def at(x, key):
        if x <= points[0]["x_m"]:
            return points[0][key]
        for a, b in zip(points, points[1:]):
            if x <= b["x_m"]:
                f = (x - a["x_m"]) / (b["x_m"] - a["x_m"])
                return a[key] + f * (b[key] - a[key])
        return points[-1][key]

    return xs, [at(x, "right_m") for x in xs], [at(x, "left_m") for x in xs]


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("config", help="a highway configuration file (JSON)")
    ap.add_argument("--run", help="a highway --out folder of this configuration: draw its paths "
                    "(trips.csv names each vehicle's entrance in runs with entrances)")
    ap.add_argument("--out", required=True, help="the PNG file to write")
    ap.add_argument("--title", default=None, help="the figure's title (default: the file name)")
    args = ap.parse_args()
    try:
        with open(args.config) as f:
            cfg = json.load(f)
    except (OSError, ValueError) as e:
        sys.exit(f"plot_road.py: --config {args.config}: {e}")
    road = cfg.get("road", {})
    xs, right, left = boundaries(road)
    fig, ax = plt.subplots(figsize=(11, 3.0))
    ax.fill_between(xs, right, left, color="#3b3f46", zorder=0)
    ax.plot(xs, right, color="white", lw=1.0)
    ax.plot(xs, left, color="white", lw=1.0)
    entrances = cfg.get("entrances", [])
    colours = ["#4a90d9", "#e8a33d", "#6cc070", "#d9534f"]
    if args.run:
        entrance_of = {}
        try:
            with open(f"{args.run}/trips.csv") as f:
                for row in csv.DictReader(f):
                    entrance_of[row["id"]] = row.get("entrance", "main")
            paths = {}
            with open(f"{args.run}/trajectories.csv") as f:
                for row in csv.DictReader(f):
                    paths.setdefault(row["id"], ([], []))
                    paths[row["id"]][0].append(float(row["x_m"]))
                    paths[row["id"]][1].append(float(row["y_m"]))
        except (OSError, KeyError, ValueError) as e:
            sys.exit(f"plot_road.py: --run {args.run}: {e}")
        names = ["main"] + [e["name"] for e in entrances]
        for vid, (px, py) in paths.items():
            name = entrance_of.get(vid, "")
            k = names.index(name) if name in names else len(colours) - 1
            ax.plot(px, py, color=colours[k % len(colours)], lw=0.5, alpha=0.6, zorder=1)
    for k, e in enumerate(entrances, start=1):
        lo, hi = e.get("y_range_m") or (min(right), max(left))
        ax.plot([e["x_m"]] * 2, [lo, hi], color=colours[k % len(colours)], lw=2.5, zorder=2)
        ax.annotate(f"entrance \"{e['name']}\"", (e["x_m"], lo), xytext=(4, -12),
                    textcoords="offset points", fontsize=8)
        if e.get("merge_by_m") is not None:
            ax.plot([e["merge_by_m"]] * 2, [min(right), max(left)], color="#ffd400", lw=1.2,
                    ls="--", zorder=2)
            ax.annotate("merge by", (e["merge_by_m"], max(left)), xytext=(3, 2),
                        textcoords="offset points", fontsize=8)
    for v in cfg.get("vehicles", []):
        length, width = v.get("length_m", 3.5), v.get("width_m", 1.6)
        ax.add_patch(plt.Rectangle((v["x_m"] - length / 2, v["y_m"] - width / 2), length, width,
                                   color="#d9534f", zorder=3))
    ax.set_xlim(xs[0], xs[-1])
    ax.set_ylim(min(right) - 0.8, max(left) + 0.8)
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")
    ax.set_title(args.title or args.config.split("/")[-1], fontsize=10)
    fig.tight_layout()
    fig.savefig(args.out, dpi=110)


if __name__ == "__main__":
    main()
