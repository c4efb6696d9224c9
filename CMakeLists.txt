cmake_minimum_required(VERSION 3.25)
project(ArmorFlow VERSION 0.1.0 LANGUAGES C CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

option(ARMORFLOW_WERROR "Treat warnings as errors (CI)" OFF)
option(ARMORFLOW_BUILD_TESTS "Build the GoogleTest suite" ON)
option(ARMORFLOW_BUILD_BENCH "Build the benchmarks in bench/" ON)
option(ARMORFLOW_BUILD_FUZZ "libFuzzer harnesses in bench/fuzz (clang only; instruments every target)" OFF)
# The project's shared folder (reference data, peer inputs) sits beside the repository; a clone
# elsewhere falls back to the copy of the reference tables in tests/data/shared.
if(EXISTS "${PROJECT_SOURCE_DIR}/../shared/reference")
  set(_shared_default "${PROJECT_SOURCE_DIR}/../shared")
else()
  set(_shared_default "${PROJECT_SOURCE_DIR}/tests/data/shared")
endif()
set(ARMORFLOW_SHARED_DIR "${_shared_default}" CACHE PATH
    "Folder with the reference data and peer inputs (shared/)")

list(APPEND CMAKE_MODULE_PATH "${PROJECT_SOURCE_DIR}/cmake")
include(ArmorFlowWarnings)
if(ARMORFLOW_BUILD_FUZZ)
  include(ArmorFlowFuzz)  # clang check, -fsanitize=fuzzer-no-link,address,undefined for every target
endif()

find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(OpenMP REQUIRED COMPONENTS CXX)
find_package(Protobuf REQUIRED)
find_package(cppzmq REQUIRED)
find_package(HDF5 REQUIRED COMPONENTS C)
find_package(yaml-cpp REQUIRED)
find_package(CLI11 REQUIRED)
find_package(Threads REQUIRED)

if(ARMORFLOW_BUILD_TESTS)
  find_package(GTest REQUIRED)
  enable_testing()
  include(ArmorFlowTesting)
endif()

# Libraries first (the folder layout mirrors the architecture, see README.md).
add_subdirectory(coupler/common)   # armorflow::common  errors, logging, grid, config schema
add_subdirectory(proto)            # armorflow::proto   generated protocol messages
add_subdirectory(coupler/wire)     # armorflow::wire    ZeroMQ transport + message translation
add_subdirectory(cfd_service/forces) # armorflow::fluid_forces  fluid-particle force laws
add_subdirectory(dem_service/engine) # armorflow::dem     DEM engine (no transport)
add_subdirectory(cfd_service/engine) # armorflow::cfd     CFD engine (no transport)
if(TARGET armorflow::dem AND TARGET armorflow::cfd AND TARGET armorflow::fluid_forces)
  add_subdirectory(coupler/core)   # armorflow::coupling stage logic, run output (no transport)
  add_subdirectory(coupler/analysis) # armorflow::analysis measured data, comparison, calibration
  # Thin executables.
  add_subdirectory(dem_service/app)
  add_subdirectory(cfd_service/app)
  add_subdirectory(coupler/app)
endif()

if(ARMORFLOW_BUILD_TESTS)
  add_subdirectory(tests)
endif()
if(ARMORFLOW_BUILD_BENCH)
  add_subdirectory(bench)
endif()
# The fuzz harnesses: libFuzzer programs in the fuzz build, else (with tests) their standalone
# smoke for ctest (docs/fuzzing.md).
if(ARMORFLOW_BUILD_FUZZ OR (ARMORFLOW_BUILD_TESTS AND TARGET armorflow::coupling))
  add_subdirectory(bench/fuzz)
endif()
