# Test support shared by every test program: synthetic images, temp dirs, data paths.
add_library(probe_test_support INTERFACE)
add_library(probe::test_support ALIAS probe_test_support)
target_include_directories(probe_test_support INTERFACE "${CMAKE_CURRENT_SOURCE_DIR}")
set(PROBE_SHARED_DATA "${PROJECT_SOURCE_DIR}/../shared/data" CACHE PATH
  "The shared test data (../shared/data beside the checkout)")
target_compile_definitions(probe_test_support INTERFACE
  PROBE_SHARED_DATA="${PROBE_SHARED_DATA}"
  PROBE_CLI="$<TARGET_FILE:probe_cli>"
  PROBE_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
find_package(ZLIB REQUIRED)

add_subdirectory(unit)
add_subdirectory(integration)
add_subdirectory(gl)
add_subdirectory(package)
if(PROBE_BUILD_BENCHMARKS)
  add_subdirectory(bench)
endif()
if(PROBE_FUZZ)
  add_subdirectory(fuzz)
endif()
