#!/bin/bash
# The small flume scenario end to end (issue: the seed's flume, tests): run the coupled model on
# tests/integration/configs/flume_tiny.yaml, make the report with scripts/flume_report.py, and
# check outputs, units and consistency against results.h5 (check_flume_run.py).
#   flume_end_to_end.sh ARMORFLOW_BINARY SOURCE_DIR WORK_DIR
set -euo pipefail
bin=$1 src=$2 work=$3
rm -rf "$work"
mkdir -p "$(dirname "$work")"
"$bin" run "$src/tests/integration/configs/flume_tiny.yaml" --out "$work"
/usr/bin/python3 "$src/scripts/flume_report.py" "$work"
/usr/bin/python3 "$src/tests/postprocess/check_flume_run.py" "$work"
# Against measured data (flume_report.py --measured): residuals, figs. 8 and 9, refusals.
/usr/bin/python3 "$src/tests/postprocess/check_flume_measured.py" "$bin" "$work"
