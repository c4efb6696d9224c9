# Tests of the CFD engine (armorflow::cfd). Physics tests compare with analytic solutions or
# published tables; each states its tolerance.
armorflow_add_test(NAME test_cfd_poiseuille SOURCES test_poiseuille.cpp LIBS armorflow::cfd
                   LABELS physics)
armorflow_add_test(NAME test_cfd_porous SOURCES test_porous.cpp LIBS armorflow::cfd
                   LABELS physics unit)
