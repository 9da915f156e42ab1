configure_file(include/probe/version.h.in "${PROJECT_BINARY_DIR}/generated/probe/version.h" @ONLY)

add_library(probe
  src/core/attributes.cpp
  src/core/atomic_file.cpp
  src/core/error.cpp
  src/core/exposure.cpp
  src/core/exr_input.cpp
  src/core/exr_output.cpp
  src/core/file_prechecks.cpp
  src/core/halves.cpp
  src/core/image.cpp
  src/core/image_io.cpp
  src/core/oiio_loader.cpp
  src/core/parallel.cpp
  src/core/response_curve.cpp
  src/core/process_threads.cpp
  src/core/png_input.cpp
  src/core/stats.cpp
  src/core/transfer.cpp
  src/ball/ball_attribute.cpp
  src/ball/ball_camera.cpp
  src/ball/ball_seeds.cpp
  src/ball/find_ball.cpp
  src/assemble/align.cpp
  src/assemble/align_shifts.cpp
  src/assemble/ball_bracket.cpp
  src/assemble/assemble.cpp
  src/assemble/bracket.cpp
  src/assemble/debevec.cpp
  src/assemble/deghost.cpp
  src/assemble/ecc.cpp
  src/assemble/exposure_check.cpp
  src/assemble/merge.cpp
  src/assemble/noise_model.cpp
  src/assemble/response.cpp
  src/assemble/robertson.cpp
  src/assemble/sampling.cpp
  src/assemble/warp.cpp
  src/layout/layout.cpp
  src/layout/detect.cpp
  src/layout/directions.cpp
  src/layout/cubemap.cpp
  src/layout/convert.cpp
  src/layout/source_prep.cpp
  src/layout/ktx2.cpp
  src/layout/cube_faces.cpp
  src/layout/probe_file.cpp
  src/layout/inspect.cpp
  src/layout/views.cpp
  src/simulate/simulate.cpp
  src/simulate/simulate_ball.cpp
  src/simulate/simulate_motion.cpp
  src/simulate/simulate_shake.cpp
  src/lighting/prefilter.cpp
  src/lighting/sh.cpp
  src/lighting/dfg.cpp
  src/display/tonemap.cpp
  src/display/materials.cpp
  src/display/bloom.cpp
  src/display/lens.cpp
  src/display/depth_of_field.cpp
  src/display/eye_adaptation.cpp
  src/display/metering.cpp
)
add_library(probe::probe ALIAS probe)
set_target_properties(probe PROPERTIES OUTPUT_NAME probe EXPORT_NAME probe)

target_include_directories(probe
  PUBLIC
    $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
    $<BUILD_INTERFACE:${PROJECT_BINARY_DIR}/generated>
    $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>
  PRIVATE src)
target_compile_features(probe PUBLIC cxx_std_20)
# Public headers use only the standard library and GLM (the display twins mirror GLSL); the
# image libraries stay behind the API.
target_link_libraries(probe
  PRIVATE
    OpenEXR::OpenEXR Imath::Imath PNG::PNG Ceres::ceres PkgConfig::OCIO
    opencv_core opencv_imgproc opencv_photo opencv_video ${CMAKE_DL_LIBS}
    $<BUILD_INTERFACE:probe::build_flags>
  PUBLIC Threads::Threads glm::glm)

# OpenImageIO lives in a module of its own, opened the first time a file needs it
# (src/core/oiio_module.h): linking it costs every process 0.26 s of start-up. It is built
# beside the programs in bin/, where the loader looks first; tests and other programs find it
# through the path compiled in here.
if(PROBE_SANITIZE)
  # Under the sanitizers the module is linked in as well (it loads at start-up, and the loader's
  # dlopen finds it open): LeakSanitizer's tracer in GCC 12's libsanitizer crashes ("Tracer
  # caught signal 11") walking the thread-local storage of libraries loaded by dlopen.
  add_library(probe_oiio SHARED src/oiio/module.cpp)
  target_link_libraries(probe PRIVATE probe_oiio)
else()
  add_library(probe_oiio MODULE src/oiio/module.cpp)
endif()
target_include_directories(probe_oiio PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_compile_features(probe_oiio PRIVATE cxx_std_20)
set_target_properties(probe_oiio PROPERTIES
  LIBRARY_OUTPUT_DIRECTORY "${PROJECT_BINARY_DIR}/bin"
  CXX_VISIBILITY_PRESET hidden VISIBILITY_INLINES_HIDDEN ON)
target_link_libraries(probe_oiio PRIVATE OpenImageIO::OpenImageIO probe::build_flags)
add_dependencies(probe probe_oiio)
# Installed: in LIBDIR/probe, found from the installed programs by its path relative to BINDIR
# (so a relocated prefix works), else at the configured prefix.
include(GNUInstallDirs)
set(PROBE_OIIO_MODULE_DIR "${CMAKE_INSTALL_LIBDIR}/probe" PARENT_SCOPE)
file(RELATIVE_PATH probe_oiio_relative "${CMAKE_INSTALL_FULL_BINDIR}" "${CMAKE_INSTALL_FULL_LIBDIR}/probe")
target_compile_definitions(probe PRIVATE
  PROBE_OIIO_MODULE_NAME="$<TARGET_FILE_NAME:probe_oiio>"
  PROBE_OIIO_MODULE_BUILD_PATH="$<TARGET_FILE:probe_oiio>"
  PROBE_OIIO_MODULE_FROM_BINDIR="${probe_oiio_relative}"
  PROBE_OIIO_MODULE_INSTALL_DIR="${CMAKE_INSTALL_FULL_LIBDIR}/probe")

# The ECC pass's sums are loops of their own that the compiler may vectorise (`omp simd`
# reductions: reassociation allowed in those loops only; no OpenMP runtime).
set_source_files_properties(src/assemble/ecc.cpp PROPERTIES COMPILE_OPTIONS -fopenmp-simd)
