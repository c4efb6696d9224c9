# armorflow::coupling: the coupler's logic without transport: run settings and their schema,
# time-step planning, pre-flow criterion, child processes, run output (HDF5 + XDMF), durable
# files and checkpoints on disk.
find_package(ZLIB REQUIRED)
add_library(armorflow_coupling
  src/RunSettings.cpp
  src/SecuritySettings.cpp
  src/EngineSchemas.cpp
  src/TimeStepPlanner.cpp
  src/LoadRamp.cpp
  src/PreflowMonitor.cpp
  src/ProcessGroup.cpp
  src/RunOutput.cpp
  src/DurableFile.cpp
  src/CheckpointStore.cpp)
add_library(armorflow::coupling ALIAS armorflow_coupling)
target_include_directories(armorflow_coupling PUBLIC include)
target_link_libraries(armorflow_coupling
  PUBLIC armorflow::common
  PRIVATE armorflow::dem armorflow::cfd armorflow::fluid_forces HDF5::HDF5 ZLIB::ZLIB armorflow::warnings)
