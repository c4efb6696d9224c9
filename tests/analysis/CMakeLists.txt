# Measured data, simulated counterparts, comparison, calibration (armorflow::analysis).
# Both suites use /usr/bin/python3 with h5py (bad files are made with it; flume_report.py is the
# reference for the simulated definitions), the second runs tiny.yaml (~1.5 s per run).
armorflow_add_test(NAME test_analysis_measured SOURCES test_measured.cpp LIBS armorflow::analysis
                   LABELS integration TIMEOUT 120)
armorflow_add_test(NAME test_analysis_calibration SOURCES test_calibration.cpp LIBS armorflow::analysis
                   LABELS integration TIMEOUT 300)
add_dependencies(test_analysis_calibration armorflow dem_service cfd_service)

# The diagnosis: its numerics, catalogue and run cache without runs (unit), and on real runs of
# the tiny cases tests/analysis/configs/{settle,shear,channel,profile,displace}.yaml
# (integration; 2-5 s per run, runs shared between the cases through a cache in the build tree,
# so a config's screening is paid by its first case).
armorflow_add_test(NAME test_analysis_diagnosis_fit SOURCES test_diagnosis_fit.cpp
                   LIBS armorflow::analysis armorflow::coupling LABELS unit TIMEOUT 60)
armorflow_add_test(NAME test_analysis_diagnose SOURCES test_diagnose.cpp LIBS armorflow::analysis
                   LABELS integration TIMEOUT 300)
add_dependencies(test_analysis_diagnose armorflow dem_service cfd_service)
