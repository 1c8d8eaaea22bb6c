#!/usr/bin/env python3
"""Plots a highway trajectories.csv as the paper's three trajectory figures.

For the chosen vehicle ids, over time-steps: lateral position p_y (m), longitudinal speed v_x
(m/s) and lateral speed v_y (m/s), one PNG each (paper section "Simulation Execution Example
and Vehicle Trajectories").

    python3 scripts/plot_trajectories.py OUT/trajectories.csv --ids 40 42 43 --out-dir OUT

Needs python3 and matplotlib only (Debian: python3-matplotlib); uses the Agg backend, so no
display is needed.
"""
import argparse
import csv
import gzip
import os
import sys

try:
    import matplotlib
except ImportError:
    sys.exit(f"plot_trajectories: matplotlib is not installed for {sys.executable}; install "
             "python3-matplotlib (Debian) and run with /usr/bin/python3")

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

FIGURES = [
    ("y_m", "Lateral position $p_y$ (m)", "lateral_position.png"),
    ("vx_mps", "Longitudinal speed $v_x$ (m/s)", "longitudinal_speed.png"),
    ("vy_mps", "Lateral speed $v_y$ (m/s)", "lateral_speed.png"),
]
REQUIRED = ["time_s", "id", "y_m", "vx_mps", "vy_mps"]


def read(path, ids):
    """Returns {id: {"step": [...], "y_m": [...], ...}} for the wanted ids."""
    series = {i: {"step": [], "desired": None, **{c: [] for c, _, _ in FIGURES}} for i in ids}
    opener = gzip.open if path.endswith(".gz") else open  # highway --gzip
    with opener(path, "rt", newline="") as f:
        reader = csv.DictReader(f)
        missing = [c for c in REQUIRED if c not in (reader.fieldnames or [])]
        if missing:
            sys.exit(f"plot_trajectories: {path}: missing columns {', '.join(missing)}")
        first_time = None
        step_s = None
        for row in reader:
            t = float(row["time_s"])
            if first_time is None:
                first_time = t
            vid = int(row["id"])
            if vid not in series:
                continue
            s = series[vid]
            if "step" in row and row["step"] != "":
                step = int(row["step"])
            else:  # older files: derive the step from the time
                if step_s is None and t > first_time:
                    step_s = t - first_time
                step = round((t - first_time) / step_s) if step_s else 0
            s["step"].append(step)
            for c, _, _ in FIGURES:
                s[c].append(float(row[c]))
            if s["desired"] is None and row.get("desired_speed_mps"):
                s["desired"] = float(row["desired_speed_mps"])
    return series


def main():
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("trajectories", help="trajectories.csv (or .csv.gz) written by highway --out DIR")
    p.add_argument("--ids", type=int, nargs="+", default=[40, 42, 43], help="vehicle ids")
    p.add_argument("--out-dir", default=None, help="where the PNGs go (default: the CSV's dir)")
    p.add_argument("--prefix", default="", help="prefix of the PNG file names")
    args = p.parse_args()

    series = read(args.trajectories, args.ids)
    empty = [i for i, s in series.items() if not s["step"]]
    if len(empty) == len(args.ids):
        sys.exit(f"plot_trajectories: none of the ids {args.ids} is in {args.trajectories}")
    for i in empty:
        print(f"plot_trajectories: id {i} not found, skipped", file=sys.stderr)
    out_dir = args.out_dir or os.path.dirname(os.path.abspath(args.trajectories))
    os.makedirs(out_dir, exist_ok=True)
    for column, label, name in FIGURES:
        fig, ax = plt.subplots(figsize=(9, 4.5))
        for vid in args.ids:
            s = series[vid]
            if not s["step"]:
                continue
            tag = f"vehicle {vid}"
            if s["desired"] is not None:
                tag += f" ($v_d$ = {s['desired']:.0f} m/s)"
            ax.plot(s["step"], s[column], label=tag, linewidth=1.5)
        ax.set_xlabel("Time (time-steps)")
        ax.set_ylabel(label)
        ax.grid(True, alpha=0.3)
        ax.legend()
        fig.tight_layout()
        path = os.path.join(out_dir, args.prefix + name)
        fig.savefig(path, dpi=120)
        plt.close(fig)
        print(path)


if __name__ == "__main__":
    main()
