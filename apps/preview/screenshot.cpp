#include "preview/screenshot.h"

#include <epoxy/gl.h>

#include <cstdio>
#include <ctime>
#include <filesystem>
#include <vector>

#include "probe/core/error.h"
#include "probe/core/image_io.h"

namespace probe::preview {

namespace {

std::string timestamp() {
  const std::time_t now = std::time(nullptr);
  char buf[32];
  std::strftime(buf, sizeof buf, "%Y%m%d-%H%M%S", std::localtime(&now));
  return buf;
}

}  // namespace

void saveScreenshot(const Renderer& renderer, int w, int h, const std::string& dir) {
  std::vector<unsigned char> rgba(static_cast<std::size_t>(w) * static_cast<std::size_t>(h) * 4);
  glBindFramebuffer(GL_READ_FRAMEBUFFER, 0);
  glPixelStorei(GL_PACK_ALIGNMENT, 1);
  glReadPixels(0, 0, w, h, GL_RGBA, GL_UNSIGNED_BYTE, rgba.data());
  Image screen(w, h, 3);
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x)
      for (int c = 0; c < 3; ++c)
        screen.at(x, y, c) = rgba[(static_cast<std::size_t>(h - 1 - y) * w + x) * 4 + c] / 255.0f;
  static int count = 0;
  const std::filesystem::path base =
      std::filesystem::path(dir) / ("probe-preview-" + timestamp() + "-" + std::to_string(++count));
  try {
    writeImage(base.string() + ".png", screen);
    writeImage(base.string() + ".exr", renderer.readSceneBuffer());
    std::printf("screenshot: %s.png (screen), %s.exr (HDR buffer)\n", base.c_str(), base.c_str());
  } catch (const Error& e) {
    std::fprintf(stderr, "probe: %s\n", e.what());
  }
}

}  // namespace probe::preview
