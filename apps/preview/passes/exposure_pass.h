// Auto-exposure (display/eye_adaptation.h): the HDR side's log luminance on a 256 x 128 grid, its
// mip chain down to one mean, and the adapted exposure in stops, a 1 x 1 target that moves toward
// the key's exposure with time constant tau (two targets, ping-ponged between frames).
#pragma once

#include "preview/gl/draw.h"
#include "preview/gl/objects.h"
#include "preview/gl/program.h"
#include "preview/passes/frame.h"

namespace probe::preview {

class ExposurePass {
 public:
  ExposurePass();  // allocates the grid and the two 1 x 1 targets
  // `dtSeconds` < 0 resets to the current scene at once.
  void run(const Frame& frame, const gl::RenderTarget& scene, double dtSeconds);

  GLuint result() const { return adapted_[current_].color.get(); }  // R32F stops
  float readStops() const;  // reads back the result's one texel

 private:
  gl::Program luminance_, adapt_;
  gl::Texture grid_;
  gl::Framebuffer gridFramebuffer_;
  int topLevel_ = 0;
  gl::RenderTarget adapted_[2];
  int current_ = 0;
  bool valid_ = false;  // adapted_[current_] holds a value
  gl::FullscreenTriangle triangle_;
};

}  // namespace probe::preview
