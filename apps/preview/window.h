// `probe preview`'s window: GLFW (resizable, vsync, an OpenGL 3.3 core context made current) and
// the Dear ImGui context drawn over it, opened together and closed together in order (ImGui
// before the window, the window before GLFW). Its callbacks turn keys, mouse and dropped files
// into Controls calls; ImGui's are installed after them and chain to them, so a click or key
// that the overlay takes does not reach the controls.
#pragma once

#include <functional>
#include <glm/vec2.hpp>
#include <optional>
#include <string>
#include <vector>

#include "preview/controls.h"

struct GLFWwindow;

namespace probe::preview {

class Window {
 public:
  using DropHandler = std::function<void(const std::vector<std::string>& files)>;

  // Throws probe::Error when no window can be opened. `controls` and `onDrop` must outlive it.
  Window(int width, int height, bool hidden, Controls& controls, DropHandler onDrop);
  Window(const Window&) = delete;
  Window& operator=(const Window&) = delete;
  ~Window();

  bool shouldClose() const;
  void requestClose();
  void pollEvents();
  void swapBuffers();
  glm::ivec2 framebufferSize() const;

  // The ImGui frame: what is drawn with ImGui between the two goes over the window's pixels.
  void beginOverlay();
  void endOverlay();

  // The framebuffer pixel under the cursor (window coordinates scaled to the framebuffer's
  // `size`), row 0 at the top; none before the cursor has been in the window or while it is over
  // the overlay.
  std::optional<glm::ivec2> cursorPixel(glm::ivec2 size) const;

  GLFWwindow* glfw() const { return window_; }

 private:
  static Window& of(GLFWwindow* w);
  void installCallbacks();

  GLFWwindow* window_ = nullptr;
  Controls& controls_;
  DropHandler onDrop_;
  bool dragging_[2] = {false, false};
  double lastX_ = 0, lastY_ = 0;
  bool cursorSeen_ = false;  // the cursor callback has been called (the cursor is in the window)
};

}  // namespace probe::preview
