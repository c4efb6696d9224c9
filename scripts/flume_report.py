#!/usr/bin/python3
"""Flume-experiment post-processing of an ArmorFlow run (docs/flume-outputs.md).

    scripts/flume_report.py RUN_DIR [--grid 0.005] [--thresholds 0.25,0.5,1.0] [--floor auto|nan|Z]
                            [--measured FILE.h5 [--case NAME]]

With --measured (the measured-data format, docs/measured-data.md) the probe speeds measured at the
same flow step and probe name are set against the simulated ones: measured-minus-simulated
residuals in analysis.h5 and the plots of the paper's figs. 8 (measured dots, simulated lines along
the flume) and 9 (differences per probe).

Reads RUN_DIR/results.h5 (never modified), writes RUN_DIR/analysis.h5 and RUN_DIR/plots/*.png.
Debian python only: python3-h5py, python3-numpy, python3-matplotlib.
Exit codes: 0 success, 1 bad command line, 2 input missing or incomplete, 7 output not writable.
"""
import argparse
import os
import sys
import warnings

import numpy as np

try:
    import h5py
except ImportError:  # pragma: no cover
    sys.stderr.write("flume_report: python3-h5py is not installed (apt-get install python3-h5py)\n")
    sys.exit(2)

SETTLE, TWO_WAY = 4, 3


class InputError(Exception):
    """results.h5 missing or lacking what the report needs (exit 2)."""


def scalar_attr(obj, name, path):
    if name not in obj.attrs:
        raise InputError(f"{path}: {obj.name} has no attribute '{name}'")
    v = np.asarray(obj.attrs[name]).reshape(-1)
    return v[0].item()


def text_attr(obj, name, default=""):
    v = obj.attrs.get(name, default)
    if isinstance(v, bytes):
        return v.decode()
    if isinstance(v, np.ndarray):
        v = v.reshape(-1)[0]
        return v.decode() if isinstance(v, bytes) else str(v)
    return str(v)


def need(group, name, path):
    if name not in group:
        raise InputError(f"{path}: {group.name}/{name} is missing")
    return group[name][()]


# ---------------------------------------------------------------------------------------------
# Flow steps
# ---------------------------------------------------------------------------------------------
def flow_steps(snaps):
    """snaps: list of (name, time, stage) sorted by name. Returns the list of snapshot indices
    that end a flow step: the last snapshot of a settle run (stage 4) that follows a two-way
    stage (3) seen since the previous step end."""
    ends, seen_two_way = [], False
    for i, (_, _, stage) in enumerate(snaps):
        if stage == TWO_WAY:
            seen_two_way = True
        last_of_run = i + 1 == len(snaps) or snaps[i + 1][2] != SETTLE
        if stage == SETTLE and last_of_run and seen_two_way:
            ends.append(i)
            seen_two_way = False
    return ends


# ---------------------------------------------------------------------------------------------
# Laser scan
# ---------------------------------------------------------------------------------------------
def scan_grid(scans, dx):
    """One (x0, y0, nx, ny) for all scans so that maps can be subtracted cell by cell.
    Grid points are x0 + i dx, y0 + j dx with x0, y0 integer multiples of dx."""
    lo = np.array([np.inf, np.inf])
    hi = -lo
    for s in scans:
        c, r = s["ball_position"], s["ball_radius"]
        if len(r):
            lo = np.minimum(lo, (c[:, :2] - r[:, None]).min(axis=0))
            hi = np.maximum(hi, (c[:, :2] + r[:, None]).max(axis=0))
    if not np.all(np.isfinite(lo)):
        raise InputError("no balls in any scanned snapshot")
    i0 = np.floor(lo / dx).astype(int)
    i1 = np.ceil(hi / dx).astype(int)
    n = i1 - i0 + 1
    return i0[0] * dx, i0[1] * dx, int(n[0]), int(n[1])


def height_map(centres, radii, x0, y0, dx, nx, ny):
    """[ny, nx]: highest z of any ball surface above grid point (x0 + i dx, y0 + j dx);
    z_c + sqrt(r^2 - d^2) for horizontal distance d < r; NaN where no ball."""
    h = np.full((ny, nx), -np.inf)
    for (cx, cy, cz), r in zip(centres, radii):
        i_lo = max(int(np.ceil((cx - r - x0) / dx)), 0)
        i_hi = min(int(np.floor((cx + r - x0) / dx)), nx - 1)
        j_lo = max(int(np.ceil((cy - r - y0) / dx)), 0)
        j_hi = min(int(np.floor((cy + r - y0) / dx)), ny - 1)
        if i_lo > i_hi or j_lo > j_hi:
            continue
        xs = x0 + dx * np.arange(i_lo, i_hi + 1)
        ys = y0 + dx * np.arange(j_lo, j_hi + 1)
        d2 = (xs[None, :] - cx) ** 2 + (ys[:, None] - cy) ** 2
        inside = d2 < r * r
        z = np.where(inside, cz + np.sqrt(np.where(inside, r * r - d2, 0.0)), -np.inf)
        win = h[j_lo:j_hi + 1, i_lo:i_hi + 1]
        np.maximum(win, z, out=win)
    h[np.isneginf(h)] = np.nan
    return h


def height_difference(new, old, floor):
    """new - old in mm. Where only one scan has a stone, the other is taken as the floor
    (None: NaN there). NaN where neither has a stone."""
    a, b = new.copy(), old.copy()
    if floor is not None:
        a[np.isnan(a) & ~np.isnan(b)] = floor
        b[np.isnan(b) & ~np.isnan(a)] = floor
    return (a - b) * 1000.0


# ---------------------------------------------------------------------------------------------
# Reading
# ---------------------------------------------------------------------------------------------
def open_h5(path, expected):
    """path opened read-only as HDF5, or InputError naming it and what was expected there."""
    if not os.path.isfile(path):
        raise InputError(f"{path}: file not found (expected {expected})")
    try:
        return h5py.File(path, "r")
    except OSError as e:
        raise InputError(f"{path}: cannot be opened as HDF5 ({e})")


def read_run(path):
    with open_h5(path, "the run's results.h5") as f:
        if "snapshots" not in f or len(f["snapshots"]) == 0:
            raise InputError(f"{path}: no /snapshots (the run wrote no output interval)")
        snaps = []
        for name in sorted(f["snapshots"]):
            g = f["snapshots"][name]
            snaps.append((name, float(scalar_attr(g, "time", path)),
                          int(round(scalar_attr(g, "stage", path)))))
        ends = flow_steps(snaps)
        if not ends:
            stages = "".join(str(s[2]) for s in snaps)
            raise InputError(f"{path}: no complete flow step (no settle-stage (4) snapshot after "
                             f"a two-way stage (3)); snapshot stages in order: {stages}")
        wanted = [0] + ends
        scans = []
        for i in wanted:
            name, t, stage = snaps[i]
            g = f["snapshots"][name]
            if "dem" not in g:
                raise InputError(f"{path}: {g.name}/dem is missing")
            d = g["dem"]
            scan = {"name": name, "time": t, "stage": stage}
            for k in ("ball_position", "ball_radius", "ball_body", "position", "id", "diameter"):
                scan[k] = need(d, k, path)
            scan["ball_position"] = np.asarray(scan["ball_position"], float).reshape(-1, 3)
            scan["position"] = np.asarray(scan["position"], float).reshape(-1, 3)
            scans.append(scan)
        series = {}
        if "series" in f:
            for k in ("time", "stage"):
                if k in f["series"]:
                    series[k] = f["series"][k][()]
        probes = None
        if "probes" in f and "velocity" in f["probes"] and "time" in f["probes"]:
            p = f["probes"]
            vel = p["velocity"][()]
            names = [n for n in text_attr(p, "names").split(",") if n]
            if len(names) != vel.shape[1]:
                names = [f"probe{i}" for i in range(vel.shape[1])]
            pos = p["position"][()] if "position" in p else None
            k = p["k"][()] if "k" in p and p["k"].shape == vel.shape[:2] else None
            probes = {"time": p["time"][()], "velocity": vel, "names": names, "position": pos,
                      "k": k}
    return snaps, ends, scans, series, probes


# ---------------------------------------------------------------------------------------------
# Measured probe speeds (docs/measured-data.md, format "armorflow-measured" version 1)
# ---------------------------------------------------------------------------------------------
def read_measured_probes(path, case):
    """{(step, probe): (speed, uncertainty or nan)} of one case. Refuses, naming the file and the
    record, what is not the format (InputError, exit 2)."""
    with open_h5(path, "measured data, docs/measured-data.md") as f:
        fmt_, ver = text_attr(f, "format"), f.attrs.get("version", None)
        if fmt_ != "armorflow-measured":
            raise InputError(f"{path}: format '{fmt_}' (expected 'armorflow-measured')")
        if ver is None or int(np.asarray(ver).reshape(-1)[0]) != 1:
            raise InputError(f"{path}: unknown version {ver} (this script reads version 1)")
        if "probe_velocities" not in f:
            raise InputError(f"{path}: no /probe_velocities records")
        g = f["probe_velocities"]

        def col(name, unit, required=True):
            if name not in g:
                if required:
                    raise InputError(f"{path}: /probe_velocities/{name}: missing column")
                return None
            u = text_attr(g[name], "unit")
            if u != unit:
                raise InputError(f"{path}: /probe_velocities/{name}: wrong unit '{u}' (expected '{unit}')")
            return g[name][()]

        dec = lambda a: [x.decode() if isinstance(x, bytes) else str(x) for x in np.asarray(a).reshape(-1)]
        cases, names = dec(col("case", "1")), dec(col("probe", "1"))
        steps = np.asarray(col("step", "1")).astype(np.int64).reshape(-1)
        speed = col("mean_speed", "m/s", required=False)
        if speed is None:
            vel = col("mean_velocity", "m/s", required=False)
            if vel is None:
                raise InputError(f"{path}: /probe_velocities: neither mean_speed nor mean_velocity")
            speed = np.linalg.norm(np.asarray(vel, float).reshape(-1, 3), axis=1)
        speed = np.asarray(speed, float).reshape(-1)
        unc = col("uncertainty", "m/s", required=False)
        unc = np.full(len(speed), np.nan) if unc is None else np.asarray(unc, float).reshape(-1)
    n = len(names)
    for what, a in (("case", cases), ("step", steps), ("speed", speed), ("uncertainty", unc)):
        if len(a) != n:
            raise InputError(f"{path}: /probe_velocities/{what}: shape mismatch: [{len(a)}] (expected [{n}])")
    known = sorted(set(cases))
    if case is None:
        if len(known) != 1:
            raise InputError(f"{path}: {len(known)} cases ({', '.join(known)}): choose one with --case")
        case = known[0]
    elif case not in known:
        raise InputError(f"{path}: no case '{case}' (the file has: {', '.join(known)})")
    out = {}
    for i in range(n):
        if cases[i] != case:
            continue
        if not np.isfinite(speed[i]) or speed[i] < 0:
            raise InputError(f"{path}: /probe_velocities record {i} ({names[i]}, step {steps[i]}): "
                             f"speed {speed[i]} (expected a finite value >= 0)")
        out[(int(steps[i]), names[i])] = (float(speed[i]), float(unc[i]))
    return case, out


def match_measured(measured, steps, probe_names, path):
    """Per flow step: measured speed, its uncertainty and measured minus simulated, NaN where the
    probe has no measurement at that step. A measured probe or step the run lacks is refused."""
    index = {n: i for i, n in enumerate(probe_names)}
    by_step = {s["k"]: s for s in steps}
    for (k, name) in measured:
        if name not in index:
            raise InputError(f"{path}: measured probe '{name}' (step {k}) is not a probe of the run "
                             f"(cfd.probes: {', '.join(probe_names)})")
        if k not in by_step or by_step[k]["probe_mean"] is None:
            raise InputError(f"{path}: measured probe '{name}' at flow step {k}: the run has "
                             f"{len(steps)} flow step(s) with probe data")
    for s in steps:
        m = np.full(len(probe_names), np.nan)
        u = np.full(len(probe_names), np.nan)
        for (k, name), (v, e) in measured.items():
            if k == s["k"]:
                m[index[name]], u[index[name]] = v, e
        s["measured"], s["measured_unc"] = m, u
        s["residual"] = m - s["probe_mean"] if s["probe_mean"] is not None else None


# ---------------------------------------------------------------------------------------------
# Per-step analysis
# ---------------------------------------------------------------------------------------------
def displacement(prev, cur):
    """Matched ids of two scans (sorted), their displacement, how many ids are in one scan only,
    and each matched stone's position in the first scan."""
    ida, idb = np.asarray(prev["id"]).astype(np.int64), np.asarray(cur["id"]).astype(np.int64)
    common, ia, ib = np.intersect1d(ida, idb, return_indices=True)
    disp = cur["position"][ib] - prev["position"][ia]
    unmatched = len(ida) + len(idb) - 2 * len(common)
    return common, disp, unmatched, prev["position"][ia]


def run_config(run_dir):
    """The run's config.yaml as a dict, or (None, reason) when it is missing or unreadable."""
    cfg = os.path.join(run_dir, "config.yaml")
    try:
        import yaml
        with open(cfg) as fh:
            return yaml.safe_load(fh) or {}, ""
    except Exception as e:  # noqa: BLE001 - a missing, unreadable or malformed config
        return None, f"{cfg}: {e}"


def layer_geometry(run_dir):
    """The revetment's geometry from the run's config.yaml (dem.revetment, the defaults of
    dem/RevetmentSettings.hpp): dict with L, slope, toe, crest, t, end_face, up, down, and the
    run's gravity (m/s^2); or (None, reason) when there is none."""
    doc, err = run_config(run_dir)
    if doc is None:
        return None, f"no layer geometry ({err})"
    dem = doc.get("dem") or {}
    if dem.get("scenario") != "revetment":
        return None, "not a revetment scenario"
    r = dem.get("revetment") or {}
    return {"L": float(r.get("length", 1.0)), "slope": float(r.get("slope", 1.0)),
            "toe": float(r.get("toe_y", 0.60)), "crest": float(r.get("crest_height", 0.40)),
            "t": float(r.get("layer_thickness", 0.218)),
            "end_face": (r.get("toe_wall_position", "foot") == "end_face"
                         and float(r.get("toe_wall_height", 0.218)) > 0.0),
            "up": float(r.get("ramp_upstream", 0.0)),
            "down": float(r.get("ramp_downstream", 0.0)),
            "gravity": np.asarray(doc.get("gravity", [0.0, 0.0, -9.81]), dtype=float)}, ""


def ramp_factor(x, geo):
    """r(x) of the section: 0 at a reach end, 1 past the ramp (RevetmentGeometry)."""
    ramp = np.ones_like(np.asarray(x, dtype=float))
    if geo["up"] > 0:
        ramp = np.minimum(ramp, np.clip(x / geo["up"], 0.0, 1.0))
    if geo["down"] > 0:
        ramp = np.minimum(ramp, np.clip((geo["L"] - x) / geo["down"], 0.0, 1.0))
    return ramp


ZONES = ("crest", "slope", "toe")


def stone_zones(position, geo):
    """Where each stone lies over the core's section (RevetmentGeometry::coreHeight), from its
    centre in plan: 0 crest (the berm, y <= r(x) (toe_y - crest_height slope)), 1 slope
    (up to the core toe y = r(x) toe_y), 2 toe (beyond the core toe, on the flume floor: the layer's
    foot, also beyond either reach end where r(x) = 0)."""
    x, y = position[:, 0], position[:, 1]
    r = ramp_factor(x, geo)
    crest_y = max(geo["toe"] - geo["crest"] * geo["slope"], 0.0)
    zone = np.where(y <= r * crest_y, 0, np.where(y < r * geo["toe"], 1, 2))
    return np.where(r <= 0.0, 2, zone).astype(np.int64)


def exposed_core(hmap, x0, y0, dx, geo):
    """The core's plan area (0 <= x <= L, 0 <= y <= r(x) toe_y: berm and slope seen from above)
    and the part of it no stone covers in a scan: (exposed m^2, plan area m^2). The plan area is
    exact (toe_y (L - ramps / 2)); the covered part counts the scan points with a stone inside
    it, dx^2 each."""
    L, toe = geo["L"], geo["toe"]
    area = toe * (L - 0.5 * min(geo["up"], L) - 0.5 * min(geo["down"], L))
    ny, nx = hmap.shape
    xs = x0 + dx * np.arange(nx)
    ys = y0 + dx * np.arange(ny)
    inside = (ys[:, None] <= ramp_factor(xs, geo)[None, :] * toe) & (ys[:, None] >= 0.0) \
        & (xs[None, :] >= 0.0) & (xs[None, :] <= L)
    covered = float(np.count_nonzero(inside & np.isfinite(hmap))) * dx * dx
    return max(area - covered, 0.0), area


def loose_stones(geometry, first_scan, dn50):
    """Ids of stones that the revetment build left outside the armour layer (on the flume floor
    beyond the layer's foot or beyond the reach), from the layer geometry of the run's config.yaml
    (`geometry`: what layer_geometry returns) and the built layer (the first scan). A builder in the flume would not leave them there; they
    roll with the first flow and would count as displaced revetment stones.

    Outside: the centre lies less than a Dn50 above the floor and beyond x in [0, L], or farther
    across than the layer's foot by more than half a Dn50: its outer foot
    y = r(x) toe_y + t / sin(alpha) (tan(alpha) = 1/slope, t the layer thickness, r(x) the ramp
    factor of the section, 0 at a reach end and 1 past the ramp) or, with
    toe_wall_position: end_face and a toe wall, the wall at y = r(x) toe_y + t sin(alpha)
    (RevetmentGeometry::footY).
    Returns (ids, description) or (None, reason) when the run is not a revetment scenario."""
    geo, reason = geometry
    if geo is None:
        return None, reason
    L, slope, toe, t, end_face = geo["L"], geo["slope"], geo["toe"], geo["t"], geo["end_face"]
    x, y = first_scan["position"][:, 0], first_scan["position"][:, 1]
    ramp = ramp_factor(x, geo)
    sin_a = 1.0 / np.sqrt(1.0 + slope * slope)
    foot = ramp * toe + (t * sin_a if end_face else t / sin_a)
    floor = float((first_scan["ball_position"][:, 2] - first_scan["ball_radius"]).min())
    on_floor = first_scan["position"][:, 2] < floor + dn50
    out = on_floor & ((x < -0.5 * dn50) | (x > L + 0.5 * dn50) | (y > foot + 0.5 * dn50))
    where = (f"toe wall (toe_y {toe:g} m x ramp + layer_thickness {t:g} m x sin(atan(1/{slope:g})))"
             if end_face else
             f"outer foot (toe_y {toe:g} m x ramp + layer_thickness {t:g} m / sin(atan(1/{slope:g})))")
    desc = (f"on the flume floor (centre < 1 Dn50 above it) and beyond the layer's {where} or "
            f"outside x in [0, {L:g}] m by > 0.5 Dn50, in the built layer (snapshot "
            f"{first_scan['name']})")
    return np.asarray(first_scan["id"], dtype=np.uint64)[out], desc


def slope_normal(slope):
    """Unit outward normal of the core's slope plane z = (toe_y - y) / slope."""
    return np.array([0.0, 1.0, slope]) / np.sqrt(1.0 + slope * slope)


def exposed_stones(scan, geo, loose):
    """Ids of the exposed layer stones in a scan: centre in the full section (up <= x <= L - down,
    past both ramps), over the slope (toe_y - slope crest_height <= y <= toe_y) and farther from
    the core plane z = (toe_y - y) / slope than half the layer thickness (the upper of its two
    stones: those the flow reaches), not loose."""
    pos = scan["position"]
    x, y = pos[:, 0], pos[:, 1]
    slope, toe = geo["slope"], geo["toe"]
    d = (pos - np.array([0.0, toe, 0.0])) @ slope_normal(slope)  # the core plane passes (., toe, 0)
    sel = ((x >= geo["up"]) & (x <= geo["L"] - geo["down"]) & (y >= toe - slope * geo["crest"])
           & (y <= toe) & (d > 0.5 * geo["t"]))
    ids = np.asarray(scan["id"], dtype=np.uint64)[sel]
    return ids if loose is None else ids[~np.isin(ids, loose)]


def required_friction_angle(force, mass, gravity, slope):
    """Per stone, in degrees: the angle between the net load T = m g + F (F the fluid force as the
    DEM applied it, buoyancy included) and the inward normal of the slope plane of tan(alpha) =
    1/slope. A stone on that plane (or in a seat that acts as one) with friction angle phi stays
    while the angle is <= phi: the friction angle it needs. Without fluid force it is alpha; it
    passes 90 deg when the load lifts the stone off the plane."""
    n = slope_normal(slope)
    t = np.asarray(mass, float)[:, None] * gravity[None, :] + np.asarray(force, float)
    tn = t @ n
    tangential = np.linalg.norm(t - tn[:, None] * n[None, :], axis=1)
    return np.degrees(np.arctan2(tangential, -tn))


def stone_stability(path, snaps, t_start, t_end, exposed, geo):
    """The friction angle the exposed stones need over the two-way snapshots with
    t_start < t <= t_end: (ids, median per stone, largest per stone, snapshots used), or a string
    saying why there is none (no two-way snapshot, no fluid force or mass in them)."""
    angles = []
    with open_h5(path, "the run's results.h5") as f:
        for name, t, stage in snaps:
            if stage != TWO_WAY or not (t_start < t <= t_end):
                continue
            d = f["snapshots"][name]["dem"]
            if "fluid_force" not in d or "mass" not in d:
                return f"no dem/fluid_force or dem/mass in snapshot {name}"
            ids = np.asarray(d["id"][()], dtype=np.uint64)
            phi = required_friction_angle(np.asarray(d["fluid_force"][()]).reshape(-1, 3),
                                          d["mass"][()], geo["gravity"], geo["slope"])
            order = {int(i): k for k, i in enumerate(ids)}
            angles.append([phi[order[int(i)]] if int(i) in order else np.nan for i in exposed])
    if not angles:
        return "no two-way snapshot in the step"
    a = np.array(angles, dtype=float).reshape(len(angles), len(exposed))
    with warnings.catch_warnings():  # a stone absent from every snapshot stays NaN
        warnings.simplefilter("ignore", RuntimeWarning)
        return exposed, np.nanmedian(a, axis=0), np.nanmax(a, axis=0), len(angles)


def probe_stats(series, probes, t_start, t_end):
    """Mean and standard deviation of each probe's speed over the two-way coupling steps with
    t_start < t <= t_end, and the mean modelled turbulent kinetic energy k there (NaN without
    /probes/k). Returns (mean, std, samples, k_mean) or None without probe data."""
    if probes is None or "time" not in series or "stage" not in series:
        return None
    st, ss = np.asarray(series["time"], float), np.asarray(series["stage"])
    pt = np.asarray(probes["time"], float)
    scale = max(1.0, float(np.abs(st).max()) if len(st) else 1.0)
    two_way_times = st[(ss == TWO_WAY) & (st > t_start) & (st <= t_end + 1e-12 * scale)]
    sel = np.zeros(len(pt), bool)
    for t in two_way_times:
        k = np.argmin(np.abs(pt - t))
        if abs(pt[k] - t) <= 1e-9 * scale:
            sel[k] = True
    n_probe = probes["velocity"].shape[1]
    if not sel.any():
        return np.full(n_probe, np.nan), np.full(n_probe, np.nan), 0, np.full(n_probe, np.nan)
    speed = np.linalg.norm(probes["velocity"][sel], axis=2)  # [samples, probes]
    k_mean = (np.asarray(probes["k"][sel], float).mean(axis=0) if probes.get("k") is not None
              else np.full(n_probe, np.nan))
    return speed.mean(axis=0), speed.std(axis=0), int(sel.sum()), k_mean


def write_ds(g, name, data, unit, **attrs):
    d = g.create_dataset(name, data=data)
    d.attrs["unit"] = unit
    for k, v in attrs.items():
        d.attrs[k] = v
    return d


# ---------------------------------------------------------------------------------------------
# Plots
# ---------------------------------------------------------------------------------------------
def save(plt, fig, plot_dir, name):
    """Writes fig as plot_dir/name (PNG, 110 dpi), closes it and returns the path."""
    path = os.path.join(plot_dir, name)
    fig.savefig(path, dpi=110, bbox_inches="tight")
    plt.close(fig)
    return path


def make_plots(plot_dir, steps, probes, extent_info, thresholds, angles):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    os.makedirs(plot_dir, exist_ok=True)
    written = []
    x0, y0, dx, nx, ny = extent_info
    extent = [x0 - dx / 2, x0 + (nx - 0.5) * dx, y0 - dx / 2, y0 + (ny - 0.5) * dx]

    for s in steps:
        diff = s["height_difference"]
        lim = np.nanmax(np.abs(diff)) if np.isfinite(diff).any() else 0.0
        lim = lim if lim > 0 else 1.0
        fig, ax = plt.subplots(figsize=(7, 5))
        cmap = plt.get_cmap("bwr").copy()
        cmap.set_bad("0.85")
        im = ax.imshow(diff, origin="lower", extent=extent, cmap=cmap, vmin=-lim, vmax=lim,
                       interpolation="nearest")
        fig.colorbar(im, ax=ax, label="height difference (mm)")
        ax.set_xlabel("x (m)")
        ax.set_ylabel("y (m)")
        ax.set_title(f"flow step {s['k']}: scan t = {s['time']:.3g} s minus t = {s['prev_time']:.3g} s\n"
                     "blue erosion, red deposition")
        ax.set_aspect("equal")
        written.append(save(plt, fig, plot_dir, f"height_difference_step{s['k']:02d}.png"))

    # displaced-stone counts
    fig, ax = plt.subplots(figsize=(7, 4))
    width = 0.8 / max(len(thresholds), 1)
    ks = np.array([s["k"] for s in steps])
    for j, th in enumerate(thresholds):
        ax.bar(ks + (j - (len(thresholds) - 1) / 2) * width, [s["counts"][j] for s in steps],
               width, label=f"> {th:g} Dn50")
    ax.set_xticks(ks)
    ax.set_xlabel("flow step")
    ax.set_ylabel("displaced stones")
    ax.legend()
    written.append(save(plt, fig, plot_dir, "displaced_counts.png"))

    # the layer's displaced stones by zone: per threshold a bar, stacked crest / slope / toe
    if steps and all(s.get("counts_zones") is not None for s in steps):
        fig, ax = plt.subplots(figsize=(7, 4))
        colours = {"crest": "tab:green", "slope": "tab:blue", "toe": "tab:brown"}
        hatches = ["", "//", "xx", "..", "\\\\"]
        for j, th in enumerate(thresholds):
            x = ks + (j - (len(thresholds) - 1) / 2) * width
            bottom = np.zeros(len(steps))
            for z, name in enumerate(ZONES):
                h = np.array([s["counts_zones"][z, j] for s in steps], dtype=float)
                ax.bar(x, h, width, bottom=bottom, color=colours[name],
                       hatch=hatches[j % len(hatches)], edgecolor="black", linewidth=0.5,
                       label=name if j == 0 else None)
                bottom += h
        ax.set_xticks(ks)
        ax.set_xlabel("flow step (bars left to right: > " + ", > ".join(f"{t:g}" for t in thresholds)
                      + " Dn50)")
        ax.set_ylabel("displaced layer stones")
        ax.legend(title="where they lay")
        written.append(save(plt, fig, plot_dir, "displaced_counts_zones.png"))

    if probes is not None and any(s["probe_mean"] is not None for s in steps):
        names = probes["names"]
        if probes["position"] is not None:
            px = np.asarray(probes["position"])[:, 0]
        else:
            px = np.array([float(n.split("-")[0]) / 100.0 for n in names])
        order = np.argsort(px, kind="stable")
        fig, ax = plt.subplots(figsize=(7, 4))
        for s in steps:
            if s["probe_mean"] is not None:
                ax.plot(px[order], s["probe_mean"][order], "o-", label=f"step {s['k']}")
        ax.set_xticks(px[order])
        ax.set_xticklabels([f"{px[i]:g}\n{names[i]}" for i in order], fontsize=8)
        ax.set_xlabel("probe x (m) / name")
        ax.set_ylabel("mean speed over two-way stage (m/s)")
        ax.set_title("probe speed along the flow")
        ax.legend()
        written.append(save(plt, fig, plot_dir, "probe_speed_along_flow.png"))

        fig, ax = plt.subplots(figsize=(max(7, 0.6 * len(names) * len(steps)), 4))
        idx = np.arange(len(names))
        w = 0.8 / len(steps)
        for j, s in enumerate(steps):
            if s["probe_mean"] is not None:
                err = s["probe_std"]
                if s.get("probe_k") is not None:  # resolved and modelled (sqrt(2k/3))
                    err = np.sqrt(err ** 2 + 2.0 * s["probe_k"] / 3.0)
                ax.errorbar(idx + (j - (len(steps) - 1) / 2) * w, s["probe_mean"],
                            yerr=err, fmt="o", capsize=3, label=f"step {s['k']}")
        ax.set_xticks(idx)
        ax.set_xticklabels(names, rotation=45)
        ax.set_ylabel("speed mean ± fluctuation (m/s)\n(resolved std; with k: and sqrt(2k/3))")
        ax.set_title("probe mean speed and fluctuation per flow step")
        ax.legend()
        written.append(save(plt, fig, plot_dir, "probe_stats.png"))

    if any(isinstance(s.get("stability"), tuple) and len(s["stability"][0]) for s in steps):
        written.append(plot_stability(plt, plot_dir, steps, angles))
    if any(s.get("residual") is not None for s in steps):
        written += plot_measured(plt, plot_dir, steps, probes)
    return written


def plot_measured(plt, plot_dir, steps, probes):
    """The paper's fig. 8 (one panel per flow step: per probe location "yyy-zzz" across the
    flume, measured dots with their uncertainty and the simulated line, along x) and fig. 9
    (measured minus simulated per probe and flow step)."""
    names = probes["names"]
    if probes["position"] is not None:
        pos = np.asarray(probes["position"], float).reshape(-1, 3)
    else:
        pos = np.column_stack([np.arange(len(names)), np.zeros(len(names)), np.zeros(len(names))])
    # probe locations in the cross-section: "yyy-zzz" = cm from the left wall - cm above the bottom
    label = [f"{round(100 * y):03d}-{round(100 * z):03d}" for y, z in pos[:, 1:]]
    groups = sorted(set(label))
    shown = [s for s in steps if s.get("residual") is not None]
    written = []
    fig, axes = plt.subplots(1, len(shown), figsize=(4.2 * len(shown), 4), sharey=True, squeeze=False)
    for ax, s in zip(axes[0], shown):
        for g_i, g in enumerate(groups):
            idx = np.array([i for i in range(len(names)) if label[i] == g])
            idx = idx[np.argsort(pos[idx, 0], kind="stable")]
            c = f"C{g_i % 10}"
            ax.plot(pos[idx, 0], s["probe_mean"][idx], "-", color=c, label=f"{g} N")
            ok = idx[np.isfinite(s["measured"][idx])]
            err = np.where(np.isfinite(s["measured_unc"][ok]), s["measured_unc"][ok], 0.0)
            ax.errorbar(pos[ok, 0], s["measured"][ok], yerr=err, fmt="o", color=c, capsize=3,
                        label=f"{g} F")
        ax.set_xlabel("x (m, flume metre from the revetment start)")
        ax.set_title(f"flow step {s['k']}")
    axes[0][0].set_ylabel("mean speed (m/s)")
    axes[0][-1].legend(fontsize=7, ncol=2)
    fig.suptitle("measured (F, dots) and simulated (N, lines) probe speeds")
    written.append(save(plt, fig, plot_dir, "probe_measured_vs_simulated.png"))

    fig, ax = plt.subplots(figsize=(max(7, 0.6 * len(names) * len(steps)), 4))
    idx = np.arange(len(names))
    w = 0.8 / max(len(steps), 1)
    for j, s in enumerate(steps):
        if s.get("residual") is not None:
            r = np.where(np.isfinite(s["residual"]), s["residual"], 0.0)
            ax.bar(idx + (j - (len(steps) - 1) / 2) * w, r, w, label=f"step {s['k']}")
    ax.axhline(0.0, color="k", lw=0.8)
    ax.set_xticks(idx)
    ax.set_xticklabels(names, rotation=45)
    ax.set_ylabel("measured - simulated speed (m/s)")
    ax.set_title("probe speed differences (no bar: not measured)")
    ax.legend()
    written.append(save(plt, fig, plot_dir, "probe_differences.png"))
    return written


# ---------------------------------------------------------------------------------------------
def write_stability(g, stability, angles, geo):
    """steps/<k>/stability: the friction angle each exposed stone needs (stone_stability)."""
    ids, med, top, samples = stability
    alpha = np.degrees(np.arctan(1.0 / geo["slope"]))
    s = g.create_group("stability")
    s.attrs.update({"samples": samples, "slope_angle": alpha,
                    "meaning": "exposed layer stones (full section, over the slope, centre more "
                               "than half the layer thickness from the core plane) at the step's "
                               "start; per two-way snapshot the angle between m g + fluid force "
                               "and the slope's inward normal"})
    write_ds(s, "id", ids.astype(np.uint64), "1")
    write_ds(s, "required_friction_angle_median", med, "deg", samples=samples,
             meaning="median over the step's two-way snapshots, order of id")
    write_ds(s, "required_friction_angle_max", top, "deg", samples=samples,
             meaning="largest over the step's two-way snapshots, order of id")
    write_ds(s, "exceedance_counts", np.array([int((med > a).sum()) for a in angles], np.int64),
             "1", angles=np.array(angles), angles_unit="deg",
             meaning="exposed stones whose median required friction angle exceeds each angle")


def stability_line(stability, angles):
    if not isinstance(stability, tuple):
        return f"stone loads: {stability}"
    ids, med, top, samples = stability
    if len(ids) == 0:
        return "stone loads: no exposed stone"
    above = "/".join(str(int((med > a).sum())) for a in angles)
    return (f"{len(ids)} exposed stones, friction angle they need (median over {samples} two-way "
            f"snapshots): p50 {np.nanpercentile(med, 50):.1f}, p90 {np.nanpercentile(med, 90):.1f}, "
            f"max {np.nanmax(med):.1f} deg (largest instant {np.nanmax(top):.1f}); "
            f"above {'/'.join(f'{a:g}' for a in angles)} deg: {above}")


def plot_stability(plt, plot_dir, steps, angles):
    """Box plot per flow step of the exposed stones' required friction angle (median over the
    step), with the angles of --angles as lines."""
    fig, ax = plt.subplots(figsize=(7, 4))
    shown = [s for s in steps if isinstance(s.get("stability"), tuple) and len(s["stability"][0])]
    ax.boxplot([s["stability"][1][np.isfinite(s["stability"][1])] for s in shown],
               positions=[s["k"] for s in shown], whis=(0, 100))
    for a in angles:
        ax.axhline(a, color="0.5", lw=0.8, ls="--")
        ax.text(ax.get_xlim()[1], a, f" {a:g}", va="center", fontsize=8, color="0.4")
    ax.set_xlabel("flow step")
    ax.set_ylabel("friction angle needed to stay (deg)\nmedian over the step, exposed stones")
    ax.set_title("load against resistance: angle of m g + fluid force to the slope normal")
    return save(plt, fig, plot_dir, "required_friction_angle.png")


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("run_dir")
    ap.add_argument("--grid", type=float, default=0.005, help="scan grid spacing in m (default 0.005)")
    ap.add_argument("--thresholds", default="0.25,0.5,1.0",
                    help="displacement thresholds in Dn50, comma-separated (default 0.25,0.5,1.0)")
    ap.add_argument("--floor", default="auto",
                    help="height (m) of the bare ground for height differences where only one scan "
                         "has a stone: a number, 'auto' (lowest ball bottom of all scans) or 'nan'")
    ap.add_argument("--measured", help="measured data (HDF5, docs/measured-data.md): probe speeds "
                    "to set against the run's, by flow step and probe name")
    ap.add_argument("--case", help="the measured case to use (default: the file's only case)")
    ap.add_argument("--angles", default="45,50,55",
                    help="friction angles in deg, comma-separated, for the counts of exposed stones "
                         "that need more (default 45,50,55: the paper's 45, riprap guidance 50-55)")
    ap.add_argument("--no-plots", action="store_true")
    try:
        args = ap.parse_args(argv)
    except SystemExit as e:
        return 1 if e.code else 0
    try:
        thresholds = [float(t) for t in args.thresholds.split(",") if t.strip()]
        angles = [float(t) for t in args.angles.split(",") if t.strip()]
        if not thresholds or not angles or args.grid <= 0:
            raise ValueError
    except ValueError:
        sys.stderr.write("flume_report: --thresholds and --angles must be comma-separated numbers, "
                         "--grid > 0\n")
        return 1

    results = os.path.join(args.run_dir, "results.h5")
    try:
        snaps, ends, scans, series, probes = read_run(results)
        dx = args.grid
        x0, y0, nx, ny = scan_grid(scans, dx)
        if args.floor == "auto":
            floor = min(float((s["ball_position"][:, 2] - s["ball_radius"]).min())
                        for s in scans if len(s["ball_radius"]))
        elif args.floor == "nan":
            floor = None
        else:
            floor = float(args.floor)
    except InputError as e:
        sys.stderr.write(f"flume_report: {e}\n")
        return 2
    except ValueError:
        sys.stderr.write("flume_report: --floor must be a number, 'auto' or 'nan'\n")
        return 1

    maps = [height_map(s["ball_position"], s["ball_radius"], x0, y0, dx, nx, ny) for s in scans]
    geometry = layer_geometry(args.run_dir)
    loose, loose_desc = loose_stones(geometry, scans[0], float(np.median(scans[0]["diameter"])))
    geo = geometry[0]
    exposed = None if geo is None else [exposed_core(m, x0, y0, dx, geo) for m in maps]
    steps = []
    for k in range(1, len(scans)):
        prev, cur = scans[k - 1], scans[k]
        ids, disp, unmatched, start = displacement(prev, cur)
        dn50 = float(np.median(cur["diameter"]))
        mag = np.linalg.norm(disp, axis=1)
        counts = np.array([int((mag > th * dn50).sum()) for th in thresholds], dtype=np.int64)
        in_layer, by_zone = None, None
        if loose is not None:
            keep = ~np.isin(ids.astype(np.uint64), loose)
            in_layer = np.array([int((mag[keep] > th * dn50).sum()) for th in thresholds],
                                dtype=np.int64)
            # The layer's displaced stones by where they lay at the start of the step.
            zone = stone_zones(start, geo)
            by_zone = np.array([[int(((mag > th * dn50) & keep & (zone == z)).sum())
                                 for th in thresholds] for z in range(len(ZONES))], dtype=np.int64)
        ps = probe_stats(series, probes, prev["time"], cur["time"])
        stability = None
        if geo is not None:
            stability = stone_stability(results, snaps, prev["time"], cur["time"],
                                        exposed_stones(prev, geo, loose), geo)
        steps.append({
            "stability": stability,
            "k": k, "time": cur["time"], "prev_time": prev["time"], "snapshot": cur["name"],
            "prev_snapshot": prev["name"], "height_map": maps[k],
            "height_difference": height_difference(maps[k], maps[k - 1], floor),
            "ids": ids, "disp": disp, "unmatched": unmatched, "dn50": dn50, "counts": counts,
            "counts_layer": in_layer, "counts_zones": by_zone,
            "probe_mean": None if ps is None else ps[0], "probe_std": None if ps is None else ps[1],
            "probe_samples": 0 if ps is None else ps[2],
            "probe_k": None if ps is None or np.all(np.isnan(ps[3])) else ps[3]})

    measured_case = None
    if args.measured:
        try:
            if probes is None:
                raise InputError(f"{results}: no /probes: the run has no probe data to compare")
            measured_case, measured = read_measured_probes(args.measured, args.case)
            match_measured(measured, steps, probes["names"], args.measured)
        except InputError as e:
            sys.stderr.write(f"flume_report: {e}\n")
            return 2

    out = os.path.join(args.run_dir, "analysis.h5")
    tmp = out + ".tmp"
    try:
        with h5py.File(tmp, "w") as f:
            f.attrs["format"] = "armorflow-flume-analysis"
            f.attrs["format_version"] = 1
            f.attrs["source"] = "results.h5"
            f.attrs["floor"] = np.nan if floor is None else floor
            write_ds(f, "initial/height_map", maps[0], "m", x0=x0, y0=y0, dx=dx,
                     snapshot=scans[0]["name"], time=scans[0]["time"],
                     layout="[ny, nx]; row j is y0 + j dx, column i is x0 + i dx; NaN: no stone")
            exposure_meaning = ("plan area of the core (0 <= x <= length, 0 <= y <= ramp(x) toe_y) "
                                "that no stone covers in this scan")

            def write_exposed(g, k):
                a, area = exposed[k]
                write_ds(g, "exposed_core_area", np.float64(a), "m^2", core_plan_area=area,
                         fraction=a / area if area > 0 else np.nan, meaning=exposure_meaning)
            if exposed is not None:
                write_exposed(f["initial"], 0)
            if loose is not None:
                write_ds(f, "loose_stones", loose, "1", meaning="ids of stones the build left "
                         "outside the armour layer: " + loose_desc)
            for s in steps:
                g = f.create_group(f"steps/{s['k']}")
                g.attrs.update({"time": s["time"], "snapshot": s["snapshot"],
                                "previous_time": s["prev_time"], "previous_snapshot": s["prev_snapshot"]})
                write_ds(g, "height_map", s["height_map"], "m", x0=x0, y0=y0, dx=dx,
                         layout="[ny, nx]; row j is y0 + j dx, column i is x0 + i dx; NaN: no stone")
                write_ds(g, "height_difference", s["height_difference"], "mm", x0=x0, y0=y0, dx=dx,
                         floor=np.nan if floor is None else floor,
                         meaning="this scan minus the previous; erosion < 0, deposition > 0")
                write_ds(g, "displacement", s["disp"].reshape(-1, 3), "m",
                         meaning="position in this scan minus position in the previous, per id")
                write_ds(g, "id", s["ids"].astype(np.uint64), "1", unmatched=s["unmatched"])
                if exposed is not None:
                    write_exposed(g, s["k"])
                write_ds(g, "displaced_counts", s["counts"], "1",
                         thresholds=np.array(thresholds), thresholds_unit="Dn50", dn50=s["dn50"],
                         meaning="stones with |displacement| > threshold x Dn50")
                if s["counts_layer"] is not None:
                    write_ds(g, "displaced_counts_layer", s["counts_layer"], "1",
                             thresholds=np.array(thresholds), thresholds_unit="Dn50",
                             dn50=s["dn50"], excluded=len(loose),
                             meaning="as displaced_counts, without the loose_stones")
                if s["counts_zones"] is not None:
                    write_ds(g, "displaced_counts_zones", s["counts_zones"], "1",
                             zones=",".join(ZONES), thresholds=np.array(thresholds),
                             thresholds_unit="Dn50", dn50=s["dn50"],
                             layout="[zone, threshold]; rows sum to displaced_counts_layer",
                             meaning="displaced_counts_layer by where each stone lay at the start "
                             "of the step: crest (the berm), slope (down to the core toe), toe "
                             "(beyond the core toe, on the flume floor)")
                if isinstance(s["stability"], tuple):
                    write_stability(g, s["stability"], angles, geo)
                if s["probe_mean"] is not None:
                    write_ds(g, "probe_mean", s["probe_mean"], "m/s", samples=s["probe_samples"],
                             meaning="mean speed over the two-way stage of this flow step")
                    write_ds(g, "probe_std", s["probe_std"], "m/s", samples=s["probe_samples"],
                             meaning="standard deviation of speed (fluctuation) over the two-way stage")
                    if s["probe_k"] is not None:
                        # What an ADV sees on top of the resolved fluctuation: the modelled
                        # u' = sqrt(2k/3) per component (isotropic k-epsilon turbulence).
                        modelled = np.sqrt(2.0 * s["probe_k"] / 3.0)
                        write_ds(g, "probe_k", s["probe_k"], "m^2/s^2", samples=s["probe_samples"],
                                 meaning="mean modelled turbulent kinetic energy over the two-way stage")
                        write_ds(g, "probe_fluctuation_modelled", modelled, "m/s",
                                 meaning="sqrt(2 probe_k / 3): modelled velocity fluctuation")
                        write_ds(g, "probe_fluctuation_total",
                                 np.sqrt(s["probe_std"] ** 2 + modelled ** 2), "m/s",
                                 meaning="sqrt(probe_std^2 + 2 probe_k / 3): resolved and modelled")
                    names = np.array([n.encode() for n in probes["names"]])
                    write_ds(g, "names", names, "1", meaning="probe names, order of probe_mean")
                if s.get("residual") is not None:
                    src = dict(measured_file=os.path.abspath(args.measured), case=measured_case)
                    write_ds(g, "probe_measured", s["measured"], "m/s", **src,
                             meaning="measured mean speed per probe (order of names); NaN: not measured")
                    write_ds(g, "probe_measured_uncertainty", s["measured_unc"], "m/s", **src,
                             meaning="standard uncertainty of probe_measured; NaN: not stated")
                    write_ds(g, "probe_residual", s["residual"], "m/s", **src,
                             meaning="measured minus simulated mean speed (fig. 9); NaN: not measured")
        os.replace(tmp, out)
        written = [] if args.no_plots else make_plots(os.path.join(args.run_dir, "plots"), steps,
                                                      probes, (x0, y0, dx, nx, ny), thresholds,
                                                      angles)
    except OSError as e:
        sys.stderr.write(f"flume_report: cannot write output in {args.run_dir}: {e}\n")
        return 7

    print(f"flume_report: {len(steps)} flow step(s), grid {nx} x {ny} at {dx * 1000:g} mm -> {out}")

    def exposure(k):
        if exposed is None:
            return ""
        a, area = exposed[k]
        return f"; core exposed {a:.4f} m^2 ({100.0 * a / area:.1f} % of its plan area)" if area > 0 else ""
    if exposed is not None:
        print(f"  built layer (t = {scans[0]['time']:.4g} s):{exposure(0)[1:]}")
    for s in steps:
        c = ", ".join(f">{t:g}Dn50: {n}" for t, n in zip(thresholds, s["counts"]))
        extra = ""
        if s["counts_layer"] is not None and len(loose):
            extra = (f"; without the {len(loose)} loose stone(s) the build left outside the layer: "
                     + ", ".join(str(n) for n in s["counts_layer"]))
        print(f"  step {s['k']} (t = {s['time']:.4g} s): displaced {c}{extra}{exposure(s['k'])}")
        if s["counts_zones"] is not None:
            print("    layer stones displaced by zone (" + " / ".join(ZONES) + "): "
                  + ", ".join(f">{t:g}Dn50: " + " / ".join(str(n) for n in s["counts_zones"][:, j])
                              for j, t in enumerate(thresholds)))
        if s["stability"] is not None:
            print(f"    {stability_line(s['stability'], angles)}")
    for p in written:
        print(f"  plot {p}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
