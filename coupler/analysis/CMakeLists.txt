# armorflow::analysis: measured data (HDF5 format, CSV import), the simulated counterparts from a
# run's results.h5, residual metrics, calibration (NLopt), synthetic data and the diagnosis. No
# transport: a model evaluation is a child process `armorflow run` (ModelRunner).
find_package(PkgConfig REQUIRED)
pkg_check_modules(NLOPT REQUIRED IMPORTED_TARGET nlopt_cxx)
# Boost.Math (header-only, Debian libboost-dev): chi-square distribution and Brent's minimiser
# of the diagnosis.
find_package(Boost 1.74 REQUIRED)

# The diagnosis plot script (scripts/diagnose_plots.py) is built into the library, so that
# `armorflow diagnose` can write and run it wherever it is installed.
set(_plots_py ${PROJECT_SOURCE_DIR}/scripts/diagnose_plots.py)
set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS ${_plots_py})
file(READ ${_plots_py} ARMORFLOW_DIAGNOSE_PLOTS_PY)
configure_file(src/DiagnosePlotsScript.hpp.in ${CMAKE_CURRENT_BINARY_DIR}/generated/DiagnosePlotsScript.hpp @ONLY)

add_library(armorflow_analysis
  src/H5.cpp
  src/MeasuredData.cpp
  src/MeasuredFile.cpp
  src/CsvImport.cpp
  src/SimulatedRecords.cpp
  src/Comparison.cpp
  src/ParameterSpace.cpp
  src/ModelRunner.cpp
  src/Calibration.cpp
  src/Synthesis.cpp
  src/ModelExtensions.cpp
  src/RunCache.cpp
  src/DiagnosisFit.cpp
  src/Diagnosis.cpp
  src/DiagnosisReport.cpp
  src/JsonText.cpp)
add_library(armorflow::analysis ALIAS armorflow_analysis)
target_include_directories(armorflow_analysis PUBLIC include PRIVATE ${CMAKE_CURRENT_BINARY_DIR}/generated)
target_link_libraries(armorflow_analysis
  PUBLIC armorflow::common
  PRIVATE armorflow::coupling HDF5::HDF5 PkgConfig::NLOPT Boost::headers armorflow::warnings)
