#include "preview/script_player.h"

#define GLFW_INCLUDE_NONE  // no GL: the player only calls the window's callbacks
#include <GLFW/glfw3.h>

#include <string>
#include <utility>

namespace probe::preview {

namespace {

// One script item played through the callbacks installed on the window, as GLFW calls them for
// real input (ImGui's, which chain to the viewer's): a key is pressed and released, a drag is a
// cursor move to the window's lower right quarter, a press, a move by (dx, dy) and a release, a
// scroll is a scroll event. So the script tests the same path a user's keys and mouse take.
void playThroughCallbacks(GLFWwindow* window, const ScriptItem& item) {
  if (item.isMove) {
    const GLFWcursorposfun cursor = glfwSetCursorPosCallback(window, nullptr);
    glfwSetCursorPosCallback(window, cursor);
    if (cursor) cursor(window, item.dx, item.dy);
  } else if (item.isClick) {
    const GLFWmousebuttonfun button = glfwSetMouseButtonCallback(window, nullptr);
    glfwSetMouseButtonCallback(window, button);
    if (!button) return;
    button(window, item.button, GLFW_PRESS, 0);
    button(window, item.button, GLFW_RELEASE, 0);
  } else if (!item.drop.empty()) {
    const GLFWdropfun drop = glfwSetDropCallback(window, nullptr);
    glfwSetDropCallback(window, drop);
    std::vector<const char*> paths;
    for (const std::string& f : item.drop) paths.push_back(f.c_str());
    if (drop) drop(window, static_cast<int>(paths.size()), paths.data());
  } else if (item.isScroll) {
    const GLFWscrollfun scroll = glfwSetScrollCallback(window, nullptr);
    glfwSetScrollCallback(window, scroll);
    if (scroll) scroll(window, 0.0, item.scroll);
  } else if (item.button >= 0) {
    const GLFWcursorposfun cursor = glfwSetCursorPosCallback(window, nullptr);
    glfwSetCursorPosCallback(window, cursor);
    const GLFWmousebuttonfun button = glfwSetMouseButtonCallback(window, nullptr);
    glfwSetMouseButtonCallback(window, button);
    if (!cursor || !button) return;
    int w = 0, h = 0;
    glfwGetWindowSize(window, &w, &h);
    const double x = 0.75 * w, y = 0.75 * h;  // away from the overlay at the top left
    cursor(window, x, y);
    button(window, item.button, GLFW_PRESS, 0);
    cursor(window, x + item.dx, y + item.dy);
    button(window, item.button, GLFW_RELEASE, 0);
  } else {
    const GLFWkeyfun key = glfwSetKeyCallback(window, nullptr);
    glfwSetKeyCallback(window, key);
    if (!key) return;
    key(window, item.key, 0, GLFW_PRESS, item.mods);
    key(window, item.key, 0, GLFW_RELEASE, item.mods);
  }
}

}  // namespace

ScriptPlayer::ScriptPlayer(std::vector<ScriptItem> items, int framesAfter)
    : items_(std::move(items)), framesAfter_(framesAfter) {}

bool ScriptPlayer::step(GLFWwindow* window, int reloads) {
  if (next_ < items_.size() && items_[next_].waitReload) {
    const auto now = std::chrono::steady_clock::now();
    if (!waiting_) waitStart_ = now, reloadsAtWait_ = reloads, waiting_ = true;
    if (reloads > reloadsAtWait_ || now - waitStart_ > std::chrono::seconds(30))
      ++next_, waiting_ = false;
  } else if (next_ < items_.size()) {
    playThroughCallbacks(window, items_[next_++]);
  } else if (framesAfter_ > 0 && ++framesAfterScript_ >= framesAfter_) {
    return false;
  }
  return true;
}

}  // namespace probe::preview
