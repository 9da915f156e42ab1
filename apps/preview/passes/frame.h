// What every pass of one frame reads: the settings, the size, where a split screen divides, which
// effects are on, and whether passes are timed. Renderer::render makes it once per frame.
#pragma once

#include <epoxy/gl.h>

#include <algorithm>
#include <chrono>

#include "preview/render_settings.h"

namespace probe::preview {

struct Frame {
  const RenderSettings& settings;
  int width = 0, height = 0;
  int splitX = 0;  // the HDR side is columns [0, splitX); splitX == width without a split
  // Effects that are on and have an HDR side to act on.
  bool bloom = false, streaks = false, flare = false, dof = false;
  bool profiling = false;

  bool lens() const { return streaks || flare; }
  bool brightPass() const { return bloom || lens(); }  // the scene writes bloom's bright pass
  int hdrColumns() const { return std::max(splitX, 1); }
  float aspect() const { return static_cast<float>(width) / static_cast<float>(height); }
};

// Milliseconds between laps, with glFinish() before each reading; 0 when profiling is off.
class PassClock {
 public:
  explicit PassClock(bool on) : on_(on) {
    if (on_) {
      glFinish();
      start_ = std::chrono::steady_clock::now();
    }
  }
  double lap() {
    if (!on_) return 0;
    glFinish();
    const auto now = std::chrono::steady_clock::now();
    const double ms = std::chrono::duration<double, std::milli>(now - start_).count();
    start_ = now;
    return ms;
  }

 private:
  bool on_;
  std::chrono::steady_clock::time_point start_;
};

}  // namespace probe::preview
