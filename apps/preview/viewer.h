// `probe preview`'s window: GLFW (resizable, vsync), the renderer, the controls, a Dear ImGui
// overlay with every value, and probes and meshes loaded on a worker thread while the window
// stays responsive (GL uploads stay on the render thread).
#pragma once

#include <optional>
#include <string>
#include <vector>

#include "preview/environment.h"
#include "preview/renderer.h"

namespace probe::preview {

struct ViewerOptions {
  std::vector<std::string> probes;  // C cycles through them
  std::vector<std::string> meshes;  // built-ins and files; M cycles; the first is shown
  RenderSettings settings;
  std::optional<OcioView> ocio;
  EnvironmentOptions environment;
  int threads = 0;  // of each probe's preparation and lighting: 0 = one per hardware thread
  bool meter =
      true;  // expose each probe by its metered exposure (PreparedEnvironment::meteredStops)
  int width = 1280, height = 720;
  // Synthetic input for tests and demos, applied one item per frame once the first probe and
  // mesh are shown: "E, E, Ctrl+E, H, Right, drag:left:40:0, scroll:-1".
  std::string script;
  int frames = 0;         // quit after this many frames past the script (0: until closed)
  std::string stateFile;  // write the final state as JSON here on exit
  std::string screenshotDir = ".";
  bool hidden = false;  // an invisible window (tests)
  bool watch = false;   // reload the probe on screen when its file changes (W toggles)
};

// Runs until the window closes; returns the exit code (1 when a probe or mesh could not be
// loaded, after printing one line for it). Throws probe::Error when no window can be opened.
int runViewer(const ViewerOptions& options);

}  // namespace probe::preview
