// The display pass: exposure x (scene + bloom + lens image), depth of field blended over it, then
// a tone map and the display encoding (or OpenColorIO's display/view transform, or nothing for
// linear output), into the caller's framebuffer. Each side of a split screen is its own program
// variant under a scissor: a software rasteriser runs both sides of a branch, so one program would
// pay the HDR side's taps on the LDR side and back.
#pragma once

#include <map>
#include <optional>
#include <string>

#include "preview/gl/draw.h"
#include "preview/gl/objects.h"
#include "preview/gl/program.h"
#include "preview/ocio_display.h"
#include "preview/passes/frame.h"

namespace probe::preview {

class CompositePass {
 public:
  CompositePass();  // compiles the default variant

  // Builds the OCIO variant (throws probe::Error naming the config when it cannot).
  void setOcioView(const OcioView& view);
  std::string ocioDescription() const;  // empty when none

  struct Inputs {
    GLuint sceneHdr = 0, sceneLdr = 0;  // sceneLdr: the split screen's LDR side
    GLuint bloom = 0;                   // bloom's level 1
    int bloomLevels = 0;
    GLuint adaptedExposure = 0, lensImage = 0, dofBlurred = 0;
    float ldrExposureStops = 0;  // undone on the LDR side
  };
  // Returns the manual exposure in stops it applied.
  float run(const Frame& frame, const Inputs& in, GLuint framebuffer, OutputKind output);

 private:
  struct Variant {
    display::ToneMap toneMap;
    bool bloom, linear, ocio, lens, dof, ldrSide;
  };
  const gl::Program& program(Variant v);

  std::map<std::string, gl::Program> variants_;
  std::string ocioShader_;
  std::optional<OcioDisplay> ocio_;
  gl::FullscreenTriangle triangle_;
};

}  // namespace probe::preview
