# Tests of the DEM engine core. Each compares with an analytic solution or an invariant; the
# tolerance is stated in the test. Labels: unit (no sockets), physics (analytic references).
set(_dem_tests
  test_contact_laws
  test_collision
  test_incline
  test_tilt
  test_mass_properties
  test_rigid_rotation
  test_energy
  test_packing
  test_state
  test_settings
  test_walls
  test_neighbors
  test_numerical)
foreach(t ${_dem_tests})
  armorflow_add_test(NAME ${t} SOURCES ${CMAKE_CURRENT_SOURCE_DIR}/${t}.cpp
                     LIBS armorflow::dem LABELS unit physics)
endforeach()

# Tests of the porosity methods and the revetment builder (a colleague's files), if present.
include(${CMAKE_CURRENT_SOURCE_DIR}/porosity_builder_tests.cmake OPTIONAL)

# bench_tilt (bench/dem) end to end on the CI flume layer, when the benchmarks are built.
if(ARMORFLOW_BUILD_BENCH)
  add_test(NAME bench_tilt_smoke
           COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/bench_tilt_smoke.sh $<TARGET_FILE:bench_tilt>
                   ${PROJECT_SOURCE_DIR} ${CMAKE_CURRENT_BINARY_DIR}/bench_tilt_smoke)
  set_tests_properties(bench_tilt_smoke PROPERTIES LABELS integration TIMEOUT 240)
endif()
