# Measured data, simulated counterparts, comparison, calibration (armorflow::analysis).
# Both suites use /usr/bin/python3 with h5py (bad files are made with it; flume_report.py is the
# reference for the simulated definitions), the second runs tiny.yaml (~1.5 s per run).
armorflow_add_test(NAME test_analysis_measured SOURCES test_measured.cpp LIBS armorflow::analysis
                   LABELS integration TIMEOUT 120)
armorflow_add_test(NAME test_analysis_calibration SOURCES test_calibration.cpp LIBS armorflow::analysis
                   LABELS integration TIMEOUT 300)
add_dependencies(test_analysis_calibration armorflow dem_service cfd_service)
