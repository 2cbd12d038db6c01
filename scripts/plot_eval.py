#!/usr/bin/python3
"""Plots of a trajectory evaluation (`viso eval`, `viso run`, `viso demo`).

Usage: plot_eval.py OUT_DIR

Reads OUT_DIR/plot_data/index.json and the per-method CSVs that the C++ evaluation wrote
(aligned positions and errors; no metric is computed here), and writes under OUT_DIR/plots/ for
each sequence: a top view of the trajectories against ground truth, the translation error over
time, and per-interval box plots of the translation error. Prints "wrote <path>" per file
(relative to OUT_DIR). Needs matplotlib (Debian: python3-matplotlib).
"""
import csv
import json
import os
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402


def read_csv(path):
    cols = {}
    with open(path, newline="") as f:
        for row in csv.DictReader(f):
            for k, v in row.items():
                cols.setdefault(k, []).append(float(v))
    return cols


def save(fig, out_dir, name):
    rel = os.path.join("plots", name)
    fig.savefig(os.path.join(out_dir, rel), dpi=120, bbox_inches="tight")
    plt.close(fig)
    print("wrote " + rel)


def plot_sequence(out_dir, seq):
    methods = [(m["name"], read_csv(os.path.join(out_dir, m["csv"]))) for m in seq["methods"]]
    methods = [(n, c) for n, c in methods if c]
    if not methods:
        return
    stem = seq["file_stem"]
    time_label = "time (s)" if seq["has_timestamps"] else "pose index"
    title = "%s (alignment %s)" % (seq["sequence"], seq["alignment"])

    # Top view: the plane of the two axes along which the ground truth spreads most (x-y for the
    # z-up world of VISO-F, x-z for KITTI's y-down camera frame).
    fig, ax = plt.subplots(figsize=(7, 6))
    ref = max(methods, key=lambda nc: len(nc[1]["t"]))[1]
    spread = {a: max(ref[a + "_ref"]) - min(ref[a + "_ref"]) for a in "xyz"}
    h, v = [a for a in "xyz" if a != min(spread, key=spread.get)]
    ax.plot(ref[h + "_ref"], ref[v + "_ref"], "k--", lw=1.5, label="ground truth")
    for name, c in methods:
        ax.plot(c[h + "_est"], c[v + "_est"], lw=1.2, label=name)
    ax.plot(ref[h + "_ref"][0], ref[v + "_ref"][0], "ko", ms=5, label="start")
    ax.set_xlabel(h + " (m)")
    ax.set_ylabel(v + " (m)")
    ax.set_aspect("equal", adjustable="datalim")
    ax.grid(True, alpha=0.3)
    ax.legend()
    ax.set_title("trajectory (%s-%s), %s" % (h, v, title))
    save(fig, out_dir, stem + "_trajectory_top.png")

    # Error over time: ATE translation and rotation.
    fig, (a1, a2) = plt.subplots(2, 1, figsize=(9, 6), sharex=True)
    for name, c in methods:
        a1.plot(c["t"], c["ate_trans_m"], lw=1.0, label=name)
        a2.plot(c["t"], c["ate_rot_deg"], lw=1.0, label=name)
    a1.set_ylabel("ATE translation (m)")
    a2.set_ylabel("ATE rotation (deg)")
    a2.set_xlabel(time_label)
    for a in (a1, a2):
        a.grid(True, alpha=0.3)
    a1.legend()
    a1.set_title("error over time, " + title)
    save(fig, out_dir, stem + "_error_over_time.png")

    # Per-interval box plots of the translation error, methods side by side per window.
    width = seq["interval"]
    windows = sorted({int(i) for _, c in methods for i in c["interval"]})
    fig, ax = plt.subplots(figsize=(min(16, max(6, 0.6 * len(windows) * len(methods) + 2)), 5))
    n = len(methods)
    span = 0.8 / n
    colors = plt.rcParams["axes.prop_cycle"].by_key()["color"]
    for k, (name, c) in enumerate(methods):
        data = [[e for e, i in zip(c["ate_trans_m"], c["interval"]) if int(i) == w] for w in windows]
        pos = [wi - 0.4 + span * (k + 0.5) for wi in range(len(windows))]
        keep = [(p, d) for p, d in zip(pos, data) if d]
        if not keep:
            continue
        bp = ax.boxplot([d for _, d in keep], positions=[p for p, _ in keep], widths=span * 0.9,
                        patch_artist=True, showfliers=False)
        col = colors[k % len(colors)]
        for box in bp["boxes"]:
            box.set_facecolor(col)
            box.set_alpha(0.6)
        ax.plot([], [], color=col, lw=6, alpha=0.6, label=name)
    unit = "s" if seq["has_timestamps"] else "poses"
    step = max(1, len(windows) // 25)  # at most about 25 labels
    ax.set_xticks(range(0, len(windows), step))
    ax.set_xticklabels(["%g-%g" % (w * width, (w + 1) * width) for w in windows[::step]], rotation=45)
    ax.set_xlabel("interval (%s)" % unit)
    ax.set_ylabel("ATE translation (m)")
    ax.grid(True, axis="y", alpha=0.3)
    ax.legend()
    ax.set_title("per-interval error, " + title)
    save(fig, out_dir, stem + "_interval_box.png")


def main():
    if len(sys.argv) != 2:
        print(__doc__, file=sys.stderr)
        return 2
    out_dir = sys.argv[1]
    with open(os.path.join(out_dir, "plot_data", "index.json")) as f:
        index = json.load(f)
    os.makedirs(os.path.join(out_dir, "plots"), exist_ok=True)
    for seq in index["sequences"]:
        plot_sequence(out_dir, seq)
    return 0


if __name__ == "__main__":
    sys.exit(main())
