cmake_minimum_required(VERSION 3.25)
project(pixels_to_policies VERSION 0.1.0 LANGUAGES CXX)

# Pixels to Policies: a ZeroMQ/protobuf Pong world service (proto/, server/, client/)
# and a bootstrapping agent that learns from its pixels (agent/). docs/README.md draws what
# depends on what; each top-level part may use only the parts listed before it here.

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

option(P2P_WERROR "Treat compiler warnings as errors" ON)
option(P2P_BUILD_TESTS "Build the tests and benchmarks" ON)
# PONG_SANITIZE (e.g. address,undefined) and PONG_FUZZ (the libFuzzer targets of tests/fuzz).
include(cmake/PongSanitize.cmake)

# Warnings apply to our targets only (generated protobuf code gets its own, milder set).
# Under Clang also its thread-safety analysis: every GUARDED_BY field is used under its mutex,
# every REQUIRES function called with it held (common/mutex.h; the Clang build is the first
# stage of scripts/sanitize.sh, and tests/common checks the analysis runs with these flags).
set(P2P_WARNINGS -Wall -Wextra -Wpedantic -Wshadow -Wnon-virtual-dtor -Wold-style-cast
    -Wcast-align -Woverloaded-virtual)
set(P2P_CLANG_WARNINGS -Wthread-safety)
add_library(p2p_warnings INTERFACE)
# A unity build (UNITY_BUILD=1 scripts/build.sh) includes each source into a generated file,
# where GCC takes a class of a source that holds a type of its anonymous namespace for one of a
# header (-Wsubobject-linkage), though the source is still a translation unit of its own
# in every other build: that warning is off for the targets built as unity files.
target_compile_options(p2p_warnings INTERFACE ${P2P_WARNINGS}
                       "$<$<CXX_COMPILER_ID:Clang>:${P2P_CLANG_WARNINGS}>"
                       "$<$<AND:$<CXX_COMPILER_ID:GNU>,$<BOOL:$<TARGET_PROPERTY:UNITY_BUILD>>>:-Wno-subobject-linkage>"
                       $<$<BOOL:${P2P_WERROR}>:-Werror>)
add_library(p2p::warnings ALIAS p2p_warnings)

find_package(Threads REQUIRED)
find_package(Protobuf REQUIRED)
find_package(PkgConfig REQUIRED)
pkg_check_modules(ZMQ REQUIRED IMPORTED_TARGET libzmq)
find_package(cppzmq REQUIRED)
find_package(Eigen3 REQUIRED NO_MODULE)
find_package(CLI11 REQUIRED)
find_package(spdlog REQUIRED)
find_package(fmt REQUIRED)
find_package(nlohmann_json REQUIRED)
find_package(Boost 1.74 REQUIRED)
pkg_check_modules(HDF5 REQUIRED IMPORTED_TARGET hdf5)

add_subdirectory(common)
add_subdirectory(metrics)
add_subdirectory(proto)
add_subdirectory(keys)
add_subdirectory(server)
add_subdirectory(client)
add_subdirectory(embedded)
add_subdirectory(web)
add_subdirectory(dataset)
add_subdirectory(agent)
add_subdirectory(bench)

include(cmake/PongInstall.cmake)
include(cmake/PongPackaging.cmake)

if(P2P_BUILD_TESTS)
  enable_testing()
  find_package(GTest REQUIRED)
  find_package(benchmark REQUIRED)
  add_subdirectory(tests)
  include(cmake/PongDeployTests.cmake)
endif()

if(PONG_FUZZ)
  add_subdirectory(tests/fuzz)
endif()
