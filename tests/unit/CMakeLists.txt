include(GoogleTest)

# One program per area; each test case becomes a CTest test (label "unit").
function(probe_unit_test name)
  add_executable(${name} ${ARGN})
  target_link_libraries(${name} PRIVATE probe::probe probe::test_support GTest::gtest_main
    probe::build_flags)
  gtest_discover_tests(${name}
    WORKING_DIRECTORY "${PROJECT_SOURCE_DIR}"
    PROPERTIES LABELS unit TIMEOUT 120
    DISCOVERY_TIMEOUT 60)
endfunction()

probe_unit_test(core_test core_test.cpp)
# Transfer decode and encode of integer codes (issue 12).
probe_unit_test(transfer_test transfer_test.cpp)
probe_unit_test(image_io_test image_io_test.cpp bad_input_test.cpp atomic_file_test.cpp exr_parity_test.cpp png_parity_test.cpp
                concurrent_open_test.cpp)
target_link_libraries(image_io_test PRIVATE ZLIB::ZLIB OpenEXR::OpenEXR)
target_include_directories(image_io_test PRIVATE "${PROJECT_SOURCE_DIR}/libprobe/src")
probe_unit_test(stats_test stats_test.cpp)
probe_unit_test(layout_detect_test layout_detect_test.cpp)
probe_unit_test(shared_data_test shared_data_test.cpp)
target_link_libraries(shared_data_test PRIVATE OpenEXR::OpenEXR)
probe_unit_test(assemble_test assemble_test.cpp exposure_check_test.cpp refine_times_test.cpp)
probe_unit_test(deghost_test deghost_test.cpp opening_test.cpp)
target_include_directories(deghost_test PRIVATE "${PROJECT_SOURCE_DIR}/libprobe/src")
target_link_libraries(deghost_test PRIVATE opencv_imgproc)
# Registration of hand-held brackets against the simulator's true transforms.
probe_unit_test(align_test align_test.cpp)
probe_unit_test(convert_test convert_test.cpp)
# Finding a chrome ball against the simulator's true circles (issue 12).
probe_unit_test(find_ball_test find_ball_test.cpp)
# Brackets of hand-cropped ball photos: probe assemble --ball (issue 12).
probe_unit_test(ball_bracket_test ball_bracket_test.cpp)
# The perspective mirror ball against the simulator's ray tracing (issue 12).
probe_unit_test(ball_perspective_test ball_perspective_test.cpp)
probe_unit_test(views_test views_test.cpp)
# GGX prefiltering against the brute-force sum (issue 13).
probe_unit_test(prefilter_test prefilter_test.cpp)
probe_unit_test(sh_test sh_test.cpp)
probe_unit_test(dfg_test dfg_test.cpp)
probe_unit_test(ktx2_test ktx2_test.cpp)
target_link_libraries(ktx2_test PRIVATE Imath::Imath)
probe_unit_test(display_test display_test.cpp)
probe_unit_test(mesh_test mesh_test.cpp)
target_link_libraries(mesh_test PRIVATE probe::preview)
probe_unit_test(preview_test preview_test.cpp)
target_link_libraries(preview_test PRIVATE probe::viewer)
# What fuzzing found (issue 10): the resampler, the response CSV and the CLI's size parser.
probe_unit_test(hardening_test hardening_test.cpp)
target_link_libraries(hardening_test PRIVATE probe::preview)
target_include_directories(hardening_test PRIVATE "${PROJECT_SOURCE_DIR}/apps/probe" "${PROJECT_SOURCE_DIR}/apps")
# The execution layer (a private header of the library's).
probe_unit_test(parallel_test parallel_test.cpp)
target_include_directories(parallel_test PRIVATE "${PROJECT_SOURCE_DIR}/libprobe/src")
# The one direction map per layout, its float and double instances, the AVX2 tap and the one
# bilinear fetch (private headers of the library's).
probe_unit_test(layout_maps_test layout_maps_test.cpp)
target_include_directories(layout_maps_test PRIVATE "${PROJECT_SOURCE_DIR}/libprobe/src")
target_link_libraries(layout_maps_test PRIVATE OpenEXR::OpenEXR Imath::Imath)
# The modules' one-way order (docs/ARCHITECTURE.md): no include from a module of libprobe to one
# above it (scripts/check-includes.sh names each).
add_test(NAME module_order COMMAND bash "${PROJECT_SOURCE_DIR}/scripts/check-includes.sh")
set_tests_properties(module_order PROPERTIES LABELS unit TIMEOUT 60)
