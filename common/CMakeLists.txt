# Pure models: plain C++, Eigen and Protobuf; nothing here knows of DDS.
add_library(updraft_util STATIC util/subprocess.cpp util/supervisor.cpp util/progress.cpp util/histogram.cpp util/wedge_guard.cpp)
target_include_directories(updraft_util PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(updraft_util PUBLIC fmt::fmt spdlog::spdlog)

add_library(updraft_physics STATIC
  physics/atmosphere.cpp physics/interpolation.cpp physics/polar.cpp
  physics/glide.cpp physics/sensors.cpp physics/thermals.cpp physics/flight.cpp physics/turbulence.cpp)
target_include_directories(updraft_physics PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(updraft_physics PUBLIC fmt::fmt)

add_library(updraft_learning STATIC
  learning/features.cpp learning/neuron.cpp learning/mlp.cpp learning/conv.cpp learning/detector_model.cpp learning/metrics.cpp learning/classifier.cpp learning/lockstep.cpp
  learning/kernel/kernel_portable.cpp learning/kernel/kernel_scalar_fma.cpp learning/kernel/kernel_avx2.cpp
  learning/kernel/kernel_avx512.cpp)
target_link_libraries(updraft_learning PUBLIC updraft_physics updraft_proto Eigen3::Eigen)
# One kernel per instruction set, chosen at run time by what the CPU has (lockstep.cpp);
# the rest of the project is built for the baseline x86-64 and runs anywhere.
set_source_files_properties(learning/kernel/kernel_scalar_fma.cpp PROPERTIES COMPILE_OPTIONS "-mfma")
set_source_files_properties(learning/kernel/kernel_avx2.cpp PROPERTIES COMPILE_OPTIONS "-mavx2;-mfma")
set_source_files_properties(learning/kernel/kernel_avx512.cpp PROPERTIES COMPILE_OPTIONS "-mavx512f;-mfma;-Wno-uninitialized;-Wno-maybe-uninitialized")
# (GCC 12 warns inside its own avx512fintrin.h about _mm512_undefined_pd: a false alarm.)
if(UPDRAFT_SANITIZE)
  # Under the sanitizers the AVX2 and AVX-512 instantiations of the one kernel template run
  # uninstrumented: checks in the hot loop made every sweep 10 x slower. The same template is
  # checked instrumented as the portable and scalar-FMA kernels (lockstep_test runs every
  # instruction set against the others, bit for bit).
  set_property(SOURCE learning/kernel/kernel_avx2.cpp learning/kernel/kernel_avx512.cpp APPEND PROPERTY COMPILE_OPTIONS
               "-fno-sanitize=all")
endif()

# Thermal detectors beyond the paper's neuron, and what they reason with (pure, no DDS).
add_library(updraft_detection STATIC detection/sink_polar.cpp detection/aircraft_class.cpp detection/kinematics.cpp detection/learned_inputs.cpp detection/detectors.cpp)
target_link_libraries(updraft_detection PUBLIC updraft_learning updraft_util)

# An experiment file read and checked (experiment/config.h): below everything that runs one,
# the simulated flights included, so that it knows none of them.
add_library(updraft_config STATIC experiment/config.cpp experiment/detector_settings.cpp)
target_link_libraries(updraft_config PUBLIC updraft_learning updraft_detection updraft_proto updraft_util fmt::fmt)

find_package(nlohmann_json 3 REQUIRED)
# Simulated flights with truth, and how detectors are scored on them: the pilot, the live
# flight's models, simulated logs and their truth, flight sets by role, the compare harness,
# scoring against the truth and bootstrap intervals. Below every sweep and benchmark.
add_library(updraft_simulation STATIC
  simulation/simulate.cpp simulation/simulated_log.cpp simulation/flight_truth.cpp simulation/flight_set.cpp
  simulation/live.cpp simulation/compare.cpp simulation/scoring.cpp simulation/bootstrap.cpp)
target_link_libraries(updraft_simulation PUBLIC updraft_config updraft_detection updraft_flightlog updraft_physics
                      updraft_util nlohmann_json::nlohmann_json)

add_library(updraft_experiment STATIC
  experiment/run.cpp experiment/flight_columns.cpp experiment/order.cpp experiment/aggregate.cpp experiment/sweep.cpp
  experiment/output.cpp experiment/run_log.cpp experiment/live_view.cpp
  experiment/study.cpp experiment/plan.cpp experiment/learned.cpp
  experiment/tuning.cpp experiment/benchmark.cpp)
find_package(nlohmann_json 3 REQUIRED)
find_package(ZLIB REQUIRED)  # CRC-32 of the run log's records
target_link_libraries(updraft_experiment PUBLIC updraft_simulation updraft_config updraft_learning updraft_detection updraft_flightlog updraft_proto updraft_util
                      spdlog::spdlog nlohmann_json::nlohmann_json PRIVATE ZLIB::ZLIB)
target_compile_definitions(updraft_experiment PRIVATE
  UPDRAFT_SOURCE_DIR="${PROJECT_SOURCE_DIR}")

# Who is in the sweep (roles, members, their leases): what presence carries (no DDS, no clock).
add_library(updraft_presence STATIC farm/presence.cpp)
target_include_directories(updraft_presence PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(updraft_presence PUBLIC fmt::fmt)

# The coordinator's and worker's decisions as pure state machines (no DDS, no clock).
add_library(updraft_farm STATIC farm/coordinator.cpp farm/worker_book.cpp farm/farm_loop.cpp)
target_link_libraries(updraft_farm PUBLIC updraft_presence updraft_experiment fmt::fmt)

# DDS as transport: participant, typed writer/reader wrapper, presence, the checks of its own
# topics, the Fast DDS workarounds. It knows no model: nothing here links the experiment.
find_package(nlohmann_json 3 REQUIRED)
find_package(tinyxml2 REQUIRED)
find_package(OpenSSL 3 REQUIRED)
add_library(updraft_dds STATIC dds/participant.cpp dds/drop_log.cpp dds/service.cpp dds/wire.cpp dds/presence.cpp
            dds/dynamic.cpp dds/profile_gen.cpp dds/security.cpp dds/catalogue.cpp dds/recording.cpp
            dds/progress_pipe.cpp dds/data_sharing.cpp
            dds/handshake_watch.cpp dds/server_watch.cpp)
target_link_libraries(updraft_dds PUBLIC updraft_idl updraft_mcap updraft_presence updraft_physics updraft_util spdlog::spdlog CLI11::CLI11
                      Threads::Threads nlohmann_json::nlohmann_json tinyxml2::tinyxml2 OpenSSL::Crypto)
target_compile_definitions(updraft_dds PRIVATE UPDRAFT_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
# Each opens a Fast DDS namespace into updraft::dds, which a unity batch would carry into
# the files after it.
set_source_files_properties(dds/participant.cpp dds/dynamic.cpp PROPERTIES SKIP_UNITY_BUILD_INCLUSION ON)

# The sweep's pipeline over DDS: its services' skeleton with the plan, the checks of its
# samples against the plan, the model calls that fill them, and its three stages.
add_library(updraft_pipeline STATIC pipeline/wire.cpp pipeline/service.cpp pipeline/stages.cpp)
target_link_libraries(updraft_pipeline PUBLIC updraft_dds updraft_farm updraft_experiment)


# Report writers shared by every command: Markdown, CSV, JSON, the plot launcher; and the
# reports themselves (study, comparison, flight).
add_library(updraft_report STATIC report/tables.cpp report/study_report.cpp report/flight_report.cpp report/compare_report.cpp
            report/benchmark_report.cpp report/live_report.cpp)
target_link_libraries(updraft_report PUBLIC updraft_experiment updraft_flightlog updraft_util nlohmann_json::nlohmann_json spdlog::spdlog)
target_compile_definitions(updraft_report PRIVATE UPDRAFT_SOURCE_DIR="${PROJECT_SOURCE_DIR}")

# Flight logs (IGC) and how detectors are scored on a real flight, without truth.
add_library(updraft_flightlog STATIC flightlog/igc.cpp flightlog/igc_writer.cpp flightlog/real_flight.cpp flightlog/units.cpp
            flightlog/wind.cpp flightlog/classify.cpp flightlog/polar_fit.cpp flightlog/reading.cpp flightlog/evaluate.cpp
            flightlog/yardstick.cpp)
target_link_libraries(updraft_flightlog PUBLIC updraft_detection)

if(UPDRAFT_FUZZ)
  # libFuzzer's coverage where the fuzz targets (tests/fuzz) parse and check.
  set_property(SOURCE experiment/config.cpp experiment/plan.cpp physics/polar.cpp learning/classifier.cpp
               flightlog/igc.cpp flightlog/real_flight.cpp flightlog/reading.cpp flightlog/units.cpp flightlog/wind.cpp
               flightlog/classify.cpp flightlog/polar_fit.cpp dds/wire.cpp pipeline/wire.cpp
               APPEND PROPERTY COMPILE_OPTIONS "-fsanitize=fuzzer-no-link")
endif()

# MCAP recordings (written and read from the spec; no DDS): chunks compressed with zstd,
# CRC-32 from zlib.
find_package(PkgConfig REQUIRED)
pkg_check_modules(ZSTD REQUIRED IMPORTED_TARGET libzstd)
add_library(updraft_mcap STATIC mcap/mcap.cpp)
target_include_directories(updraft_mcap PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(updraft_mcap PUBLIC fmt::fmt PRIVATE ZLIB::ZLIB PkgConfig::ZSTD)

# The Foxglove WebSocket protocol and updraft's flight in Foxglove's well-known schemas (pure;
# the socket is services/updraft's bridge).
add_library(updraft_foxglove STATIC foxglove/protocol.cpp foxglove/scene.cpp)
target_include_directories(updraft_foxglove PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(updraft_foxglove PUBLIC fmt::fmt nlohmann_json::nlohmann_json)
