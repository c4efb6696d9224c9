#!/usr/bin/env python3
"""The modelled turbulence at a flume run's stones and one stone diameter above them.

For each two-way flow step of RUN (a run directory with results.h5 and snapshots/), over every
fifth snapshot of the step from the fifth on, the stones in the full section (x in [X0, X1])
whose point one nominal diameter above the centre lies in the open flow (cell porosity > 0.9
there, interpolated): the medians of
  - u' = sqrt(2k/3) at the centre and at the point above,
  - the turbulence length L = C_mu^(3/4) k^(3/2) / eps there,
  - the u' the stone feels through Vickery's admittance, sqrt(2k/3 R(sqrt(A)/L)) with
    sqrt(A) = sqrt(pi/4) d (docs/forces.md, turbulent_dispersion), R by quadrature over the von
    Karman spectrum,
  - the eddy lifetime L / u' (Gosman & Ioannides 1983), against the force model's fixed T_L,
  - the ratio of the felt u' above to the felt u' at the centre.
What a load taken from the flow above a stone (Hofland 2005) would change (docs/flume.md,
session 21). Fields are interpolated trilinearly between cell centres, as the force model does.

  flume_stone_turbulence.py RUN [--x0 0.5] [--x1 2.0]
"""
import argparse
import glob
import os
import sys

import h5py
import numpy as np

CMU = 0.09


def interpolate(field, origin, spacing, counts, points):
    """Trilinear interpolation of a cell-centred field stored [k][j][i] at points (N, 3)."""
    q = (points - origin) / spacing - 0.5
    i0 = np.floor(q).astype(int)
    t = q - i0
    out = np.zeros(len(points))
    for dx in (0, 1):
        for dy in (0, 1):
            for dz in (0, 1):
                ix = np.clip(i0[:, 0] + dx, 0, counts[0] - 1)
                iy = np.clip(i0[:, 1] + dy, 0, counts[1] - 1)
                iz = np.clip(i0[:, 2] + dz, 0, counts[2] - 1)
                w = ((t[:, 0] if dx else 1 - t[:, 0]) * (t[:, 1] if dy else 1 - t[:, 1]) *
                     (t[:, 2] if dz else 1 - t[:, 2]))
                out += w * field[iz, iy, ix]
    return out


_F = np.logspace(-9, 5, 8000)
_S = 4.0 / (1.0 + 70.8 * _F**2) ** (5.0 / 6.0)


def admittance_variance(x):
    """R(x) = int chi^2 S df / int S df, chi^2 = 1 / (1 + (2 x f)^(4/3))^2 (Vickery 1965)."""
    x = np.atleast_1d(x)
    chi2 = 1.0 / (1.0 + (2.0 * x[:, None] * _F[None, :]) ** (4.0 / 3.0)) ** 2
    return np.trapz(chi2 * _S, _F, axis=1) / np.trapz(_S, _F)


def two_way_steps(files):
    """The snapshot files of each two-way stage (stage 3), in order."""
    blocks, previous = [], None
    for name in files:
        with h5py.File(name, "r") as g:
            stage = int(g.attrs["stage"][0])
        if stage == 3:
            if previous != 3:
                blocks.append([])
            blocks[-1].append(name)
        previous = stage
    return blocks


def main():
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("run")
    p.add_argument("--x0", type=float, default=0.5, help="start of the full section, m")
    p.add_argument("--x1", type=float, default=2.0, help="end of the full section, m")
    a = p.parse_args()
    results = os.path.join(a.run, "results.h5")
    if not os.path.exists(results):
        sys.exit(f"flume_stone_turbulence: {results}: file not found (expected the run's results.h5)")
    with h5py.File(results, "r") as f:
        origin = np.array(f["grid"].attrs["origin"], float)
        spacing = np.array(f["grid"].attrs["spacing"], float)
        counts = np.array(f["grid"].attrs["counts"], int)
    files = sorted(glob.glob(os.path.join(a.run, "snapshots", "*.h5")))
    blocks = two_way_steps(files)
    if not blocks:
        sys.exit(f"flume_stone_turbulence: {a.run}/snapshots: no two-way (stage 3) snapshot")
    print("step  stones  u'_centre  u'_above  L_centre  L_above  felt_centre  felt_above  "
          "ratio  T_centre  T_above   (medians; m/s, m, s)")
    for number, block in enumerate(blocks, 1):
        rows = []
        for name in block[4::5]:
            with h5py.File(name, "r") as g:
                k, eps, por = g["cfd/k"][:], g["cfd/epsilon"][:], g["cfd/porosity"][:]
                pos, d = g["dem/position"][:], g["dem/diameter"][:]
            sel = (pos[:, 0] > a.x0) & (pos[:, 0] < a.x1)
            pos, d = pos[sel], d[sel]
            above = pos + np.c_[np.zeros(len(d)), np.zeros(len(d)), d]
            exposed = interpolate(por, origin, spacing, counts, above) > 0.9
            pos, above, d = pos[exposed], above[exposed], d[exposed]
            for point, tag in ((pos, "c"), (above, "a")):
                kk = np.maximum(interpolate(k, origin, spacing, counts, point), 1e-12)
                ee = np.maximum(interpolate(eps, origin, spacing, counts, point), 1e-12)
                length = CMU**0.75 * kk**1.5 / ee
                u = np.sqrt(2.0 * kk / 3.0)
                felt = u * np.sqrt(admittance_variance(np.sqrt(np.pi / 4.0) * d / length))
                if tag == "c":
                    uc, lc, fc, tc = u, length, felt, length / u
                else:
                    rows.extend(zip(uc, u, lc, length, fc, felt, felt / fc, tc, length / u))
        if not rows:
            print(f"{number:4d}  no exposed stones in the full section")
            continue
        m = np.median(np.array(rows), axis=0)
        print(f"{number:4d}  {len(rows):6d}  " + "  ".join(f"{v:8.3f}" for v in m))


if __name__ == "__main__":
    main()
