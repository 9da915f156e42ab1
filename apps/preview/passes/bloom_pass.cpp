#include "preview/passes/bloom_pass.h"

#include "probe/display/bloom.h"

namespace probe::preview {

BloomPass::BloomPass(const Downsample& down)
    : down_(down), up_(gl::makeProgram("fullscreen.vert", "bloom_up.frag")) {}

void BloomPass::resize(int w, int h) {
  const auto sizes = display::bloomLevelSizes(w, h);
  levels_.resize(sizes.size());
  for (std::size_t i = 0; i < sizes.size(); ++i)
    levels_[i].ensure(sizes[i][0], sizes[i][1], GL_RGBA16F, false, GL_LINEAR);
}

void BloomPass::run(const Frame& f, const gl::RenderTarget& bright) {
  // Under a split screen each level is drawn over the columns that reach the HDR side only, the
  // rest cleared to the 0 the chain would compute there (display::bloomSplitColumns).
  const bool split = f.hdrColumns() < f.width;
  auto columns = [&](const gl::RenderTarget& level) {
    return display::bloomSplitColumns(f.width, f.hdrColumns(), level.width);
  };
  const gl::RenderTarget* source = &bright;
  for (gl::RenderTarget& level : levels_) {
    down_.run(*source, level, split, columns(level));
    source = &level;
  }
  // Up the chain: each level adds the tent-filtered level below it (U_i = L_i + tent(U_i+1)).
  glEnable(GL_BLEND);
  glBlendFunc(GL_ONE, GL_ONE);
  for (int i = static_cast<int>(levels_.size()) - 2; i >= 0; --i) {
    gl::RenderTarget& fine = levels_[static_cast<std::size_t>(i)];
    glBindFramebuffer(GL_FRAMEBUFFER, fine.framebuffer.get());
    glViewport(0, 0, fine.width, fine.height);
    if (split) {
      glScissor(0, 0, columns(fine), fine.height);
      glEnable(GL_SCISSOR_TEST);
    }
    gl::Draw(up_)
        .texture("coarse", levels_[static_cast<std::size_t>(i) + 1].color.get())
        .set("radius", glm::vec2(1.0f / static_cast<float>(fine.width),
                                 1.0f / static_cast<float>(fine.height)))
        .fullscreen(triangle_);
    glDisable(GL_SCISSOR_TEST);
  }
  glDisable(GL_BLEND);
}

}  // namespace probe::preview
