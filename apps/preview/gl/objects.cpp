#include "preview/gl/objects.h"

#include <string>

#include "probe/core/error.h"

namespace probe::preview::gl {

bool RenderTarget::ensure(int w, int h, GLenum format, bool withDepth, GLenum filter) {
  if (color && w == width && h == height && format == internalFormat && bool(depth) == withDepth)
    return false;
  color = makeTexture();
  glBindTexture(GL_TEXTURE_2D, color.get());
  const bool floating = format == GL_RGBA16F || format == GL_RGBA32F || format == GL_R16F ||
                        format == GL_R32F || format == GL_RG16F;
  const GLenum base = (format == GL_R16F || format == GL_R32F) ? GL_RED
                      : format == GL_RG16F                     ? GL_RG
                                                               : GL_RGBA;
  glTexImage2D(GL_TEXTURE_2D, 0, static_cast<GLint>(format), w, h, 0, base,
               floating ? GL_FLOAT : GL_UNSIGNED_BYTE, nullptr);
  glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MIN_FILTER, static_cast<GLint>(filter));
  glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MAG_FILTER,
                  filter == GL_NEAREST ? GL_NEAREST : GL_LINEAR);
  glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_WRAP_S, GL_CLAMP_TO_EDGE);
  glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_WRAP_T, GL_CLAMP_TO_EDGE);
  framebuffer = makeFramebuffer();
  glBindFramebuffer(GL_FRAMEBUFFER, framebuffer.get());
  glFramebufferTexture2D(GL_FRAMEBUFFER, GL_COLOR_ATTACHMENT0, GL_TEXTURE_2D, color.get(), 0);
  depth.reset();
  if (withDepth) {
    depth = makeTexture();
    glBindTexture(GL_TEXTURE_2D, depth.get());
    glTexImage2D(GL_TEXTURE_2D, 0, GL_DEPTH_COMPONENT24, w, h, 0, GL_DEPTH_COMPONENT,
                 GL_UNSIGNED_INT, nullptr);
    glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MIN_FILTER, GL_NEAREST);
    glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MAG_FILTER, GL_NEAREST);
    glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_WRAP_S, GL_CLAMP_TO_EDGE);
    glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_WRAP_T, GL_CLAMP_TO_EDGE);
    glFramebufferTexture2D(GL_FRAMEBUFFER, GL_DEPTH_ATTACHMENT, GL_TEXTURE_2D, depth.get(), 0);
  }
  const GLenum status = glCheckFramebufferStatus(GL_FRAMEBUFFER);
  glBindFramebuffer(GL_FRAMEBUFFER, 0);
  if (status != GL_FRAMEBUFFER_COMPLETE)
    throw Error("OpenGL: a " + std::to_string(w) + " x " + std::to_string(h) +
                " render target is incomplete (status 0x" +
                [&] {
                  char buf[16];
                  std::snprintf(buf, sizeof buf, "%x", status);
                  return std::string(buf);
                }() +
                ")");
  width = w;
  height = h;
  internalFormat = format;
  return true;
}

void checkError(const char* what) {
  GLenum first = GL_NO_ERROR;
  for (GLenum e = glGetError(); e != GL_NO_ERROR; e = glGetError())
    if (first == GL_NO_ERROR) first = e;
  if (first != GL_NO_ERROR) {
    char buf[16];
    std::snprintf(buf, sizeof buf, "0x%04x", first);
    throw Error(std::string("OpenGL error ") + buf + " in " + what);
  }
}

}  // namespace probe::preview::gl
