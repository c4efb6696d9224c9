# Tests of the porosity methods and the revetment builder. Included (OPTIONAL) by
# tests/dem/CMakeLists.txt.
armorflow_add_test(NAME test_porosity_geometry
  SOURCES ${CMAKE_CURRENT_LIST_DIR}/test_porosity_geometry.cpp
  LIBS armorflow::dem LABELS unit physics)
armorflow_add_test(NAME test_porosity_methods
  SOURCES ${CMAKE_CURRENT_LIST_DIR}/test_porosity_methods.cpp
  LIBS armorflow::dem LABELS unit physics)
armorflow_add_test(NAME test_revetment
  SOURCES ${CMAKE_CURRENT_LIST_DIR}/test_revetment.cpp
  LIBS armorflow::dem LABELS unit physics TIMEOUT 240)
