# armorflow::analysis: measured data (HDF5 format, CSV import), the simulated counterparts from a
# run's results.h5, residual metrics, calibration (NLopt) and synthetic data. No transport: a
# model evaluation is a child process `armorflow run` (ModelRunner).
find_package(PkgConfig REQUIRED)
pkg_check_modules(NLOPT REQUIRED IMPORTED_TARGET nlopt_cxx)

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
  src/Synthesis.cpp)
add_library(armorflow::analysis ALIAS armorflow_analysis)
target_include_directories(armorflow_analysis PUBLIC include)
target_link_libraries(armorflow_analysis
  PUBLIC armorflow::common
  PRIVATE armorflow::coupling HDF5::HDF5 PkgConfig::NLOPT armorflow::warnings)
