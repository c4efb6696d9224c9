#!/usr/bin/python3
"""Plots of an `armorflow diagnose` directory (docs/diagnosis.md).

    /usr/bin/python3 scripts/diagnose_plots.py DIR

reads DIR/residuals.csv (one line per record: measured value, its sigma, the baseline's
simulated value, the chosen candidate's held-out prediction and the extended rerun's value,
where and when the record was measured) and writes into DIR/plots/:

  measured_vs_simulated.png   one panel per quantity: simulated against measured, 1:1 line
  residuals_per_probe.png     (simulated - measured) / sigma per probe and flow step
  residuals_vs_position.png   residual / sigma against x (along the flow)
  residuals_vs_height.png     ... against the height above the bed (z - grid bottom)
  residuals_vs_velocity.png   ... against the measured speed
  residuals_vs_time.png       ... against time (particle samples) or flow step (probes, counts)

Baseline in blue circles, the extended model (rerun) in orange crosses. The armorflow command
runs a copy of this file built into it (DIR/plot_diagnosis.py).
"""
import csv
import math
import os
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402


def number(text):
    try:
        v = float(text)
    except ValueError:
        return math.nan
    return v


def load(path):
    with open(path, newline="") as f:
        rows = list(csv.DictReader(f))
    for r in rows:
        for k in ("x", "y", "z", "height", "speed", "time", "step", "measured", "sigma", "baseline",
                  "heldout", "extended"):
            r[k] = number(r.get(k, ""))
    return rows


def finite(*values):
    return all(not math.isnan(v) for v in values)


def series(rows, axis, which):
    xs, zs = [], []
    for r in rows:
        v = r[which]
        if finite(r[axis], v, r["measured"], r["sigma"]):
            xs.append(r[axis])
            zs.append((v - r["measured"]) / r["sigma"])
    return xs, zs


def quantities(rows):
    seen = []
    for r in rows:
        if r["quantity"] not in seen:
            seen.append(r["quantity"])
    return seen


def has_extended(rows):
    return any(not math.isnan(r["extended"]) for r in rows)


def measured_vs_simulated(rows, out):
    qs = quantities(rows)
    fig, axes = plt.subplots(1, len(qs), figsize=(4.2 * len(qs), 4), squeeze=False)
    for ax, q in zip(axes[0], qs):
        sel = [r for r in rows if r["quantity"] == q]
        unit = sel[0]["unit"]
        m = [r["measured"] for r in sel]
        ax.errorbar(m, [r["baseline"] for r in sel], xerr=[r["sigma"] for r in sel], fmt="o", ms=4,
                    color="tab:blue", label="baseline", alpha=0.8)
        if has_extended(sel):
            ax.plot(m, [r["extended"] for r in sel], "x", color="tab:orange", label="extended")
        lo = min(m + [r["baseline"] for r in sel])
        hi = max(m + [r["baseline"] for r in sel])
        ax.plot([lo, hi], [lo, hi], "k-", lw=0.8)
        ax.set_xlabel("measured %s [%s]" % (q, unit))
        ax.set_ylabel("simulated [%s]" % unit)
        ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(os.path.join(out, "measured_vs_simulated.png"), dpi=110)
    plt.close(fig)


def per_probe(rows, out):
    sel = [r for r in rows if r["quantity"] in ("mean_speed", "mean_velocity")]
    if not sel:
        return False
    labels, base, ext = [], [], []
    for r in sel:
        comp = r["record"].split()[-1]
        labels.append("%s s%d %s" % (r["location"], int(r["step"]), comp if comp != "speed" else "|u|"))
        base.append((r["baseline"] - r["measured"]) / r["sigma"])
        ext.append((r["extended"] - r["measured"]) / r["sigma"] if finite(r["extended"]) else math.nan)
    fig, ax = plt.subplots(figsize=(max(5, 0.45 * len(labels) + 2), 4))
    idx = range(len(labels))
    ax.bar([i - 0.2 for i in idx], base, width=0.4, color="tab:blue", label="baseline")
    if has_extended(sel):
        ax.bar([i + 0.2 for i in idx], ext, width=0.4, color="tab:orange", label="extended")
    for y in (-2, 2):
        ax.axhline(y, color="grey", lw=0.6, ls="--")
    ax.axhline(0, color="k", lw=0.8)
    ax.set_xticks(list(idx))
    ax.set_xticklabels(labels, rotation=70, fontsize=7)
    ax.set_ylabel("(simulated - measured) / sigma")
    ax.set_title("probe residuals per probe and flow step")
    ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(os.path.join(out, "residuals_per_probe.png"), dpi=110)
    plt.close(fig)
    return True


def against(rows, axis, label, name, out):
    qs = [q for q in quantities(rows) if series([r for r in rows if r["quantity"] == q], axis, "baseline")[0]]
    if not qs:
        return False
    fig, axes = plt.subplots(1, len(qs), figsize=(4.2 * len(qs), 3.6), squeeze=False)
    for ax, q in zip(axes[0], qs):
        sel = [r for r in rows if r["quantity"] == q]
        x, z = series(sel, axis, "baseline")
        ax.plot(x, z, "o", ms=4, color="tab:blue", label="baseline", alpha=0.8)
        x, z = series(sel, axis, "extended")
        if x:
            ax.plot(x, z, "x", color="tab:orange", label="extended")
        for y in (-2, 2):
            ax.axhline(y, color="grey", lw=0.6, ls="--")
        ax.axhline(0, color="k", lw=0.8)
        ax.set_xlabel(label)
        ax.set_ylabel("%s: (sim - meas) / sigma" % q)
        ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(os.path.join(out, name), dpi=110)
    plt.close(fig)
    return True


def main():
    if len(sys.argv) != 2:
        print(__doc__)
        return 1
    d = sys.argv[1]
    rows = load(os.path.join(d, "residuals.csv"))
    out = os.path.join(d, "plots")
    os.makedirs(out, exist_ok=True)
    if not rows:
        print("no records")
        return 1
    made = ["measured_vs_simulated.png"]
    measured_vs_simulated(rows, out)
    if per_probe(rows, out):
        made.append("residuals_per_probe.png")
    for axis, label, name in (("x", "x along the flow [m]", "residuals_vs_position.png"),
                              ("height", "height above the bed [m]", "residuals_vs_height.png"),
                              ("speed", "measured speed [m/s]", "residuals_vs_velocity.png")):
        if against(rows, axis, label, name, out):
            made.append(name)
    timed = [r for r in rows if finite(r["time"])]
    stepped = [dict(r, time=r["step"]) for r in rows if not finite(r["time"]) and finite(r["step"]) and r["step"] > 0]
    if timed:
        if against(timed, "time", "time [s]", "residuals_vs_time.png", out):
            made.append("residuals_vs_time.png")
    elif stepped:
        if against(stepped, "time", "flow step", "residuals_vs_time.png", out):
            made.append("residuals_vs_time.png")
    print(" ".join(made))
    return 0


if __name__ == "__main__":
    sys.exit(main())
