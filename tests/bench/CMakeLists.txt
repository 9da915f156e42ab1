# Benchmarks are programs, never part of ctest: they print tables of time and error beside a
# peer run in the same process on the same data. See docs/benchmarks.md.
add_executable(io_bench io_bench.cpp)
target_link_libraries(io_bench PRIVATE probe::probe probe::test_support ${OpenCV_LIBS}
  probe::build_flags)
target_include_directories(io_bench SYSTEM PRIVATE ${OpenCV_INCLUDE_DIRS})
set_target_properties(io_bench PROPERTIES RUNTIME_OUTPUT_DIRECTORY "${PROJECT_BINARY_DIR}/bin")

add_executable(assemble_bench assemble_bench.cpp)
target_link_libraries(assemble_bench PRIVATE probe::probe probe::test_support ${OpenCV_LIBS}
  probe::build_flags)
target_include_directories(assemble_bench SYSTEM PRIVATE ${OpenCV_INCLUDE_DIRS})
set_target_properties(assemble_bench PROPERTIES RUNTIME_OUTPUT_DIRECTORY "${PROJECT_BINARY_DIR}/bin")

# Nine 12 MP JPEGs through probe assemble and OpenCV's pipeline, as whole processes (peak
# memory, wall time) and by stage.
add_executable(big_bracket_bench big_bracket_bench.cpp)
target_link_libraries(big_bracket_bench PRIVATE probe::probe probe::test_support ${OpenCV_LIBS}
  probe::build_flags)
target_include_directories(big_bracket_bench SYSTEM PRIVATE ${OpenCV_INCLUDE_DIRS})
add_dependencies(big_bracket_bench probe_cli)  # runs `probe assemble` as a process
set_target_properties(big_bracket_bench PROPERTIES RUNTIME_OUTPUT_DIRECTORY "${PROJECT_BINARY_DIR}/bin")

add_executable(deghost_bench deghost_bench.cpp)
target_link_libraries(deghost_bench PRIVATE probe::probe probe::test_support ${OpenCV_LIBS}
  probe::build_flags)
target_include_directories(deghost_bench SYSTEM PRIVATE ${OpenCV_INCLUDE_DIRS})
set_target_properties(deghost_bench PROPERTIES RUNTIME_OUTPUT_DIRECTORY "${PROJECT_BINARY_DIR}/bin")

add_executable(convert_bench convert_bench.cpp)
target_link_libraries(convert_bench PRIVATE probe::probe probe::test_support ${OpenCV_LIBS}
  OpenImageIO::OpenImageIO probe::build_flags)
target_include_directories(convert_bench SYSTEM PRIVATE ${OpenCV_INCLUDE_DIRS})
set_target_properties(convert_bench PROPERTIES RUNTIME_OUTPUT_DIRECTORY "${PROJECT_BINARY_DIR}/bin")

# Not a benchmark: draws the layout pictures in docs/layouts.md.
add_executable(layout_pictures ../tools/layout_pictures.cpp)
target_link_libraries(layout_pictures PRIVATE probe::probe probe::build_flags)
set_target_properties(layout_pictures PROPERTIES RUNTIME_OUTPUT_DIRECTORY "${PROJECT_BINARY_DIR}/bin")

# Not a benchmark: draws the before/after pictures of the README's section on real brackets.
add_executable(bracket_pictures ../tools/bracket_pictures.cpp)
target_link_libraries(bracket_pictures PRIVATE probe::probe ${OpenCV_LIBS} probe::build_flags)
target_include_directories(bracket_pictures SYSTEM PRIVATE ${OpenCV_INCLUDE_DIRS})
set_target_properties(bracket_pictures PROPERTIES RUNTIME_OUTPUT_DIRECTORY "${PROJECT_BINARY_DIR}/bin")

# The previewer's renderer on a headless EGL context, pass by pass, with a Dear ImGui overlay
# (ImGui's OpenGL 3 backend; its loader dlopens libGL.so.1, glvnd dispatches to the EGL context).
add_executable(render_bench render_bench.cpp)
target_link_libraries(render_bench PRIVATE probe::preview probe::test_support PkgConfig::IMGUI
  ${CMAKE_DL_LIBS} probe::build_flags)
target_compile_definitions(render_bench PRIVATE PROBE_SAMPLES_DIR="${PROJECT_SOURCE_DIR}/samples")
set_target_properties(render_bench PROPERTIES RUNTIME_OUTPUT_DIRECTORY "${PROJECT_BINARY_DIR}/bin")

# Registration of simulated hand-held brackets against their true transforms, beside
# findShifts and Hugin's align_image_stack (a subprocess).
add_executable(align_bench align_bench.cpp)
target_link_libraries(align_bench PRIVATE probe::probe probe::test_support ${OpenCV_LIBS}
  probe::build_flags)
target_include_directories(align_bench SYSTEM PRIVATE ${OpenCV_INCLUDE_DIRS})
set_target_properties(align_bench PROPERTIES RUNTIME_OUTPUT_DIRECTORY "${PROJECT_BINARY_DIR}/bin")
