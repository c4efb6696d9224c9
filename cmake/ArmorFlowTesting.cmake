# armorflow_add_test(NAME <name> SOURCES <files...> LIBS <targets...> LABELS <unit|integration|...>
#                    [TIMEOUT <s>])
# One GoogleTest executable per call; tests are discovered so ctest lists each case.
# ARMORFLOW_TEST_TIMEOUT_SCALE multiplies every TIMEOUT: sanitizer builds run several times
# slower (scripts/sanitize.sh sets 4); tolerances are never scaled.
include(GoogleTest)
set(ARMORFLOW_TEST_TIMEOUT_SCALE 1 CACHE STRING "factor on every test's TIMEOUT (4 in scripts/sanitize.sh)")
function(armorflow_add_test)
  cmake_parse_arguments(T "" "NAME;TIMEOUT" "SOURCES;LIBS;LABELS" ${ARGN})
  if(NOT T_TIMEOUT)
    set(T_TIMEOUT 300)
  endif()
  math(EXPR T_TIMEOUT "${T_TIMEOUT} * ${ARMORFLOW_TEST_TIMEOUT_SCALE}")
  add_executable(${T_NAME} ${T_SOURCES})
  target_link_libraries(${T_NAME} PRIVATE ${T_LIBS} GTest::gtest GTest::gtest_main
                                          armorflow::warnings)
  target_include_directories(${T_NAME} PRIVATE ${PROJECT_SOURCE_DIR}/tests/support)
  target_compile_definitions(${T_NAME} PRIVATE
    ARMORFLOW_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
    ARMORFLOW_BINARY_DIR="${PROJECT_BINARY_DIR}"
    ARMORFLOW_SHARED_DIR="${ARMORFLOW_SHARED_DIR}")
  gtest_discover_tests(${T_NAME} PROPERTIES LABELS "${T_LABELS}" TIMEOUT ${T_TIMEOUT}
                       DISCOVERY_TIMEOUT 60)
endfunction()
