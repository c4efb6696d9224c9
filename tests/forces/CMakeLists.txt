# Tests of armorflow::fluid_forces (cfd_service/forces). All are unit tests (no sockets, no mesh
# beyond a small in-memory grid); the physics checks compare with hand-computed published formulas
# or analytic solutions, with the tolerance stated at each check.
armorflow_add_test(NAME test_fluid_drag_laws SOURCES test_drag_laws.cpp
                   LIBS armorflow::fluid_forces LABELS unit)
armorflow_add_test(NAME test_fluid_force_laws SOURCES test_force_laws.cpp
                   LIBS armorflow::fluid_forces LABELS unit)
armorflow_add_test(NAME test_fluid_force_model SOURCES test_force_model.cpp
                   LIBS armorflow::fluid_forces LABELS unit)
armorflow_add_test(NAME test_fluid_momentum_exchange SOURCES test_momentum_exchange.cpp
                   LIBS armorflow::fluid_forces armorflow::cfd LABELS unit)
armorflow_add_test(NAME test_fluid_force_config SOURCES test_force_config.cpp
                   LIBS armorflow::fluid_forces LABELS unit)
