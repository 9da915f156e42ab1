#include "preview/viewer.h"

#include <epoxy/gl.h>
// GLFW after epoxy: epoxy provides the GL declarations.
#include <GLFW/glfw3.h>
#include <backends/imgui_impl_glfw.h>
#include <backends/imgui_impl_opengl3.h>
#include <imgui.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <deque>
#include <filesystem>
#include <fstream>
#include <future>
#include <map>
#include <sstream>
#include <thread>

#include "preview/controls.h"
#include "preview/gl/headless_context.h"
#include "preview/loader.h"
#include "preview/mesh.h"
#include "preview/screenshot.h"
#include "preview/script_player.h"
#include "probe/core/error.h"
#include "probe/core/stats.h"

namespace probe::preview {

namespace {

std::string glfwLastError() {
  const char* description = nullptr;
  glfwGetError(&description);
  return description ? description : "unknown GLFW error";
}

template <class T>
struct Loading {
  std::future<T> future;
  std::optional<T> value;
  std::string error;
  bool failed = false;
  bool pending() const { return future.valid(); }
  // Takes the result when it is there; returns true once.
  bool poll() {
    if (!future.valid() || future.wait_for(std::chrono::seconds(0)) != std::future_status::ready)
      return false;
    try {
      value = future.get();
    } catch (const std::exception& e) {
      error = e.what();
      failed = true;
    }
    return true;
  }
};

struct Viewer {
  const ViewerOptions& o;
  GLFWwindow* window = nullptr;
  Controls controls;
  // Deques: a dropped file adds one, and a worker may hold a reference to another meanwhile.
  std::deque<Loading<PreparedEnvironment>> probes;
  std::deque<Loading<MeshData>> meshes;
  std::vector<std::string> probeNames, meshNames;  // those given, then those dropped
  // --watch: each probe file's time and size when its load started, and a reload in flight.
  struct Stamp {
    std::filesystem::file_time_type time{};
    std::uintmax_t size = 0;
    bool valid = false;
    bool operator==(const Stamp&) const = default;
  };
  std::deque<Stamp> stamps;
  std::deque<Loading<PreparedEnvironment>> reloads;
  std::chrono::steady_clock::time_point lastWatch{};
  std::string reloadError;
  // The pbr materials' lighting per probe (HDR, then the LDR side's), made on a worker the first
  // time a probe is shown with one of them.
  struct LightingPair {
    ImageBasedLighting hdr, ldr;
  };
  std::deque<Loading<LightingPair>> lighting;
  int uploadedProbe = -1, uploadedMesh = -1, uploadedLighting = -1;
  bool dragging[2] = {false, false};
  double lastX = 0, lastY = 0;
  bool cursorSeen = false;  // the cursor callback has been called (the cursor is in the window)
  int exitCode = 0;
  Loader loader;  // last: joined first, before the state its jobs' futures feed
  explicit Viewer(const ViewerOptions& options)
      : o(options),
        controls(static_cast<int>(options.probes.size()), static_cast<int>(options.meshes.size()),
                 options.settings, options.ocio.has_value()),
        probeNames(options.probes),
        meshNames(options.meshes) {
    controls.state().watch = options.watch;
  }

  // The value under the cursor (window coordinates scaled to the framebuffer's), from the frame
  // just rendered; not while the cursor is over the overlay.
  void readCursor(const Renderer& renderer, int fw, int fh) {
    ViewerState& st = controls.state();
    st.cursor.valid = false;
    if (!cursorSeen || ImGui::GetIO().WantCaptureMouse) return;
    int ww = 0, wh = 0;
    glfwGetWindowSize(window, &ww, &wh);
    if (ww <= 0 || wh <= 0) return;
    const int x = static_cast<int>(lastX * fw / ww), y = static_cast<int>(lastY * fh / wh);
    const std::optional<glm::vec3> rgb = renderer.readScenePixel(x, y);
    if (!rgb) return;
    st.cursor.valid = true;
    st.cursor.x = x;
    st.cursor.y = y;
    st.cursor.rgb = *rgb;
    st.cursor.luminance = luminance(rgb->r, rgb->g, rgb->b);
    st.cursor.direction = st.settings.camera.rayDirection(static_cast<float>(x) + 0.5f,
                                                          static_cast<float>(y) + 0.5f, fw, fh);
  }

  static Stamp stampOf(const std::string& file) {
    std::error_code ec, ec2;
    Stamp s;
    s.time = std::filesystem::last_write_time(file, ec);
    s.size = std::filesystem::file_size(file, ec2);
    s.valid = !ec && !ec2;
    return s;
  }

  std::future<PreparedEnvironment> loadProbeFile(const std::string& file) {
    return loader.submit([file, env = o.environment] { return prepareEnvironment(file, env); });
  }

  // --watch / W: four times a second, the probe on screen is reloaded when its file's time or
  // size changed since its load started. The new one replaces it once loaded (and once no
  // lighting is being made from the old); one that fails to load is one line on stderr and in
  // the overlay, and the last good one stays (a tool may be halfway through writing the file:
  // the next change is tried again).
  void watchProbes() {
    ViewerState& st = controls.state();
    const auto i = static_cast<std::size_t>(st.probeIndex);
    Loading<PreparedEnvironment>& r = reloads[i];
    if (r.pending() && !lighting[i].pending() && r.poll()) {
      if (r.failed) {
        reloadError = r.error;
        std::fprintf(stderr, "probe: %s (reloading; still showing the last good one)\n",
                     r.error.c_str());
      } else {
        probes[i].value = std::move(r.value);
        probes[i].failed = false;
        lighting[i] = {};
        if (uploadedProbe == st.probeIndex) uploadedProbe = -1;
        if (uploadedLighting == st.probeIndex) uploadedLighting = -1;
        reloadError.clear();
        ++st.reloads;
        std::printf("reloaded: %s\n", probeNames[i].c_str());
      }
      r = {};
    }
    if (!st.watch || r.pending()) return;
    const auto now = std::chrono::steady_clock::now();
    if (now - lastWatch < std::chrono::milliseconds(250)) return;
    lastWatch = now;
    const Stamp current = stampOf(probeNames[i]);
    if (!current.valid || current == stamps[i]) return;
    stamps[i] = current;
    r.future = loadProbeFile(probeNames[i]);
  }

  // Files dropped on the window: each image (or KTX2) is a probe, anything else a mesh (Assimp's
  // formats). Each loads on the loader, in the order dropped, and is shown as soon as it is
  // ready; one that fails is reported as a failed probe or mesh is.
  void drop(const std::vector<std::string>& files) {
    static const std::vector<std::string> kImages = {
        ".exr", ".hdr", ".pic", ".png", ".jpg", ".jpeg", ".tif", ".tiff", ".ppm", ".pfm", ".ktx2"};
    for (const std::string& file : files) {
      std::string ext = std::filesystem::path(file).extension().string();
      for (char& c : ext) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
      const bool image = std::find(kImages.begin(), kImages.end(), ext) != kImages.end();
      if (image) {
        probes.emplace_back();
        stamps.push_back(stampOf(file));
        probes.back().future = loadProbeFile(file);
        lighting.emplace_back();
        reloads.emplace_back();
        probeNames.push_back(file);
        controls.addProbe();
      } else {
        meshes.emplace_back();
        meshes.back().future = loader.submit([file] { return meshByName(file); });
        meshNames.push_back(file);
        controls.addMesh();
      }
      std::printf("dropped: %s (%s)\n", file.c_str(), image ? "probe" : "mesh");
    }
  }

  void startLoading() {
    // On the loader in order, probes and meshes taking turns: the first probe and the first mesh
    // come first.
    probes.resize(o.probes.size());
    lighting.resize(o.probes.size());
    reloads.resize(o.probes.size());
    for (const std::string& p : o.probes) stamps.push_back(stampOf(p));
    meshes.resize(o.meshes.size());
    for (std::size_t i = 0; i < std::max(o.probes.size(), o.meshes.size()); ++i) {
      if (i < o.probes.size()) probes[i].future = loadProbeFile(o.probes[i]);
      if (i < o.meshes.size())
        meshes[i].future = loader.submit([name = o.meshes[i]] { return meshByName(name); });
    }
  }

  // A file that fails to load is one line on stderr and a non-zero exit code. The window closes
  // only when there is nothing to show (the first probe or mesh failed before anything was on
  // screen); a later one is reported in the overlay while the window keeps rendering what it has.
  void pollLoading() {
    for (std::size_t i = 0; i < probes.size(); ++i)
      if (probes[i].poll() && probes[i].failed) fail(probes[i].error, uploadedProbe < 0 && i == 0);
    for (std::size_t i = 0; i < meshes.size(); ++i)
      if (meshes[i].poll() && meshes[i].failed) fail(meshes[i].error, uploadedMesh < 0 && i == 0);
  }

  void fail(const std::string& message, bool nothingToShow) {
    std::fprintf(stderr, "probe: %s\n", message.c_str());
    exitCode = 1;
    if (nothingToShow) glfwSetWindowShouldClose(window, GLFW_TRUE);
  }

  // Starts making probe i's lighting if nothing has yet.
  void requestLighting(std::size_t i) {
    Loading<LightingPair>& l = lighting[i];
    if (l.pending() || l.value || l.failed || !probes[i].value) return;
    const PreparedEnvironment* env = &*probes[i].value;
    const int threads = o.environment.load.threads;
    l.future = loader.submit([env, threads] {
      LightingPair pair;
      pair.hdr = makeLighting(env->mips, threads);
      pair.ldr = makeLdrLighting(env->mips, env->meteredStops, threads);
      return pair;
    });
  }

  static Viewer& of(GLFWwindow* w) { return *static_cast<Viewer*>(glfwGetWindowUserPointer(w)); }
};

// The probe's log2 luminance over the sphere (L), with three marks: the scene luminance this
// exposure shows as mid grey (green), the one it clips at (red, exposed value 1), and the bloom
// threshold (yellow; the bright pass compares scene values with it).
void drawHistogram(const display::LuminanceHistogram& h, float exposureStops,
                   float bloomThreshold) {
  if (h.fraction.empty()) return;
  const float peak = *std::max_element(h.fraction.begin(), h.fraction.end());
  ImGui::PlotHistogram("##luminance", h.fraction.data(), static_cast<int>(h.fraction.size()), 0,
                       nullptr, 0.0f, peak > 0 ? peak : 1.0f, ImVec2(360, 70));
  const ImVec2 a = ImGui::GetItemRectMin(), b = ImGui::GetItemRectMax();
  ImDrawList* draw = ImGui::GetWindowDrawList();
  auto mark = [&](float stops, ImU32 colour) {
    const float t = h.position(stops) / static_cast<float>(h.fraction.size());
    if (t < 0 || t > 1) return;
    const float x = a.x + t * (b.x - a.x);
    draw->AddLine(ImVec2(x, a.y), ImVec2(x, b.y), colour, 2.0f);
  };
  mark(std::log2(0.18f) - exposureStops, IM_COL32(60, 220, 60, 255));
  mark(-exposureStops, IM_COL32(240, 60, 60, 255));
  if (bloomThreshold > 0) mark(std::log2(bloomThreshold), IM_COL32(240, 220, 40, 255));
  ImGui::Text(
      "log2 luminance (L) %.0f .. %.0f stops; unlit %.1f %%; marks: mid grey, clip, bloom "
      "threshold",
      h.loStops, h.hiStops, 100.0 * h.unlit);
}

void drawOverlay(Viewer& v, const Renderer& renderer, double frameMs, const std::string& glName) {
  const ViewerState& st = v.controls.state();
  const RenderSettings& s = st.settings;
  const display::MaterialParams& m = s.materialParams;
  if (st.showOverlay) {
    ImGui::SetNextWindowPos(ImVec2(10, 10), ImGuiCond_FirstUseEver);
    ImGui::SetNextWindowBgAlpha(0.6f);
    ImGui::Begin("probe preview", nullptr,
                 ImGuiWindowFlags_AlwaysAutoResize | ImGuiWindowFlags_NoFocusOnAppearing);
    const auto& probe = v.probes[static_cast<std::size_t>(st.probeIndex)];
    ImGui::Text("probe %d/%zu: %s", st.probeIndex + 1, v.probes.size(),
                std::filesystem::path(v.probeNames[static_cast<std::size_t>(st.probeIndex)])
                    .filename()
                    .c_str());
    if (probe.value) {
      ImGui::Text("  %s, cube faces %d", probe.value->description.c_str(),
                  probe.value->cube().size);
      if (probe.value->transfer.decoded)
        ImGui::Text("  input: %s", probe.value->transfer.describe().c_str());
      if (!probe.value->ballModel.empty())
        ImGui::TextWrapped("  mirror ball: %s", probe.value->ballModel.c_str());
    } else if (probe.failed)
      ImGui::TextColored(ImVec4(1, 0.4f, 0.3f, 1), "  failed: %s (still showing the last probe)",
                         probe.error.c_str());
    else
      ImGui::TextColored(ImVec4(1, 0.8f, 0.3f, 1), "  loading...");
    if (st.watch)
      ImGui::Text("  watching its file (W): %d reload%s", st.reloads, st.reloads == 1 ? "" : "s");
    if (!v.reloadError.empty())
      ImGui::TextColored(ImVec4(1, 0.4f, 0.3f, 1),
                         "  reload failed: %s (still showing the last good one)",
                         v.reloadError.c_str());
    const auto& mesh = v.meshes[static_cast<std::size_t>(st.meshIndex)];
    if (mesh.value)
      ImGui::Text("mesh: %s (%zu triangles)", mesh.value->name.c_str(),
                  mesh.value->triangleCount());
    else if (mesh.failed)
      ImGui::TextColored(ImVec4(1, 0.4f, 0.3f, 1), "mesh failed: %s", mesh.error.c_str());
    else
      ImGui::TextColored(ImVec4(1, 0.8f, 0.3f, 1), "mesh: %s loading...",
                         v.meshNames[static_cast<std::size_t>(st.meshIndex)].c_str());
    ImGui::Separator();
    ImGui::Text("material (H): %s", display::materialName(s.material).data());
    ImGui::Text("colour (1 2 3): %.2f %.2f %.2f   reflect (R): %.2f", m.color.r, m.color.g,
                m.color.b, m.reflectFactor);
    ImGui::Text("eta (A): %.3f   eta rgb (5 6 7): %.3f %.3f %.3f", m.eta, m.etaRgb.r, m.etaRgb.g,
                m.etaRgb.b);
    ImGui::Text("fresnel bias/scale/power (B S P): %.2f %.2f %.2f", m.fresnelBias, m.fresnelScale,
                m.fresnelPower);
    ImGui::Text("pbr: roughness (G) %.2f   metallic (J) %.2f", m.roughness, m.metallic);
    if (display::usesImageBasedLighting(s.material)) {
      const auto& l = v.lighting[static_cast<std::size_t>(st.probeIndex)];
      if (l.value)
        ImGui::Text("  lit by a %zu-level GGX chain (%d px), SH irradiance, DFG; made in %.0f ms",
                    l.value->hdr.specular.size(), l.value->hdr.specular.front().size,
                    l.value->hdr.milliseconds);
      else if (l.failed)
        ImGui::TextColored(ImVec4(1, 0.4f, 0.3f, 1), "  lighting failed: %s", l.error.c_str());
      else
        ImGui::TextColored(ImVec4(1, 0.8f, 0.3f, 1),
                           "  lighting: prefiltering... (shown as reflect)");
    }
    ImGui::Separator();
    if (s.useOcio)
      ImGui::Text("display (F7): OCIO %s", renderer.ocioDescription().c_str());
    else
      ImGui::Text("tone map (F2-F6): %s", display::toneMapName(s.toneMap).data());
    ImGui::Text("exposure (E): %+.2f stops%s", s.toneMapParams.exposureStops,
                s.autoExposure ? " + auto (X)" : "");
    if (!s.autoExposure)
      ImGui::Text("  over the probe's metered %+.2f stops (auto-exposure: X)", s.baseExposureStops);
    ImGui::Text("bloom (K O T): %s, intensity %.3f, threshold %.3g, %d levels",
                s.bloom ? "on" : "off", s.bloomIntensity, s.bloomThreshold, renderer.bloomLevels());
    if (s.streaks.intensity > 0)
      ImGui::Text("streaks (U Y N): intensity %.3f, %d directions from %.0f degrees",
                  s.streaks.intensity, s.streaks.count, s.streaks.angleDegrees);
    else
      ImGui::Text("streaks (U Y N): off");
    if (s.flare.intensity > 0)
      ImGui::Text("lens flare (I 8 9): intensity %.3f, %d ghosts, halo %.2f", s.flare.intensity,
                  s.flare.ghosts, s.flare.haloWidth);
    else
      ImGui::Text("lens flare (I 8 9): off");
    if (s.dof.fNumber > 0)
      ImGui::Text(
          "depth of field (V Z F, middle click): f/%.2g, focus %.2f (x 10 cm), %.0f mm lens",
          s.dof.fNumber, display::focusDistance(s.dof, s.camera.distance, s.camera.fovYDegrees),
          display::focalLengthMm(s.camera.fovYDegrees));
    else
      ImGui::Text("depth of field (V Z F, middle click): off");
    if (st.showHistogram && probe.value)
      drawHistogram(probe.value->histogram, renderer.lastExposureStops(), s.bloomThreshold);
    ImGui::Text("split (D, Left/Right): %s at %.2f (HDR left, LDR right)", s.split ? "on" : "off",
                s.splitPosition);
    ImGui::Text("camera: yaw %.1f pitch %.1f distance %.2f", s.camera.yawDegrees,
                s.camera.pitchDegrees, s.camera.distance);
    if (st.cursor.valid) {
      const glm::vec3 d = st.cursor.direction;
      const double azimuth = std::atan2(d.x, -d.z) * 180 / 3.14159265358979,
                   elevation = std::asin(std::clamp(d.y, -1.0f, 1.0f)) * 180 / 3.14159265358979;
      ImGui::Text("cursor (%d, %d): radiance %.4g %.4g %.4g, luminance %.4g (%+.2f stops)",
                  st.cursor.x, st.cursor.y, st.cursor.rgb.r, st.cursor.rgb.g, st.cursor.rgb.b,
                  st.cursor.luminance,
                  st.cursor.luminance > 0 ? std::log2(st.cursor.luminance) : -99.0);
      ImGui::Text(
          "  view ray (%.3f, %.3f, %.3f): azimuth %.1f, elevation %.1f degrees (the sky's "
          "direction there)",
          d.x, d.y, d.z, azimuth, elevation);
    }
    ImGui::Separator();
    ImGui::Text("frame %.2f ms (%.0f fps)", frameMs, frameMs > 0 ? 1000.0 / frameMs : 0.0);
    ImGui::TextDisabled("%s", glName.c_str());
    ImGui::TextDisabled("F1 help, F12 screenshot");
    ImGui::End();
  }
  if (st.showHelp) {
    ImGui::SetNextWindowPos(ImVec2(420, 10), ImGuiCond_FirstUseEver);
    ImGui::Begin("keys (F1)", nullptr, ImGuiWindowFlags_AlwaysAutoResize);
    for (const KeyBinding& b : Controls::bindings())
      ImGui::Text("%-20s %s", b.keys.c_str(), b.what.c_str());
    ImGui::End();
  }
}

}  // namespace

int runViewer(const ViewerOptions& o) {
  if (o.probes.empty()) throw Error("no probe to preview");
  if (o.meshes.empty()) throw Error("no mesh to preview");
  ScriptPlayer script(parseScript(o.script), o.frames);
  glfwSetErrorCallback(nullptr);
  if (!glfwInit()) throw Error("cannot open a window: " + glfwLastError());
  struct Terminate {
    ~Terminate() { glfwTerminate(); }
  } terminate;
  glfwWindowHint(GLFW_CONTEXT_VERSION_MAJOR, 3);
  glfwWindowHint(GLFW_CONTEXT_VERSION_MINOR, 3);
  glfwWindowHint(GLFW_OPENGL_PROFILE, GLFW_OPENGL_CORE_PROFILE);
  glfwWindowHint(GLFW_OPENGL_FORWARD_COMPAT, GLFW_TRUE);
  glfwWindowHint(GLFW_RESIZABLE, GLFW_TRUE);
  glfwWindowHint(GLFW_VISIBLE, o.hidden ? GLFW_FALSE : GLFW_TRUE);
  GLFWwindow* window = glfwCreateWindow(o.width, o.height, "probe preview", nullptr, nullptr);
  if (!window) throw Error("cannot open a window: " + glfwLastError());
  glfwMakeContextCurrent(window);
  glfwSwapInterval(1);

  Viewer v(o);
  v.window = window;
  glfwSetWindowUserPointer(window, &v);
  // Ours first: ImGui's callbacks (installed next) chain to them.
  glfwSetKeyCallback(window, [](GLFWwindow* w, int key, int, int action, int mods) {
    if (action == GLFW_RELEASE || ImGui::GetIO().WantCaptureKeyboard) return;
    Viewer::of(w).controls.pressKey(key, mods);
  });
  glfwSetMouseButtonCallback(window, [](GLFWwindow* w, int button, int action, int) {
    Viewer& self = Viewer::of(w);
    if (button == GLFW_MOUSE_BUTTON_MIDDLE && action == GLFW_PRESS &&
        !ImGui::GetIO().WantCaptureMouse)
      self.controls.state().focusRequested = true;  // click to focus
    if (button > 1) return;
    // A drag starts where the cursor last was (the cursor callback keeps lastX, lastY).
    self.dragging[button] = action == GLFW_PRESS && !ImGui::GetIO().WantCaptureMouse;
  });
  glfwSetCursorPosCallback(window, [](GLFWwindow* w, double x, double y) {
    Viewer& self = Viewer::of(w);
    for (int b = 0; b < 2; ++b)
      if (self.dragging[b]) self.controls.drag(b, x - self.lastX, y - self.lastY);
    self.lastX = x;
    self.lastY = y;
    self.cursorSeen = true;
  });
  glfwSetScrollCallback(window, [](GLFWwindow* w, double, double dy) {
    if (!ImGui::GetIO().WantCaptureMouse) Viewer::of(w).controls.scroll(dy);
  });
  glfwSetDropCallback(window, [](GLFWwindow* w, int count, const char** paths) {
    Viewer::of(w).drop(std::vector<std::string>(paths, paths + count));
  });

  IMGUI_CHECKVERSION();
  ImGui::CreateContext();
  ImGui::GetIO().IniFilename = nullptr;  // no imgui.ini left in the working folder
  ImGui_ImplGlfw_InitForOpenGL(window, true);
  ImGui_ImplOpenGL3_Init("#version 330 core");
  struct ImGuiShutdown {
    ~ImGuiShutdown() {
      ImGui_ImplOpenGL3_Shutdown();
      ImGui_ImplGlfw_Shutdown();
      ImGui::DestroyContext();
    }
  } imguiShutdown;

  int code = 0;
  {
    Renderer renderer;
    if (o.ocio) renderer.setOcioView(*o.ocio);
    const std::string glName = gl::describeCurrentContext();
    v.startLoading();

    using Clock = std::chrono::steady_clock;
    auto last = Clock::now();
    double frameMs = 0;
    bool firstShown = false;
    while (!glfwWindowShouldClose(window)) {
      glfwPollEvents();
      v.pollLoading();
      v.watchProbes();
      ViewerState& st = v.controls.state();
      if (st.quitRequested) break;
      const auto& probe = v.probes[static_cast<std::size_t>(st.probeIndex)];
      if (probe.value && v.uploadedProbe != st.probeIndex) {
        renderer.setEnvironment(probe.value->cube(), probe.value->mips, probe.value->meteredStops);
        v.uploadedProbe = st.probeIndex;
      }
      // Metered by the probe on screen (the last good one while the selected one failed).
      const auto* onScreen =
          v.uploadedProbe >= 0 ? &v.probes[static_cast<std::size_t>(v.uploadedProbe)] : nullptr;
      st.settings.baseExposureStops =
          (o.meter && onScreen && onScreen->value) ? onScreen->value->meteredStops : 0.0f;
      const auto& mesh = v.meshes[static_cast<std::size_t>(st.meshIndex)];
      if (mesh.value && v.uploadedMesh != st.meshIndex) {
        renderer.setMesh(*mesh.value);
        v.uploadedMesh = st.meshIndex;
      }
      const bool lit = display::usesImageBasedLighting(st.settings.material);
      const auto index = static_cast<std::size_t>(st.probeIndex);
      if (lit && probe.value) v.requestLighting(index);
      if (v.lighting[index].poll() && v.lighting[index].failed)
        std::fprintf(stderr, "probe: %s: %s\n", v.probeNames[index].c_str(),
                     v.lighting[index].error.c_str());
      if (v.lighting[index].value && v.uploadedLighting != st.probeIndex &&
          v.uploadedProbe == st.probeIndex) {
        renderer.setLighting(v.lighting[index].value->hdr, &v.lighting[index].value->ldr);
        v.uploadedLighting = st.probeIndex;
      }
      const bool lightingShown = !lit || v.uploadedLighting == st.probeIndex;
      // A failed probe or mesh counts as shown (the last good one stays on screen), so a script
      // goes on past it.
      const bool probeSettled =
          v.uploadedProbe == st.probeIndex || (probe.failed && v.uploadedProbe >= 0);
      const bool meshSettled =
          v.uploadedMesh == st.meshIndex || (mesh.failed && v.uploadedMesh >= 0);
      const bool ready = probeSettled && meshSettled && (lightingShown || probe.failed);
      const auto now = Clock::now();
      const double dt = std::chrono::duration<double>(now - last).count();
      last = now;
      frameMs = frameMs == 0 ? dt * 1000 : 0.9 * frameMs + 0.1 * dt * 1000;

      int fw = 0, fh = 0;
      glfwGetFramebufferSize(window, &fw, &fh);
      if (renderer.hasEnvironment() && fw > 0 && fh > 0) {
        RenderSettings shown = st.settings;
        if (!lightingShown)
          shown.material = display::Material::Reflect;  // until its lighting is made
        renderer.render(shown, fw, fh, firstShown ? dt : -1.0, 0);
        firstShown = true;
        v.readCursor(renderer, fw, fh);
        if (st.focusRequested) {
          // Focus on what the cursor shows (the sky, at infinity, or no cursor: unchanged).
          st.focusRequested = false;
          if (st.cursor.valid)
            if (const std::optional<float> d = renderer.readSceneDistance(st.cursor.x, st.cursor.y))
              st.settings.dof.focus = *d;
        }
      } else {
        glBindFramebuffer(GL_FRAMEBUFFER, 0);
        glViewport(0, 0, fw, fh);
        glClearColor(0.18f, 0.18f, 0.18f, 1);
        glClear(GL_COLOR_BUFFER_BIT);
      }
      ImGui_ImplOpenGL3_NewFrame();
      ImGui_ImplGlfw_NewFrame();
      ImGui::NewFrame();
      drawOverlay(v, renderer, frameMs, glName);
      ImGui::Render();
      ImGui_ImplOpenGL3_RenderDrawData(ImGui::GetDrawData());
      if (st.screenshotRequested && renderer.hasEnvironment()) {
        saveScreenshot(renderer, fw, fh, o.screenshotDir);
        st.screenshotRequested = false;
      }
      glfwSwapBuffers(window);

      if (ready && !script.step(window, st.reloads)) break;
    }
    code = v.exitCode;
  }
  if (!o.stateFile.empty()) {
    std::ofstream out(o.stateFile);
    out << describeStateJson(v.controls.state()) << "\n";
    if (!out) std::fprintf(stderr, "probe: %s: cannot write the state\n", o.stateFile.c_str());
  }
  glfwDestroyWindow(window);
  return code;
}

}  // namespace probe::preview
