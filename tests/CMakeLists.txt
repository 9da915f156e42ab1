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

# The sanitizer and clang stages of scripts/test.sh run only some sets, and build only those.
option(PROBE_BUILD_INTEGRATION_TESTS "Build the integration tests (whole probe runs)" ON)
option(PROBE_BUILD_GL_TESTS "Build the renderer's GL tests" ON)
add_subdirectory(unit)
if(PROBE_BUILD_INTEGRATION_TESTS)
  add_subdirectory(integration)
  add_subdirectory(package)
endif()
if(PROBE_BUILD_GL_TESTS)
  add_subdirectory(gl)
endif()
if(PROBE_BUILD_BENCHMARKS)
  add_subdirectory(bench)
endif()
if(PROBE_FUZZ)
  add_subdirectory(fuzz)
endif()
