// Bloom's 13-tap step down (bloom_down.frag), shared by the bloom chain and the lens flare's own
// source level.
#pragma once

#include "preview/gl/draw.h"
#include "preview/gl/objects.h"
#include "preview/gl/program.h"

namespace probe::preview {

class Downsample {
 public:
  Downsample() : program_(gl::makeProgram("fullscreen.vert", "bloom_down.frag")) {}
  // From `from` into `to`; with split set, over to's first `columns` columns only, the rest
  // cleared to 0.
  void run(const gl::RenderTarget& from, const gl::RenderTarget& to, bool split, int columns) const;

 private:
  gl::Program program_;
  gl::FullscreenTriangle triangle_;
};

}  // namespace probe::preview
