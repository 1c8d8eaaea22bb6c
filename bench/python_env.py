#!/usr/bin/python3
"""Speed of the Python environments (issue 34; reported in docs/python.md).

  PYTHONPATH=build/release/python /usr/bin/python3 bench/python_env.py \
      [--highway build/release/apps/highway] [--duration 300] [--repeats 5] [--json FILE]

Three measures, each on the default road (500 m) at 9400 veh/h, simulation.duration_s long:
  1. HighwayParallelEnv with every agent driven from Python by the neutral action (7), the
     action dict built each step ({a: 7 for a in env.agents}): steps per second;
  2. the same environment with every agent driven by the built-in MCTS (nudging) at 30 and
     100 iterations (env.step({})): steps per second;
  3. the overhead of 2 over the same run without Python in the loop: lfmcts.run() (the
     highway binary's run, in this process) and, with --highway, the binary itself
     (`highway --quiet --config FILE`, process start and its summary.json included).
Medians over the repeats; the runs of one repeat go one after another, so that each ratio
compares runs made under the same load (env / run per repeat, then the median).
"""

import argparse
import json
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import lfmcts


def config(duration_s, kind=None, iterations=None):
    c = {
        "simulation": {"duration_s": duration_s, "seed": 1},
        "demand": {"flow_veh_per_h": 9400},
        "output": {"trajectories": False, "fcd": False},
    }
    if kind:
        c["planner"] = {"kind": kind, "iterations": iterations}
    return c


def env_loop(c, neutral):
    """Steps a HighwayParallelEnv run to its end: every agent given the neutral action (the
    dict built each step) or none (the planner drives). Returns (wall s, steps, summary)."""
    env = lfmcts.HighwayParallelEnv(c)
    env.reset(seed=1)
    steps = 0
    start = time.perf_counter()
    while env.agents:
        env.step({a: 7 for a in env.agents} if neutral else {})
        steps += 1
    wall = time.perf_counter() - start
    return wall, steps, env.summary()


def in_process_run(c):
    start = time.perf_counter()
    summary = lfmcts.run(c)
    return time.perf_counter() - start, summary


def binary_run(highway, c, folder):
    path = Path(folder) / "config.json"
    path.write_text(json.dumps(c))
    out = Path(tempfile.mkdtemp(dir=folder))
    start = time.perf_counter()
    subprocess.run(
        [highway, "--quiet", "--config", str(path), "--out", str(out)],
        check=True,
        stdout=subprocess.DEVNULL,
    )
    return time.perf_counter() - start


def main():
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--highway", help="the highway binary, to time it too")
    parser.add_argument("--duration", type=float, default=300.0, help="simulated s per run")
    parser.add_argument("--repeats", type=int, default=5)
    parser.add_argument("--json", help="write the medians here as JSON")
    args = parser.parse_args()
    if args.repeats < 1 or not args.duration > 0:
        parser.error("--repeats >= 1 and --duration > 0")

    results = {"duration_s": args.duration, "repeats": args.repeats, "cases": {}}
    neutral = []
    for _ in range(args.repeats):
        wall, steps, summary = env_loop(config(args.duration), neutral=True)
        neutral.append(steps / wall)
    results["cases"]["python_neutral"] = {
        "steps_per_s": statistics.median(neutral),
        "vehicles_per_step": summary["vehicle_steps"] / summary["steps"],
    }
    with tempfile.TemporaryDirectory() as folder:
        for iterations in (30, 100):
            c = config(args.duration, "mcts-nudging", iterations)
            env_rate, ratios, binary_ratios, runs, binaries = [], [], [], [], []
            for _ in range(args.repeats):
                wall, steps, summary = env_loop(c, neutral=False)
                run_wall, run_summary = in_process_run(c)
                assert run_summary["collisions"] == summary["collisions"]  # the same run
                env_rate.append(steps / wall)
                ratios.append(wall / run_wall)
                runs.append(run_wall)
                if args.highway:
                    b = binary_run(args.highway, c, folder)
                    binaries.append(b)
                    binary_ratios.append(wall / b)
            case = {
                "steps_per_s": statistics.median(env_rate),
                "vehicles_per_step": summary["vehicle_steps"] / summary["steps"],
                "run_wall_s": statistics.median(runs),
                "env_over_run": statistics.median(ratios),
            }
            if args.highway:
                case["binary_wall_s"] = statistics.median(binaries)
                case["env_over_binary"] = statistics.median(binary_ratios)
            results["cases"][f"mcts_nudging_{iterations}"] = case

    print(f"{'case':<20} {'steps/s':>10} {'veh/step':>9} {'env/run':>8} {'env/binary':>11}")
    for name, case in results["cases"].items():
        ratio = f"{case['env_over_run']:.3f}" if "env_over_run" in case else "-"
        binary = f"{case['env_over_binary']:.3f}" if "env_over_binary" in case else "-"
        print(
            f"{name:<20} {case['steps_per_s']:>10.0f} {case['vehicles_per_step']:>9.1f} "
            f"{ratio:>8} {binary:>11}"
        )
    if args.json:
        Path(args.json).write_text(json.dumps(results, indent=2) + "\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())
