# The previewer's renderer as a library target, independent of any window: GL object owners,
# contexts (EGL headless, GLFW), the passes over an RGBA16F framebuffer, meshes, OCIO on the GPU.
# `probe render` and `probe preview` (apps/probe) both use it; so do the GL tests.

# GLSL files embedded at build time (cmake/EmbedShaders.cmake).
file(GLOB_RECURSE probe_shader_files RELATIVE "${PROJECT_SOURCE_DIR}/shaders"
  CONFIGURE_DEPENDS
  "${PROJECT_SOURCE_DIR}/shaders/*.vert" "${PROJECT_SOURCE_DIR}/shaders/*.frag"
  "${PROJECT_SOURCE_DIR}/shaders/*.glsl")
list(SORT probe_shader_files)
set(probe_shader_paths "")
foreach(rel IN LISTS probe_shader_files)
  list(APPEND probe_shader_paths "${PROJECT_SOURCE_DIR}/shaders/${rel}")
endforeach()
set(probe_embedded "${PROJECT_BINARY_DIR}/generated/preview/embedded_shaders.cpp")
add_custom_command(OUTPUT "${probe_embedded}"
  COMMAND "${CMAKE_COMMAND}" -DSHADER_DIR=${PROJECT_SOURCE_DIR}/shaders
          "-DFILES=${probe_shader_files}" -DOUTPUT=${probe_embedded}
          -P "${PROJECT_SOURCE_DIR}/cmake/EmbedShaders.cmake"
  DEPENDS ${probe_shader_paths} "${PROJECT_SOURCE_DIR}/cmake/EmbedShaders.cmake"
  COMMENT "Embedding GLSL from shaders/"
  VERBATIM)

add_library(probe_preview STATIC
  camera.cpp
  environment.cpp
  mesh.cpp
  ocio_display.cpp
  renderer.cpp
  passes/bloom_pass.cpp
  passes/composite_pass.cpp
  passes/dof_pass.cpp
  passes/downsample.cpp
  passes/exposure_pass.cpp
  passes/gpu_scene.cpp
  passes/lens_pass.cpp
  passes/scene_pass.cpp
  gl/draw.cpp
  gl/headless_context.cpp
  gl/objects.cpp
  gl/program.cpp
  gl/uniform_declarations.cpp
  "${probe_embedded}"
)
add_library(probe::preview ALIAS probe_preview)
target_include_directories(probe_preview PUBLIC "${PROJECT_SOURCE_DIR}/apps")
target_link_libraries(probe_preview
  PUBLIC probe::probe glm::glm PkgConfig::EPOXY Threads::Threads
  PRIVATE assimp::assimp PkgConfig::OCIO probe::build_flags)

# The viewer: the window (GLFW, Dear ImGui: Debian's static libimgui with its GLFW and OpenGL 3
# backends), the overlay, the controls, the assets and their loader, the script player, the
# screenshots. Separate so that the renderer above links no windowing library.
add_library(probe_viewer STATIC assets.cpp controls.cpp loader.cpp overlay.cpp screenshot.cpp
  script.cpp script_player.cpp viewer.cpp window.cpp)
add_library(probe::viewer ALIAS probe_viewer)
target_link_libraries(probe_viewer
  PUBLIC probe::preview
  PRIVATE glfw PkgConfig::IMGUI ${CMAKE_DL_LIBS} probe::build_flags)
