# The fuzz build (ARMORFLOW_BUILD_FUZZ, docs/fuzzing.md): libFuzzer needs clang. Every target is
# compiled with coverage instrumentation for libFuzzer plus AddressSanitizer and
# UndefinedBehaviorSanitizer (any undefined behaviour aborts, so the fuzzer counts it as a crash);
# the harnesses in bench/fuzz add -fsanitize=fuzzer at link time (libFuzzer's main).
if(NOT CMAKE_CXX_COMPILER_ID STREQUAL "Clang")
  message(FATAL_ERROR "ARMORFLOW_BUILD_FUZZ needs clang (libFuzzer), got ${CMAKE_CXX_COMPILER_ID}: "
                      "configure with -DCMAKE_C_COMPILER=clang -DCMAKE_CXX_COMPILER=clang++ "
                      "(bench/fuzz/run.sh does)")
endif()
add_compile_options(-fsanitize=fuzzer-no-link,address,undefined -fno-sanitize-recover=undefined
                    -fno-omit-frame-pointer -g)
add_link_options(-fsanitize=address,undefined)
