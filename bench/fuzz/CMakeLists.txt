# libFuzzer harnesses (docs/fuzzing.md), configured with ARMORFLOW_BUILD_FUZZ=ON and clang; every
# target of that build carries -fsanitize=fuzzer-no-link,address,undefined (cmake/ArmorFlowFuzz.cmake).
#   fuzz_codec   the message decoder: every Envelope body and its raw array frames
#   fuzz_config  the config loader, --set overrides and validation against the full run schema
#                (engine sections included), the schema built once
#   fuzz_run_settings  readRunSettings(): the above plus the checks across keys and the engines'
#                reading of their sections, as `armorflow check` (slow: schemas built per input)
#   fuzz_seeds   writes the seed corpora and dictionaries (one valid message of each kind)
# run.sh builds them in build-fuzz/ and runs each for >= 1e6 executions.
add_executable(fuzz_codec fuzz_codec.cpp)
target_link_libraries(fuzz_codec PRIVATE armorflow::wire armorflow::warnings)
add_executable(fuzz_config fuzz_config.cpp)
target_link_libraries(fuzz_config PRIVATE armorflow::coupling armorflow::common armorflow::warnings)
add_executable(fuzz_run_settings fuzz_run_settings.cpp)
target_link_libraries(fuzz_run_settings PRIVATE armorflow::coupling armorflow::common
                                                armorflow::warnings)
foreach(t fuzz_codec fuzz_config fuzz_run_settings)
  target_link_options(${t} PRIVATE -fsanitize=fuzzer)
endforeach()
add_executable(fuzz_seeds fuzz_seeds.cpp)
target_link_libraries(fuzz_seeds PRIVATE armorflow::wire armorflow::coupling armorflow::warnings)
set_target_properties(fuzz_codec fuzz_config fuzz_run_settings fuzz_seeds PROPERTIES
  RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/bin)

# A short smoke of each harness for ctest (label "fuzz"): the seeds, then 10^4 mutated inputs.
if(ARMORFLOW_BUILD_TESTS)
  set(_seeds ${CMAKE_CURRENT_BINARY_DIR}/seeds)
  add_test(NAME fuzz_seeds COMMAND fuzz_seeds ${_seeds}
           ${PROJECT_SOURCE_DIR}/configs/default.yaml
           ${PROJECT_SOURCE_DIR}/tests/integration/configs/tiny.yaml
           ${PROJECT_SOURCE_DIR}/tests/integration/configs/swap_analytic.yaml)
  set_tests_properties(fuzz_seeds PROPERTIES FIXTURES_SETUP fuzz_seeds LABELS fuzz)
  foreach(t codec config run_settings)
    set(_scratch ${CMAKE_CURRENT_BINARY_DIR}/smoke-${t})
    set(_runs 10000)
    if(t STREQUAL "run_settings")
      set(_runs 1000)  # ~100 inputs/s
    endif()
    set(_corpus ${t})
    if(NOT t STREQUAL "codec")
      set(_corpus config)
    endif()
    add_test(NAME fuzz_${t}_smoke
             COMMAND sh -c "rm -rf '${_scratch}' && mkdir -p '${_scratch}' && ASAN_OPTIONS=malloc_context_size=0:max_malloc_fill_size=0:quarantine_size_mb=16 exec '$<TARGET_FILE:fuzz_${t}>' -runs=${_runs} -seed=1 -max_len=16384 -dict='${_seeds}/${_corpus}.dict' '${_scratch}' '${_seeds}/${_corpus}'")
    set_tests_properties(fuzz_${t}_smoke PROPERTIES FIXTURES_REQUIRED fuzz_seeds LABELS fuzz
                         TIMEOUT 300)
  endforeach()
endif()
