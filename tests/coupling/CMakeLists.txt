armorflow_add_test(NAME test_coupling_planner SOURCES test_planner.cpp LIBS armorflow::coupling LABELS unit)
armorflow_add_test(NAME test_coupling_output SOURCES test_output.cpp LIBS armorflow::coupling HDF5::HDF5 LABELS unit)
armorflow_add_test(NAME test_coupling_checkpoint_store SOURCES test_checkpoint_store.cpp LIBS armorflow::coupling HDF5::HDF5 LABELS unit)
armorflow_add_test(NAME test_coupling_run_settings SOURCES test_run_settings.cpp LIBS armorflow::coupling Threads::Threads LABELS unit)
