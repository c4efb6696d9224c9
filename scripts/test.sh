#!/usr/bin/env bash
# Quick start (b): install what is missing, build, and run the whole test suite through ctest.
set -euo pipefail
ROOT=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
BUILD=${ARMORFLOW_BUILD_DIR:-$ROOT/build}
"$ROOT/scripts/setup.sh"
cd "$BUILD"
ctest --output-on-failure -j"$(nproc)" --timeout 900 "$@"
