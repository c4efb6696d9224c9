#!/usr/bin/env python3
"""Plots bench_tilt outputs: the fraction of the layer displaced beyond 0.5 Dn50 against the slope
angle (slope direction) or the along-flow load tan t (flow direction), one line per output file.

    plot_tilt.py OUT.png FILE=LABEL [FILE=LABEL ...]

FILE is what bench_tilt printed (its stdout); the direction is read from it (slope if it does not
say). Files of both
directions go to two panels. Also writes OUT.csv (label, direction, x, beyond_0.25, beyond_0.5,
beyond_1, stones)."""
import csv
import math
import re
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402


def read(path):
    stones, flow, rows = None, False, []  # outputs before --direction existed were "slope"
    for line in open(path, encoding="utf-8"):
        m = re.match(r"layer: (\d+) stones", line)
        if m:
            stones = int(m.group(1))
        if line.startswith("tilted about"):
            flow = "-y" in line
        f = line.split()
        if len(f) == 10 and re.match(r"^-?\d+(\.\d+)?$", f[0]) and not line.startswith("["):
            rows.append((float(f[0]), float(f[1]), int(f[2]), int(f[3]), int(f[4])))
    if stones is None or not rows:
        sys.exit(f"{path}: not a bench_tilt output (no layer line or no rows)")
    # x: the slope angle (column 2), or for the flow direction tan t of the tilt (column 1;
    # outputs of a065715's bench before the tan_t column printed the slope there).
    return stones, flow, [((math.tan(math.radians(r[0])) if flow else r[1]),) + r[2:] for r in rows]


def main(argv):
    if len(argv) < 3 or any("=" not in a for a in argv[2:]):
        sys.exit(__doc__)
    out = argv[1]
    fig, axes = plt.subplots(1, 2, figsize=(11, 4.2))
    table = []
    for arg in argv[2:]:
        path, label = arg.split("=", 1)
        stones, flow, rows = read(path)
        ax = axes[1 if flow else 0]
        ax.plot([r[0] for r in rows], [100.0 * r[2] / stones for r in rows], marker="o", ms=3,
                label=label)
        for r in rows:
            table.append([label, "flow" if flow else "slope", r[0], r[1], r[2], r[3], stones])
    axes[0].set_xlabel("slope angle (deg)")
    axes[1].set_xlabel("along-flow load / weight, tan t")
    for ax, title in zip(axes, ("tilted down the slope", "tilted along the flow")):
        ax.set_ylabel("layer stones displaced > 0.5 Dn50 (%)")
        ax.set_title(title)
        ax.grid(alpha=0.3)
        ax.legend(fontsize=8)
    axes[0].axvline(45.0, color="k", lw=0.8, ls="--")
    axes[0].text(45.5, 1.0, "stones' friction angle 45°", fontsize=8)
    fig.tight_layout()
    fig.savefig(out, dpi=110)
    csv_path = re.sub(r"\.(png|svg)$", "", out) + ".csv"
    with open(csv_path, "w", newline="", encoding="utf-8") as f:
        w = csv.writer(f)
        w.writerow(["label", "direction", "x", "beyond_0.25", "beyond_0.5", "beyond_1", "stones"])
        w.writerows(table)
    print(f"wrote {out} and {csv_path}")


if __name__ == "__main__":
    main(sys.argv)
