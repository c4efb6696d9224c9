# The coupler: a runtime library (the stage runner over armorflow::wire) and the thin
# `armorflow` command.
add_library(armorflow_coupler_runtime src/Conductor.cpp src/CouplerState.cpp src/CouplerSecurity.cpp)
add_library(armorflow::coupler_runtime ALIAS armorflow_coupler_runtime)
target_include_directories(armorflow_coupler_runtime PUBLIC include)
target_link_libraries(armorflow_coupler_runtime
  PUBLIC armorflow::coupling armorflow::common
  PRIVATE armorflow::wire armorflow::warnings)

add_executable(armorflow src/main.cpp src/MeasuredCommand.cpp src/CalibrateCommand.cpp src/SynthCommand.cpp
                         src/DiagnoseCommand.cpp)
target_link_libraries(armorflow PRIVATE armorflow::coupler_runtime armorflow::analysis armorflow::coupling armorflow::wire CLI11::CLI11
                                        armorflow::warnings)
set_target_properties(armorflow PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/bin)
