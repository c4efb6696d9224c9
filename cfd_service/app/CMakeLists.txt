add_executable(cfd_service src/main.cpp src/CfdService.cpp)
target_link_libraries(cfd_service PRIVATE armorflow::cfd armorflow::fluid_forces armorflow::wire
                                          CLI11::CLI11 armorflow::warnings)
set_target_properties(cfd_service PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/bin)
