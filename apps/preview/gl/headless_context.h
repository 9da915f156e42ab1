// An OpenGL 3.3+ core context with no display, on EGL: a GPU through EGL's device platform when
// there is one, otherwise Mesa's surfaceless platform (llvmpipe in CI). It renders only into
// framebuffer objects, so it needs no surface at all (EGL_KHR_surfaceless_context).
#pragma once

#include <string>

namespace probe::preview::gl {

class HeadlessContext {
 public:
  // Creates the context and makes it current on this thread; throws probe::Error saying what
  // each platform answered. PROBE_EGL_PLATFORM=device|surfaceless forces one platform.
  HeadlessContext();
  ~HeadlessContext();
  HeadlessContext(const HeadlessContext&) = delete;
  HeadlessContext& operator=(const HeadlessContext&) = delete;

  void makeCurrent();
  const std::string& platform() const noexcept { return platform_; }  // "device", "surfaceless"

 private:
  void* display_ = nullptr;
  void* context_ = nullptr;
  std::string platform_;
};

// GL_RENDERER and GL_VERSION of the current context: "llvmpipe (LLVM 15.0.6, 256 bits); 4.5 (Core
// Profile) Mesa 22.3.6".
std::string describeCurrentContext();

}  // namespace probe::preview::gl
