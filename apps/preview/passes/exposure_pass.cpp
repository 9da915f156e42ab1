#include "preview/passes/exposure_pass.h"

#include <algorithm>

namespace probe::preview {

namespace {

// The grid: a power of two, so that its mip chain ends in an exact mean.
constexpr int kGridWidth = 256, kGridHeight = 128;

}  // namespace

ExposurePass::ExposurePass()
    : luminance_(gl::makeProgram("fullscreen.vert", "luminance.frag")),
      adapt_(gl::makeProgram("fullscreen.vert", "adapt.frag")) {
  grid_ = gl::makeTexture();
  glBindTexture(GL_TEXTURE_2D, grid_.get());
  int levels = 0;
  for (int lw = kGridWidth, lh = kGridHeight;; lw = std::max(1, lw / 2), lh = std::max(1, lh / 2)) {
    glTexImage2D(GL_TEXTURE_2D, levels, GL_R32F, lw, lh, 0, GL_RED, GL_FLOAT, nullptr);
    if (lw == 1 && lh == 1) break;
    ++levels;
  }
  topLevel_ = levels;
  glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MIN_FILTER, GL_LINEAR_MIPMAP_NEAREST);
  glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MAG_FILTER, GL_LINEAR);
  glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MAX_LEVEL, levels);
  gridFramebuffer_ = gl::makeFramebuffer();
  glBindFramebuffer(GL_FRAMEBUFFER, gridFramebuffer_.get());
  glFramebufferTexture2D(GL_FRAMEBUFFER, GL_COLOR_ATTACHMENT0, GL_TEXTURE_2D, grid_.get(), 0);
  glBindFramebuffer(GL_FRAMEBUFFER, 0);
  for (gl::RenderTarget& a : adapted_) a.ensure(1, 1, GL_R32F, false, GL_NEAREST);
}

void ExposurePass::run(const Frame& f, const gl::RenderTarget& scene, double dt) {
  const display::EyeAdaptationParams& p = f.settings.adaptation;
  glBindFramebuffer(GL_FRAMEBUFFER, gridFramebuffer_.get());
  glViewport(0, 0, kGridWidth, kGridHeight);
  // The grid spans the HDR part of the screen only.
  const float fraction = static_cast<float>(f.hdrColumns()) / static_cast<float>(f.width);
  gl::Draw(luminance_)
      .texture("scene", scene.color.get())
      .set("cell", glm::vec2(fraction / kGridWidth, 1.0f / kGridHeight))
      .set("uvScale", glm::vec2(fraction, 1.0f))
      .fullscreen(triangle_);
  glBindTexture(GL_TEXTURE_2D, grid_.get());
  glGenerateMipmap(GL_TEXTURE_2D);

  const int next = 1 - current_;
  glBindFramebuffer(GL_FRAMEBUFFER, adapted_[next].framebuffer.get());
  glViewport(0, 0, 1, 1);
  gl::Draw(adapt_)
      .texture("logLuminance", grid_.get())
      .texture("previous", adapted_[current_].color.get())
      .set("topLevel", static_cast<float>(topLevel_))
      .set("dt", (dt < 0 || !valid_) ? -1.0f : static_cast<float>(dt))
      .set("tau", p.tauSeconds)
      .set("key", p.key)
      .set("minStops", p.minStops)
      .set("maxStops", p.maxStops)
      .fullscreen(triangle_);
  current_ = next;
  valid_ = true;
}

float ExposurePass::readStops() const {
  float value = 0;
  glBindFramebuffer(GL_READ_FRAMEBUFFER, adapted_[current_].framebuffer.get());
  glReadPixels(0, 0, 1, 1, GL_RED, GL_FLOAT, &value);
  glBindFramebuffer(GL_READ_FRAMEBUFFER, 0);
  return value;
}

}  // namespace probe::preview
