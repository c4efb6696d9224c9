#!/bin/bash
# One flume campaign as a whole-run benchmark (issue: the seed's flume, "scale and speed"):
# runs the coupled model on a flume config, makes the report (scripts/flume_report.py) and prints
# stones, balls, cells, simulated time and the wall time split into DEM, CFD and exchange.
#   bench/flume/run_campaign.sh BUILD_DIR CONFIG OUT_DIR [--set key=value ...]
# e.g. bench/flume/run_campaign.sh build configs/flume/flume-1to1.yaml runs/flume-1to1
set -euo pipefail
build=$1 config=$2 out=$3
shift 3
here=$(cd "$(dirname "$0")/../.." && pwd)
start=$(date +%s)
"$build/bin/armorflow" run "$config" --out "$out" "$@" | tee "$out.log" | grep -v '^\[' || true
end=$(date +%s)
/usr/bin/python3 "$here/scripts/flume_report.py" "$out"
/usr/bin/python3 - "$out" "$((end - start))" <<'PY'
import sys, h5py, re
run, wall = sys.argv[1], int(sys.argv[2])
f = h5py.File(f"{run}/results.h5", "r")
snap = sorted(f["snapshots"].keys())[0]
d = f["snapshots"][snap]["dem"]
cells = int(f["grid"].attrs["counts"].prod())
print(f"campaign {run}: {d['id'].shape[0]} stones, {d['ball_radius'].shape[0]} balls, {cells} CFD cells")
log = open(f"{run}/logs/dem_service.log").read()
m = re.search(r"revetment: .*?, ([0-9.]+) s wall", log)
if m: print(f"  revetment build: {float(m.group(1)):.0f} s wall")
for line in open(f"{run}.log"):
    if line.startswith("run complete"): print("  " + line.strip())
print(f"  wall time of the command: {wall} s")
# Per stage, from the per-step series (docs/output.md): wall per simulated second, each solver's
# compute, and the exchange (the wall beyond the critical path of the two computes).
s = f["series"]
if "exchange_wall_time" in s:
    import numpy as np
    st, t = s["stage"][:], s["time"][:]
    dt = np.diff(t, prepend=t[0] - (t[1] - t[0]))
    a, b, e = (s[k][:] for k in ("dem_compute_wall_time", "cfd_compute_wall_time", "exchange_wall_time"))
    for k, name in ((1, "pre-flow"), (2, "one-way"), (3, "two-way"), (4, "settle")):
        m = (st == k) & np.isfinite(e)
        if not m.any():
            continue
        wall_k = np.nansum(np.diff(s["wall_time"][:], prepend=np.nan)[m])
        print(f"  {name:8s}: {m.sum():6d} steps, {dt[m].sum():7.2f} s simulated, {wall_k:8.1f} s wall "
              f"({wall_k / dt[m].sum():5.1f} s/s); DEM {a[m].sum():7.1f} s, CFD {b[m].sum():7.1f} s "
              f"computing; exchange {e[m].sum():6.2f} s = {100 * e[m].sum() / wall_k:.2f} % "
              f"(median {1e3 * np.median(e[m]):.2f} ms a step)")
PY
