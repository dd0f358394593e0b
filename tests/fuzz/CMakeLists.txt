# Fuzz targets. The replay drivers (any compiler) run each target's body over its seed corpus
# and every kept crash input in ctest; with HYPERFIT_FUZZ (clang) the libFuzzer binaries are
# built too (scripts/fuzz.sh).
foreach(target scenario solve)
  add_executable(${target}_fuzz_replay ${target}_fuzz.cc replay_main.cc)
  target_link_libraries(${target}_fuzz_replay PRIVATE hyperfit_io hyperfit_warnings)
  target_compile_definitions(${target}_fuzz_replay PRIVATE HYPERFIT_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
  if(HYPERFIT_FUZZ)
    add_executable(${target}_fuzzer ${target}_fuzz.cc)
    target_link_libraries(${target}_fuzzer PRIVATE hyperfit_io hyperfit_warnings)
    target_compile_definitions(${target}_fuzzer PRIVATE HYPERFIT_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
    target_link_options(${target}_fuzzer PRIVATE -fsanitize=fuzzer)
    set_target_properties(${target}_fuzzer PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR})
  endif()
endforeach()
add_test(NAME fuzz_replay_scenario
         COMMAND scenario_fuzz_replay ${PROJECT_SOURCE_DIR}/scenarios ${PROJECT_SOURCE_DIR}/tests/bad_inputs/cases
                 ${CMAKE_CURRENT_SOURCE_DIR}/regress/scenario)
add_test(NAME fuzz_replay_solve
         COMMAND solve_fuzz_replay ${CMAKE_CURRENT_SOURCE_DIR}/seeds/solve ${CMAKE_CURRENT_SOURCE_DIR}/regress/solve)
set_tests_properties(fuzz_replay_scenario fuzz_replay_solve PROPERTIES TIMEOUT 600)
