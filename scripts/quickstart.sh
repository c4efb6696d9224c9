#!/usr/bin/env bash
# Quick start (a): install what is missing, build, and run the default coupled scenario with all
# processes on this machine. Prints where the results are.
set -euo pipefail
ROOT=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
BUILD=${ARMORFLOW_BUILD_DIR:-$ROOT/build}
"$ROOT/scripts/setup.sh"
cd "$ROOT"
exec "$BUILD/bin/armorflow" run "${1:-configs/default.yaml}" --out "${ARMORFLOW_RUN_DIR:-runs/default}"
