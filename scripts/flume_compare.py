#!/usr/bin/python3
"""Side-by-side displaced-stone fractions of flume campaigns (docs/flume.md, "told apart").

    scripts/flume_compare.py OUT.png RUN_DIR[=LABEL] RUN_DIR[=LABEL] ... [--velocities 1.0,1.4,1.7,2.0]

Reads each RUN_DIR/analysis.h5 (written by scripts/flume_report.py) and plots, per flow step, the
percentage of the revetment's stones displaced by more than each threshold (the counts without
the loose stones the build left outside the layer, where the report has them), one line per run
and threshold. Writes OUT.png and OUT.csv (run, label, step, velocity, threshold_dn50, count,
stones, percent). --velocities labels the steps (m/s, the section velocity v of the schedule).
Debian python only: python3-h5py, python3-numpy, python3-matplotlib.
Exit codes: 0 success, 1 bad command line, 2 input missing or incomplete, 7 output not writable.
"""
import argparse
import csv
import os
import sys

import h5py
import numpy as np


def read_counts(run_dir):
    path = os.path.join(run_dir, "analysis.h5")
    if not os.path.isfile(path):
        raise ValueError(f"{path}: missing (run scripts/flume_report.py {run_dir} first)")
    with h5py.File(path, "r") as f:
        if "steps" not in f or len(f["steps"]) == 0:
            raise ValueError(f"{path}: no /steps")
        loose = set(int(i) for i in f["loose_stones"][()]) if "loose_stones" in f else set()
        rows = []
        for k in sorted(f["steps"], key=int):
            g = f["steps"][k]
            name = "displaced_counts_layer" if "displaced_counts_layer" in g else "displaced_counts"
            c = g[name]
            stones = int(len(g["id"])) - len([i for i in g["id"][()] if int(i) in loose])
            rows.append((int(k), [float(t) for t in c.attrs["thresholds"]], [int(n) for n in c[()]], stones))
    return rows


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("out", help="output PNG (a CSV of the same name is written next to it)")
    ap.add_argument("runs", nargs="+", help="RUN_DIR or RUN_DIR=LABEL")
    ap.add_argument("--velocities", default="", help="step labels in m/s, comma-separated")
    try:
        args = ap.parse_args(argv)
        vel = [float(v) for v in args.velocities.split(",") if v.strip()]
    except (SystemExit, ValueError):
        sys.stderr.write("flume_compare: bad command line (see --help)\n")
        return 1
    runs = []
    for spec in args.runs:
        d, _, label = spec.partition("=")
        try:
            runs.append((d, label or os.path.basename(os.path.normpath(d)), read_counts(d)))
        except (ValueError, OSError, KeyError) as e:
            sys.stderr.write(f"flume_compare: {e}\n")
            return 2
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    fig, ax = plt.subplots(figsize=(6.4, 4.2))
    styles = ["-o", "--s", ":^", "-.d"]
    table = []
    for r, (d, label, rows) in enumerate(runs):
        thresholds = rows[0][1]
        for j, th in enumerate(thresholds):
            xs = [vel[k - 1] if k - 1 < len(vel) else k for k, _, _, _ in rows]
            ps = [100.0 * n[j] / max(stones, 1) for _, _, n, stones in rows]
            ax.plot(xs, ps, styles[j % len(styles)], color=f"C{r}", label=f"{label}, > {th:g} Dn50")
            for (k, _, n, stones), x, p in zip(rows, xs, ps):
                table.append([d, label, k, x, th, n[j], stones, round(p, 3)])
    ax.set_xlabel("section velocity v (m/s)" if vel else "flow step")
    ax.set_ylabel("stones displaced (% of the layer)")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=7)
    fig.tight_layout()
    try:
        fig.savefig(args.out, dpi=110)
        with open(os.path.splitext(args.out)[0] + ".csv", "w", newline="") as fh:
            w = csv.writer(fh)
            w.writerow(["run", "label", "step", "velocity", "threshold_dn50", "count", "stones", "percent"])
            w.writerows(table)
    except OSError as e:
        sys.stderr.write(f"flume_compare: cannot write {args.out}: {e}\n")
        return 7
    print(f"flume_compare: {len(runs)} run(s) -> {args.out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
