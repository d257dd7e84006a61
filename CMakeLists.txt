cmake_minimum_required(VERSION 3.25)
project(guff VERSION 0.1.0 LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
include(GNUInstallDirs)

# Every binary of every preset lands in build/<preset>/bin.
set(CMAKE_RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bin)
set(CMAKE_LIBRARY_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/lib)
set(CMAKE_ARCHIVE_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/lib)

option(GUFF_WERROR "Treat warnings as errors" OFF)
option(GUFF_SANITIZE "Build with AddressSanitizer + UndefinedBehaviorSanitizer" OFF)
option(GUFF_BUILD_TESTS "Build the test suite" ON)
option(GUFF_BUILD_BENCH "Build the benchmarks" ON)
option(GUFF_BUILD_EXAMPLES "Build the SDK examples (examples/)" ON)
option(GUFF_BUILD_FUZZ "Build the libFuzzer targets (needs clang)" OFF)

include(cmake/GuffOptions.cmake)

# Dependencies, all from Debian 12 packages (tools/install-deps.sh installs them).
find_package(glm CONFIG REQUIRED)
find_package(Threads REQUIRED)
find_package(Protobuf REQUIRED)
find_package(gRPC CONFIG REQUIRED)
find_package(Boost 1.74 REQUIRED)

add_subdirectory(proto)
add_subdirectory(core)
add_subdirectory(client)
add_subdirectory(server)
if(GUFF_BUILD_EXAMPLES)
  add_subdirectory(examples)
endif()
# find_package(guff CONFIG) for projects outside the tree: the export set and package files.
include(cmake/GuffPackage.cmake)

if(GUFF_BUILD_TESTS)
  find_package(GTest REQUIRED)
  enable_testing()
  add_subdirectory(tests)
endif()
if(GUFF_BUILD_BENCH)
  find_package(benchmark REQUIRED)
  add_subdirectory(bench)
endif()
if(GUFF_BUILD_FUZZ)
  add_subdirectory(tests/fuzz)
endif()
