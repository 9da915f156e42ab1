include(GoogleTest)

# The `probe` command end to end: its output, exit codes and error lines.
add_executable(cli_test cli_test.cpp)
target_link_libraries(cli_test PRIVATE probe::probe probe::test_support GTest::gtest_main
  nlohmann_json::nlohmann_json probe::build_flags)
add_dependencies(cli_test probe_cli)
gtest_discover_tests(cli_test
  WORKING_DIRECTORY "${PROJECT_SOURCE_DIR}"
  PROPERTIES LABELS integration TIMEOUT 120
  DISCOVERY_TIMEOUT 60)

add_executable(assemble_cli_test assemble_cli_test.cpp)
target_link_libraries(assemble_cli_test PRIVATE probe::probe probe::test_support GTest::gtest_main
  probe::build_flags)
add_dependencies(assemble_cli_test probe_cli)
gtest_discover_tests(assemble_cli_test
  WORKING_DIRECTORY "${PROJECT_SOURCE_DIR}"
  PROPERTIES LABELS integration TIMEOUT 300
  DISCOVERY_TIMEOUT 60)

add_executable(convert_cli_test convert_cli_test.cpp)
target_link_libraries(convert_cli_test PRIVATE probe::probe probe::test_support GTest::gtest_main
  Imath::Imath probe::build_flags)
add_dependencies(convert_cli_test probe_cli)
gtest_discover_tests(convert_cli_test
  WORKING_DIRECTORY "${PROJECT_SOURCE_DIR}"
  PROPERTIES LABELS integration TIMEOUT 300
  DISCOVERY_TIMEOUT 60)
