#!/usr/bin/env python3
"""Is a difference in overlaps between two planners of issue 30's robustness study more than
noise? (docs/results.md, "Robust guidance"). Standard library only.

usage: robust_stats.py [--scene S]... [--flow F] [--iterations N] [--resamples R] [--out MD]
                       A B

A and B are the two sides, each PLANNER:CSV[,CSV...] (a `planner` column value and the merged
results/robust/<grid>.csv files to take its rows from), e.g.
nn-mcts:results/robust/robust.csv,results/robust/robust-seeds.csv. For each scene (default:
every scene both sides have) at the flow (default 9400 veh/h) and budget (default 100
iterations), it prints each side's per-seed overlaps (the `collisions` column), mean and sample
standard deviation; the difference of means A - B with
- Welch's t test (unequal variances, Welch-Satterthwaite degrees of freedom, two-sided p from
  the regularised incomplete beta function);
- a percentile bootstrap 95 % interval of the difference of means (each side resampled with
  replacement on its own, R resamples, default 10000, fixed seed 1);
- the seeds both sides ran, paired: the mean and sd of A - B per seed, the paired t test, and
  the issue's per-seed target (no seed worse by more than 2).
"within noise" means the bootstrap interval contains 0 and Welch's p >= 0.05.
A markdown table goes to --out (default: standard output).
"""

import argparse
import csv
import math
import os
import random
import statistics
import sys


def betacf(a, b, x):
    """Continued fraction of the incomplete beta function (Numerical Recipes, 6.4)."""
    tiny, eps = 1e-300, 3e-16
    qab, qap, qam = a + b, a + 1.0, a - 1.0
    c, d = 1.0, 1.0 - qab * x / qap
    d = 1.0 / (d if abs(d) > tiny else tiny)
    h = d
    for m in range(1, 1000):
        m2 = 2 * m
        aa = m * (b - m) * x / ((qam + m2) * (a + m2))
        d = 1.0 + aa * d
        d = 1.0 / (d if abs(d) > tiny else tiny)
        c = 1.0 + aa / c
        c = c if abs(c) > tiny else tiny
        h *= d * c
        aa = -(a + m) * (qab + m) * x / ((a + m2) * (qap + m2))
        d = 1.0 + aa * d
        d = 1.0 / (d if abs(d) > tiny else tiny)
        c = 1.0 + aa / c
        c = c if abs(c) > tiny else tiny
        delta = d * c
        h *= delta
        if abs(delta - 1.0) < eps:
            break
    return h


def betainc(a, b, x):
    """The regularised incomplete beta function I_x(a, b)."""
    if x <= 0.0:
        return 0.0
    if x >= 1.0:
        return 1.0
    front = math.exp(math.lgamma(a + b) - math.lgamma(a) - math.lgamma(b) + a * math.log(x) +
                     b * math.log(1.0 - x))
    if x < (a + 1.0) / (a + b + 2.0):
        return front * betacf(a, b, x) / a
    return 1.0 - front * betacf(b, a, 1.0 - x) / b


def t_two_sided(t, df):
    """P(|T| >= |t|) for Student's t with df degrees of freedom."""
    if math.isinf(t):
        return 0.0
    return betainc(df / 2.0, 0.5, df / (df + t * t))


def welch(a, b):
    """(t, df, p) of Welch's test of mean(a) - mean(b); None when both variances are 0."""
    va, vb = statistics.variance(a) / len(a), statistics.variance(b) / len(b)
    if va + vb == 0.0:
        return None
    t = (statistics.fmean(a) - statistics.fmean(b)) / math.sqrt(va + vb)
    df = (va + vb) ** 2 / (va * va / (len(a) - 1) + vb * vb / (len(b) - 1))
    return t, df, t_two_sided(t, df)


def paired(d):
    """(t, df, p) of the one-sample t test of mean(d) = 0; None when sd(d) is 0."""
    sd = statistics.stdev(d)
    if sd == 0.0:
        return None
    t = statistics.fmean(d) / (sd / math.sqrt(len(d)))
    return t, len(d) - 1, t_two_sided(t, len(d) - 1)


def bootstrap(a, b, resamples, rng):
    """A percentile 95 % interval of mean(a) - mean(b), each side resampled on its own."""
    diffs = sorted(
        statistics.fmean(rng.choices(a, k=len(a))) - statistics.fmean(rng.choices(b, k=len(b)))
        for _ in range(resamples))
    return diffs[int(0.025 * resamples)], diffs[int(math.ceil(0.975 * resamples)) - 1]


def side(spec):
    planner, _, paths = spec.partition(":")
    if not planner or not paths:
        raise argparse.ArgumentTypeError("%r: allowed PLANNER:CSV[,CSV...]" % spec)
    return planner, paths.split(",")


def load(planner, paths, flow, iterations):
    """{scene: {seed: overlaps}}; a seed found twice must have the same count."""
    out = {}
    for path in paths:
        with open(path, newline="") as f:
            for row in csv.DictReader(f):
                if (row["planner"] != planner or int(float(row["flow_veh_per_h"])) != flow or
                        int(float(row["iterations"] or 0)) != iterations):
                    continue
                seeds = out.setdefault(row["scene"], {})
                seed, n = int(float(row["seed"])), int(float(row["collisions"]))
                if seeds.get(seed, n) != n:
                    raise SystemExit("robust_stats.py: %s seed %d of %s twice, %d and %d overlaps"
                                     % (row["scene"], seed, planner, seeds[seed], n))
                seeds[seed] = n
    return out


def main(argv):
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("a", type=side)
    p.add_argument("b", type=side)
    p.add_argument("--scene", action="append")
    p.add_argument("--flow", type=int, default=9400)
    p.add_argument("--iterations", type=int, default=100)
    p.add_argument("--resamples", type=int, default=10000)
    p.add_argument("--out")
    args = p.parse_args(argv[1:])
    (pa, fa), (pb, fb) = args.a, args.b
    A, B = load(pa, fa, args.flow, args.iterations), load(pb, fb, args.flow, args.iterations)
    scenes = args.scene or sorted(set(A) & set(B))
    rng = random.Random(1)
    lines = ["%s (A) against %s (B), %d veh/h, %d iterations: overlaps per 300 s run. Made by "
             "`scripts/robust_stats.py` from %s." % (pa, pb, args.flow, args.iterations,
                                                     ", ".join("`%s`" % f for f in
                                                               sorted(set(fa) | set(fb)))), ""]
    for scene in scenes:
        a, b = A.get(scene, {}), B.get(scene, {})
        if len(a) < 2 or len(b) < 2:
            raise SystemExit("robust_stats.py: %s: fewer than 2 seeds (A %d, B %d)"
                             % (scene, len(a), len(b)))
        av, bv = [a[s] for s in sorted(a)], [b[s] for s in sorted(b)]
        ma, mb = statistics.fmean(av), statistics.fmean(bv)
        w = welch(av, bv)
        lo, hi = bootstrap(av, bv, args.resamples, rng)
        common = sorted(set(a) & set(b))
        d = [a[s] - b[s] for s in common]
        pt = paired(d) if len(d) >= 2 else None
        noise = lo <= 0.0 <= hi and (w is None or w[2] >= 0.05)
        lines += ["### %s" % scene, "",
                  "| | seeds | per seed | mean | sd |", "|---|---|---|---:|---:|"]
        for name, vals, seeds in (("A " + pa, av, a), ("B " + pb, bv, b)):
            lines.append("| %s | %d-%d (%d) | %s | %.2f | %.2f |" % (
                name, min(seeds), max(seeds), len(seeds), ", ".join(str(v) for v in vals),
                statistics.fmean(vals), statistics.stdev(vals)))
        lines += ["", "- A - B: %+.2f overlaps a run; Welch %s; bootstrap 95 %% interval "
                  "[%+.2f, %+.2f] (%d resamples): **%s**." % (
                      ma - mb, "t = %.2f, df = %.1f, p = %.3f" % w if w else "no variance",
                      lo, hi, args.resamples,
                      "within noise" if noise else "more than noise"),
                  "- Paired by seed (%d seeds): A - B per seed %s; mean %+.2f, sd %.2f; %s; "
                  "seeds worse by more than 2: %s." % (
                      len(d), ", ".join("%+d" % x for x in d), statistics.fmean(d),
                      statistics.stdev(d) if len(d) >= 2 else float("nan"),
                      "paired t = %.2f, df = %d, p = %.3f" % pt if pt else "no paired test",
                      ", ".join("%d (%+d)" % (s, x) for s, x in zip(common, d) if x > 2) or
                      "none"), ""]
    text = "\n".join(lines)
    if args.out:
        with open(args.out + ".tmp", "w") as f:
            f.write(text)
        os.replace(args.out + ".tmp", args.out)
    else:
        sys.stdout.write(text)
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
