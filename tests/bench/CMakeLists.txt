# Benchmarks are programs, never part of ctest: they print tables of time and error beside a
# peer run in the same process on the same data. See docs/benchmarks.md.

# probe_program(NAME SOURCE [extra libraries...]): a program in bin/ on the library and OpenCV.
function(probe_program name source)
  add_executable(${name} ${source})
  target_link_libraries(${name} PRIVATE probe::probe ${OpenCV_LIBS} ${ARGN} probe::build_flags)
  target_include_directories(${name} SYSTEM PRIVATE ${OpenCV_INCLUDE_DIRS})
  set_target_properties(${name} PROPERTIES RUNTIME_OUTPUT_DIRECTORY "${PROJECT_BINARY_DIR}/bin")
endfunction()

probe_program(io_bench io_bench.cpp probe::test_support)
probe_program(assemble_bench assemble_bench.cpp probe::test_support)
# Nine 12 MP JPEGs through probe assemble and OpenCV's pipeline, as whole processes (peak
# memory, wall time) and by stage.
probe_program(big_bracket_bench big_bracket_bench.cpp probe::test_support)
add_dependencies(big_bracket_bench probe_cli)  # runs `probe assemble` as a process
probe_program(deghost_bench deghost_bench.cpp probe::test_support)
probe_program(convert_bench convert_bench.cpp probe::test_support OpenImageIO::OpenImageIO)
# Registration of simulated hand-held brackets against their true transforms, beside
# findShifts and Hugin's align_image_stack (a subprocess).
probe_program(align_bench align_bench.cpp probe::test_support)
# Finding a chrome ball in the simulator's hard cases, beside cv::HoughCircles alone.
probe_program(find_ball_bench find_ball_bench.cpp probe::test_support)
probe_program(views_bench views_bench.cpp probe::test_support)
probe_program(prefilter_bench prefilter_bench.cpp probe::test_support)

# Not benchmarks: the pictures in docs/layouts.md and in the README's section on real brackets.
probe_program(layout_pictures ../tools/layout_pictures.cpp)
probe_program(bracket_pictures ../tools/bracket_pictures.cpp)

# The previewer's renderer on a headless EGL context, pass by pass, with a Dear ImGui overlay
# (ImGui's OpenGL 3 backend; its loader dlopens libGL.so.1, glvnd dispatches to the EGL context).
add_executable(render_bench render_bench.cpp)
target_link_libraries(render_bench PRIVATE probe::preview probe::test_support PkgConfig::IMGUI
  ${CMAKE_DL_LIBS} probe::build_flags)
target_compile_definitions(render_bench PRIVATE PROBE_SAMPLES_DIR="${PROJECT_SOURCE_DIR}/samples")
set_target_properties(render_bench PROPERTIES RUNTIME_OUTPUT_DIRECTORY "${PROJECT_BINARY_DIR}/bin")
