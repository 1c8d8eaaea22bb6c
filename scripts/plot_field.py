#!/usr/bin/env python3
"""Draws the shape of the lane-free potential field f_ij (include/lfmcts/lanefree/field.hpp).

    python3 scripts/plot_field.py [--out docs/img/field.png] [--table]

The formula is repeated here (it is four lines): the ego i at the origin, neighbour j at
(dx, dy); the follower is i when dx >= 0, else j;
    L = (l_i + l_j)/2 + s0 + h * v_follower + tc * max(0, v_follower - v_leader)
    W = (w_i + w_j)/2 + m
    f = -max(0, 1 - (dx/L)^2 - (dy/W)^2)
Defaults are those of MdpParams. --table prints an ASCII table instead of (or besides) the PNG,
for docs/mdp.md; the PNG needs python3-matplotlib (Agg backend, no display).
"""
import argparse

S0, H, TC, M = 2.0, 0.5, 1.0, 0.5  # MdpParams defaults
L_SUM, W_SUM = 3.5, 1.6            # (l_i + l_j)/2, (w_i + w_j)/2 for two 3.5 x 1.6 m cars


def field(dx, dy, v_ego, v_other):
    ahead = dx >= 0.0
    follower, leader = (v_ego, v_other) if ahead else (v_other, v_ego)
    half_length = L_SUM + S0 + H * follower + TC * max(0.0, follower - leader)
    half_width = W_SUM + M
    return -max(0.0, 1.0 - (dx / half_length) ** 2 - (dy / half_width) ** 2) + 0.0  # no -0.0


CASES = [  # (title, ego speed, neighbour speed) in m/s
    ("same speed 25 / 25 m/s", 25.0, 25.0),
    ("slower neighbour: ego 25, j 15 m/s", 25.0, 15.0),
    ("faster neighbour: ego 25, j 35 m/s", 25.0, 35.0),
]


def table():
    dxs = [-40, -30, -20, -10, -5, 0, 5, 10, 20, 30, 40]
    dys = [0.0, 1.0, 2.0]
    for title, vi, vj in CASES:
        print(f"{title}: f(dx, dy), dx = px_j - px_i in m (columns), dy in m (rows)")
        print("dy\\dx " + "".join(f"{dx:>7}" for dx in dxs))
        for dy in dys:
            print(f"{dy:5.1f} " + "".join(f"{field(dx, dy, vi, vj):7.2f}" for dx in dxs))
        print()


def plot(out):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    n_x, n_y = 321, 81
    xs = [-50.0 + 100.0 * i / (n_x - 1) for i in range(n_x)]
    ys = [-4.0 + 8.0 * k / (n_y - 1) for k in range(n_y)]
    fig, axes = plt.subplots(len(CASES), 1, figsize=(8, 6.5), sharex=True)
    for ax, (title, vi, vj) in zip(axes, CASES):
        z = [[field(x, y, vi, vj) for x in xs] for y in ys]
        im = ax.contourf(xs, ys, z, levels=[-1.0 + 0.1 * i for i in range(11)], cmap="viridis")
        ax.add_patch(plt.Rectangle((-1.75, -0.8), 3.5, 1.6, fill=False, color="white", lw=1.5))
        ax.set_title(title, fontsize=10)
        ax.set_ylabel("dy (m)")
    axes[-1].set_xlabel("dx = px_j - px_i (m); ego i at the origin (white), j ahead for dx > 0")
    fig.colorbar(im, ax=axes, label="f_ij")
    fig.savefig(out, dpi=110)
    print(f"wrote {out}")


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", default="docs/img/field.png")
    parser.add_argument("--table", action="store_true", help="print an ASCII table")
    args = parser.parse_args()
    if args.table:
        table()
    else:
        plot(args.out)


if __name__ == "__main__":
    main()
