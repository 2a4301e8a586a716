find_package(GTest REQUIRED)
find_package(nlohmann_json 3 REQUIRED)
include(GoogleTest)

add_library(updraft_test_support STATIC support/test_files.cpp support/netns.cpp support/sweeps.cpp)
target_include_directories(updraft_test_support PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(updraft_test_support PUBLIC updraft_util fmt::fmt nlohmann_json::nlohmann_json GTest::gtest)
target_compile_definitions(updraft_test_support PUBLIC UPDRAFT_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
                           UPDRAFT_BIN_DIR="${CMAKE_RUNTIME_OUTPUT_DIRECTORY}")

set(UPDRAFT_TEST_DEFINES
  UPDRAFT_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
  UPDRAFT_BIN_DIR="${CMAKE_RUNTIME_OUTPUT_DIRECTORY}"
  UPDRAFT_TEST_DATA_DIR="${CMAKE_CURRENT_SOURCE_DIR}/data")

# One executable per source folder, mirroring the tree.
# LABEL: unit (default: no process of ours, seconds), process (starts updraft processes),
# root (network namespaces, a Slurm cluster): `ctest -L unit` runs in seconds.
function(updraft_test name)
  cmake_parse_arguments(T "" "LABEL" "SOURCES;LIBS" ${ARGN})
  if(NOT T_LABEL)
    set(T_LABEL unit)
  endif()
  add_executable(${name} ${T_SOURCES})
  target_link_libraries(${name} PRIVATE ${T_LIBS} updraft_test_support GTest::gtest GTest::gmock GTest::gtest_main)
  target_compile_definitions(${name} PRIVATE ${UPDRAFT_TEST_DEFINES})
  gtest_discover_tests(${name} DISCOVERY_TIMEOUT 30 PROPERTIES TIMEOUT 300 LABELS ${T_LABEL})
endfunction()

updraft_test(physics_test
  SOURCES common/physics/atmosphere_test.cpp common/physics/interpolation_test.cpp
          common/physics/polar_test.cpp common/physics/glide_test.cpp common/physics/thermals_test.cpp common/physics/flight_test.cpp common/physics/turbulence_test.cpp
  LIBS updraft_physics)
updraft_test(learning_test
  SOURCES common/learning/neuron_test.cpp common/learning/metrics_test.cpp common/learning/classifier_test.cpp
          common/learning/lockstep_test.cpp common/learning/mlp_test.cpp common/learning/conv_test.cpp
  LIBS updraft_learning)
updraft_test(experiment_test
  SOURCES common/experiment/config_test.cpp common/experiment/run_test.cpp common/experiment/aggregate_test.cpp
          common/simulation/scoring_test.cpp common/experiment/live_view_test.cpp
          common/simulation/compare_test.cpp common/experiment/study_test.cpp common/experiment/run_log_test.cpp common/experiment/options_test.cpp common/experiment/order_test.cpp common/simulation/simulate_test.cpp common/simulation/bootstrap_test.cpp
          common/experiment/log_estimates_test.cpp common/experiment/benchmark_test.cpp
          common/experiment/detector_settings_test.cpp
  LIBS updraft_experiment)
updraft_test(report_test
  SOURCES common/report/study_report_test.cpp
  LIBS updraft_report)
updraft_test(detection_test
  SOURCES common/detection/sink_polar_test.cpp common/detection/detectors_test.cpp common/detection/learned_inputs_test.cpp
  LIBS updraft_detection)
updraft_test(mcap_test
  SOURCES common/mcap/mcap_test.cpp
  LIBS updraft_mcap)
updraft_test(foxglove_unit_test
  SOURCES common/foxglove/protocol_test.cpp
  LIBS updraft_foxglove)
updraft_test(flightlog_test
  SOURCES common/flightlog/igc_test.cpp common/flightlog/reading_test.cpp
  LIBS updraft_flightlog)
updraft_test(farm_test
  SOURCES common/farm/coordinator_test.cpp common/farm/worker_book_test.cpp common/farm/presence_test.cpp common/farm/farm_loop_test.cpp common/farm/stage_loop_test.cpp
          common/util/supervisor_test.cpp common/util/histogram_test.cpp common/util/subprocess_test.cpp common/util/recent_map_test.cpp common/util/wedge_guard_test.cpp common/util/last_event_test.cpp
          common/util/idle_trim_test.cpp
  LIBS updraft_farm updraft_util)
# A type only the tests know, for the dynamic-type printer (fastddsgen at build time).
set(PROBE_OUT ${CMAKE_CURRENT_BINARY_DIR}/probe)
add_custom_command(
  OUTPUT ${PROBE_OUT}/echo_probe.cxx ${PROBE_OUT}/echo_probePubSubTypes.cxx ${PROBE_OUT}/echo_probeTypeObject.cxx
  COMMAND ${CMAKE_COMMAND} -E make_directory ${PROBE_OUT}
  COMMAND ${FASTDDSGEN} -typeobject -replace -d ${PROBE_OUT} ${CMAKE_CURRENT_SOURCE_DIR}/data/echo_probe.idl
  DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/data/echo_probe.idl
  VERBATIM)
add_library(echo_probe_types STATIC ${PROBE_OUT}/echo_probe.cxx ${PROBE_OUT}/echo_probePubSubTypes.cxx
            ${PROBE_OUT}/echo_probeTypeObject.cxx)
target_include_directories(echo_probe_types PUBLIC ${PROBE_OUT})
target_link_libraries(echo_probe_types PUBLIC fastrtps fastcdr)
target_compile_options(echo_probe_types PRIVATE -w)
set_target_properties(echo_probe_types PROPERTIES UNITY_BUILD OFF)  # generated: see idl/CMakeLists.txt
updraft_test(dds_test
  SOURCES common/dds/dynamic_test.cpp common/dds/security_test.cpp common/dds/service_test.cpp
          common/dds/presence_test.cpp common/dds/progress_pipe_test.cpp common/dds/data_sharing_test.cpp
          common/dds/handshake_watch_test.cpp common/dds/server_watch_test.cpp common/dds/wire_bytes_test.cpp
          common/dds/renewal_watch_test.cpp common/dds/routed_writer_test.cpp
          common/pipeline/wire_test.cpp common/pipeline/stage_test.cpp
  LIBS updraft_pipeline echo_probe_types)

updraft_test(cli_test
  SOURCES services/updraft_cli_test.cpp
  LIBS updraft_experiment
  LABEL process)
add_dependencies(cli_test updraft)

if(UPDRAFT_BUILD_BENCHMARKS)
  find_package(benchmark REQUIRED)
  add_executable(training_bench bench/training_bench.cpp)
  target_link_libraries(training_bench PRIVATE updraft_experiment benchmark::benchmark)
  target_compile_definitions(training_bench PRIVATE ${UPDRAFT_TEST_DEFINES})
  # The coordinator's ceiling: pipelines that answer orders at once (scripts/bench-farm).
  add_executable(synthetic_pipelines bench/synthetic_pipelines.cpp)
  target_link_libraries(synthetic_pipelines PRIVATE updraft_pipeline)
  # What a participant renewal leaves in resident memory (docs/hardening.md).
  add_executable(renewal_memory bench/renewal_memory.cpp)
  target_link_libraries(renewal_memory PRIVATE updraft_dds)
  add_executable(live_bench bench/live_bench.cpp)
  target_link_libraries(live_bench PRIVATE updraft_dds)
  add_dependencies(live_bench updraft-detector)
endif()

# Distributed sweep: real processes over real DDS. Serial, so that each owns the machine's
# two cores and /dev/shm can be checked exactly.
add_executable(foreign_writer support/foreign_writer.cpp)
target_link_libraries(foreign_writer PRIVATE updraft_idl)
add_executable(sweep_dds_test services/sweep_dds_test.cpp support/sweep_watch.cpp)
target_link_libraries(sweep_dds_test PRIVATE updraft_experiment updraft_pipeline updraft_test_support GTest::gtest GTest::gmock GTest::gtest_main)
target_compile_definitions(sweep_dds_test PRIVATE ${UPDRAFT_TEST_DEFINES})
add_dependencies(sweep_dds_test updraft foreign_writer)
gtest_discover_tests(sweep_dds_test DISCOVERY_TIMEOUT 30 PROPERTIES TIMEOUT 400 RUN_SERIAL TRUE LABELS process)

# Several hosts: network namespaces on a bridge (root); serial, like the other process tests.
add_executable(multihost_test services/multihost_test.cpp)
target_link_libraries(multihost_test PRIVATE updraft_test_support updraft_dds GTest::gtest GTest::gmock GTest::gtest_main)
target_compile_definitions(multihost_test PRIVATE ${UPDRAFT_TEST_DEFINES})
add_dependencies(multihost_test updraft)
gtest_discover_tests(multihost_test DISCOVERY_TIMEOUT 30 PROPERTIES TIMEOUT 600 RUN_SERIAL TRUE LABELS root)

# Slurm: a three-node cluster in network namespaces runs deploy/slurm's batch script (root).
add_executable(slurm_test services/slurm_test.cpp)
target_link_libraries(slurm_test PRIVATE updraft_test_support GTest::gtest GTest::gmock GTest::gtest_main)
target_compile_definitions(slurm_test PRIVATE ${UPDRAFT_TEST_DEFINES})
target_include_directories(slurm_test PRIVATE ${PROJECT_SOURCE_DIR}/common)
add_dependencies(slurm_test updraft)
gtest_discover_tests(slurm_test DISCOVERY_TIMEOUT 30 PROPERTIES TIMEOUT 600 RUN_SERIAL TRUE LABELS root)

# The README's minimal subscriber: built and run by the detector test.
add_executable(detections_subscriber examples/detections_subscriber.cpp)
target_link_libraries(detections_subscriber PRIVATE updraft_idl)

add_executable(detector_test services/detector_test.cpp)
target_link_libraries(detector_test PRIVATE updraft_experiment updraft_idl updraft_test_support
                      GTest::gtest GTest::gmock GTest::gtest_main)
target_compile_definitions(detector_test PRIVATE ${UPDRAFT_TEST_DEFINES})
add_dependencies(detector_test updraft updraft-detector detections_subscriber)
gtest_discover_tests(detector_test DISCOVERY_TIMEOUT 30 PROPERTIES TIMEOUT 300 RUN_SERIAL TRUE LABELS process)

add_executable(live_test services/live_test.cpp)
target_link_libraries(live_test PRIVATE updraft_test_support nlohmann_json::nlohmann_json
                      GTest::gtest GTest::gmock GTest::gtest_main)
target_compile_definitions(live_test PRIVATE ${UPDRAFT_TEST_DEFINES})
add_dependencies(live_test updraft)
gtest_discover_tests(live_test DISCOVERY_TIMEOUT 30 PROPERTIES TIMEOUT 300 RUN_SERIAL TRUE LABELS process)

# Kubernetes manifests, checked offline (no cluster here): structure and cross-references.
add_test(NAME K8sManifests.AreCompleteAndConsistent
         COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/deploy/k8s_test.py ${PROJECT_SOURCE_DIR}/deploy
                 ${CMAKE_RUNTIME_OUTPUT_DIRECTORY})
set_tests_properties(K8sManifests.AreCompleteAndConsistent PROPERTIES LABELS unit)

# Another vendor: Eclipse Cyclone DDS programs in C, their types generated here from our IDL
# by Cyclone's own idlc (never by our code generator), run against updraft's processes.
enable_language(C)
find_package(CycloneDDS REQUIRED)
idlc_generate(TARGET cyclone_detections_types FILES ${PROJECT_SOURCE_DIR}/idl/detections.idl)
idlc_generate(TARGET cyclone_live_types FILES ${PROJECT_SOURCE_DIR}/idl/updraft.idl)
add_executable(cyclone_detections_reader interop/cyclone_detections_reader.c)
target_link_libraries(cyclone_detections_reader PRIVATE cyclone_detections_types CycloneDDS::ddsc)
add_executable(cyclone_flight_writer interop/cyclone_flight_writer.c)
target_link_libraries(cyclone_flight_writer PRIVATE cyclone_live_types CycloneDDS::ddsc)
add_executable(interop_test services/interop_test.cpp)
target_link_libraries(interop_test PRIVATE updraft_experiment updraft_test_support GTest::gtest GTest::gmock GTest::gtest_main)
target_compile_definitions(interop_test PRIVATE ${UPDRAFT_TEST_DEFINES})
add_dependencies(interop_test updraft updraft-detector cyclone_detections_reader cyclone_flight_writer)
gtest_discover_tests(interop_test DISCOVERY_TIMEOUT 30 PROPERTIES TIMEOUT 600 RUN_SERIAL TRUE LABELS root)

# The live web view in a real browser (headless Chromium through Selenium), inside a namespace.
add_executable(web_test services/web_test.cpp)
target_link_libraries(web_test PRIVATE updraft_experiment updraft_test_support nlohmann_json::nlohmann_json GTest::gtest GTest::gmock GTest::gtest_main)
target_compile_definitions(web_test PRIVATE ${UPDRAFT_TEST_DEFINES})
add_dependencies(web_test updraft)
gtest_discover_tests(web_test DISCOVERY_TIMEOUT 30 PROPERTIES TIMEOUT 400 RUN_SERIAL TRUE LABELS root)

# DDS-Security: a PKI made by `updraft pki`, secure processes, plain and forging intruders.
add_executable(secure_test services/security_test.cpp)
target_link_libraries(secure_test PRIVATE updraft_test_support updraft_dds GTest::gtest GTest::gmock GTest::gtest_main)
target_compile_definitions(secure_test PRIVATE ${UPDRAFT_TEST_DEFINES})
add_dependencies(secure_test updraft foreign_writer)
gtest_discover_tests(secure_test DISCOVERY_TIMEOUT 30 PROPERTIES TIMEOUT 400 RUN_SERIAL TRUE LABELS process)

if(UPDRAFT_FUZZ)
  add_subdirectory(fuzz)
endif()

# The coordination under a seeded nemesis, deterministically (tests/sim): a library, its
# replay command (coordination_sim --seed N) and the tests CI runs.
add_library(updraft_coordination_sim STATIC sim/coordination_sim.cpp)
target_include_directories(updraft_coordination_sim PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(updraft_coordination_sim PUBLIC updraft_farm updraft_experiment updraft_util fmt::fmt)
add_executable(coordination_sim sim/coordination_sim_main.cpp)
target_link_libraries(coordination_sim PRIVATE updraft_coordination_sim CLI11::CLI11)
updraft_test(coordination_sim_test SOURCES sim/coordination_sim_test.cpp LIBS updraft_coordination_sim)

# Foxglove and MCAP: the bridge, the recorder and the player as processes, checked by
# Foxglove's and MCAP's own clients (node, tests/node).
add_executable(foxglove_test services/foxglove_test.cpp)
target_link_libraries(foxglove_test PRIVATE updraft_dds updraft_mcap updraft_test_support GTest::gtest GTest::gmock GTest::gtest_main)
target_compile_definitions(foxglove_test PRIVATE ${UPDRAFT_TEST_DEFINES})
add_dependencies(foxglove_test updraft)
gtest_discover_tests(foxglove_test DISCOVERY_TIMEOUT 30 PROPERTIES TIMEOUT 400 RUN_SERIAL TRUE LABELS process)
