#include "preview/passes/downsample.h"

namespace probe::preview {

void Downsample::run(const gl::RenderTarget& from, const gl::RenderTarget& to, bool split,
                     int columns) const {
  glBindFramebuffer(GL_FRAMEBUFFER, to.framebuffer.get());
  glViewport(0, 0, to.width, to.height);
  if (split) {
    glClearColor(0, 0, 0, 0);
    glClear(GL_COLOR_BUFFER_BIT);
    glScissor(0, 0, columns, to.height);
    glEnable(GL_SCISSOR_TEST);
  }
  gl::Draw(program_)
      .texture("source", from.color.get())
      .set("sourceTexel",
           glm::vec2(1.0f / static_cast<float>(from.width), 1.0f / static_cast<float>(from.height)))
      .fullscreen(triangle_);
  glDisable(GL_SCISSOR_TEST);
}

}  // namespace probe::preview
