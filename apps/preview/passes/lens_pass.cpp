#include "preview/passes/lens_pass.h"

#include <algorithm>
#include <cmath>

#include "probe/display/bloom.h"
#include "probe/display/lens.h"

namespace probe::preview {

LensPass::LensPass(const Downsample& down)
    : down_(down),
      source_(gl::makeProgram("fullscreen.vert", "lens_down.frag")),
      streak_(gl::makeProgram("fullscreen.vert", "streak.frag")),
      flare_(gl::makeProgram("fullscreen.vert", "flare.frag")) {}

void LensPass::resize(int w, int h) {
  const auto sizes = display::bloomLevelSizes(w, h);
  levelCount_ = static_cast<int>(sizes.size());
  const auto& lens = sizes[static_cast<std::size_t>(display::streakSourceLevel(levelCount_))];
  for (gl::RenderTarget* t : {&sourceImage_, &ping_, &pong_, &image_})
    t->ensure(lens[0], lens[1], GL_RGBA16F, false, GL_LINEAR);
  const auto& flareSize = sizes[static_cast<std::size_t>(display::flareSourceLevel(levelCount_))];
  flareSource_.ensure(flareSize[0], flareSize[1], GL_RGBA16F, false, GL_LINEAR);
}

void LensPass::run(const Frame& f, const gl::RenderTarget& bright, Times& times) {
  PassClock clock(f.profiling);
  glBindFramebuffer(GL_FRAMEBUFFER, sourceImage_.framebuffer.get());
  glViewport(0, 0, sourceImage_.width, sourceImage_.height);
  gl::Draw(source_)
      .texture("source", bright.color.get())
      .set("sourceTexel",
           glm::vec2(1.0f / static_cast<float>(f.width), 1.0f / static_cast<float>(f.height)))
      .set("scale",
           glm::vec2(static_cast<float>(f.width) / static_cast<float>(sourceImage_.width),
                     static_cast<float>(f.height) / static_cast<float>(sourceImage_.height)))
      .fullscreen(triangle_);
  glBindFramebuffer(GL_FRAMEBUFFER, image_.framebuffer.get());
  glClearColor(0, 0, 0, 0);
  glClear(GL_COLOR_BUFFER_BIT);
  const double sourceMs = clock.lap();
  if (f.streaks) streaks(f);
  times.streaks = clock.lap() + (f.streaks ? sourceMs : 0.0);
  if (f.flare) flare(f);
  times.flare = clock.lap() + (f.streaks ? 0.0 : sourceMs);
}

void LensPass::streaks(const Frame& f) {
  // Per direction kStreakPasses passes, ping-ponging; the last one adds into the lens image.
  const display::StreakParams& p = f.settings.streaks;
  glViewport(0, 0, image_.width, image_.height);
  const glm::vec2 texel(1.0f / static_cast<float>(sourceImage_.width),
                        1.0f / static_cast<float>(sourceImage_.height));
  const int count = std::max(1, p.count);
  for (int k = 0; k < count; ++k) {
    const gl::RenderTarget* from = &sourceImage_;
    for (int n = 0; n < display::kStreakPasses; ++n) {
      const bool last = n == display::kStreakPasses - 1;
      const gl::RenderTarget& to = last ? image_ : (n % 2 == 0 ? ping_ : pong_);
      glBindFramebuffer(GL_FRAMEBUFFER, to.framebuffer.get());
      const float step = std::pow(static_cast<float>(display::kStreakTaps), static_cast<float>(n));
      const auto w4 = display::streakWeights(p.attenuation, n);
      if (last) {
        glEnable(GL_BLEND);
        glBlendFunc(GL_ONE, GL_ONE);
      }
      gl::Draw(streak_)
          .texture("source", from->color.get())
          .set("sourceTexel", texel)
          .set("direction", display::streakDirection(p, k))
          .set("step", step)
          .set("weights", glm::vec4(w4[0], w4[1], w4[2], w4[3]))
          .set("weight", last ? p.intensity / static_cast<float>(count) : 1.0f)
          .fullscreen(triangle_);
      if (last) glDisable(GL_BLEND);
      from = &to;
    }
  }
}

void LensPass::flare(const Frame& f) {
  const bool own = display::flareSourceLevel(levelCount_) > display::streakSourceLevel(levelCount_);
  if (own) down_.run(sourceImage_, flareSource_, false, 0);  // bloom's 13-tap step
  const gl::RenderTarget& source = own ? flareSource_ : sourceImage_;
  const display::FlareParams& p = f.settings.flare;
  glBindFramebuffer(GL_FRAMEBUFFER, image_.framebuffer.get());
  glViewport(0, 0, image_.width, image_.height);
  glEnable(GL_BLEND);
  glBlendFunc(GL_ONE, GL_ONE);
  gl::Draw(flare_)
      .texture("source", source.color.get())
      .set("weight", p.intensity)
      .set("sourceTexel", glm::vec2(1.0f / static_cast<float>(source.width),
                                    1.0f / static_cast<float>(source.height)))
      .set("ghosts", std::clamp(p.ghosts, 0, 16))
      .set("dispersal", p.dispersal)
      .set("haloWidth", p.haloWidth)
      .set("chromatic", p.chromatic)
      .set("aspect", f.aspect())
      .fullscreen(triangle_);
  glDisable(GL_BLEND);
}

}  // namespace probe::preview
