// Move-only owners of OpenGL objects: each destructor deletes its object, so a GL name is never
// leaked or deleted twice (LearnOpenGL's raw `unsigned int ID` is the counter-example). They must
// be created and destroyed with the owning context current, on the thread that renders.
#pragma once

#include <epoxy/gl.h>

#include <utility>

namespace probe::preview::gl {

// One GL name with the function that deletes it.
template <void (*Delete)(GLuint)>
class Object {
 public:
  Object() = default;
  explicit Object(GLuint name) : name_(name) {}
  ~Object() { reset(); }
  Object(const Object&) = delete;
  Object& operator=(const Object&) = delete;
  Object(Object&& other) noexcept : name_(std::exchange(other.name_, 0)) {}
  Object& operator=(Object&& other) noexcept {
    if (this != &other) {
      reset();
      name_ = std::exchange(other.name_, 0);
    }
    return *this;
  }

  GLuint get() const noexcept { return name_; }
  explicit operator bool() const noexcept { return name_ != 0; }
  void reset() noexcept {
    if (name_ != 0) Delete(name_);
    name_ = 0;
  }

 private:
  GLuint name_ = 0;
};

namespace detail {
inline void deleteTexture(GLuint n) { glDeleteTextures(1, &n); }
inline void deleteBuffer(GLuint n) { glDeleteBuffers(1, &n); }
inline void deleteFramebuffer(GLuint n) { glDeleteFramebuffers(1, &n); }
inline void deleteRenderbuffer(GLuint n) { glDeleteRenderbuffers(1, &n); }
inline void deleteVertexArray(GLuint n) { glDeleteVertexArrays(1, &n); }
inline void deleteQuery(GLuint n) { glDeleteQueries(1, &n); }
inline void deleteShader(GLuint n) { glDeleteShader(n); }
inline void deleteProgram(GLuint n) { glDeleteProgram(n); }
}  // namespace detail

using Texture = Object<detail::deleteTexture>;
using Buffer = Object<detail::deleteBuffer>;
using Framebuffer = Object<detail::deleteFramebuffer>;
using Renderbuffer = Object<detail::deleteRenderbuffer>;
using VertexArray = Object<detail::deleteVertexArray>;
using Query = Object<detail::deleteQuery>;
using ShaderObject = Object<detail::deleteShader>;
using ProgramObject = Object<detail::deleteProgram>;

inline Texture makeTexture() {
  GLuint n = 0;
  glGenTextures(1, &n);
  return Texture(n);
}
inline Buffer makeBuffer() {
  GLuint n = 0;
  glGenBuffers(1, &n);
  return Buffer(n);
}
inline Framebuffer makeFramebuffer() {
  GLuint n = 0;
  glGenFramebuffers(1, &n);
  return Framebuffer(n);
}
inline Renderbuffer makeRenderbuffer() {
  GLuint n = 0;
  glGenRenderbuffers(1, &n);
  return Renderbuffer(n);
}
inline VertexArray makeVertexArray() {
  GLuint n = 0;
  glGenVertexArrays(1, &n);
  return VertexArray(n);
}

// A 2D colour target with its framebuffer (and optionally a depth buffer): one render pass's
// output that a later pass samples.
struct RenderTarget {
  Texture color;
  Texture depth;  // GL_DEPTH_COMPONENT24, sampled by depth of field (GL_NEAREST)
  Framebuffer framebuffer;
  int width = 0, height = 0;
  GLenum internalFormat = 0;

  // (Re)allocates when the size or format changed; returns whether it did.
  bool ensure(int width, int height, GLenum internalFormat, bool withDepth,
              GLenum filter = GL_LINEAR);
};

// Throws probe::Error naming `what` when the GL error flag is set (after draining it).
void checkError(const char* what);

}  // namespace probe::preview::gl
