# Post-processing scripts (Debian python: python3-h5py, python3-numpy, python3-matplotlib).
# check_flume_report.py builds a synthetic results.h5, runs scripts/flume_report.py on it and
# checks analysis.h5 and the plots against analytic values.
add_test(NAME flume_report_consistency
         COMMAND /usr/bin/python3 ${PROJECT_SOURCE_DIR}/tests/postprocess/check_flume_report.py
                 ${PROJECT_SOURCE_DIR}/scripts/flume_report.py)
set_tests_properties(flume_report_consistency PROPERTIES LABELS integration TIMEOUT 120)
