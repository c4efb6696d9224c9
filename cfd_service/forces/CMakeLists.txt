# armorflow::fluid_forces: fluid-particle force laws, their registries, the per-particle force
# model and the momentum exchange with the grid. Used by the CFD service (live flow) and the DEM
# service (imposed flow): depends on armorflow::common and Eigen only (no solver, no transport).
add_library(armorflow_fluid_forces
  src/DragLaws.cpp
  src/DragLawRegistry.cpp
  src/ForceLaws.cpp
  src/OptionalForceRegistry.cpp
  src/Interpolation.cpp
  src/GridDerivatives.cpp
  src/ForceSettings.cpp
  src/ParticleForceModel.cpp
  src/MomentumExchange.cpp
  src/ForceConfig.cpp)
add_library(armorflow::fluid_forces ALIAS armorflow_fluid_forces)
target_include_directories(armorflow_fluid_forces PUBLIC include)
target_link_libraries(armorflow_fluid_forces
  PUBLIC armorflow::common Eigen3::Eigen
  PRIVATE armorflow::warnings)
