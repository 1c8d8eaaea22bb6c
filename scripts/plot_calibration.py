#!/usr/bin/env python3
"""Plots a calibration report written by nn_train --calibration (format "lfmcts-calibration").

usage: scripts/plot_calibration.py REPORT.json [--out-prefix PREFIX]

Writes PREFIX_reliability.png (accuracy per confidence bin against the diagonal of perfect
calibration, as in Guo et al. 2017 and the paper's appendix A) and PREFIX_histogram.png (the
number of samples per confidence bin). PREFIX defaults to the report's path without ".json".
"""
import argparse
import json
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("report", help="calibration report JSON")
    parser.add_argument("--out-prefix", help="output path prefix")
    args = parser.parse_args()
    try:
        with open(args.report, encoding="utf-8") as f:
            report = json.load(f)
    except (OSError, json.JSONDecodeError) as e:
        print(f"plot_calibration: error: {args.report}: {e}", file=sys.stderr)
        return 2
    if report.get("format") != "lfmcts-calibration":
        print(f"plot_calibration: error: {args.report}: not an lfmcts-calibration report",
              file=sys.stderr)
        return 2
    prefix = args.out_prefix or (args.report[:-5] if args.report.endswith(".json") else args.report)
    bins = report["reliability_diagram"]
    lower = [b["lower"] for b in bins]
    width = [b["upper"] - b["lower"] for b in bins]
    centres = [lo + w / 2 for lo, w in zip(lower, width)]

    fig, ax = plt.subplots(figsize=(5, 5))
    ax.bar(lower, [b["accuracy"] for b in bins], width=width, align="edge", edgecolor="black",
           color="tab:blue", label="accuracy")
    gaps = [b["mean_confidence"] - b["accuracy"] if b["count"] else 0 for b in bins]
    ax.bar(lower, gaps, bottom=[b["accuracy"] for b in bins], width=width, align="edge",
           edgecolor="tab:red", color="tab:red", alpha=0.3, label="gap to mean confidence")
    ax.plot([0, 1], [0, 1], "k--", label="perfect calibration")
    ax.set_xlim(0, 1)
    ax.set_ylim(0, 1)
    ax.set_xlabel("confidence")
    ax.set_ylabel("accuracy")
    ax.set_title(f"Reliability diagram (n = {report['samples']}, "
                 f"ECE = {report['expected_calibration_error']:.3f})")
    ax.legend(loc="upper left")
    fig.tight_layout()
    fig.savefig(prefix + "_reliability.png", dpi=120)
    plt.close(fig)

    fig, ax = plt.subplots(figsize=(6, 4))
    ax.bar(centres, report["confidence_histogram"]["counts"], width=width, edgecolor="black",
           color="tab:blue")
    ax.axvline(report["accuracy"], color="k", linestyle="--", label="accuracy")
    ax.axvline(report["mean_confidence"], color="tab:red", linestyle=":", label="mean confidence")
    ax.set_xlim(0, 1)
    ax.set_xlabel("confidence")
    ax.set_ylabel("samples")
    ax.set_title("Confidence histogram")
    ax.legend()
    fig.tight_layout()
    fig.savefig(prefix + "_histogram.png", dpi=120)
    plt.close(fig)
    print(f"wrote {prefix}_reliability.png and {prefix}_histogram.png")
    return 0


if __name__ == "__main__":
    sys.exit(main())
