// Streaks and lens flare (display/lens.h): a reduced image of the bright pass at bloom's
// streakSourceLevel, the streaks' ping-pong passes per direction, the flare's ghosts and halo
// (from flareSourceLevel's size, a 13-tap step smaller when that is a level lower), all added into
// one lens image already scaled by their intensities, which the composite reads with one tap.
#pragma once

#include "preview/gl/draw.h"
#include "preview/gl/objects.h"
#include "preview/gl/program.h"
#include "preview/passes/downsample.h"
#include "preview/passes/frame.h"

namespace probe::preview {

class LensPass {
 public:
  explicit LensPass(const Downsample& down);
  void resize(int width, int height);

  struct Times {
    double streaks = 0, flare = 0;  // the shared source image counts to the streaks when on
  };
  // The streaks and the flare that `frame` has on; at least one must be.
  void run(const Frame& frame, const gl::RenderTarget& bright, Times& times);

  GLuint result() const { return image_.color.get(); }

 private:
  void streaks(const Frame& frame);
  void flare(const Frame& frame);

  const Downsample& down_;
  gl::Program source_, streak_, flare_;
  gl::RenderTarget sourceImage_, ping_, pong_, image_, flareSource_;
  int levelCount_ = 0;  // bloom's, for the levels the images sit at
  gl::FullscreenTriangle triangle_;
};

}  // namespace probe::preview
