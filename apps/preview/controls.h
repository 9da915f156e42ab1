// The previewer's keyboard and mouse controls as plain state changes, with no window: the GLFW
// callbacks and the scripted key presses of the tests both go through `pressKey`. Keys follow
// the seed demo's manual, Ctrl (or Shift) stepping the other way.
#pragma once

#include <string>
#include <vector>

#include "preview/renderer.h"

namespace probe::preview {

struct ViewerState {
  RenderSettings settings;
  int probeIndex = 0;  // into the probes given
  int meshIndex = 0;   // into the meshes offered (built-ins, then files)
  bool showHelp = false;
  bool showOverlay = true;
  bool ocioAvailable = false;
  bool screenshotRequested = false;
  bool quitRequested = false;
  bool watch = false;          // reload the probe on screen when its file changes (--watch, W)
  bool showHistogram = false;  // the probe's log-luminance histogram in the overlay (L)
  bool focusRequested =
      false;  // F or a middle click: focus where the cursor is (the viewer does it)
  // The value under the cursor, read from the HDR scene buffer each frame: the radiance, its
  // luminance, and the view ray's direction (where the sky is seen, the probe direction it comes
  // from), at window pixel (x, y), row 0 at the top.
  struct Cursor {
    bool valid = false;
    int x = 0, y = 0;
    glm::vec3 rgb{0.0f}, direction{0.0f};
    float luminance = 0;
  } cursor;
  int reloads = 0;  // probes reloaded because their file changed
};

struct KeyBinding {
  std::string keys;  // "E / Ctrl+E"
  std::string what;
};

class Controls {
 public:
  Controls(int probeCount, int meshCount, RenderSettings initial, bool ocioAvailable);

  // A GLFW key code (GLFW_KEY_*) with GLFW modifier bits; returns whether anything changed.
  bool pressKey(int key, int mods);
  // Mouse: a left drag orbits, a right drag or the wheel zooms.
  void drag(int button, double dx, double dy);
  void scroll(double dy);
  // A probe or mesh added while running (a file dropped on the window): counted, and selected.
  // Returns its index.
  int addProbe();
  int addMesh();

  const ViewerState& state() const { return state_; }
  ViewerState& state() { return state_; }
  static const std::vector<KeyBinding>& bindings();

 private:
  ViewerState state_;
  RenderSettings initial_;
  int probeCount_, meshCount_;
};

// The state as JSON (for the tests and for --print-state).
std::string describeStateJson(const ViewerState& state);

}  // namespace probe::preview
