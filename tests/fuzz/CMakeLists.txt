# libFuzzer targets (UPDRAFT_FUZZ, clang): one per parser and for every wire check.
# scripts/fuzz runs each for a bounded time over its seed corpus in corpus/<target>/.
function(updraft_fuzzer name)
  cmake_parse_arguments(F "" "" "LIBS" ${ARGN})
  add_executable(${name}_fuzz ${name}_fuzz.cpp)
  target_link_libraries(${name}_fuzz PRIVATE ${F_LIBS})
  target_compile_definitions(${name}_fuzz PRIVATE UPDRAFT_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
  target_compile_options(${name}_fuzz PRIVATE -fsanitize=fuzzer-no-link)
  target_link_options(${name}_fuzz PRIVATE -fsanitize=fuzzer)
endfunction()

updraft_fuzzer(experiment LIBS updraft_experiment)
updraft_fuzzer(polar LIBS updraft_physics)
updraft_fuzzer(checkpoint LIBS updraft_learning)
updraft_fuzzer(igc LIBS updraft_flightlog)
updraft_fuzzer(igc_round_trip LIBS updraft_flightlog)
updraft_fuzzer(wire LIBS updraft_pipeline)
updraft_fuzzer(progress LIBS updraft_dds)
updraft_fuzzer(foxglove LIBS updraft_foxglove)
updraft_fuzzer(mcap_round_trip LIBS updraft_mcap)

# The wire corpus's generator: one valid sample of each type (run by scripts/fuzz --seeds).
add_executable(wire_seeds wire_seeds.cpp)
target_link_libraries(wire_seeds PRIVATE updraft_pipeline)
target_compile_definitions(wire_seeds PRIVATE UPDRAFT_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
