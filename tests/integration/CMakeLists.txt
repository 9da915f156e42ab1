include(GoogleTest)

# One program per command area, run against the built `probe` (label "integration"):
# probe_integration_test(NAME TIMEOUT_SECONDS SOURCE [extra libraries...])
function(probe_integration_test name timeout source)
  add_executable(${name} ${source})
  target_link_libraries(${name} PRIVATE probe::probe probe::test_support GTest::gtest_main
    probe::build_flags ${ARGN})
  add_dependencies(${name} probe_cli)
  gtest_discover_tests(${name}
    WORKING_DIRECTORY "${PROJECT_SOURCE_DIR}"
    PROPERTIES LABELS integration TIMEOUT ${timeout}
    DISCOVERY_TIMEOUT 60)
endfunction()

# The `probe` command end to end: its output, exit codes and error lines.
probe_integration_test(cli_test 120 cli_test.cpp nlohmann_json::nlohmann_json)
probe_integration_test(assemble_cli_test 300 assemble_cli_test.cpp)
probe_integration_test(convert_cli_test 300 convert_cli_test.cpp Imath::Imath)
probe_integration_test(render_cli_test 300 render_cli_test.cpp nlohmann_json::nlohmann_json)
