#!/usr/bin/python3
"""Side-by-side displaced-stone fractions of flume campaigns (docs/flume.md, "told apart").

    scripts/flume_compare.py OUT.png RUN_DIR[=LABEL] RUN_DIR[=LABEL] ... [--velocities 1.0,1.4,1.7,2.0]
    scripts/flume_compare.py OUT.png EARLIER.csv[=LABEL] RUN_DIR[=LABEL] ...

Reads each RUN_DIR/analysis.h5 (written by scripts/flume_report.py) and plots, per flow step, the
percentage of the revetment's stones displaced by more than each threshold (the counts without
the loose stones the build left outside the layer, where the report has them), one line per run
and threshold. Writes OUT.png and OUT.csv (run, label, step, velocity, threshold_dn50, count,
stones, percent). --velocities labels the steps (m/s, the section velocity v of the schedule).

Runs given the same LABEL are an ensemble (e.g. the same config on layers of different
dem.revetment.seed): the plot shows their median percentage per step with the band from the
smallest to the largest member, and OUT-ensemble.csv holds, per label, step and threshold, the
members that reached that step, the median, smallest and largest count and percent. One run of
a layer says little about an onset: two layers of one config can differ as much as two models.

An argument ending in .csv is an earlier OUT.csv of this script: its runs join the comparison
with their counts and labels (=LABEL gives all of them that label), so an ensemble can grow over
sessions without keeping every run directory.

Runs whose report has the load against resistance (analysis.h5 steps/<k>/stability) also go into
OUT-stability.csv: per run, step and angle of the report's --angles, the exposed stones, the
50th and 90th percentile and the largest of their required friction angle (median over the step),
the largest single value, and how many exposed stones need more than the angle.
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


TABLE_HEADER = ["run", "label", "step", "velocity", "threshold_dn50", "count", "stones", "percent"]
STABILITY_HEADER = ["run", "label", "step", "velocity", "exposed", "p50_deg", "p90_deg", "max_deg",
                    "largest_deg", "angle_deg", "above"]


def read_stability(run_dir):
    """Per step of RUN_DIR/analysis.h5 with a stability group: (step, exposed, p50, p90, max of
    the per-stone medians, the largest value, [(angle, count above)]); [] without any."""
    rows = []
    with h5py.File(os.path.join(run_dir, "analysis.h5"), "r") as f:
        for k in sorted(f["steps"], key=int):
            g = f["steps"][k]
            if "stability" not in g:
                continue
            st = g["stability"]
            med = st["required_friction_angle_median"][()]
            top = st["required_friction_angle_max"][()]
            c = st["exceedance_counts"]
            if len(med) == 0:
                rows.append((int(k), 0, np.nan, np.nan, np.nan, np.nan, []))
                continue
            rows.append((int(k), len(med), float(np.nanpercentile(med, 50)),
                         float(np.nanpercentile(med, 90)), float(np.nanmax(med)),
                         float(np.nanmax(top)),
                         [(float(a), int(n)) for a, n in zip(c.attrs["angles"], c[()])]))
    return rows


def read_table(path, label=""):
    """The runs of an earlier OUT.csv: [(run, label, rows)] with rows as read_counts gives them."""
    with open(path, newline="") as fh:
        lines = list(csv.reader(fh))
    if not lines or lines[0] != TABLE_HEADER:
        raise ValueError(f"{path}: line 1 is {lines[0] if lines else 'missing'}; expected the header "
                         f"{','.join(TABLE_HEADER)} of a flume_compare table")
    runs = {}
    for n, row in enumerate(lines[1:], start=2):
        if not row:
            continue
        if len(row) != len(TABLE_HEADER):
            raise ValueError(f"{path}: line {n} has {len(row)} fields; expected {len(TABLE_HEADER)}")
        try:
            step, th, count, stones = int(row[2]), float(row[4]), int(row[5]), int(row[6])
        except ValueError:
            raise ValueError(f"{path}: line {n}: step, threshold_dn50, count and stones must be numbers, "
                             f"got {row[2]}, {row[4]}, {row[5]}, {row[6]}") from None
        if count < 0 or stones <= 0 or count > stones:
            raise ValueError(f"{path}: line {n}: count {count} of {stones} stones; expected "
                             f"0 <= count <= stones and stones > 0")
        run = runs.setdefault(row[0], {"label": label or row[1], "steps": {}})
        run["steps"].setdefault(step, {"stones": stones, "counts": {}})["counts"][th] = count
    out = []
    for name, run in runs.items():
        rows = []
        for k in sorted(run["steps"]):
            st = run["steps"][k]
            ths = list(st["counts"])
            rows.append((k, ths, [st["counts"][t] for t in ths], st["stones"]))
        if any(r[1] != rows[0][1] for r in rows):
            raise ValueError(f"{path}: run {name} has different thresholds in different steps")
        out.append((name, run["label"], rows))
    if not out:
        raise ValueError(f"{path}: no rows below the header")
    return out


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("out", help="output PNG (a CSV of the same name is written next to it)")
    ap.add_argument("runs", nargs="+", help="RUN_DIR or RUN_DIR=LABEL, or an earlier OUT.csv[=LABEL]")
    ap.add_argument("--velocities", default="", help="step labels in m/s, comma-separated")
    try:
        args = ap.parse_args(argv)
        vel = [float(v) for v in args.velocities.split(",") if v.strip()]
    except (SystemExit, ValueError):
        sys.stderr.write("flume_compare: bad command line (see --help)\n")
        return 1
    runs, stability = [], []
    for spec in args.runs:
        d, _, label = spec.partition("=")
        try:
            if d.endswith(".csv"):
                runs.extend(read_table(d, label))
            else:
                runs.append((d, label or os.path.basename(os.path.normpath(d)), read_counts(d)))
                for k, n, p50, p90, pmax, top, above in read_stability(d):
                    x = vel[k - 1] if k - 1 < len(vel) else k
                    for a, m in above:
                        stability.append([d, runs[-1][1], k, x, n, round(p50, 3), round(p90, 3),
                                          round(pmax, 3), round(top, 3), a, m])
        except (ValueError, OSError, KeyError) as e:
            sys.stderr.write(f"flume_compare: {e}\n")
            return 2
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    fig, ax = plt.subplots(figsize=(6.4, 4.2))
    styles = ["-o", "--s", ":^", "-.d"]
    table = []
    labels = list(dict.fromkeys(label for _, label, _ in runs))  # in the order given
    groups = {label: [r for r in runs if r[1] == label] for label in labels}
    for r, (d, label, rows) in enumerate(runs):
        for j, th in enumerate(rows[0][1]):
            for k, _, n, stones in rows:
                x = vel[k - 1] if k - 1 < len(vel) else k
                table.append([d, label, k, x, th, n[j], stones, round(100.0 * n[j] / max(stones, 1), 3)])
    ensemble = []
    for g, label in enumerate(labels):
        members = groups[label]
        thresholds = members[0][2][0][1]
        if any(m[2][0][1] != thresholds for m in members):
            sys.stderr.write(f"flume_compare: the runs labelled '{label}' have different thresholds "
                             f"({', '.join(f'{m[0]}: {m[2][0][1]}' for m in members)}); expected the same\n")
            return 2
        steps = sorted({k for m in members for k, _, _, _ in m[2]})
        for j, th in enumerate(thresholds):
            xs, med, lo, hi = [], [], [], []
            for k in steps:
                at = [(n[j], stones) for m in members for kk, _, n, stones in m[2] if kk == k]
                counts = np.array([c for c, _ in at], dtype=float)
                pct = np.array([100.0 * c / max(st, 1) for c, st in at])
                x = vel[k - 1] if k - 1 < len(vel) else k
                xs.append(x)
                med.append(float(np.median(pct)))
                lo.append(float(pct.min()))
                hi.append(float(pct.max()))
                ensemble.append([label, k, x, th, len(at), float(np.median(counts)), int(counts.min()),
                                 int(counts.max()), round(med[-1], 3), round(lo[-1], 3), round(hi[-1], 3)])
            name = f"{label}, > {th:g} Dn50" + (f" (median of {len(members)})" if len(members) > 1 else "")
            ax.plot(xs, med, styles[j % len(styles)], color=f"C{g}", label=name)
            if len(members) > 1:
                ax.fill_between(xs, lo, hi, color=f"C{g}", alpha=0.12, linewidth=0)
    ax.set_xlabel("section velocity v (m/s)" if vel else "flow step")
    ax.set_ylabel("stones displaced (% of the layer)")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=7)
    fig.tight_layout()
    try:
        fig.savefig(args.out, dpi=110)
        with open(os.path.splitext(args.out)[0] + ".csv", "w", newline="") as fh:
            w = csv.writer(fh)
            w.writerow(TABLE_HEADER)
            w.writerows(table)
        with open(os.path.splitext(args.out)[0] + "-ensemble.csv", "w", newline="") as fh:
            w = csv.writer(fh)
            w.writerow(["label", "step", "velocity", "threshold_dn50", "members", "median_count",
                        "min_count", "max_count", "median_percent", "min_percent", "max_percent"])
            w.writerows(ensemble)
        if stability:
            with open(os.path.splitext(args.out)[0] + "-stability.csv", "w", newline="") as fh:
                w = csv.writer(fh)
                w.writerow(STABILITY_HEADER)
                w.writerows(stability)
    except OSError as e:
        sys.stderr.write(f"flume_compare: cannot write {args.out}: {e}\n")
        return 7
    print(f"flume_compare: {len(runs)} run(s) in {len(labels)} label(s) -> {args.out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
