#include "preview/window.h"

#include <epoxy/gl.h>
// GLFW after epoxy: epoxy provides the GL declarations.
#include <GLFW/glfw3.h>
#include <backends/imgui_impl_glfw.h>
#include <backends/imgui_impl_opengl3.h>
#include <imgui.h>

#include <utility>

#include "probe/core/error.h"

namespace probe::preview {

namespace {

std::string glfwLastError() {
  const char* description = nullptr;
  glfwGetError(&description);
  return description ? description : "unknown GLFW error";
}

}  // namespace

Window::Window(int width, int height, bool hidden, Controls& controls, DropHandler onDrop)
    : controls_(controls), onDrop_(std::move(onDrop)) {
  glfwSetErrorCallback(nullptr);
  if (!glfwInit()) throw Error("cannot open a window: " + glfwLastError());
  glfwWindowHint(GLFW_CONTEXT_VERSION_MAJOR, 3);
  glfwWindowHint(GLFW_CONTEXT_VERSION_MINOR, 3);
  glfwWindowHint(GLFW_OPENGL_PROFILE, GLFW_OPENGL_CORE_PROFILE);
  glfwWindowHint(GLFW_OPENGL_FORWARD_COMPAT, GLFW_TRUE);
  glfwWindowHint(GLFW_RESIZABLE, GLFW_TRUE);
  glfwWindowHint(GLFW_VISIBLE, hidden ? GLFW_FALSE : GLFW_TRUE);
  window_ = glfwCreateWindow(width, height, "probe preview", nullptr, nullptr);
  if (!window_) {
    const Error error("cannot open a window: " + glfwLastError());
    glfwTerminate();
    throw error;
  }
  glfwMakeContextCurrent(window_);
  glfwSwapInterval(1);

  installCallbacks();  // ours first: ImGui's callbacks (installed next) chain to them
  IMGUI_CHECKVERSION();
  ImGui::CreateContext();
  ImGui::GetIO().IniFilename = nullptr;  // no imgui.ini left in the working folder
  ImGui_ImplGlfw_InitForOpenGL(window_, true);
  ImGui_ImplOpenGL3_Init("#version 330 core");
}

Window::~Window() {
  ImGui_ImplOpenGL3_Shutdown();
  ImGui_ImplGlfw_Shutdown();
  ImGui::DestroyContext();
  glfwDestroyWindow(window_);
  glfwTerminate();
}

bool Window::shouldClose() const { return glfwWindowShouldClose(window_); }

void Window::requestClose() { glfwSetWindowShouldClose(window_, GLFW_TRUE); }

void Window::pollEvents() { glfwPollEvents(); }

void Window::swapBuffers() { glfwSwapBuffers(window_); }

glm::ivec2 Window::framebufferSize() const {
  int w = 0, h = 0;
  glfwGetFramebufferSize(window_, &w, &h);
  return {w, h};
}

void Window::beginOverlay() {
  ImGui_ImplOpenGL3_NewFrame();
  ImGui_ImplGlfw_NewFrame();
  ImGui::NewFrame();
}

void Window::endOverlay() {
  ImGui::Render();
  ImGui_ImplOpenGL3_RenderDrawData(ImGui::GetDrawData());
}

std::optional<glm::ivec2> Window::cursorPixel(glm::ivec2 size) const {
  if (!cursorSeen_ || ImGui::GetIO().WantCaptureMouse) return std::nullopt;
  int ww = 0, wh = 0;
  glfwGetWindowSize(window_, &ww, &wh);
  if (ww <= 0 || wh <= 0) return std::nullopt;
  return glm::ivec2(static_cast<int>(lastX_ * size.x / ww), static_cast<int>(lastY_ * size.y / wh));
}

Window& Window::of(GLFWwindow* w) { return *static_cast<Window*>(glfwGetWindowUserPointer(w)); }

void Window::installCallbacks() {
  glfwSetWindowUserPointer(window_, this);
  glfwSetKeyCallback(window_, [](GLFWwindow* w, int key, int, int action, int mods) {
    if (action == GLFW_RELEASE || ImGui::GetIO().WantCaptureKeyboard) return;
    of(w).controls_.pressKey(key, mods);
  });
  glfwSetMouseButtonCallback(window_, [](GLFWwindow* w, int button, int action, int) {
    Window& self = of(w);
    if (button == GLFW_MOUSE_BUTTON_MIDDLE && action == GLFW_PRESS &&
        !ImGui::GetIO().WantCaptureMouse)
      self.controls_.state().focusRequested = true;  // click to focus
    if (button > 1) return;
    // A drag starts where the cursor last was (the cursor callback keeps lastX_, lastY_).
    self.dragging_[button] = action == GLFW_PRESS && !ImGui::GetIO().WantCaptureMouse;
  });
  glfwSetCursorPosCallback(window_, [](GLFWwindow* w, double x, double y) {
    Window& self = of(w);
    for (int b = 0; b < 2; ++b)
      if (self.dragging_[b]) self.controls_.drag(b, x - self.lastX_, y - self.lastY_);
    self.lastX_ = x;
    self.lastY_ = y;
    self.cursorSeen_ = true;
  });
  glfwSetScrollCallback(window_, [](GLFWwindow* w, double, double dy) {
    if (!ImGui::GetIO().WantCaptureMouse) of(w).controls_.scroll(dy);
  });
  glfwSetDropCallback(window_, [](GLFWwindow* w, int count, const char** paths) {
    of(w).onDrop_(std::vector<std::string>(paths, paths + count));
  });
}

}  // namespace probe::preview
