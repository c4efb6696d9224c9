#!/usr/bin/python3
"""Consistency check of scripts/flume_report.py on a synthetic results.h5.

    check_flume_report.py PATH/TO/flume_report.py

Scene: spheres of radius R resting on the plane z = 0 (one stone is a clump of two balls).
Two flow steps. In step 1 stone 13 moves by a known vector V; in step 2 nothing moves.
An intermediate settle snapshot puts stone 13 somewhere else, so that using any but the last
settle snapshot of a step is detected. Probe speeds during the two-way stages are base ± a
(mean base, population std a); all other stages carry 99 m/s, so leaking them is detected.
Prints 'N passed, M failed'; exit status 1 on any failure.
"""
import hashlib
import os
import shutil
import subprocess
import sys
import tempfile

import h5py
import numpy as np

SCRIPT = sys.argv[1] if len(sys.argv) > 1 else os.path.join(
    os.path.dirname(__file__), "..", "..", "scripts", "flume_report.py")
DX = 0.005
R = 0.055                     # ball radius (m); stone diameter 0.11 m ~ the flume's Dn50 0.109 m
D = 2 * R
V = np.array([0.060, -0.035, 0.015])  # imposed displacement: horizontal part on the 5 mm lattice

passed, failed = 0, 0


def check(cond, what):
    global passed, failed
    if cond:
        passed += 1
        print(f"PASS {what}")
    else:
        failed += 1
        print(f"FAIL {what}")


# stones: id -> list of ball centres (balls of radius R)
STONES0 = {
    10: [(0.1013, 0.1021, R)],
    11: [(0.3007, 0.1017, R), (0.3457, 0.1017, R)],   # a clump of two overlapping balls
    12: [(0.1009, 0.3031, R)],
    13: [(0.3011, 0.3023, R)],                         # the one that moves
}


def moved(stones, sid, v):
    out = {k: [tuple(c) for c in b] for k, b in stones.items()}
    out[sid] = [tuple(np.array(c) + v) for c in stones[sid]]
    return out


STONES1 = moved(STONES0, 13, V)
STONES_MID = moved(STONES0, 13, np.array([0.5, 0.5, 0.0]))   # a transient position mid-settle


def write_dem(g, stones, order):
    ids = list(order)
    bp, br, bb = [], [], []
    for i, sid in enumerate(ids):
        for c in stones[sid]:
            bp.append(c)
            br.append(R)
            bb.append(i)
    pos = np.array([np.mean(stones[s], axis=0) for s in ids])

    def ds(name, data, unit):
        d = g.create_dataset(name, data=data)
        d.attrs["unit"] = unit
    ds("id", np.array(ids, dtype=np.uint64), "1")
    ds("position", pos, "m")
    ds("diameter", np.full(len(ids), D), "m")
    ds("volume", np.array([len(stones[s]) * 4 / 3 * np.pi * R ** 3 for s in ids]), "m^3")
    ds("ball_position", np.array(bp, dtype=float), "m")
    ds("ball_radius", np.array(br), "m")
    ds("ball_body", np.array(bb, dtype=np.uint64), "1")


# coupling steps: time 0.1 k, stages
STAGES = [1, 1, 2, 2, 3, 3, 3, 3, 4, 4, 2, 3, 3, 3, 3, 4, 4]
TIMES = 0.1 * np.arange(1, len(STAGES) + 1)
# snapshots: (series index, stone state)
SNAPS = [(0, STONES0), (3, STONES0), (5, STONES0), (8, STONES_MID), (9, STONES1),
         (10, STONES1), (12, STONES1), (16, STONES1)]
NAMES = ["030-080", "070-040", "110-020"]
PX = np.array([0.30, 0.70, 1.10])
BASE = {1: np.array([1.0, 1.4, 1.9]), 2: np.array([1.6, 2.0, 2.5])}
AMP = {1: np.array([0.10, 0.20, 0.05]), 2: np.array([0.30, 0.01, 0.15])}
# Modelled k (m^2/s^2) at the probes: mean KM over the two-way samples (alternating +- 0.004).
KM = {1: np.array([0.015, 0.006, 0.024]), 2: np.array([0.0375, 0.0096, 0.06])}


def probe_k(t):
    k = np.full((len(t), 3), 99.0)
    count = {1: 0, 2: 0}
    for n in range(len(t)):
        if n < len(STAGES) and STAGES[n] == 3:
            step = 1 if n < 10 else 2
            k[n] = KM[step] + (0.004 if count[step] % 2 == 0 else -0.004)
            count[step] += 1
    return k


def probe_velocity():
    t = np.append(TIMES, TIMES[-1] + 0.1)            # the coupler writes one sample more
    vel = np.zeros((len(t), 3, 3))
    rng = np.random.default_rng(5)
    count = {1: 0, 2: 0}
    for n in range(len(t)):
        if n < len(STAGES) and STAGES[n] == 3:
            step = 1 if n < 10 else 2
            sign = 1 if count[step] % 2 == 0 else -1
            count[step] += 1
            speed = BASE[step] + sign * AMP[step]
        else:
            speed = np.full(3, 99.0)
        dirs = rng.normal(size=(3, 3))
        dirs /= np.linalg.norm(dirs, axis=1)[:, None]
        vel[n] = dirs * speed[:, None]
    return t, vel


def build(path):
    with h5py.File(path, "w") as f:
        f.attrs["format"] = "armorflow-results"
        f.attrs["format_version"] = 1
        s = f.create_group("series")
        s.create_dataset("time", data=TIMES).attrs["unit"] = "s"
        s.create_dataset("stage", data=np.array(STAGES, dtype=float)).attrs["unit"] = "1"
        p = f.create_group("probes")
        p.attrs["names"] = ",".join(NAMES).encode()
        t, vel = probe_velocity()
        p.create_dataset("time", data=t).attrs["unit"] = "s"
        p.create_dataset("velocity", data=vel).attrs["unit"] = "m/s"
        p.create_dataset("k", data=probe_k(t)).attrs["unit"] = "m^2/s^2"
        p.create_dataset("position", data=np.c_[PX, [0.1, 0.1, 0.1], [0.8, 0.4, 0.2]]).attrs["unit"] = "m"
        for n, (i, stones) in enumerate(SNAPS):
            g = f.create_group(f"snapshots/{n:06d}")
            g.attrs["time"] = np.array([TIMES[i]])
            g.attrs["step"] = np.array([i + 1])
            g.attrs["stage"] = np.array([STAGES[i]])
            order = sorted(stones) if n % 2 == 0 else sorted(stones, reverse=True)  # shuffled ids
            write_dem(g.create_group("dem"), stones, order)


def analytic_map(stones, x0, y0, nx, ny):
    """Brute force over all balls and all grid points (independent of the tool's windowing)."""
    xs = x0 + DX * np.arange(nx)
    ys = y0 + DX * np.arange(ny)
    best = np.full((ny, nx), np.nan)
    for balls in stones.values():
        for cx, cy, cz in balls:
            d2 = (xs[None, :] - cx) ** 2 + (ys[:, None] - cy) ** 2
            z = np.where(d2 < R * R, cz + np.sqrt(np.clip(R * R - d2, 0, None)), np.nan)
            best = np.fmax(best, z)
    return best


def run(args):
    return subprocess.run(["/usr/bin/python3", SCRIPT] + args, capture_output=True, text=True)


def main():
    tmp = tempfile.mkdtemp(prefix="flume-report-")
    res = os.path.join(tmp, "results.h5")
    build(res)
    digest = hashlib.sha256(open(res, "rb").read()).hexdigest()

    r = run([tmp, "--grid", str(DX), "--thresholds", "0.25,0.5,1.0", "--floor", "0"])
    print(r.stdout, r.stderr)
    check(r.returncode == 0, f"flume_report exits 0 (got {r.returncode})")
    check(hashlib.sha256(open(res, "rb").read()).hexdigest() == digest, "results.h5 unchanged")
    ana = os.path.join(tmp, "analysis.h5")
    check(os.path.isfile(ana), "analysis.h5 written")
    if not os.path.isfile(ana):
        return

    with h5py.File(ana, "r") as f:
        # every dataset has a unit
        missing = []
        f.visititems(lambda n, o: missing.append(n) if isinstance(o, h5py.Dataset)
                     and "unit" not in o.attrs else None)
        check(not missing, f"every dataset has a 'unit' attribute (missing: {missing})")
        check(sorted(f["steps"].keys()) == ["1", "2"], f"two flow steps (got {sorted(f['steps'])})")

        h1 = f["steps/1/height_map"]
        x0, y0, dx = (float(h1.attrs[k]) for k in ("x0", "y0", "dx"))
        ny, nx = h1.shape
        check(abs(dx - DX) < 1e-15 and h1.attrs["unit"] in ("m", b"m"), "height_map attrs dx = 0.005, unit m")
        allb = np.array([c for st in (STONES0, STONES1) for b in st.values() for c in b])
        check(x0 <= allb[:, 0].min() - R and x0 + (nx - 1) * dx >= allb[:, 0].max() + R
              and y0 <= allb[:, 1].min() - R and y0 + (ny - 1) * dx >= allb[:, 1].max() + R,
              "scan grid covers every ball of both scans")

        # 1. height maps: pointwise the analytic sphere caps at the grid points; NaN where no ball
        for key, stones in (("initial/height_map", STONES0), ("steps/1/height_map", STONES1),
                            ("steps/2/height_map", STONES1)):
            h = f[key][()]
            a = analytic_map(stones, x0, y0, nx, ny)
            same_nan = np.array_equal(np.isnan(h), np.isnan(a))
            err = np.nanmax(np.abs(h - a)) if same_nan else np.inf
            check(same_nan and err < 1e-12, f"{key} = analytic caps at grid points (max err {err:.1e} m)")
        # ... and within the grid resolution of the true surface: each ball's apex is seen within
        # the cap drop over half a cell diagonal, R - sqrt(R^2 - dx^2/2), and never above the apex
        h = f["steps/1/height_map"][()]
        xs, ys = x0 + dx * np.arange(nx), y0 + dx * np.arange(ny)
        ok = True
        for b in STONES1.values():
            for cx, cy, cz in b:
                win = h[np.ix_(np.abs(ys - cy) < R, np.abs(xs - cx) < R)]
                top = np.nanmax(win)
                ok &= cz + np.sqrt(R * R - dx * dx / 2) - 1e-12 <= top <= cz + R + 1e-12
        check(ok, "each ball apex found within the grid resolution (drop <= R - sqrt(R^2 - dx^2/2))")

        # 2. height difference: integral = change of the volume under the visible top surface
        diff = f["steps/1/height_difference"]
        check(diff.attrs["unit"] in ("mm", b"mm"), "height_difference unit mm")
        vol = np.nansum(diff[()]) / 1000.0 * dx * dx
        expected = np.pi * R * R * V[2]
        # The horizontal part of V is a whole number of cells, so old and new footprints hold the
        # same lattice points and every covered point rises by exactly V_z: the sum is N dx^2 V_z.
        # N dx^2 differs from pi R^2 by at most the area of the band of cells cut by the rim,
        # |N dx^2 - pi R^2| <= 2 pi R * sqrt(2) dx (cells within half a diagonal of the circle).
        tol = V[2] * 2 * np.pi * R * np.sqrt(2) * dx
        check(abs(vol - expected) <= tol,
              f"sum(diff) dx^2 = {vol:.4e} m^3 vs pi R^2 Vz = {expected:.4e} (tol {tol:.1e}, "
              f"{100 * tol / expected:.0f} %: one rim band of cells)")
        # the cancellation argument itself: the sum is exactly (lattice points under stone 13) dx^2 Vz
        (cx, cy, _), = STONES0[13]
        xs, ys = x0 + dx * np.arange(nx), y0 + dx * np.arange(ny)
        n_pts = int(((xs[None, :] - cx) ** 2 + (ys[:, None] - cy) ** 2 < R * R).sum())
        check(abs(vol - n_pts * dx * dx * V[2]) <= 1e-9 * expected,
              f"sum(diff) dx^2 = N dx^2 Vz with N = {n_pts} lattice points under the stone (1e-9 rel.)")
        d = diff[()]
        check(np.nanmin(d) < 0 and np.nanmax(d) > 0, "step 1 shows erosion (<0) and deposition (>0)")
        d2 = f["steps/2/height_difference"][()]
        check(np.nanmax(np.abs(d2)) == 0.0, "step 2 (no motion): height difference is zero")

        # 3. displacements and counts
        ids = f["steps/1/id"][()]
        disp = f["steps/1/displacement"][()]
        check(f["steps/1/displacement"].attrs["unit"] in ("m", b"m") and disp.shape == (4, 3),
              "displacement [n, 3] in m")
        k13 = list(ids).index(13)
        check(np.max(np.abs(disp[k13] - V)) < 1e-12, f"stone 13 displacement {disp[k13]} = {V} (1e-12)")
        others = np.delete(disp, k13, axis=0)
        check(np.max(np.abs(others)) < 1e-12, "other stones not displaced (1e-12)")
        c = f["steps/1/displaced_counts"]
        # |V| = 0.0711 m; Dn50 = 0.11 m: > 0.0275 yes, > 0.055 yes, > 0.11 no
        check(list(c[()]) == [1, 1, 0] and list(c.attrs["thresholds"]) == [0.25, 0.5, 1.0],
              f"step 1 counts {list(c[()])} == [1, 1, 0] with thresholds attr")
        check(list(f["steps/2/displaced_counts"][()]) == [0, 0, 0], "step 2 counts == [0, 0, 0]")

        # 4. probes
        for k in (1, 2):
            m, s = f[f"steps/{k}/probe_mean"][()], f[f"steps/{k}/probe_std"][()]
            names = [n.decode() if isinstance(n, bytes) else n for n in f[f"steps/{k}/names"][()]]
            check(np.allclose(m, BASE[k], atol=1e-12) and np.allclose(s, AMP[k], atol=1e-12)
                  and names == NAMES and f[f"steps/{k}/probe_mean"].attrs["unit"] in ("m/s", b"m/s"),
                  f"step {k} probe mean {m} / std {s} over the two-way stage only")
            pk = f[f"steps/{k}/probe_k"][()]
            mod = f[f"steps/{k}/probe_fluctuation_modelled"][()]
            tot = f[f"steps/{k}/probe_fluctuation_total"][()]
            check(np.allclose(pk, KM[k], rtol=1e-12, atol=0)
                  and np.allclose(mod, np.sqrt(2 * KM[k] / 3), rtol=1e-12, atol=0)
                  and np.allclose(tot, np.sqrt(AMP[k] ** 2 + 2 * KM[k] / 3), rtol=1e-12, atol=0)
                  and f[f"steps/{k}/probe_k"].attrs["unit"] in ("m^2/s^2", b"m^2/s^2"),
                  f"step {k} modelled k {pk}, sqrt(2k/3) {mod}, total fluctuation {tot}")

    # 5. plots
    for p in ("probe_speed_along_flow.png", "height_difference_step01.png",
              "height_difference_step02.png", "displaced_counts.png", "probe_stats.png"):
        fp = os.path.join(tmp, "plots", p)
        okp = os.path.isfile(fp) and open(fp, "rb").read(8) == b"\x89PNG\r\n\x1a\n"
        check(okp, f"plot {p} is a PNG")

    # 6. loose stones: without a config.yaml there is no layer geometry and no classification;
    # with a revetment config whose layer ends at y = toe_y + t/sin(45 deg) = 0.01 + 0.1 sqrt(2)
    # = 0.151 m (+ half a Dn50 = 0.206 m), stones 12 and 13 (y = 0.30 m, on the floor) lie
    # outside it: the step-1 counts without them drop to [0, 0, 0] (13 was the one that moved).
    with h5py.File(ana, "r") as f:
        check("loose_stones" not in f and "displaced_counts_layer" not in f["steps/1"],
              "no config.yaml: no loose_stones, no displaced_counts_layer")
    with open(os.path.join(tmp, "config.yaml"), "w") as fh:
        fh.write("dem:\n  scenario: revetment\n  revetment: {length: 1.0, slope: 1.0, toe_y: 0.01, "
                 "layer_thickness: 0.1}\n")
    r = run([tmp, "--grid", str(DX), "--thresholds", "0.25,0.5,1.0", "--floor", "0", "--no-plots"])
    check(r.returncode == 0 and "without the 2 loose stone(s)" in r.stdout
          and "stone loads: no dem/fluid_force or dem/mass in snapshot" in r.stdout,
          f"with a revetment config.yaml: exit 0, 2 loose stones named ({r.stdout.strip()[-160:]})")
    with h5py.File(ana, "r") as f:
        loose = sorted(int(i) for i in f["loose_stones"][()]) if "loose_stones" in f else None
        check(loose == [12, 13] and f["loose_stones"].attrs["unit"] in ("1", b"1"),
              f"loose_stones {loose} == [12, 13], unit 1")
        cl = f["steps/1/displaced_counts_layer"][()] if "displaced_counts_layer" in f["steps/1"] else None
        check(cl is not None and list(cl) == [0, 0, 0] and list(f["steps/1/displaced_counts"][()]) == [1, 1, 0],
              f"step 1 counts without them {None if cl is None else list(cl)} == [0, 0, 0], all stones [1, 1, 0]")

    # 7. scripts/flume_compare.py on that analysis: percentages of the layer's stones (4 - 2 loose)
    cmp_script = os.path.join(os.path.dirname(SCRIPT), "flume_compare.py")
    out_png = os.path.join(tmp, "compare.png")
    r = subprocess.run(["/usr/bin/python3", cmp_script, out_png, tmp + "=synthetic",
                        "--velocities", "1.0,1.4"], capture_output=True, text=True)
    check(r.returncode == 0 and os.path.isfile(out_png)
          and open(out_png, "rb").read(8) == b"\x89PNG\r\n\x1a\n", f"flume_compare writes a PNG ({r.stderr.strip()})")
    rows = open(os.path.join(tmp, "compare.csv")).read().split("\n")[1:]
    want = [f"{tmp},synthetic,{k},{v},{t},0,2,0.0" for k, v in ((1, 1.0), (2, 1.4)) for t in (0.25, 0.5, 1.0)]
    check(sorted(x for x in rows if x) == sorted(want), f"flume_compare CSV rows {rows[:2]}... = {want[:2]}...")
    # An ensemble: three runs under one label (the analysis above and two copies whose step-1
    # layer counts are [1, 1, 0] and [2, 1, 1]): median, smallest and largest per threshold.
    members = [tmp]
    for i, counts in enumerate(([1, 1, 0], [2, 1, 1])):
        m = os.path.join(tmp, f"member{i}")
        os.makedirs(m, exist_ok=True)
        shutil.copy(ana, os.path.join(m, "analysis.h5"))
        with h5py.File(os.path.join(m, "analysis.h5"), "r+") as f:
            f["steps/1/displaced_counts_layer"][...] = counts
        members.append(m)
    r = subprocess.run(["/usr/bin/python3", cmp_script, out_png] + [m + "=layers" for m in members]
                       + [tmp + "=single", "--velocities", "1.0,1.4"], capture_output=True, text=True)
    check(r.returncode == 0 and "4 run(s) in 2 label(s)" in r.stdout, f"flume_compare ensemble: exit 0 ({r.stdout.strip()} {r.stderr.strip()})")
    ens = [x.split(",") for x in open(os.path.join(tmp, "compare-ensemble.csv")).read().split("\n")[1:] if x]
    got = {(e[0], int(e[1]), float(e[3])): e[4:] for e in ens}
    want = {("layers", 1, 0.25): ["3", "1.0", "0", "2", "50.0", "0.0", "100.0"],
            ("layers", 1, 0.5): ["3", "1.0", "0", "1", "50.0", "0.0", "50.0"],
            ("layers", 1, 1.0): ["3", "0.0", "0", "1", "0.0", "0.0", "50.0"],
            ("layers", 2, 0.5): ["3", "0.0", "0", "0", "0.0", "0.0", "0.0"],
            ("single", 1, 0.5): ["1", "0.0", "0", "0", "0.0", "0.0", "0.0"]}
    check(len(ens) == 12 and all(got.get(k) == v for k, v in want.items()),
          f"flume_compare ensemble rows {[(k, got.get(k)) for k in want]} == {want}")
    # The same ensemble grown from the table of an earlier comparison: the three members read
    # back from compare.csv plus the run directory again give the same medians with 4 members.
    table = os.path.join(tmp, "earlier.csv")
    with open(os.path.join(tmp, "compare.csv")) as src, open(table, "w") as dst:
        dst.write("".join(l for l in src if ",single," not in l))
    r = subprocess.run(["/usr/bin/python3", cmp_script, out_png, table, tmp + "=layers",
                        "--velocities", "1.0,1.4"], capture_output=True, text=True)
    ens = [x.split(",") for x in open(os.path.join(tmp, "compare-ensemble.csv")).read().split("\n")[1:] if x]
    got = {(e[0], int(e[1]), float(e[3])): e[4:] for e in ens}
    check(r.returncode == 0 and "4 run(s) in 1 label(s)" in r.stdout
          and got.get(("layers", 1, 0.25)) == ["4", "0.5", "0", "2", "25.0", "0.0", "100.0"]
          and got.get(("layers", 1, 1.0)) == ["4", "0.0", "0", "1", "0.0", "0.0", "50.0"],
          f"flume_compare from an earlier table: 4 members, step 1 {got.get(('layers', 1, 0.25))} "
          f"({r.stdout.strip()} {r.stderr.strip()})")
    with open(table, "a") as fh:
        fh.write(f"{tmp},layers,2,1.4,0.25,3,2,150.0\n")
    bad_line = len(open(table).read().splitlines())
    r = subprocess.run(["/usr/bin/python3", cmp_script, out_png, table], capture_output=True, text=True)
    check(r.returncode == 2 and f"earlier.csv: line {bad_line}: count 3 of 2 stones" in r.stderr,
          f"flume_compare table with more stones displaced than the layer has: exit 2, line named ({r.stderr.strip()})")
    with open(table, "w") as fh:
        fh.write("run,label,step\n")
    r = subprocess.run(["/usr/bin/python3", cmp_script, out_png, table], capture_output=True, text=True)
    check(r.returncode == 2 and "line 1 is" in r.stderr and "expected the header" in r.stderr,
          f"flume_compare table with a wrong header: exit 2, named ({r.stderr.strip()})")
    with h5py.File(os.path.join(members[2], "analysis.h5"), "r+") as f:
        f["steps/1/displaced_counts_layer"].attrs["thresholds"] = [0.3, 0.5, 1.0]
    r = subprocess.run(["/usr/bin/python3", cmp_script, out_png] + [m + "=layers" for m in members],
                       capture_output=True, text=True)
    check(r.returncode == 2 and "labelled 'layers' have different thresholds" in r.stderr,
          f"flume_compare ensemble of different thresholds: exit 2, named ({r.stderr.strip()})")
    r = subprocess.run(["/usr/bin/python3", cmp_script, out_png, os.path.join(tmp, "nothing")],
                       capture_output=True, text=True)
    check(r.returncode == 2 and "analysis.h5: missing" in r.stderr, f"flume_compare without analysis.h5: exit 2 ({r.stderr.strip()})")

    # 7b. the exposed core: with a core of plan 1.0 m x 0.4 m (no ramps) holding all five balls,
    # the built layer covers the union of five discs of radius R, two of them (stone 11) 0.045 m
    # apart: 5 pi R^2 - lens = 0.042822 m^2, so 0.357178 m^2 of the core are exposed. The scan
    # counts 5 mm points: a disc of 11 points' radius is counted to < 1 % of its area. Stone 13
    # moves within the core without touching another stone: the exposure stays. With ramps of
    # 0.2 m at both ends the plan area is 0.4 x (1 - 0.2) = 0.32 m^2.
    core = os.path.join(tmp, "core")
    os.makedirs(core, exist_ok=True)
    shutil.copy(os.path.join(tmp, "results.h5"), core)
    union = 5 * np.pi * R ** 2 - (2 * R ** 2 * np.arccos(0.045 / (2 * R))
                                  - 0.0225 * np.sqrt(4 * R ** 2 - 0.045 ** 2))
    for ramps, area in ((0.0, 0.4), (0.2, 0.32)):
        with open(os.path.join(core, "config.yaml"), "w") as fh:
            fh.write("dem:\n  scenario: revetment\n  revetment: {length: 1.0, slope: 1.0, toe_y: 0.4, "
                     f"ramp_upstream: {ramps}, ramp_downstream: {ramps}}}\n")
        r = run([core, "--grid", str(DX), "--floor", "0", "--no-plots"])
        with h5py.File(os.path.join(core, "analysis.h5"), "r") as f:
            e0 = f["initial/exposed_core_area"]
            got = [float(e0[()])] + [float(f[f"steps/{k}/exposed_core_area"][()]) for k in (1, 2)]
            plan, unit = float(e0.attrs["core_plan_area"]), e0.attrs["unit"]
        check(r.returncode == 0 and abs(plan - area) < 1e-12 and unit in ("m^2", b"m^2")
              and f"({100 * got[1] / area:.1f} % of its plan area)" in r.stdout,
              f"exposed core, ramps {ramps} m: plan area {plan} == {area} m^2, printed ({r.stdout.strip()[-90:]})")
        if ramps == 0.0:
            check(abs(got[0] - (area - union)) < 0.01 * union and max(got) - min(got) < 0.01 * union,
                  f"exposed core {got} == {area - union:.6f} m^2 (0.4 - the five discs) within 1 % of "
                  "the discs' area, unchanged by a move within the core")

    # 7d. the layer's displaced stones by zone, from where they lay before the step. Stones 10
    # and 11 lie at y = 0.10 m, 12 and 13 at y = 0.30 m; only 13 moves (0.65 Dn50). Berm edge at
    # toe_y - crest_height x slope: with toe_y 0.4, crest 0.2 it is at 0.2 m, so 13 is on the
    # slope; with toe_y 0.25, crest 0.1 (edge 0.15 m) 13 lies beyond the core toe (on the floor,
    # still inside the layer, whose outer foot is 0.25 + 0.218 sqrt(2) = 0.56 m); with toe_y 0.6
    # and crest 0.2 (edge at 0.4 m) 13 lies on the berm.
    for toe, crest, want in ((0.4, 0.2, [[0, 0, 0], [1, 1, 0], [0, 0, 0]]),
                             (0.25, 0.1, [[0, 0, 0], [0, 0, 0], [1, 1, 0]]),
                             (0.6, 0.2, [[1, 1, 0], [0, 0, 0], [0, 0, 0]])):
        with open(os.path.join(core, "config.yaml"), "w") as fh:
            fh.write("dem:\n  scenario: revetment\n  revetment: {length: 1.0, slope: 1.0, "
                     f"toe_y: {toe}, crest_height: {crest}}}\n")
        plots = [] if toe == 0.25 else ["--no-plots"]  # one case draws the plots
        r = run([core, "--grid", str(DX), "--floor", "0", "--thresholds", "0.25,0.5,1.0"] + plots)
        if not plots:
            png = os.path.join(core, "plots", "displaced_counts_zones.png")
            with open(png, "rb") as fh:
                check(fh.read(8) == b"\x89PNG\r\n\x1a\n", "plot displaced_counts_zones.png is a PNG")
        with h5py.File(os.path.join(core, "analysis.h5"), "r") as f:
            z = f["steps/1/displaced_counts_zones"]
            got = z[()].tolist()
            zones = z.attrs["zones"]
            zones = zones.decode() if isinstance(zones, bytes) else zones
            layer = f["steps/1/displaced_counts_layer"][()].tolist()
            step2 = f["steps/2/displaced_counts_zones"][()].tolist()
        line = " / ".join(str(want[k][1]) for k in range(3))
        check(r.returncode == 0 and got == want and zones == "crest,slope,toe"
              and [sum(c) for c in zip(*got)] == layer and step2 == [[0, 0, 0]] * 3
              and f">0.5Dn50: {line}" in r.stdout,
              f"zones toe_y {toe}, crest {crest}: {got} == {want}, rows sum to the layer's "
              f"counts {layer}, printed ({r.stdout.strip()[-120:]})")

    # 7c. load against resistance on a 1:1 slope (toe_y 0.75 m, crest 0.45 m, plane z = 0.75 - y):
    # single-ball stones of density 2650 in three two-way snapshots. Exposed are those in the
    # section (0 <= x <= 1) over the slope (0.30 <= y <= 0.75) whose centre lies more than half the
    # layer thickness (0.109 m) from the plane. A: buoyancy only, so its load is its submerged
    # weight: 45 deg to the normal. B: buoyancy + f W' along the flow, f = 0.5, 0.5, 1.0: median
    # atan(sqrt(sin^2 + f^2) / cos) = atan(sqrt(1.5)) = 50.77 deg, largest atan(sqrt(3)) = 60 deg.
    # E: pushed off the slope by 2 W' along its outward normal (an angle beyond 90 deg). C lies
    # 0.035 m from the plane (buried), D outside the section: both have loads of 50 W' that would
    # show if they were counted. Expected angles are computed here as arccos(-T.n / |T|).
    slope_dir = os.path.join(tmp, "slope")
    os.makedirs(slope_dir, exist_ok=True)
    with open(os.path.join(slope_dir, "config.yaml"), "w") as fh:
        fh.write("gravity: [0, 0, -9.81]\ndem:\n  scenario: revetment\n  revetment: {length: 1.0, "
                 "slope: 1.0, toe_y: 0.75, crest_height: 0.45, layer_thickness: 0.218}\n")
    centres = {1: (0.5, 0.5, 0.45), 2: (0.3, 0.4, 0.55), 3: (0.5, 0.6, 0.20), 4: (1.2, 0.5, 0.45),
               5: (0.7, 0.5, 0.45)}
    vol, rho_s, rho_w, g = 4 / 3 * np.pi * R ** 3, 2650.0, 1000.0, 9.81
    mass = rho_s * vol
    w_sub = (rho_s - rho_w) * vol * g
    nrm = np.array([0.0, 1.0, 1.0]) / np.sqrt(2.0)
    buoy = np.array([0.0, 0.0, rho_w * vol * g])

    def loads(f_b):
        return {1: buoy, 2: buoy + np.array([f_b * w_sub, 0, 0]), 3: buoy + 50 * w_sub * np.array([1, 0, 0]),
                4: buoy + 50 * w_sub * np.array([1, 0, 0]), 5: buoy + 2 * w_sub * nrm}

    def angle(F):
        T = F + np.array([0, 0, -mass * g])
        return np.degrees(np.arccos(-T @ nrm / np.linalg.norm(T)))
    snaps = [(0.1, 1, loads(0.0)), (0.2, 3, loads(0.5)), (0.3, 3, loads(1.0)), (0.4, 3, loads(0.5)),
             (0.5, 4, loads(0.0))]
    with h5py.File(os.path.join(slope_dir, "results.h5"), "w") as f:
        f.create_dataset("series/time", data=[t for t, _, _ in snaps]).attrs["unit"] = "s"
        f.create_dataset("series/stage", data=[float(st) for _, st, _ in snaps]).attrs["unit"] = "1"
        for n, (t, st, F) in enumerate(snaps):
            grp = f.create_group(f"snapshots/{n:06d}")
            grp.attrs["time"], grp.attrs["step"], grp.attrs["stage"] = [t], [n + 1], [st]
            ids = sorted(centres, reverse=n % 2 == 1)            # shuffled between snapshots
            d = grp.create_group("dem")
            for name, data, unit in (
                    ("id", np.array(ids, np.uint64), "1"), ("position", [centres[i] for i in ids], "m"),
                    ("diameter", np.full(len(ids), D), "m"), ("mass", np.full(len(ids), mass), "kg"),
                    ("density", np.full(len(ids), rho_s), "kg/m^3"),
                    ("fluid_force", np.array([F[i] for i in ids]), "N"),
                    ("ball_position", [centres[i] for i in ids], "m"), ("ball_radius", np.full(len(ids), R), "m"),
                    ("ball_body", np.arange(len(ids), dtype=np.uint64), "1")):
                d.create_dataset(name, data=data).attrs["unit"] = unit
    r = run([slope_dir, "--grid", "0.01", "--angles", "46,50,55,90"])
    exp_med = {1: angle(loads(0.5)[1]), 2: angle(loads(0.5)[2]), 5: angle(loads(0.5)[5])}
    exp_max = {1: exp_med[1], 2: angle(loads(1.0)[2]), 5: exp_med[5]}
    check(r.returncode == 0 and "3 exposed stones" in r.stdout and "above 46/50/55/90 deg: 2/2/1/1" in r.stdout,
          f"stone loads on a 1:1 slope: exit 0, 3 exposed stones, counts printed ({r.stdout.strip()[-220:]})")
    with h5py.File(os.path.join(slope_dir, "analysis.h5"), "r") as f:
        st = f["steps/1/stability"] if "stability" in f["steps/1"] else None
        ok = st is not None
        if ok:
            got_ids = [int(i) for i in st["id"][()]]
            med = dict(zip(got_ids, st["required_friction_angle_median"][()]))
            top = dict(zip(got_ids, st["required_friction_angle_max"][()]))
            ok = (sorted(got_ids) == [1, 2, 5] and int(st.attrs["samples"]) == 3
                  and all(abs(med[i] - exp_med[i]) < 1e-9 and abs(top[i] - exp_max[i]) < 1e-9 for i in got_ids)
                  and abs(exp_med[1] - 45.0) < 1e-9 and abs(exp_med[2] - np.degrees(np.arctan(np.sqrt(1.5)))) < 1e-9
                  and abs(exp_max[2] - 60.0) < 1e-9 and exp_med[5] > 90.0
                  and list(st["exceedance_counts"][()]) == [2, 2, 1, 1]
                  and list(st["exceedance_counts"].attrs["angles"]) == [46, 50, 55, 90]
                  and st["required_friction_angle_median"].attrs["unit"] in ("deg", b"deg")
                  and abs(float(st.attrs["slope_angle"]) - 45.0) < 1e-12)
        check(ok, f"required friction angles: ids [1, 2, 5] (buried and outside left out), A 45, B 50.77 "
                  f"(largest 60), E {exp_med[5]:.2f} deg, 1e-9; counts [2, 2, 1, 1] "
                  f"(got {None if st is None else (med, top)})")
    fp = os.path.join(slope_dir, "plots", "required_friction_angle.png")
    check(os.path.isfile(fp) and open(fp, "rb").read(8) == b"\x89PNG\r\n\x1a\n", "plot required_friction_angle.png")
    # ... and into scripts/flume_compare.py's OUT-stability.csv: one row per angle with the exposed
    # stones, the 50th/90th percentile and largest of their medians and the largest single value.
    cmp_png = os.path.join(slope_dir, "cmp.png")
    r = subprocess.run(["/usr/bin/python3", os.path.join(os.path.dirname(SCRIPT), "flume_compare.py"),
                        cmp_png, slope_dir + "=slope", "--velocities", "1.7"], capture_output=True, text=True)
    rows = [x.split(",") for x in open(os.path.join(slope_dir, "cmp-stability.csv")).read().split("\n")[1:] if x] \
        if os.path.isfile(os.path.join(slope_dir, "cmp-stability.csv")) else []
    meds = sorted(exp_med.values())
    ok = (r.returncode == 0 and len(rows) == 4
          and [(float(x[9]), int(x[10])) for x in rows] == [(46.0, 2), (50.0, 2), (55.0, 1), (90.0, 1)]
          and all(x[1] == "slope" and x[2] == "1" and float(x[3]) == 1.7 and x[4] == "3" for x in rows)
          and abs(float(rows[0][5]) - np.percentile(meds, 50)) < 1e-3
          and abs(float(rows[0][6]) - np.percentile(meds, 90)) < 1e-3
          and abs(float(rows[0][7]) - meds[-1]) < 1e-3 and abs(float(rows[0][8]) - max(exp_max.values())) < 1e-3)
    check(ok, f"flume_compare stability table: 4 rows, exposed 3, p50/p90/max of the medians, counts per angle "
              f"({r.stderr.strip()} {rows[:1]})")
    r = run([slope_dir, "--angles", "steep"])
    check(r.returncode == 1 and "--angles" in r.stderr, f"--angles steep: exit 1, named ({r.stderr.strip()})")

    # 8. errors: missing file, no snapshots
    empty = tempfile.mkdtemp(prefix="flume-report-empty-")
    r = run([empty])
    check(r.returncode == 2 and "results.h5" in r.stderr, f"missing results.h5: exit 2, named ({r.stderr.strip()})")
    with h5py.File(os.path.join(empty, "results.h5"), "w") as f:
        f.create_group("series")
    r = run([empty])
    check(r.returncode == 2 and "results.h5" in r.stderr and "snapshots" in r.stderr,
          f"no snapshots: exit 2, named ({r.stderr.strip()})")
    if failed == 0:
        shutil.rmtree(tmp, ignore_errors=True)
    shutil.rmtree(empty, ignore_errors=True)


if __name__ == "__main__":
    try:
        main()
    except Exception as e:  # a crash is a failure, not a pass
        import traceback
        traceback.print_exc()
        failed += 1
    print(f"{passed} passed, {failed} failed")
    sys.exit(1 if failed else 0)
