# armorflow::dem — the DEM engine core (no transport). See docs/dem.md.
add_library(armorflow_dem
  src/BallArrays.cpp
  src/ContactModelRegistry.cpp
  src/DemConfig.cpp
  src/DemModel.cpp
  src/Integrator.cpp
  src/LinearContactModel.cpp
  src/MassProperties.cpp
  src/PolygonWall.cpp
  src/RigidShape.cpp
  src/ScenarioRegistry.cpp
  src/Scene.cpp
  src/SceneState.cpp
  src/TiltTest.cpp
  src/TimeStep.cpp
  src/VerletList.cpp
  src/WallSet.cpp)
add_library(armorflow::dem ALIAS armorflow_dem)
target_include_directories(armorflow_dem PUBLIC include)
target_link_libraries(armorflow_dem
  PUBLIC armorflow::common Eigen3::Eigen OpenMP::OpenMP_CXX
  PRIVATE armorflow::warnings)
# sqrt without the errno branch in the contact loop; results are unchanged (no fast-math).
target_compile_options(armorflow_dem PRIVATE -fno-math-errno)

# The porosity methods and the revetment builder (a colleague's files) append their sources and,
# for the builder, define ARMORFLOW_DEM_HAS_REVETMENT. Absent file: the engine builds without them.
include(${CMAKE_CURRENT_SOURCE_DIR}/porosity_builder.cmake OPTIONAL)
