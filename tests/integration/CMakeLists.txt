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
# --input-transfer: 8/16-bit inputs decoded to linear, LDR outputs keeping their codes (issue 12).
probe_integration_test(transfer_cli_test 120 transfer_cli_test.cpp)
# A simulated chrome ball found by probe convert (issue 12).
probe_integration_test(ball_cli_test 120 ball_cli_test.cpp)
# The mirror ball's camera model and reflectance through probe convert (issue 12).
probe_integration_test(ball_camera_cli_test 120 ball_camera_cli_test.cpp)
probe_integration_test(views_cli_test 120 views_cli_test.cpp)
probe_integration_test(prefilter_cli_test 120 prefilter_cli_test.cpp nlohmann_json::nlohmann_json)
# Hostile headers (../shared/data/fuzz and made here): one error line, a stated peak memory.
probe_integration_test(hostile_files_test 120 hostile_files_test.cpp)
# probe's envmap=cube against OpenEXR's exrenvmap (package openexr), both ways.
probe_integration_test(exrenvmap_cli_test 120 exrenvmap_cli_test.cpp OpenEXR::OpenEXR)
# --threads 1 runs on one thread, whatever the command (issue 27).
probe_integration_test(threads_cli_test 180 threads_cli_test.cpp)
# probe render / probe preview end to end, labelled gl-cli (not integration): under LeakSanitizer these run
# with leak detection off (scripts/test.sh), because Mesa's DRI driver leaks two 56-byte blocks
# and is unloaded (dlclose at eglTerminate / XCloseDisplay) before the report, so the leak can
# be neither attributed nor suppressed by name; ASan's other checks and UBSan stay on.
add_executable(render_cli_test render_cli_test.cpp)
target_link_libraries(render_cli_test PRIVATE probe::probe probe::test_support GTest::gtest_main
  probe::build_flags nlohmann_json::nlohmann_json PkgConfig::OCIO)
add_dependencies(render_cli_test probe_cli)
gtest_discover_tests(render_cli_test
  WORKING_DIRECTORY "${PROJECT_SOURCE_DIR}"
  PROPERTIES LABELS gl-cli TIMEOUT 300
  DISCOVERY_TIMEOUT 60)
