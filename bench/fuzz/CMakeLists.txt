# Fuzz harnesses (docs/fuzzing.md), one LLVMFuzzerTestOneInput source each:
#   fuzz_codec   the message decoder: every Envelope body and its raw array frames
#   fuzz_config  the config loader, --set overrides and validation against the full run schema
#                (engine sections included)
#   fuzz_run_settings  readRunSettings(): the above plus the checks across keys and the engines'
#                reading of their sections, as `armorflow check`
#   fuzz_seeds   writes the seed corpora and dictionaries (one valid message of each kind)
# With ARMORFLOW_BUILD_FUZZ=ON (clang; every target carries -fsanitize=fuzzer-no-link,address,
# undefined, cmake/ArmorFlowFuzz.cmake) they are libFuzzer programs; run.sh builds them in
# build-fuzz/ and runs each for >= 1e6 executions. In any other build with tests, the same sources
# are linked with standalone_main.cpp (no libFuzzer: the seeds, then deterministic mutations of
# them) as fuzz_<name>_standalone, the CI smoke.
set(_fuzz_targets codec config run_settings)
set(_fuzz_libs_codec armorflow::wire)
set(_fuzz_libs_config armorflow::coupling armorflow::common)
set(_fuzz_libs_run_settings armorflow::coupling armorflow::common)
if(ARMORFLOW_BUILD_FUZZ)
  foreach(t ${_fuzz_targets})
    add_executable(fuzz_${t} fuzz_${t}.cpp)
    target_link_libraries(fuzz_${t} PRIVATE ${_fuzz_libs_${t}} armorflow::warnings)
    target_link_options(fuzz_${t} PRIVATE -fsanitize=fuzzer)
    set_target_properties(fuzz_${t} PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/bin)
  endforeach()
else()
  foreach(t ${_fuzz_targets})
    add_executable(fuzz_${t}_standalone fuzz_${t}.cpp standalone_main.cpp)
    target_link_libraries(fuzz_${t}_standalone PRIVATE ${_fuzz_libs_${t}} armorflow::warnings)
    set_target_properties(fuzz_${t}_standalone PROPERTIES
                          RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/bin)
  endforeach()
endif()
add_executable(fuzz_seeds fuzz_seeds.cpp)
target_link_libraries(fuzz_seeds PRIVATE armorflow::wire armorflow::coupling armorflow::warnings)
set_target_properties(fuzz_seeds PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/bin)

# A short smoke of each harness for ctest (label "fuzz"): the seeds, then mutated inputs.
if(ARMORFLOW_BUILD_TESTS)
  set(_seeds ${CMAKE_CURRENT_BINARY_DIR}/seeds)
  add_test(NAME fuzz_seeds COMMAND fuzz_seeds ${_seeds}
           ${PROJECT_SOURCE_DIR}/configs/default.yaml
           ${PROJECT_SOURCE_DIR}/configs/flume/flume-1to1.yaml
           ${PROJECT_SOURCE_DIR}/tests/integration/configs/tiny.yaml
           ${PROJECT_SOURCE_DIR}/tests/integration/configs/flume_tiny.yaml
           ${PROJECT_SOURCE_DIR}/tests/integration/configs/swap_analytic.yaml)
  set_tests_properties(fuzz_seeds PROPERTIES FIXTURES_SETUP fuzz_seeds LABELS fuzz)
  foreach(t ${_fuzz_targets})
    set(_corpus ${t})
    if(NOT t STREQUAL "codec")
      set(_corpus config)
    endif()
    if(ARMORFLOW_BUILD_FUZZ)
      # libFuzzer: 10^4 inputs (10^3 for run_settings), the new corpus in a scratch folder.
      set(_scratch ${CMAKE_CURRENT_BINARY_DIR}/smoke-${t})
      set(_runs 10000)
      if(t STREQUAL "run_settings")
        set(_runs 1000)
      endif()
      add_test(NAME fuzz_${t}_smoke
               COMMAND sh -c "rm -rf '${_scratch}' && mkdir -p '${_scratch}' && ASAN_OPTIONS=malloc_context_size=0:max_malloc_fill_size=0:quarantine_size_mb=16 exec '$<TARGET_FILE:fuzz_${t}>' -runs=${_runs} -seed=1 -max_len=16384 -dict='${_seeds}/${_corpus}.dict' '${_scratch}' '${_seeds}/${_corpus}'")
      set_tests_properties(fuzz_${t}_smoke PROPERTIES FIXTURES_REQUIRED fuzz_seeds LABELS fuzz
                           TIMEOUT 300)
    else()
      # Standalone: every seed, then a fixed set of mutated inputs (a few seconds each on one
      # core of the CI machine; the decoder is some 50 times faster per input than the configs).
      set(_mutations 4000)
      if(t STREQUAL "codec")
        set(_mutations 200000)
      endif()
      add_test(NAME fuzz_${t}_standalone
               COMMAND fuzz_${t}_standalone -mutations=${_mutations} -seed=1 -max_len=16384
                       -dict=${_seeds}/${_corpus}.dict
                       -artifact=${CMAKE_CURRENT_BINARY_DIR}/crash-${t} ${_seeds}/${_corpus})
      set_tests_properties(fuzz_${t}_standalone PROPERTIES FIXTURES_REQUIRED fuzz_seeds
                           LABELS fuzz TIMEOUT 300)
    endif()
  endforeach()
endif()
