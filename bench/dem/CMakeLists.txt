# Whole-run DEM benchmark against the bed32k peer case (see README.md and run_bed32k.sh).
add_executable(bench_bed32k bench_bed32k.cpp)
target_link_libraries(bench_bed32k PRIVATE armorflow::dem armorflow::warnings)
