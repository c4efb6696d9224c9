armorflow_add_test(NAME test_wire_codec SOURCES test_codec.cpp LIBS armorflow::wire armorflow::proto LABELS unit)
armorflow_add_test(NAME test_wire_channel SOURCES test_channel.cpp LIBS armorflow::wire
                   LABELS unit TIMEOUT 120)
armorflow_add_test(NAME test_wire_message_limit SOURCES test_message_limit.cpp LIBS armorflow::wire
                   LABELS unit TIMEOUT 120)
armorflow_add_test(NAME test_wire_curve SOURCES test_curve.cpp LIBS armorflow::wire
                   LABELS integration TIMEOUT 120)
