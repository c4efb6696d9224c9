#!/usr/bin/python3
"""End-to-end check of a real coupled flume run and its report (issue: the seed's flume, tests).

    check_flume_run.py RUN_DIR

RUN_DIR holds results.h5 from `armorflow run` and analysis.h5 + plots/ from
scripts/flume_report.py. Checked, each against results.h5 read here independently:
  1. presence and units: every flow step has height_map (m), height_difference (mm),
     displacement (m), displaced_counts (1, thresholds in Dn50), probe_mean/probe_std (m/s);
     the plots of figs. 4/8, 5/10 and 9 exist and are PNG files;
  2. displacements = body position in the step's scan minus the previous scan, per id (1e-12 m);
     counts = number of |displacement| > threshold x Dn50;
  3. probe mean and fluctuation = mean and population std of the speed over the step's two-way
     stage (1e-12 relative);
     the modelled part (k-epsilon): /probes/k finite and >= 0 there, probe_k = its mean and
     probe_fluctuation_total = sqrt(probe_std^2 + 2 probe_k / 3) (1e-12 relative);
  4. height difference: (a) every lattice point where the map changes lies in the old or new
     footprint (plan disc of a ball) of a stone one of whose balls moved by more than 1e-9 m
     (translation or rotation): unmoved stones
     leave no trace; (b) the map integrates to the change of the volume under the visible top
     surface of the displaced stones, sum(dh) dx^2 = V(new) - V(old), with V computed here from
     the balls on the same 5 mm lattice (1e-9 relative + 1e-12 m^3); (c) that volume change is
     bounded by the displaced stones' own motion: |sum(dh) dx^2| <= sum_i A_i (|dz_i| + 2 r_i)
     over the displaced stones (A_i the plan area of stone i's balls, r_i its largest ball);
  5. the run moved something: at least one stone displaced by > 1e-6 m over the campaign.
Prints 'N passed, M failed'; exit status 1 on any failure.
"""
import os
import sys

import h5py
import numpy as np

run = sys.argv[1]
passed, failed = 0, 0


def check(cond, what):
    global passed, failed
    if cond:
        passed += 1
        print(f"PASS {what}")
    else:
        failed += 1
        print(f"FAIL {what}")


def unit(ds):
    u = ds.attrs.get("unit")
    return u.decode() if isinstance(u, bytes) else u


def top_surface(balls, x0, y0, dx, nx, ny):
    """Highest ball surface over each lattice point (written here again, independently)."""
    xs = x0 + dx * np.arange(nx)
    ys = y0 + dx * np.arange(ny)
    X, Y = np.meshgrid(xs, ys)
    h = np.full((ny, nx), np.nan)
    for (cx, cy, cz), r in balls:
        d2 = (X - cx) ** 2 + (Y - cy) ** 2
        m = d2 < r * r
        z = cz + np.sqrt(np.maximum(r * r - d2, 0.0))
        h[m] = np.fmax(h[m], z[m])
    return h


res = h5py.File(os.path.join(run, "results.h5"), "r")
ana = h5py.File(os.path.join(run, "analysis.h5"), "r")
steps = sorted(ana["steps"].keys(), key=int)
check(len(steps) >= 2, f"{len(steps)} flow steps in analysis.h5 (>= 2)")


def scan(name):
    s = res["snapshots"][name]["dem"]
    return {"id": s["id"][()], "pos": s["position"][()], "body": s["ball_body"][()],
            "bpos": s["ball_position"][()], "brad": s["ball_radius"][()],
            "time": float(res["snapshots"][name].attrs["time"][0])}


moved_total = 0.0
series_t = res["series/time"][()]
series_stage = res["series/stage"][()]
probe_t = res["probes/time"][()]
probe_v = res["probes/velocity"][()]
probe_k = res["probes/k"][()] if "probes/k" in res else None
for k in steps:
    g = ana["steps"][k]
    # 1. presence and units
    want = {"height_map": "m", "height_difference": "mm", "displacement": "m",
            "displaced_counts": "1", "probe_mean": "m/s", "probe_std": "m/s", "id": "1"}
    check(all(n in g and unit(g[n]) == u for n, u in want.items()),
          f"step {k}: datasets and units {sorted(want.items())}")
    cnt = g["displaced_counts"]
    thr = cnt.attrs["thresholds"]
    check(cnt.attrs["thresholds_unit"] in ("Dn50", b"Dn50") and len(thr) == cnt.shape[0],
          f"step {k}: count thresholds {list(thr)} in Dn50")
    # 2. displacements and counts from the snapshots
    new, old = scan(g.attrs["snapshot"]), scan(g.attrs["previous_snapshot"])
    ids = g["id"][()]
    po = {int(i): p for i, p in zip(old["id"], old["pos"])}
    pn = {int(i): p for i, p in zip(new["id"], new["pos"])}
    disp = np.array([pn[int(i)] - po[int(i)] for i in ids])
    check(np.max(np.abs(disp - g["displacement"][()])) <= 1e-12,
          f"step {k}: displacement = position difference of the scans (1e-12 m)")
    dn50 = float(cnt.attrs["dn50"])
    mag = np.linalg.norm(disp, axis=1)
    expect = [int((mag > t * dn50).sum()) for t in thr]
    check(list(cnt[()]) == expect, f"step {k}: counts {list(cnt[()])} = {expect}")
    # The counts without the stones the build left outside the layer (a revetment run has both).
    check("loose_stones" in ana and "displaced_counts_layer" in g
          and unit(g["displaced_counts_layer"]) == "1",
          f"step {k}: loose_stones and displaced_counts_layer (unit 1) present")
    if "loose_stones" in ana and "displaced_counts_layer" in g:
        keep = ~np.isin(ids, ana["loose_stones"][()])
        expect_layer = [int((mag[keep] > t * dn50).sum()) for t in thr]
        check(list(g["displaced_counts_layer"][()]) == expect_layer,
              f"step {k}: counts without the {int((~keep).sum())} loose stone(s) "
              f"{list(g['displaced_counts_layer'][()])} = {expect_layer}")
        # ... and split by zone: every layer stone in exactly one of crest / slope / toe.
        z = g["displaced_counts_zones"][()] if "displaced_counts_zones" in g else None
        check(z is not None and z.shape == (3, len(thr))
              and list(z.sum(axis=0)) == list(g["displaced_counts_layer"][()]),
              f"step {k}: displaced_counts_zones {None if z is None else z.tolist()} sum to "
              "displaced_counts_layer")
    moved_total = max(moved_total, float(mag.max()))
    # 3. probe statistics over this step's two-way stage
    t_prev, t_end = old["time"], new["time"]
    two = series_t[(series_stage == 3) & (series_t > t_prev) & (series_t <= t_end)]
    sel = np.isin(probe_t, two)
    speed = np.linalg.norm(probe_v[sel], axis=2)
    ok = sel.sum() == g["probe_mean"].attrs["samples"] and np.allclose(
        speed.mean(axis=0), g["probe_mean"][()], rtol=1e-12, atol=0) and np.allclose(
        speed.std(axis=0), g["probe_std"][()], rtol=1e-12, atol=1e-15)
    check(ok, f"step {k}: probe mean/std over {sel.sum()} two-way samples")
    # 3b. the modelled fluctuation (the tiny flume runs k-epsilon): /probes/k over the same samples
    if probe_k is None:
        check(False, f"step {k}: /probes/k (the CFD runs k-epsilon) is missing")
    else:
        km = probe_k[sel].mean(axis=0)
        ok = (np.all(np.isfinite(probe_k[sel])) and np.all(probe_k[sel] >= 0)
              and np.allclose(km, g["probe_k"][()], rtol=1e-12, atol=0)
              and np.allclose(np.sqrt(g["probe_std"][()] ** 2 + 2 * km / 3),
                              g["probe_fluctuation_total"][()], rtol=1e-12, atol=0))
        check(ok, f"step {k}: modelled k {km} >= 0 and total fluctuation sqrt(std^2 + 2k/3)")
    # 4. height difference against the balls
    hd = g["height_difference"]
    dx, x0, y0 = float(hd.attrs["dx"]), float(hd.attrs["x0"]), float(hd.attrs["y0"])
    floor = float(hd.attrs["floor"])
    ny, nx = hd.shape
    dh = hd[()] / 1000.0
    # ball_body indexes the body arrays of the same snapshot; a stone "moved" when any of its
    # balls moved (a rotation without translation also changes the scan)
    def body_ids(s):
        return np.array([int(s["id"][b]) for b in s["body"]])

    # A ball moved by delta changes the height of a grid point under it by at most
    # delta + sqrt(2 r delta): z = z_c + sqrt(r^2 - d^2) is steep at the rim of its cap (a stone
    # resting with round-off motion of 1e-13 m changes a rim point by up to 1e-7 m). So stones
    # that moved by more than MOVED are "displaced", and a point "changed" when |dh| exceeds what
    # the others can do there: MOVED + sqrt(2 r_max MOVED).
    MOVED = 1e-9  # m
    bo, bn = body_ids(old), body_ids(new)
    moved = set()
    for i in ids:
        a, b = old["bpos"][bo == i], new["bpos"][bn == i]
        if a.shape != b.shape or np.max(np.abs(a - b)) > MOVED:
            moved.add(int(i))
    rim = MOVED + np.sqrt(2.0 * max(old["brad"].max(), new["brad"].max()) * MOVED)
    mo = [(p, r) for p, r, i in zip(old["bpos"], old["brad"], bo) if i in moved]
    mn = [(p, r) for p, r, i in zip(new["bpos"], new["brad"], bn) if i in moved]
    foot = ~np.isnan(top_surface(mo, x0, y0, dx, nx, ny)) | ~np.isnan(
        top_surface(mn, x0, y0, dx, nx, ny))
    changed = np.nan_to_num(np.abs(dh)) > rim  # m
    check(not (changed & ~foot).any(),
          f"step {k}: the map changes only under displaced stones ({int(changed.sum())} points, "
          f"{len(moved)} stones moved)")
    ho = top_surface(list(zip(old["bpos"], old["brad"])), x0, y0, dx, nx, ny)
    hn = top_surface(list(zip(new["bpos"], new["brad"])), x0, y0, dx, nx, ny)
    vo = np.nansum(np.where(np.isnan(ho), floor, ho) - floor) * dx * dx
    vn = np.nansum(np.where(np.isnan(hn), floor, hn) - floor) * dx * dx
    vol = np.nansum(dh) * dx * dx
    check(abs(vol - (vn - vo)) <= 1e-9 * max(abs(vn), abs(vo)) + 1e-12,
          f"step {k}: sum(dh) dx^2 = {vol:.4e} m^3 = V(new) - V(old) = {vn - vo:.4e} m^3")
    bound = 0.0
    for i in moved:
        sel_o = bo == i
        area = np.count_nonzero(~np.isnan(top_surface(
            list(zip(old["bpos"][sel_o], old["brad"][sel_o])), x0, y0, dx, nx, ny))) * dx * dx
        bound += area * (abs(pn[i][2] - po[i][2]) + 2 * old["brad"][sel_o].max())
    check(abs(vol) <= bound + 1e-12,
          f"step {k}: |volume change| {abs(vol):.3e} <= displaced stones' bound {bound:.3e} m^3")

check(moved_total > 1e-6, f"largest displacement of a step {moved_total:.3e} m > 1e-6 m")
plots = ["height_difference_step01.png", "displaced_counts.png", "probe_speed_along_flow.png",
         "probe_stats.png"]
for p in plots:
    path = os.path.join(run, "plots", p)
    ok = os.path.isfile(path) and open(path, "rb").read(8) == b"\x89PNG\r\n\x1a\n"
    check(ok, f"plot {p} is a PNG")
print(f"{passed} passed, {failed} failed")
sys.exit(1 if failed else 0)
