// OpenColorIO's display/view transform run on the GPU: OCIO generates the GLSL function
// (OCIODisplay) and any LUT textures; this uploads them and binds them for the display pass.
#pragma once

#include <memory>
#include <string>
#include <vector>

#include "preview/gl/objects.h"
#include "preview/gl/program.h"

namespace probe::preview {

struct OcioView;

class OcioDisplay {
 public:
  // Reads the config, builds the processor scene_linear -> display/view and its GPU shader;
  // throws probe::Error naming the config file. Needs a current GL context (LUT uploads).
  explicit OcioDisplay(const OcioView& view);
  ~OcioDisplay();
  OcioDisplay(OcioDisplay&&) noexcept;
  OcioDisplay& operator=(OcioDisplay&&) noexcept;

  const std::string& shaderText() const;   // GLSL defining vec4 OCIODisplay(vec4)
  const std::string& description() const;  // "config.ocio: sRGB / Standard"
  // Binds the LUT textures from texture unit `firstUnit` on and sets OCIO's uniforms on the
  // program in use.
  void bind(const gl::Program& program, int firstUnit) const;

 private:
  struct State;
  std::unique_ptr<State> s_;
};

}  // namespace probe::preview
