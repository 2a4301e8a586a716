add_executable(updraft main.cpp launch.cpp)
target_link_libraries(updraft PRIVATE updraft_dds CLI11::CLI11 spdlog::spdlog)
# `updraft run` starts the services: build them with it.
add_dependencies(updraft updraft-atmosphere updraft-glider updraft-worker updraft-farm)
