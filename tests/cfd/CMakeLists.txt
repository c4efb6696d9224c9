# Tests of the CFD engine (armorflow::cfd). Physics tests compare with analytic solutions or
# published tables; each states its tolerance.
armorflow_add_test(NAME test_cfd_poiseuille SOURCES test_poiseuille.cpp LIBS armorflow::cfd
                   LABELS physics)
armorflow_add_test(NAME test_cfd_porous SOURCES test_porous.cpp LIBS armorflow::cfd
                   LABELS physics unit)
armorflow_add_test(NAME test_cfd_cavity SOURCES test_cavity.cpp LIBS armorflow::cfd
                   LABELS physics)
target_include_directories(test_cfd_cavity PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/../../bench/cfd)
armorflow_add_test(NAME test_cfd_solvers SOURCES test_solvers.cpp LIBS armorflow::cfd
                   LABELS unit)
armorflow_add_test(NAME test_cfd_facade SOURCES test_facade.cpp LIBS armorflow::cfd
                   LABELS unit)
armorflow_add_test(NAME test_cfd_turbulence SOURCES test_turbulence.cpp LIBS armorflow::cfd
                   LABELS physics)
armorflow_add_test(NAME test_cfd_kepsilon SOURCES test_kepsilon.cpp LIBS armorflow::cfd
                   LABELS physics)
armorflow_add_test(NAME test_cfd_outlet SOURCES test_outlet.cpp LIBS armorflow::cfd
                   LABELS physics)
