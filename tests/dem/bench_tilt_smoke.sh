#!/bin/bash
# bench_tilt end to end on the CI flume layer (tests/integration/configs/flume_tiny.yaml): both
# directions give a row per held angle and the summary; the built layer is at rest at tilt 0 (no
# stone beyond 0.5 Dn50); a bad direction and a config without a revetment are refused by name.
#   bench_tilt_smoke.sh BENCH_TILT SOURCE_DIR WORK_DIR
set -euo pipefail
bin=$1 src=$2 work=$3
rm -rf "$work" && mkdir -p "$work"
export ARMORFLOW_CACHE_DIR="$work/cache"
cfg="$src/tests/integration/configs/flume_tiny.yaml"
fail() { echo "FAIL: $*"; exit 1; }

"$bin" "$cfg" --increment 10 --max 20 --hold 0.05 --stop 0 > "$work/slope.txt" 2>&1 ||
  { cat "$work/slope.txt"; fail "slope run exited with $?"; }
grep -q '^layer: [0-9]* stones' "$work/slope.txt" || fail "no layer line"
grep -q '^tilted about x' "$work/slope.txt" || fail "slope run not tilted about x"
rows=$(grep -cE '^ +(0|10|20)\.0 ' "$work/slope.txt")
[ "$rows" = 3 ] || { cat "$work/slope.txt"; fail "expected 3 rows (0, 10, 20 deg), got $rows"; }
# Row at tilt 0: slope 45.00 deg, no stone beyond 0.5 Dn50 (column 4).
awk '$1 == "0.0" { if ($2 != "45.00" || $4 != 0) exit 1 }' "$work/slope.txt" ||
  fail "tilt 0 row: expected slope 45.00 and no stone beyond 0.5 Dn50"
grep -qE '^first stone beyond 0.5 Dn50 (at slope [0-9.]+ deg|not reached); first in the full section ' \
  "$work/slope.txt" || fail "no summary line"

"$bin" "$cfg" --direction flow --increment 10 --max 10 --hold 0.05 --stop 0 > "$work/flow.txt" 2>&1 ||
  { cat "$work/flow.txt"; fail "flow run exited with $?"; }
grep -q '^tilted about -y' "$work/flow.txt" || fail "flow run not tilted about -y"
grep -qE '^ +tilt +tan_t ' "$work/flow.txt" || fail "flow run has no tan_t column"
awk '$1 == "10.0" { if ($2 != "0.18") exit 1 }' "$work/flow.txt" ||
  fail "flow row at 10 deg: expected tan t = 0.18"
grep -q 'settled state from the build cache' "$work/flow.txt" ||
  fail "the second run of the same dem section did not reuse the build cache"

if "$bin" "$cfg" --direction sideways > "$work/bad.txt" 2>&1; then fail "bad direction accepted"; fi
grep -q 'sideways not in {slope,flow}' "$work/bad.txt" || { cat "$work/bad.txt"; fail "bad direction message"; }
if "$bin" "$src/tests/integration/configs/tiny.yaml" > "$work/nonrev.txt" 2>&1; then
  fail "a config without a revetment accepted"
fi
grep -q 'dem.scenario = particles, expected revetment' "$work/nonrev.txt" ||
  { cat "$work/nonrev.txt"; fail "no-revetment message"; }
echo "bench_tilt smoke: ok"
