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
PY
