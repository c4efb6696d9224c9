# Porosity methods and the revetment builder, added to the DEM engine library. Included
# (OPTIONAL) by dem_service/engine/CMakeLists.txt after armorflow_dem is defined.
target_sources(armorflow_dem PRIVATE
  ${CMAKE_CURRENT_LIST_DIR}/src/PorosityGeometry.cpp
  ${CMAKE_CURRENT_LIST_DIR}/src/PorosityMethods.cpp
  ${CMAKE_CURRENT_LIST_DIR}/src/PorositySmoothing.cpp
  ${CMAKE_CURRENT_LIST_DIR}/src/Porosity.cpp
  ${CMAKE_CURRENT_LIST_DIR}/src/PorosityConfig.cpp)
target_link_libraries(armorflow_dem PRIVATE OpenMP::OpenMP_CXX)
