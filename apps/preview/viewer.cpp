#include "preview/viewer.h"

#include <epoxy/gl.h>

#include <chrono>
#include <cstdio>
#include <fstream>
#include <optional>

#include "preview/assets.h"
#include "preview/controls.h"
#include "preview/gl/headless_context.h"
#include "preview/overlay.h"
#include "preview/screenshot.h"
#include "preview/script_player.h"
#include "preview/window.h"
#include "probe/core/error.h"
#include "probe/core/stats.h"

namespace probe::preview {

namespace {

// Each frame's step (for eye adaptation) and the frame time, smoothed for the overlay.
class FrameClock {
 public:
  // The seconds since the last tick (or since the clock was made).
  double tick() {
    const auto now = Clock::now();
    const double dt = std::chrono::duration<double>(now - last_).count();
    last_ = now;
    ms_ = ms_ == 0 ? dt * 1000 : 0.9 * ms_ + 0.1 * dt * 1000;
    return dt;
  }
  double smoothedMs() const { return ms_; }

 private:
  using Clock = std::chrono::steady_clock;
  Clock::time_point last_ = Clock::now();
  double ms_ = 0;
};

// The value under the cursor, from the frame just rendered; not while the cursor is over the
// overlay.
void readCursor(ViewerState& st, const Window& window, const Renderer& renderer, glm::ivec2 size) {
  st.cursor.valid = false;
  const std::optional<glm::ivec2> p = window.cursorPixel(size);
  if (!p) return;
  const std::optional<glm::vec3> rgb = renderer.readScenePixel(p->x, p->y);
  if (!rgb) return;
  st.cursor.valid = true;
  st.cursor.x = p->x;
  st.cursor.y = p->y;
  st.cursor.rgb = *rgb;
  st.cursor.luminance = luminance(rgb->r, rgb->g, rgb->b);
  st.cursor.direction = st.settings.camera.rayDirection(
      static_cast<float>(p->x) + 0.5f, static_cast<float>(p->y) + 0.5f, size.x, size.y);
}

// The scene, once a probe is on the renderer (a lit material as reflect until its lighting is
// there), then the value under the cursor and the focus a middle click or F asked for; grey
// before. `dt` is the eye adaptation's step (negative: adapt at once). Returns whether the scene
// was rendered.
bool drawScene(ViewerState& st, const Window& window, Renderer& renderer, bool lightingShown,
               glm::ivec2 size, double dt) {
  if (!renderer.hasEnvironment() || size.x <= 0 || size.y <= 0) {
    glBindFramebuffer(GL_FRAMEBUFFER, 0);
    glViewport(0, 0, size.x, size.y);
    glClearColor(0.18f, 0.18f, 0.18f, 1);
    glClear(GL_COLOR_BUFFER_BIT);
    return false;
  }
  RenderSettings shown = st.settings;
  if (!lightingShown) shown.material = display::Material::Reflect;
  renderer.render(shown, size.x, size.y, dt, 0);
  readCursor(st, window, renderer, size);
  if (st.focusRequested) {
    // Focus on what the cursor shows (the sky, at infinity, or no cursor: unchanged).
    st.focusRequested = false;
    if (st.cursor.valid)
      if (const std::optional<float> d = renderer.readSceneDistance(st.cursor.x, st.cursor.y))
        st.settings.dof.focus = *d;
  }
  return true;
}

void writeStateFile(const ViewerState& st, const std::string& file) {
  if (file.empty()) return;
  std::ofstream out(file);
  out << describeStateJson(st) << "\n";
  if (!out) std::fprintf(stderr, "probe: %s: cannot write the state\n", file.c_str());
}

}  // namespace

int runViewer(const ViewerOptions& o) {
  if (o.probes.empty()) throw Error("no probe to preview");
  if (o.meshes.empty()) throw Error("no mesh to preview");
  ScriptPlayer script(parseScript(o.script), o.frames);
  Controls controls(static_cast<int>(o.probes.size()), static_cast<int>(o.meshes.size()),
                    o.settings, o.ocio.has_value());
  controls.state().watch = o.watch;
  Assets assets(o, controls);
  Window window(o.width, o.height, o.hidden, controls,
                [&assets](const std::vector<std::string>& files) { assets.drop(files); });
  {
    Renderer renderer;
    if (o.ocio) renderer.setOcioView(*o.ocio);
    const std::string glName = gl::describeCurrentContext();
    assets.startLoading();
    FrameClock clock;
    bool sceneShown = false;  // the eye adapts at once on the first frame with a scene
    while (!window.shouldClose()) {
      window.pollEvents();
      if (!assets.poll()) window.requestClose();
      ViewerState& st = controls.state();
      if (st.quitRequested) break;
      const Assets::Shown shown = assets.show(renderer);
      const double dt = clock.tick();
      const glm::ivec2 size = window.framebufferSize();
      if (drawScene(st, window, renderer, shown.lighting, size, sceneShown ? dt : -1.0))
        sceneShown = true;
      window.beginOverlay();
      drawOverlay(st, assets, renderer, clock.smoothedMs(), glName);
      window.endOverlay();
      if (st.screenshotRequested && renderer.hasEnvironment()) {
        saveScreenshot(renderer, size.x, size.y, o.screenshotDir);
        st.screenshotRequested = false;
      }
      window.swapBuffers();
      if (shown.settled && !script.step(window.glfw(), st.reloads)) break;
    }
  }
  writeStateFile(controls.state(), o.stateFile);
  return assets.exitCode();
}

}  // namespace probe::preview
