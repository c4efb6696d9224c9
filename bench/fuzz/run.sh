#!/usr/bin/env bash
# Builds the libFuzzer harnesses with clang in their own build directory and runs each for a
# fixed number of executions (docs/fuzzing.md). Prints, per target, the executions done, the
# corpus size, the speed and the crashes (the reproducers are kept in build-fuzz/fuzz/artifacts).
#
#   bench/fuzz/run.sh                     # 1e6 executions of each target
#   FUZZ_RUNS=10000 bench/fuzz/run.sh     # a smoke run
#   FUZZ_TARGETS=codec bench/fuzz/run.sh  # some targets (codec, config, run_settings)
#   bench/fuzz/run.sh -- -jobs=2          # extra libFuzzer flags after --
# Environment: ARMORFLOW_FUZZ_BUILD_DIR (default build-fuzz), FUZZ_RUNS, FUZZ_TARGETS,
# FUZZ_MAX_LEN (16384 bytes), JOBS (build parallelism, 2).
set -euo pipefail
ROOT=$(cd "$(dirname "${BASH_SOURCE[0]}")/../.." && pwd)
BUILD=${ARMORFLOW_FUZZ_BUILD_DIR:-$ROOT/build-fuzz}
RUNS=${FUZZ_RUNS:-1000000}
TARGETS=${FUZZ_TARGETS:-codec config run_settings}
# Throughput: no allocation stacks, no fill, a small quarantine (reproduce a crash without these).
export ASAN_OPTIONS=${ASAN_OPTIONS:-malloc_context_size=0:max_malloc_fill_size=0:quarantine_size_mb=16}
MAX_LEN=${FUZZ_MAX_LEN:-16384}
EXTRA=()
if [[ "${1:-}" == "--" ]]; then shift; EXTRA=("$@"); fi

launcher=()
if command -v ccache >/dev/null; then
  launcher=(-DCMAKE_C_COMPILER_LAUNCHER=ccache -DCMAKE_CXX_COMPILER_LAUNCHER=ccache)
fi
cmake -S "$ROOT" -B "$BUILD" -DCMAKE_BUILD_TYPE=RelWithDebInfo \
  -DCMAKE_C_COMPILER=clang -DCMAKE_CXX_COMPILER=clang++ "${launcher[@]}" \
  -DARMORFLOW_BUILD_FUZZ=ON -DARMORFLOW_BUILD_BENCH=OFF -DARMORFLOW_BUILD_TESTS=OFF >/dev/null
t0=$(date +%s)
cmake --build "$BUILD" -j"${JOBS:-2}" --target fuzz_codec fuzz_config fuzz_run_settings fuzz_seeds >/dev/null
echo "build: $(( $(date +%s) - t0 )) s"

WORK=$BUILD/fuzz
SEEDS=$WORK/seeds
mkdir -p "$WORK/artifacts"
"$BUILD/bin/fuzz_seeds" "$SEEDS" "$ROOT"/configs/*.yaml "$ROOT"/configs/flume/*.yaml \
  "$ROOT"/tests/integration/configs/*.yaml

status=0
printf '%-13s %12s %8s %10s %8s  %s\n' target executions corpus "exec/s" crashes artifacts
for t in $TARGETS; do
  corpus=$WORK/corpus-$t
  seeds=$t; [[ $t == codec ]] || seeds=config
  mkdir -p "$corpus"
  log=$WORK/$t.log
  t1=$(date +%s)
  set +e
  "$BUILD/bin/fuzz_$t" -runs="$RUNS" -max_len="$MAX_LEN" -dict="$SEEDS/$seeds.dict" \
    -print_final_stats=1 -artifact_prefix="$WORK/artifacts/$t-" "${EXTRA[@]}" \
    "$corpus" "$SEEDS/$seeds" >"$log" 2>&1
  rc=$?
  set -e
  secs=$(( $(date +%s) - t1 ))
  execs=$(grep -o 'stat::number_of_executed_units: *[0-9]*' "$log" | grep -o '[0-9]*$' | tail -1)
  speed=$(grep -o 'stat::average_exec_per_sec: *[0-9]*' "$log" | grep -o '[0-9]*$' | tail -1)
  crashes=$(ls "$WORK/artifacts" | grep -c "^$t-" || true)
  printf '%-13s %12s %8s %10s %8s  %s\n' "$t" "${execs:-?}" "$(ls "$corpus" | wc -l)" \
    "${speed:-?}" "$crashes" "$(ls "$WORK/artifacts" | grep "^$t-" | tr '\n' ' ')"
  echo "              ${secs} s, log $log"
  if [[ $rc -ne 0 || $crashes -ne 0 ]]; then
    status=1
    grep -m3 -E 'ERROR: |SUMMARY: |==[0-9]+==' "$log" | sed 's/^/         /' || true
  fi
done
exit $status
