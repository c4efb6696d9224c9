#!/bin/bash
# The small flume scenario end to end (issue: the seed's flume, tests): run the coupled model on
# tests/integration/configs/flume_tiny.yaml, make the report with scripts/flume_report.py, and
# check outputs, units and consistency against results.h5 (check_flume_run.py).
#   flume_end_to_end.sh ARMORFLOW_BINARY SOURCE_DIR WORK_DIR
set -euo pipefail
bin=$1 src=$2 work=$3
rm -rf "$work" "$work.again"
mkdir -p "$(dirname "$work")"
# A build cache of the test's own (docs/revetment.md "Build cache"): the first run settles the
# layer and writes it, a second run of the same config reuses it and gives the same results.
export ARMORFLOW_CACHE_DIR="$work.cache"
rm -rf "$ARMORFLOW_CACHE_DIR"
"$bin" run "$src/tests/integration/configs/flume_tiny.yaml" --out "$work"
grep -q "settled state from the build cache" "$work/logs/dem_service.log" &&
  { echo "FAIL: the first run found a build cache"; exit 1; }
"$bin" run "$src/tests/integration/configs/flume_tiny.yaml" --out "$work.again" >/dev/null
grep -q "settled state from the build cache" "$work.again/logs/dem_service.log" ||
  { echo "FAIL: the second run of the same config settled the layer again"; exit 1; }
# Killed in the one-way stage and resumed: the DEM's frozen flow (with k and epsilon, which the
# admittance-filtered fluctuation drag needs) comes back from its checkpoint, and the run ends
# as the uninterrupted one did. Checkpoints every 4 ms; the coupler dies at coupling step 55
# (one-way: steps 45-63 of the first flow step).
rm -rf "$work.killed"
set +e
ARMORFLOW_TEST_KILL_AT_STEP=55 "$bin" run "$src/tests/integration/configs/flume_tiny.yaml" \
  --out "$work.killed" --set checkpoint.interval=0.004 >/dev/null 2>&1
code=$?
set -e
[ "$code" = 137 ] || { echo "FAIL: the killed run exited with $code, expected 137 (SIGKILL)"; exit 1; }
"$bin" resume "$work.killed" >/dev/null 2>"$work.killed.err" ||
  { cat "$work.killed.err"; echo "FAIL: the resume failed"; exit 1; }
grep -Eq "resuming from checkpoint step-0*[0-9]+ at t = .*, one-way\)" "$work.killed.err" ||
  { cat "$work.killed.err"; echo "FAIL: the resume did not start from a one-way checkpoint"; exit 1; }
echo "PASS killed at coupling step 55 and resumed from a one-way checkpoint"
/usr/bin/python3 - "$work" "$work.again" "$work.killed" <<'PY'
import glob, os, sys, h5py, numpy as np
first, again, resumed = sys.argv[1:4]
files = ["results.h5"] + sorted(os.path.relpath(f, first)
                                for f in glob.glob(os.path.join(first, "snapshots", "*.h5")))
diff, count = [], 0
for rel in files:
    a, b = h5py.File(os.path.join(first, rel), "r"), h5py.File(os.path.join(again, rel), "r")
    names = []
    a.visititems(lambda n, o: names.append(n) if isinstance(o, h5py.Dataset) else None)
    for n in names:
        if n.endswith("wall_time"):
            continue
        count += 1
        if n not in b or not np.array_equal(a[n][()], b[n][()], equal_nan=True):
            diff.append(f"{rel}:{n}")
if diff:
    sys.exit(f"FAIL: the run from the build cache differs in {diff[:5]}")
print(f"PASS run from the build cache equals the first run bit for bit: {count} datasets in "
      f"{len(files)} files (all but wall_time)")
a, b = h5py.File(os.path.join(first, "results.h5"), "r"), h5py.File(os.path.join(resumed, "results.h5"), "r")
names = []
a.visititems(lambda n, o: names.append(n) if isinstance(o, h5py.Dataset) else None)
diff = [n for n in names if not n.endswith("wall_time") and
        (n not in b or not np.array_equal(a[n][()], b[n][()], equal_nan=True))]
if diff:
    sys.exit(f"FAIL: the run killed in its one-way stage and resumed differs in {diff[:5]}")
print(f"PASS the resumed run equals the uninterrupted one bit for bit: {len(names)} datasets of "
      "results.h5 (all but wall_time)")
PY
rm -rf "$work.again" "$work.killed" "$work.killed.err"
/usr/bin/python3 "$src/scripts/flume_report.py" "$work"
/usr/bin/python3 "$src/tests/postprocess/check_flume_run.py" "$work"
# Against measured data (flume_report.py --measured): residuals, figs. 8 and 9, refusals.
/usr/bin/python3 "$src/tests/postprocess/check_flume_measured.py" "$bin" "$work"
