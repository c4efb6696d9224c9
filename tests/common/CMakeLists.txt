armorflow_add_test(NAME test_common_config SOURCES test_config.cpp LIBS armorflow::common LABELS unit)
