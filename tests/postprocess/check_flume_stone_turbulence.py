#!/usr/bin/env python3
"""Checks scripts/flume_stone_turbulence.py against analytic values.

A synthetic run: a 10 x 6 x 12 grid with k and eps linear in z, open flow (porosity 1) above z = 0.2 m and 0.5
below; five two-way snapshots (the script reads the fifth) after a one-way one, with three stones
whose points one diameter above lie in the open flow and one whose point above does not.
Trilinear interpolation is exact for a linear field between cell centres, so every median
(u' = sqrt(2k/3), L = C_mu^(3/4) k^(3/2) / eps, the felt u' with R(sqrt(pi/4) d / L), their
ratio, the eddy lifetime L / u', at the centres and above) is the one from the exact k and eps at
the points, within the three printed decimals; the admittance's R is 1
at x -> 0 and R x -> (3/2) B(3/4, 5/4) = 1.6661 for x -> infinity (docs/forces.md; 1 % at x = 1000).
A run without two-way snapshots is refused with the directory named.

  check_flume_stone_turbulence.py SCRIPT
"""
import importlib.util
import math
import os
import subprocess
import sys
import tempfile

import h5py
import numpy as np

script = sys.argv[1]
spec = importlib.util.spec_from_file_location("fst", script)
fst = importlib.util.module_from_spec(spec)
spec.loader.exec_module(fst)
failures = []


def check(cond, what):
    if not cond:
        failures.append(what)
        print("FAIL", what)


# R(x) limits.
check(abs(fst.admittance_variance(1e-6)[0] - 1.0) < 1e-3, f"R(0) = {fst.admittance_variance(1e-6)}")
beta = math.gamma(0.75) * math.gamma(1.25) / math.gamma(2.0)
rx = fst.admittance_variance(1000.0)[0] * 1000.0
check(abs(rx / (1.5 * beta) - 1.0) < 0.01, f"R(1000) * 1000 = {rx}, expected {1.5 * beta}")

origin = np.array([0.0, 0.0, 0.0])
spacing = np.array([0.1, 0.1, 0.05])
counts = np.array([10, 6, 12])
zc = origin[2] + (np.arange(counts[2]) + 0.5) * spacing[2]


def k_of(z):
    return 0.02 + 0.4 * z


def eps_of(z):
    return 0.01 + 0.2 * z


def grid(values):
    return np.broadcast_to(values[:, None, None], (counts[2], counts[1], counts[0])).copy()


k, eps = grid(k_of(zc)), grid(eps_of(zc))
por = np.where(zc[:, None, None] > 0.2, 1.0, 0.5) * np.ones_like(k)
stones = np.array([[0.8, 0.3, 0.26], [1.0, 0.25, 0.30], [1.2, 0.3, 0.34], [1.0, 0.35, 0.04]])
diam = np.array([0.10, 0.11, 0.12, 0.10])

with tempfile.TemporaryDirectory() as run:
    with h5py.File(os.path.join(run, "results.h5"), "w") as f:
        g = f.create_group("grid")
        g.attrs["origin"], g.attrs["spacing"], g.attrs["counts"] = origin, spacing, counts
    os.makedirs(os.path.join(run, "snapshots"))
    for n, stage in enumerate([2, 3, 3, 3, 3, 3]):
        with h5py.File(os.path.join(run, "snapshots", f"{n:06d}.h5"), "w") as s:
            s.attrs["stage"] = np.array([stage])
            s["cfd/k"], s["cfd/epsilon"], s["cfd/porosity"] = k, eps, por
            s["dem/position"], s["dem/diameter"] = stones, diam
    out = subprocess.run([sys.executable, script, run, "--x0", "0.5", "--x1", "1.5"],
                         capture_output=True, text=True)
    check(out.returncode == 0, f"exit {out.returncode}: {out.stderr}")
    rows = [l.split() for l in out.stdout.splitlines() if l.strip() and l.split()[0] == "1"]
    check(len(rows) == 1, f"one row for step 1, got: {out.stdout}")
    if rows:
        v = [float(x) for x in rows[0][1:]]
        zs, zt, d = stones[:3, 2], stones[:3, 2] + diam[:3], diam[:3]
        uc, ua = np.sqrt(2 * k_of(zs) / 3), np.sqrt(2 * k_of(zt) / 3)
        lc = fst.CMU**0.75 * k_of(zs)**1.5 / eps_of(zs)
        la = fst.CMU**0.75 * k_of(zt)**1.5 / eps_of(zt)
        fc = uc * np.sqrt(fst.admittance_variance(np.sqrt(np.pi / 4) * d / lc))
        fa = ua * np.sqrt(fst.admittance_variance(np.sqrt(np.pi / 4) * d / la))
        expected = [3, np.median(uc), np.median(ua), np.median(lc), np.median(la), np.median(fc),
                    np.median(fa), np.median(fa / fc), np.median(lc / uc), np.median(la / ua)]
        names = ["stones", "u'_centre", "u'_above", "L_centre", "L_above", "felt_centre",
                 "felt_above", "ratio", "T_centre", "T_above"]
        for name, got, want in zip(names, v, expected):
            if want is not None:
                # printed with three decimals
                check(abs(got - want) <= 5e-4 + 1e-12, f"{name}: {got}, expected {want:.6f}")
    empty = os.path.join(run, "empty")
    os.makedirs(os.path.join(empty, "snapshots"))
    with h5py.File(os.path.join(empty, "results.h5"), "w") as f:
        g = f.create_group("grid")
        g.attrs["origin"], g.attrs["spacing"], g.attrs["counts"] = origin, spacing, counts
    bad = subprocess.run([sys.executable, script, empty], capture_output=True, text=True)
    check(bad.returncode != 0 and "no two-way (stage 3) snapshot" in bad.stderr and empty in bad.stderr,
          f"refusal without two-way snapshots: rc {bad.returncode}, {bad.stderr!r}")

print("FAILED" if failures else "PASS", len(failures), "failure(s)")
sys.exit(1 if failures else 0)
