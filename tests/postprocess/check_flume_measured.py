#!/usr/bin/python3
"""flume_report.py --measured on a real run (tests/postprocess/flume_end_to_end.sh).

    check_flume_measured.py ARMORFLOW_BINARY RUN_DIR

Measured data are made from the run itself (`armorflow measured extract`), every probe speed of
flow step 1 raised by 0.1 m/s and given an uncertainty of 0.03 m/s, probe 2 of step 2 left out
(not measured). The report must then give residuals (measured - simulated) of +0.1 m/s within
1e-9 m/s, NaN where not measured, the measured values and uncertainties as given, and the plots of
figs. 8 and 9. A measured probe the run does not have, a wrong unit and an unknown case are
refused with exit 2 and a message naming the file, the probe or column and the value."""
import os
import shutil
import subprocess
import sys

import h5py
import numpy as np

binary, run = sys.argv[1], sys.argv[2]
here = os.path.dirname(os.path.abspath(__file__))
report = os.path.join(here, "..", "..", "scripts", "flume_report.py")
work = os.path.join(run, "measured-check")
shutil.rmtree(work, ignore_errors=True)
os.makedirs(work)
sim = os.path.join(work, "sim.h5")
subprocess.run([binary, "measured", "extract", run, "--out", sim], check=True)

failures = []


def expect(cond, what):
    if not cond:
        failures.append(what)
        print("FAIL:", what)


def make(path, edit):
    """A copy of sim.h5 as a measured file, changed by edit(group, keep-mask)."""
    with h5py.File(sim, "r") as src, h5py.File(path, "w") as dst:
        for k, v in src.attrs.items():
            dst.attrs[k] = v
        g = src["probe_velocities"]
        keep = np.ones(len(g["step"]), bool)
        cols = {k: g[k][()] for k in g}
        units = {k: g[k].attrs["unit"] for k in g}
        edit(cols, units, keep)
        out = dst.create_group("probe_velocities")
        for k, v in cols.items():
            d = out.create_dataset(k, data=v[keep])
            d.attrs["unit"] = units[k]


def shifted(cols, units, keep):
    step = cols["step"]
    cols["mean_speed"] = cols["mean_speed"] + np.where(step == 1, 0.1, 0.0)
    cols["uncertainty"] = np.full(len(step), 0.03)
    units["uncertainty"] = "m/s"
    keep[np.flatnonzero(step == 2)[1]] = False
    for k in ("mean_velocity", "velocity_fluctuation", "speed_fluctuation"):
        cols.pop(k, None)


meas = os.path.join(work, "measured.h5")
make(meas, shifted)
subprocess.run([binary, "measured", "check", meas], check=True)  # the format's own validator
r = subprocess.run([sys.executable, report, run, "--measured", meas], capture_output=True, text=True)
print(r.stdout, r.stderr)
expect(r.returncode == 0, f"report with --measured exits 0 (got {r.returncode})")
with h5py.File(os.path.join(run, "analysis.h5"), "r") as f, h5py.File(sim, "r") as s:
    g1, g2 = f["steps/1"], f["steps/2"]
    res1, res2 = g1["probe_residual"][()], g2["probe_residual"][()]
    print("residuals step 1:", res1, "step 2:", res2)
    expect(g1["probe_residual"].attrs["unit"] == "m/s", "residual unit m/s")
    expect(np.all(np.abs(res1 - 0.1) < 1e-9), "step 1 residuals +0.1 m/s within 1e-9")
    expect(np.isnan(res2[1]) and np.all(np.abs(np.delete(res2, 1)) < 1e-9),
           "step 2: probe 2 NaN (not measured), the others 0 within 1e-9")
    expect(np.all(g1["probe_measured_uncertainty"][()] == 0.03), "uncertainty 0.03 m/s as given")
    expect(np.all(np.abs(g1["probe_measured"][()] - g1["probe_mean"][()] - 0.1) < 1e-9),
           "probe_measured = simulated + 0.1")
for plot in ("probe_measured_vs_simulated.png", "probe_differences.png"):
    p = os.path.join(run, "plots", plot)
    expect(os.path.isfile(p) and os.path.getsize(p) > 1000, f"plot {plot} written")


def refused(name, edit, needle, extra=()):
    path = os.path.join(work, name)
    make(path, edit)
    r = subprocess.run([sys.executable, report, run, "--measured", path, *extra],
                       capture_output=True, text=True)
    print(name, "->", r.returncode, r.stderr.strip())
    expect(r.returncode == 2, f"{name}: exit 2 (got {r.returncode})")
    expect(path in r.stderr and needle in r.stderr, f"{name}: message names the file and '{needle}'")


def renamed(cols, units, keep):
    cols["probe"] = np.array([b"999-999" if i == 0 else n for i, n in enumerate(cols["probe"])])


def cm(cols, units, keep):
    units["mean_speed"] = "cm/s"


refused("unknown_probe.h5", renamed, "'999-999'")
refused("wrong_unit.h5", cm, "wrong unit 'cm/s'")
refused("unknown_case.h5", lambda c, u, k: None, "no case 'nosuch'", ["--case", "nosuch"])

if failures:
    print(f"{len(failures)} check(s) failed")
    sys.exit(1)
print("flume report against measured data: all checks passed")
