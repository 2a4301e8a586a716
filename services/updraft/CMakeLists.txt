find_package(nlohmann_json 3 REQUIRED)
find_package(PkgConfig REQUIRED)
pkg_check_modules(HTTPLIB REQUIRED IMPORTED_TARGET cpp-httplib)
add_executable(updraft main.cpp command.cpp sweep.cpp report.cpp pki.cpp dds_profile.cpp launch.cpp echo.cpp live.cpp web.cpp flight.cpp compare.cpp study.cpp simulate.cpp record.cpp bridge.cpp benchmark.cpp)
target_compile_definitions(updraft PRIVATE UPDRAFT_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
target_link_libraries(updraft PRIVATE updraft_pipeline updraft_flightlog updraft_report CLI11::CLI11 spdlog::spdlog nlohmann_json::nlohmann_json PkgConfig::HTTPLIB updraft_foxglove)
# `updraft run` starts the services: build them with it.
add_dependencies(updraft updraft-atmosphere updraft-glider updraft-worker updraft-farm updraft-detector)
