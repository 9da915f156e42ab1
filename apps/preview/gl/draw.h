// One draw call's bindings: the program in use, its samplers bound by name to texture units in the
// order given, its uniforms set by name (a name that no source of the program declares throws:
// Program::location), then, for a full-screen pass, one triangle over the viewport
// (fullscreen.vert makes its corners from gl_VertexID, so no vertex buffer is bound).
//
//   gl::Draw(program).texture("scene", target.color.get()).set("gain", 2.0f).fullscreen(triangle);
#pragma once

#include <epoxy/gl.h>

#include <string>

#include "preview/gl/objects.h"
#include "preview/gl/program.h"

namespace probe::preview::gl {

// The empty vertex array a core-profile context needs bound for the full-screen triangle.
class FullscreenTriangle {
 public:
  FullscreenTriangle() : vao_(makeVertexArray()) {}
  void draw() const;

 private:
  VertexArray vao_;
};

class Draw {
 public:
  explicit Draw(const Program& program) : program_(program) { program.use(); }

  // Binds `texture` to the next free unit and points the sampler uniform at it; leaves unit 0
  // active.
  Draw& texture(const std::string& sampler, GLuint texture, GLenum target = GL_TEXTURE_2D);
  template <class T>
  Draw& set(const std::string& uniform, const T& value) {
    program_.set(uniform, value);
    return *this;
  }
  Draw& set(const std::string& uniform, const glm::vec3* values, int count) {
    program_.set(uniform, values, count);
    return *this;
  }

  // The first unit that texture() has not used (for bindings made elsewhere, e.g. OCIO's LUTs).
  int nextUnit() const noexcept { return unit_; }
  const Program& program() const noexcept { return program_; }

  void fullscreen(const FullscreenTriangle& triangle) const { triangle.draw(); }

 private:
  const Program& program_;
  int unit_ = 0;
};

}  // namespace probe::preview::gl
