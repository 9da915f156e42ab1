include(GoogleTest)

# The renderer on a headless EGL context (Mesa llvmpipe in CI, a GPU where there is one), its
# images compared with the CPU twins in probe/display (label "gl").
add_executable(gl_render_test render_test.cpp shader_test.cpp)
target_link_libraries(gl_render_test PRIVATE probe::preview probe::probe probe::test_support
  GTest::gtest_main PkgConfig::OCIO probe::build_flags)
gtest_discover_tests(gl_render_test
  WORKING_DIRECTORY "${PROJECT_SOURCE_DIR}"
  PROPERTIES LABELS gl TIMEOUT 300
  DISCOVERY_TIMEOUT 60)
