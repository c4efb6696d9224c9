add_executable(dem_service src/main.cpp src/DemService.cpp)
target_link_libraries(dem_service PRIVATE armorflow::dem armorflow::fluid_forces armorflow::wire
                                          CLI11::CLI11 armorflow::warnings)
set_target_properties(dem_service PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/bin)
