# Porosity methods and the revetment builder, added to the DEM engine library. Included
# (OPTIONAL) by dem_service/engine/CMakeLists.txt after armorflow_dem is defined.
target_sources(armorflow_dem PRIVATE
  ${CMAKE_CURRENT_LIST_DIR}/src/PorosityGeometry.cpp
  ${CMAKE_CURRENT_LIST_DIR}/src/PorosityMethods.cpp
  ${CMAKE_CURRENT_LIST_DIR}/src/PorositySmoothing.cpp
  ${CMAKE_CURRENT_LIST_DIR}/src/Porosity.cpp
  ${CMAKE_CURRENT_LIST_DIR}/src/PorosityConfig.cpp
  ${CMAKE_CURRENT_LIST_DIR}/src/RevetmentRandom.cpp
  ${CMAKE_CURRENT_LIST_DIR}/src/StoneShapes.cpp
  ${CMAKE_CURRENT_LIST_DIR}/src/ClumpTemplates.cpp
  ${CMAKE_CURRENT_LIST_DIR}/src/RevetmentGeometry.cpp
  ${CMAKE_CURRENT_LIST_DIR}/src/Revetment.cpp
  ${CMAKE_CURRENT_LIST_DIR}/src/RevetmentConfig.cpp)
# Enables the "revetment" scenario and its config hooks in the core (ScenarioRegistry.hpp).
target_compile_definitions(armorflow_dem PUBLIC ARMORFLOW_DEM_HAS_REVETMENT)
