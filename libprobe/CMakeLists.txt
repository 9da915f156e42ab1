configure_file(include/probe/version.h.in "${PROJECT_BINARY_DIR}/generated/probe/version.h" @ONLY)

add_library(probe
  src/core/attributes.cpp
  src/core/atomic_file.cpp
  src/core/error.cpp
  src/core/exposure.cpp
  src/core/file_prechecks.cpp
  src/core/halves.cpp
  src/core/image.cpp
  src/core/image_io.cpp
  src/core/parallel.cpp
  src/core/stats.cpp
  src/core/transfer.cpp
  src/assemble/align.cpp
  src/assemble/ball_bracket.cpp
  src/assemble/assemble.cpp
  src/assemble/bracket.cpp
  src/assemble/debevec.cpp
  src/assemble/deghost.cpp
  src/assemble/exposure_check.cpp
  src/assemble/merge.cpp
  src/assemble/response.cpp
  src/assemble/robertson.cpp
  src/assemble/sampling.cpp
  src/assemble/simulate.cpp
  src/assemble/simulate_ball.cpp
  src/assemble/simulate_motion.cpp
  src/assemble/simulate_shake.cpp
  src/layout/layout.cpp
  src/layout/detect.cpp
  src/layout/ball_camera.cpp
  src/layout/find_ball.cpp
  src/layout/ball_attribute.cpp
  src/layout/directions.cpp
  src/layout/cubemap.cpp
  src/layout/convert.cpp
  src/layout/source_prep.cpp
  src/layout/ktx2.cpp
  src/layout/cube_faces.cpp
  src/layout/probe_file.cpp
  src/layout/inspect.cpp
  src/layout/views.cpp
  src/lighting/prefilter.cpp
  src/lighting/sh.cpp
  src/lighting/dfg.cpp
  src/display/tonemap.cpp
  src/display/materials.cpp
  src/display/bloom.cpp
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
    OpenImageIO::OpenImageIO OpenEXR::OpenEXR Imath::Imath Ceres::ceres PkgConfig::OCIO
    opencv_core opencv_imgproc opencv_photo opencv_video
    $<BUILD_INTERFACE:probe::build_flags>
  PUBLIC Threads::Threads glm::glm)
