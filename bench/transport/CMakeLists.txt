# Transport benchmark: bench_exchange measures one coupling exchange over armorflow::wire
# (separate peer process, tcp and ipc) next to the ZeroMQ floor and memcpy; run.sh runs it next to
# the peer pyzmq benchmark (shared/peers/transport) and prints the ratios. See README.md.
add_executable(bench_exchange bench_exchange.cpp)
target_link_libraries(bench_exchange PRIVATE armorflow::wire armorflow::warnings)
