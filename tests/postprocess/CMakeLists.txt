# Post-processing scripts (Debian python: python3-h5py, python3-numpy, python3-matplotlib).
# check_flume_report.py builds a synthetic results.h5, runs scripts/flume_report.py on it and
# checks analysis.h5 and the plots against analytic values.
add_test(NAME flume_report_consistency
         COMMAND /usr/bin/python3 ${PROJECT_SOURCE_DIR}/tests/postprocess/check_flume_report.py
                 ${PROJECT_SOURCE_DIR}/scripts/flume_report.py)
set_tests_properties(flume_report_consistency PROPERTIES LABELS integration TIMEOUT 120)

# The small flume scenario end to end: a coupled run, its report, and the outputs checked
# against results.h5 (presence, units, displacements, counts, probe statistics, height-difference
# volume against the displaced stones).
add_test(NAME flume_end_to_end
         COMMAND ${PROJECT_SOURCE_DIR}/tests/postprocess/flume_end_to_end.sh $<TARGET_FILE:armorflow>
                 ${PROJECT_SOURCE_DIR} ${CMAKE_CURRENT_BINARY_DIR}/flume_tiny_run)
set_tests_properties(flume_end_to_end PROPERTIES LABELS integration TIMEOUT 300)

# scripts/flume_stone_turbulence.py on a synthetic run with linear k and eps (exact medians) and
# the admittance's limits; a run without two-way snapshots refused.
add_test(NAME flume_stone_turbulence
         COMMAND /usr/bin/python3 ${PROJECT_SOURCE_DIR}/tests/postprocess/check_flume_stone_turbulence.py
                 ${PROJECT_SOURCE_DIR}/scripts/flume_stone_turbulence.py)
set_tests_properties(flume_stone_turbulence PROPERTIES LABELS integration TIMEOUT 60)
