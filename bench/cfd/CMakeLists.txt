# CFD benchmarks: bench_cavity (2D Re 1000 129^2 vs Ghia, 3D Re 100 64^3); run_cavity.sh runs it
# next to OpenFOAM's simpleFoam and prints the ratio.
add_executable(bench_cavity bench_cavity.cpp)
target_link_libraries(bench_cavity PRIVATE armorflow::cfd OpenMP::OpenMP_CXX armorflow::warnings)
target_compile_definitions(bench_cavity PRIVATE ARMORFLOW_SHARED_DIR="${ARMORFLOW_SHARED_DIR}")
