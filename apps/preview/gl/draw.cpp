#include "preview/gl/draw.h"

namespace probe::preview::gl {

void FullscreenTriangle::draw() const {
  glBindVertexArray(vao_.get());
  glDrawArrays(GL_TRIANGLES, 0, 3);
}

Draw& Draw::texture(const std::string& sampler, GLuint texture, GLenum target) {
  const GLint location = program_.location(sampler);  // throws for an undeclared name first
  glActiveTexture(static_cast<GLenum>(GL_TEXTURE0 + unit_));
  glBindTexture(target, texture);
  glActiveTexture(GL_TEXTURE0);
  glUniform1i(location, unit_);
  ++unit_;
  return *this;
}

}  // namespace probe::preview::gl
