// The previewer's --script player: the items parsed by script.h, one per frame once the frame
// shows what it should (the probe, mesh and lighting settled), played through the window's GLFW
// callbacks as real input is, so that a script tests the path a user's keys and mouse take. Then
// --frames more frames, and the viewer quits.
#pragma once

#include <chrono>
#include <cstddef>
#include <vector>

#include "preview/script.h"

struct GLFWwindow;

namespace probe::preview {

class ScriptPlayer {
 public:
  // `framesAfter`: the frames to run past the script's end (0: until the window closes).
  ScriptPlayer(std::vector<ScriptItem> items, int framesAfter);

  // After a settled frame: plays the next item, or at a wait-reload holds until `reloads` (the
  // viewer's count of --watch reloads) grows, 30 s at most. Returns false once the frames after
  // the script have run: the viewer quits.
  bool step(GLFWwindow* window, int reloads);

 private:
  std::vector<ScriptItem> items_;
  int framesAfter_;
  std::size_t next_ = 0;
  int framesAfterScript_ = 0;
  bool waiting_ = false;  // at a wait-reload item
  std::chrono::steady_clock::time_point waitStart_{};
  int reloadsAtWait_ = 0;
};

}  // namespace probe::preview
