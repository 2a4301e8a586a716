add_executable(updraft main.cpp)
target_link_libraries(updraft PRIVATE updraft_experiment CLI11::CLI11 spdlog::spdlog)
