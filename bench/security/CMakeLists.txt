# CURVE cost benchmark: plain vs CURVE connection set-up, refusal and frame round trips over
# tcp loopback (docs/security.md).
add_executable(bench_curve bench_curve.cpp)
target_link_libraries(bench_curve PRIVATE armorflow::wire armorflow::warnings)
