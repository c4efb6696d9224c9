# Coupling benchmarks: what a moving stone does to the flow through the porosity it displaces.
add_executable(bench_moving_stone bench_moving_stone.cpp)
target_link_libraries(bench_moving_stone PRIVATE armorflow::cfd armorflow::dem armorflow::fluid_forces
                      CLI11::CLI11 armorflow::warnings)
