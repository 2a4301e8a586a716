cmake_minimum_required(VERSION 3.22)
project(updraft VERSION 0.1.0 LANGUAGES CXX)

option(UPDRAFT_BUILD_TESTS "Build the unit and integration tests" ON)
option(UPDRAFT_BUILD_BENCHMARKS "Build the benchmarks" ON)
option(UPDRAFT_SANITIZE "Build with AddressSanitizer and UndefinedBehaviorSanitizer (scripts/sanitize)" OFF)
option(UPDRAFT_FUZZ "Build the libFuzzer targets in tests/fuzz (clang; scripts/fuzz)" OFF)
option(UPDRAFT_TSAN "Build with ThreadSanitizer (scripts/tsan)" OFF)
# Each target's sources compiled in batches, one translation unit each: the headers (Fast DDS,
# Protobuf, Eigen, spdlog) are parsed and their templates compiled once a batch rather than
# once a file. It is what lets CI's three builds fit (docs/hardening.md has the figures).
# Files with flags of their own (the SIMD kernels, the fuzz coverage) stay alone, and so do
# generated code (idl/) and the two files that open a Fast DDS namespace (common/dds). OFF
# rebuilds one file at a time, for editing, and is how to check that every file includes what
# it uses (a batch hides a missing include).
option(UPDRAFT_UNITY_BUILD "Compile each target's sources in batches (CMAKE_UNITY_BUILD)" ON)
set(CMAKE_UNITY_BUILD ${UPDRAFT_UNITY_BUILD})

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE Release)
endif()
set(CMAKE_RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bin)

find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(Protobuf REQUIRED)
find_package(fmt REQUIRED)
find_package(spdlog REQUIRED)
find_package(CLI11 REQUIRED)
find_package(Threads REQUIRED)

add_compile_options(-Wall -Wextra -Wpedantic)
# Never fuse a * b + c behind the code's back: results must be the same bits on every
# host, so fused multiply-adds are written out where they are meant (learning/lockstep.h).
add_compile_options(-ffp-contract=off)
add_compile_definitions(UPDRAFT_VERSION="${PROJECT_VERSION}")
if(UPDRAFT_SANITIZE)
  # Every finding stops the process: a test that trips one fails.
  add_compile_options(-fsanitize=address,undefined -fno-sanitize-recover=all -fno-omit-frame-pointer)
  add_link_options(-fsanitize=address,undefined)
endif()
if(UPDRAFT_TSAN)
  if(UPDRAFT_SANITIZE)
    message(FATAL_ERROR "UPDRAFT_TSAN and UPDRAFT_SANITIZE exclude each other: one build folder each")
  endif()
  add_compile_options(-fsanitize=thread -fno-omit-frame-pointer)
  add_link_options(-fsanitize=thread)
endif()
if(UPDRAFT_FUZZ)
  if(NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
    message(FATAL_ERROR "UPDRAFT_FUZZ needs clang: configure with CC=clang CXX=clang++")
  endif()
  # Coverage for libFuzzer's guidance goes only where the fuzz targets parse and check
  # (common/CMakeLists.txt): everywhere it kept Eigen from inlining and slowed the sanitizer
  # suite, which runs from the same build, several times over.
endif()

add_subdirectory(idl)
add_subdirectory(common)
add_subdirectory(services)

if(UPDRAFT_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
