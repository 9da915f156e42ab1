// Depth of field (display/depth_of_field.h) at half resolution: the scene prepared with each
// pixel's signed circle of confusion from its depth, then blurred into far and near fields,
// premultiplied, which the composite blends over the sharp scene.
#pragma once

#include "preview/gl/draw.h"
#include "preview/gl/objects.h"
#include "preview/gl/program.h"
#include "preview/passes/frame.h"

namespace probe::preview {

class DofPass {
 public:
  DofPass();
  // Allocates at half of the frame's size on its first run after a resize: nothing while off.
  void run(const Frame& frame, const gl::RenderTarget& scene);
  GLuint result() const { return blurred_.color.get(); }

 private:
  gl::Program prepare_, blur_;
  gl::RenderTarget prepared_, blurred_;
  gl::FullscreenTriangle triangle_;
};

}  // namespace probe::preview
