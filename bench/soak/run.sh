#!/usr/bin/env bash
# Soak: one coupled run for a fixed wall time, sampling the resident memory (VmRSS from
# /proc/PID/status) of the coupler and both services; prints the growth from the first sample
# after the warm-up to the last one, per process, in % (target: < 1 % over an hour). README.md.
#
#   bench/soak/run.sh                               # one hour of configs/default.yaml
#   bench/soak/run.sh --minutes 10 --interval 5     # shorter
#   bench/soak/run.sh --config tests/integration/configs/tiny.yaml --set output.interval=1
# Options: --minutes M (60), --interval S between samples (10), --warmup S before the reference
# sample (300: the stages before two-way coupling allocate as they start), --config FILE (configs/default.yaml), --out DIR (runs/soak-<date>), --set K=V
# (passed on to `armorflow run`; the flow schedule is one step long enough never to end).
# Environment: ARMORFLOW_BUILD_DIR (default build) holds bin/armorflow and the services.
set -euo pipefail
ROOT=$(cd "$(dirname "${BASH_SOURCE[0]}")/../.." && pwd)
BUILD=${ARMORFLOW_BUILD_DIR:-$ROOT/build}
MINUTES=60 INTERVAL=10 WARMUP=300
CONFIG=$ROOT/configs/default.yaml
OUT=$ROOT/runs/soak-$(date -u +%Y%m%dT%H%M%SZ)
SETS=(--set "flow.steps=[{velocity: 1.0, duration: 1.0e6}]" --set "output.interval=2.0")
while [[ $# -gt 0 ]]; do
  case $1 in
    --minutes) MINUTES=$2; shift 2 ;;
    --interval) INTERVAL=$2; shift 2 ;;
    --warmup) WARMUP=$2; shift 2 ;;
    --config) CONFIG=$2; shift 2 ;;
    --out) OUT=$2; shift 2 ;;
    --set) SETS+=(--set "$2"); shift 2 ;;
    *) echo "unknown option $1 (see the header of $0)" >&2; exit 1 ;;
  esac
done
[[ -x $BUILD/bin/armorflow ]] || { echo "no $BUILD/bin/armorflow: build first (scripts/quickstart.sh)" >&2; exit 1; }
mkdir -p "$OUT"
CSV=$OUT/rss.csv

"$BUILD/bin/armorflow" run "$CONFIG" --out "$OUT/run" "${SETS[@]}" >"$OUT/stdout.txt" 2>"$OUT/stderr.txt" &
COUPLER=$!
trap 'kill -TERM $COUPLER 2>/dev/null || true' EXIT INT TERM
childpid() { grep -o "launched $1 (pid [0-9]*)" "$OUT/stderr.txt" | grep -o '[0-9]*' | tail -1; }
for _ in $(seq 100); do
  DEM=$(childpid dem_service || true); CFD=$(childpid cfd_service || true)
  [[ -n $DEM && -n $CFD ]] && break
  sleep 0.1
done
[[ -n ${DEM:-} && -n ${CFD:-} ]] || { echo "the coupler did not launch both services:" >&2; cat "$OUT/stderr.txt" >&2; exit 1; }
echo "soak: $CONFIG for $MINUTES min, sample every $INTERVAL s after $WARMUP s warm-up"
echo "      coupler pid $COUPLER, dem_service pid $DEM, cfd_service pid $CFD, output $OUT"

rss() { awk '/^VmRSS:/ {print $2}' "/proc/$1/status" 2>/dev/null || echo ""; }
echo "elapsed_s,coupler_kib,dem_kib,cfd_kib" >"$CSV"
start=$(date +%s)
end=$(( start + MINUTES * 60 ))
while (( $(date +%s) < end )); do
  if ! kill -0 "$COUPLER" 2>/dev/null; then
    echo "the run ended before the soak did:" >&2; tail -5 "$OUT/stderr.txt" >&2; exit 1
  fi
  echo "$(( $(date +%s) - start )),$(rss "$COUPLER"),$(rss "$DEM"),$(rss "$CFD")" >>"$CSV"
  sleep "$INTERVAL"
done
progress=$(grep -E '^\[' "$OUT/stdout.txt" | tail -1 || true)
kill -TERM "$COUPLER"
set +e; wait "$COUPLER"; rc=$?; set -e
trap - EXIT INT TERM
echo "      last progress line: $progress"
echo "      coupler stopped by SIGTERM: exit code $rc (130 expected)"
/usr/bin/python3 - "$CSV" "$WARMUP" <<'PY'
import csv, sys
rows = [r for r in csv.DictReader(open(sys.argv[1])) if all(r.values())]
warm = float(sys.argv[2])
after = [r for r in rows if float(r["elapsed_s"]) >= warm]
if len(after) < 2:
    sys.exit(f"only {len(after)} samples after the {warm:.0f} s warm-up: run longer")
span = (float(after[-1]["elapsed_s"]) - float(after[0]["elapsed_s"])) / 3600
print(f"{'process':12} {'first MiB':>10} {'last MiB':>10} {'max MiB':>10} {'growth %':>9} {'%/hour':>8}")
worst = 0.0
for key, name in (("coupler_kib", "coupler"), ("dem_kib", "dem_service"), ("cfd_kib", "cfd_service")):
    v = [float(r[key]) for r in after]
    growth = 100 * (v[-1] - v[0]) / v[0]
    worst = max(worst, growth / span if span > 0 else 0)
    print(f"{name:12} {v[0]/1024:10.1f} {v[-1]/1024:10.1f} {max(v)/1024:10.1f} {growth:9.3f} "
          f"{growth / span if span > 0 else float('nan'):8.3f}")
print(f"{len(after)} samples over {span * 60:.1f} min after warm-up; "
      f"target < 1 % growth per hour: {'met' if worst < 1 else 'NOT met'}")
PY
