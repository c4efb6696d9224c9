#!/usr/bin/env bash
# AddressSanitizer + UndefinedBehaviorSanitizer: builds the project with
# -fsanitize=address,undefined (GCC, the project's compiler; any undefined behaviour aborts) in
# its own build directory and runs tests there through ctest (docs/reliability.md).
#
#   scripts/sanitize.sh                    # the unit tests (label unit)
#   scripts/sanitize.sh -L 'unit|integration'   # any ctest arguments instead
# Environment: ARMORFLOW_SANITIZE_BUILD_DIR (default build-sanitize), JOBS (2).
# Leaks are reported (LeakSanitizer) and fail the test. Reports of child processes go to their
# logs; the integration tests then fail on the child's exit code.
set -euo pipefail
ROOT=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
BUILD=${ARMORFLOW_SANITIZE_BUILD_DIR:-$ROOT/build-sanitize}
FLAGS="-fsanitize=address,undefined -fno-sanitize-recover=all -fno-omit-frame-pointer"
launcher=()
if command -v ccache >/dev/null; then
  launcher=(-DCMAKE_C_COMPILER_LAUNCHER=ccache -DCMAKE_CXX_COMPILER_LAUNCHER=ccache)
fi
cmake -S "$ROOT" -B "$BUILD" -DCMAKE_BUILD_TYPE=RelWithDebInfo "${launcher[@]}" \
  -DCMAKE_C_FLAGS="$FLAGS" -DCMAKE_CXX_FLAGS="$FLAGS" \
  -DCMAKE_EXE_LINKER_FLAGS="-fsanitize=address,undefined" \
  -DCMAKE_SHARED_LINKER_FLAGS="-fsanitize=address,undefined" \
  -DARMORFLOW_BUILD_BENCH=OFF >/dev/null
t0=$(date +%s)
cmake --build "$BUILD" -j"${JOBS:-2}" >/dev/null
echo "sanitizer build: $(( $(date +%s) - t0 )) s in $BUILD"
export ASAN_OPTIONS=${ASAN_OPTIONS:-detect_leaks=1:halt_on_error=1:strict_string_checks=1:detect_stack_use_after_return=1}
export UBSAN_OPTIONS=${UBSAN_OPTIONS:-print_stacktrace=1:halt_on_error=1}
args=("$@")
[[ ${#args[@]} -gt 0 ]] || args=(-L unit)
cd "$BUILD"
ctest --output-on-failure -j"${JOBS:-2}" --timeout 1800 "${args[@]}"
