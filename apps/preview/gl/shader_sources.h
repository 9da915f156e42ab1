// The GLSL files of shaders/, embedded into the binary at build time (cmake/EmbedShaders.cmake).
#pragma once

#include <cstddef>

namespace probe::preview {

struct EmbeddedShader {
  const char* path;  // relative to shaders/, e.g. "lib/tonemap.glsl"
  const char* text;
};

extern const EmbeddedShader kEmbeddedShaders[];
extern const std::size_t kEmbeddedShaderCount;

}  // namespace probe::preview
