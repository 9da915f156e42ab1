# libFuzzer targets (PROBE_FUZZ=ON, clang only): scripts/fuzz.sh builds them into
# build/fuzz/fuzz/ and runs each over its seed corpus, corpus/<target>/.
# The library is built with -fsanitize=fuzzer-no-link (cmake/ProbeWarnings.cmake), so its code
# is coverage-instrumented; the targets link libFuzzer's main.
add_custom_target(probe_fuzz)

function(probe_fuzz_target name)
  cmake_parse_arguments(ARG "" "" "SOURCES;DEFINITIONS;LIBRARIES" ${ARGN})
  add_executable(${name} ${ARG_SOURCES})
  target_include_directories(${name} PRIVATE "${CMAKE_CURRENT_SOURCE_DIR}")
  target_compile_definitions(${name} PRIVATE ${ARG_DEFINITIONS})
  target_link_libraries(${name} PRIVATE probe::probe ${ARG_LIBRARIES} probe::build_flags)
  target_compile_options(${name} PRIVATE -fsanitize=fuzzer)
  target_link_options(${name} PRIVATE -fsanitize=fuzzer)
  set_target_properties(${name} PROPERTIES RUNTIME_OUTPUT_DIRECTORY "${PROJECT_BINARY_DIR}/fuzz")
  add_dependencies(probe_fuzz ${name})
endfunction()

foreach(ext exr hdr png jpg tif)
  probe_fuzz_target(fuzz_image_${ext} SOURCES fuzz_image.cpp DEFINITIONS "PROBE_FUZZ_EXT=\".${ext}\"")
endforeach()
probe_fuzz_target(fuzz_ktx2 SOURCES fuzz_ktx2.cpp)
probe_fuzz_target(fuzz_cube_faces SOURCES fuzz_cube_faces.cpp)
probe_fuzz_target(fuzz_bracket SOURCES fuzz_bracket.cpp)
probe_fuzz_target(fuzz_exposure_list SOURCES fuzz_exposure_list.cpp)
probe_fuzz_target(fuzz_response_csv SOURCES fuzz_response_csv.cpp)
probe_fuzz_target(fuzz_transfer_spec SOURCES fuzz_transfer_spec.cpp)
# The CLI's parsers are header-only in apps/probe; view_options.h also includes preview headers
# (declarations only: nothing of probe_preview is linked).
probe_fuzz_target(fuzz_number_list SOURCES fuzz_number_list.cpp)
probe_fuzz_target(fuzz_parse_size SOURCES fuzz_parse_size.cpp LIBRARIES CLI11::CLI11)
target_include_directories(fuzz_number_list PRIVATE "${PROJECT_SOURCE_DIR}/apps")
target_include_directories(fuzz_parse_size PRIVATE "${PROJECT_SOURCE_DIR}/apps")
probe_fuzz_target(fuzz_byte_size SOURCES fuzz_byte_size.cpp LIBRARIES CLI11::CLI11)
target_include_directories(fuzz_byte_size PRIVATE "${PROJECT_SOURCE_DIR}/apps")
probe_fuzz_target(fuzz_detect SOURCES fuzz_detect.cpp)
probe_fuzz_target(fuzz_convert SOURCES fuzz_convert.cpp)
probe_fuzz_target(fuzz_ball_attribute SOURCES fuzz_ball_attribute.cpp)
# The previewer's --script items (apps/preview/script.cpp, compiled in: the viewer library needs
# a window system, the parser only GLFW's key codes).
probe_fuzz_target(fuzz_script SOURCES fuzz_script.cpp "${PROJECT_SOURCE_DIR}/apps/preview/script.cpp")
target_include_directories(fuzz_script PRIVATE "${PROJECT_SOURCE_DIR}/apps")
# The shaders' uniform declarations (apps/preview/gl/uniform_declarations.cpp, no GL).
probe_fuzz_target(fuzz_glsl_uniforms SOURCES fuzz_glsl_uniforms.cpp
  "${PROJECT_SOURCE_DIR}/apps/preview/gl/uniform_declarations.cpp")
target_include_directories(fuzz_glsl_uniforms PRIVATE "${PROJECT_SOURCE_DIR}/apps")
