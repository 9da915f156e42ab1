// Bloom (display/bloom.h): the bright pass that the scene wrote, down a chain of half-size levels
// (13 taps each), then back up, each level adding the tent-filtered level below it. The result is
// level 1, which the composite reads.
#pragma once

#include <vector>

#include "preview/gl/draw.h"
#include "preview/gl/objects.h"
#include "preview/gl/program.h"
#include "preview/passes/downsample.h"
#include "preview/passes/frame.h"

namespace probe::preview {

class BloomPass {
 public:
  explicit BloomPass(const Downsample& down);
  void resize(int width, int height);  // levels 1..N of display::bloomLevelSizes
  void run(const Frame& frame, const gl::RenderTarget& bright);

  int levelCount() const { return static_cast<int>(levels_.size()); }
  GLuint result() const { return levels_.empty() ? 0 : levels_[0].color.get(); }

 private:
  const Downsample& down_;
  gl::Program up_;
  std::vector<gl::RenderTarget> levels_;
  gl::FullscreenTriangle triangle_;
};

}  // namespace probe::preview
