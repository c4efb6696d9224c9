# Whole-run DEM benchmark against the bed32k peer case (see README.md and run_bed32k.sh).
add_executable(bench_bed32k bench_bed32k.cpp)
target_link_libraries(bench_bed32k PRIVATE armorflow::dem armorflow::warnings)
# The revetment of a run config built alone: stones, porosity, layer thickness, build time.
add_executable(bench_revetment bench_revetment.cpp)
target_link_libraries(bench_revetment PRIVATE armorflow::dem armorflow::common armorflow::warnings)
# The tilt test of a run config's revetment: the slope angle at which the layer moves under its
# own weight (docs/flume.md).
add_executable(bench_tilt bench_tilt.cpp)
target_link_libraries(bench_tilt PRIVATE armorflow::dem armorflow::common CLI11::CLI11
                      armorflow::warnings)
