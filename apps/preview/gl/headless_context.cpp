#include "preview/gl/headless_context.h"

#include <epoxy/egl.h>
#include <epoxy/gl.h>

#include <cstdlib>
#include <cstring>
#include <vector>

#include "probe/core/error.h"

namespace probe::preview::gl {

namespace {

bool hasExtension(const char* list, const char* name) {
  if (list == nullptr) return false;
  const std::size_t n = std::strlen(name);
  for (const char* p = list; (p = std::strstr(p, name)) != nullptr; p += n)
    if ((p == list || p[-1] == ' ') && (p[n] == ' ' || p[n] == '\0')) return true;
  return false;
}

std::string eglErrorName() {
  char buf[32];
  std::snprintf(buf, sizeof buf, "EGL error 0x%04x", eglGetError());
  return buf;
}

// Initialises `display` and creates a 3.3 core context on it; an empty string on success,
// otherwise what failed.
std::string tryDisplay(EGLDisplay display, EGLContext& context) {
  if (display == EGL_NO_DISPLAY) return "no display (" + eglErrorName() + ")";
  EGLint major = 0, minor = 0;
  if (!eglInitialize(display, &major, &minor))
    return "eglInitialize failed (" + eglErrorName() + ")";
  const char* extensions = eglQueryString(display, EGL_EXTENSIONS);
  if (!hasExtension(extensions, "EGL_KHR_surfaceless_context")) {
    eglTerminate(display);
    return "no EGL_KHR_surfaceless_context";
  }
  if (!eglBindAPI(EGL_OPENGL_API)) {
    eglTerminate(display);
    return "no desktop OpenGL (" + eglErrorName() + ")";
  }
  const EGLint configAttributes[] = {EGL_SURFACE_TYPE,
                                     EGL_PBUFFER_BIT,
                                     EGL_RENDERABLE_TYPE,
                                     EGL_OPENGL_BIT,
                                     EGL_RED_SIZE,
                                     8,
                                     EGL_GREEN_SIZE,
                                     8,
                                     EGL_BLUE_SIZE,
                                     8,
                                     EGL_ALPHA_SIZE,
                                     8,
                                     EGL_NONE};
  EGLConfig config = nullptr;
  EGLint count = 0;
  if (!eglChooseConfig(display, configAttributes, &config, 1, &count) || count < 1) {
    eglTerminate(display);
    return "no config with EGL_PBUFFER_BIT and EGL_OPENGL_BIT";
  }
  const EGLint contextAttributes[] = {EGL_CONTEXT_MAJOR_VERSION,
                                      3,
                                      EGL_CONTEXT_MINOR_VERSION,
                                      3,
                                      EGL_CONTEXT_OPENGL_PROFILE_MASK,
                                      EGL_CONTEXT_OPENGL_CORE_PROFILE_BIT,
                                      EGL_NONE};
  context = eglCreateContext(display, config, EGL_NO_CONTEXT, contextAttributes);
  if (context == EGL_NO_CONTEXT) {
    eglTerminate(display);
    return "no OpenGL 3.3 core context (" + eglErrorName() + ")";
  }
  if (!eglMakeCurrent(display, EGL_NO_SURFACE, EGL_NO_SURFACE, context)) {
    eglDestroyContext(display, context);
    eglTerminate(display);
    context = EGL_NO_CONTEXT;
    return "eglMakeCurrent failed (" + eglErrorName() + ")";
  }
  return {};
}

}  // namespace

HeadlessContext::HeadlessContext() {
  const char* forced = std::getenv("PROBE_EGL_PLATFORM");
  const std::string only = forced ? forced : "";
  const char* clientExtensions = eglQueryString(EGL_NO_DISPLAY, EGL_EXTENSIONS);
  std::string failures;
  auto note = [&](const std::string& what, const std::string& why) {
    if (!failures.empty()) failures += "; ";
    failures += what + ": " + why;
  };
  auto attempt = [&](EGLDisplay display, const std::string& name) {
    EGLContext context = EGL_NO_CONTEXT;
    const std::string why = tryDisplay(display, context);
    if (why.empty()) {
      display_ = display;
      context_ = context;
      platform_ = name;
      return true;
    }
    note(name, why);
    return false;
  };

  // Devices: hardware first; Mesa's software device is kept as a last resort after surfaceless.
  std::vector<EGLDeviceEXT> hardware, software;
  if ((only.empty() || only == "device") &&
      hasExtension(clientExtensions, "EGL_EXT_device_enumeration") &&
      hasExtension(clientExtensions, "EGL_EXT_platform_device")) {
    EGLint count = 0;
    eglQueryDevicesEXT(0, nullptr, &count);
    std::vector<EGLDeviceEXT> devices(static_cast<std::size_t>(std::max(count, 0)));
    if (count > 0 && eglQueryDevicesEXT(count, devices.data(), &count)) {
      devices.resize(static_cast<std::size_t>(count));
      for (EGLDeviceEXT d : devices) {
        const char* ext = eglQueryDeviceStringEXT(d, EGL_EXTENSIONS);
        (hasExtension(ext, "EGL_MESA_device_software") ? software : hardware).push_back(d);
      }
    }
  }
  for (EGLDeviceEXT d : hardware)
    if (attempt(eglGetPlatformDisplayEXT(EGL_PLATFORM_DEVICE_EXT, d, nullptr), "device")) return;
  if ((only.empty() || only == "surfaceless") &&
      hasExtension(clientExtensions, "EGL_MESA_platform_surfaceless")) {
    if (attempt(
            eglGetPlatformDisplayEXT(EGL_PLATFORM_SURFACELESS_MESA, EGL_DEFAULT_DISPLAY, nullptr),
            "surfaceless"))
      return;
  } else if (only.empty() || only == "surfaceless") {
    note("surfaceless", "EGL_MESA_platform_surfaceless is not offered");
  }
  for (EGLDeviceEXT d : software)
    if (attempt(eglGetPlatformDisplayEXT(EGL_PLATFORM_DEVICE_EXT, d, nullptr), "device (software)"))
      return;
  if (failures.empty()) failures = "no EGL platform to try";
  throw Error("cannot create a headless OpenGL 3.3 context: " + failures);
}

HeadlessContext::~HeadlessContext() {
  if (display_ != nullptr) {
    eglMakeCurrent(display_, EGL_NO_SURFACE, EGL_NO_SURFACE, EGL_NO_CONTEXT);
    if (context_ != nullptr) eglDestroyContext(display_, context_);
    eglTerminate(display_);
  }
}

void HeadlessContext::makeCurrent() {
  eglMakeCurrent(display_, EGL_NO_SURFACE, EGL_NO_SURFACE, context_);
}

std::string describeCurrentContext() {
  auto str = [](GLenum e) {
    const GLubyte* s = glGetString(e);
    return s ? std::string(reinterpret_cast<const char*>(s)) : std::string("?");
  };
  return str(GL_RENDERER) + "; " + str(GL_VERSION);
}

}  // namespace probe::preview::gl
