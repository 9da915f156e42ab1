cmake_minimum_required(VERSION 3.25)
project(probe
  VERSION 0.1.0
  DESCRIPTION "HDR light probes: assemble from photos, convert layouts, preview"
  LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

option(PROBE_BUILD_TESTS "Build the test programs" ON)
option(PROBE_BUILD_BENCHMARKS "Build the benchmark programs (never part of ctest)" ON)
option(PROBE_SANITIZE "Build with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)
option(PROBE_WERROR "Treat compiler warnings as errors" OFF)
option(PROBE_FUZZ "Build the libFuzzer targets in tests/fuzz (clang only; scripts/fuzz.sh)" OFF)
if(PROBE_FUZZ AND NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
  message(FATAL_ERROR "PROBE_FUZZ needs clang (libFuzzer): configure with -DCMAKE_CXX_COMPILER=clang++")
endif()

list(APPEND CMAKE_MODULE_PATH "${CMAKE_CURRENT_SOURCE_DIR}/cmake")
include(ProbeWarnings)
include(ProbeDependencies)

add_subdirectory(libprobe)
add_subdirectory(apps)

if(PROBE_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()

include(ProbeInstall)
