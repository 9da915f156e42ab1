// render_bench: the previewer's renderer (apps/preview, probe::preview) frame by frame on a
// headless EGL context, pass by pass, beside a skybox-only frame run in the same process on the
// same data, with the previewer's Dear ImGui overlay drawn on top.
//
//   render_bench [--data ../shared/data] [--samples SOURCE/samples/probes] [--frames 30] [--warmup
//   5]
//                [--quick] [--size WxH]...
//
// For each resolution (1280x720 and 1920x1080 unless --size is given) and each case (a 1024-face
// cube map and the built-in sphere; the same cube map and the 100k-triangle dragon; the small
// samples/probes/sunset.exr at its own face size and the sphere), every configuration below is
// rendered into an RGBA8 framebuffer of our own with OutputKind::Display (no readback):
//
//   skybox only                      showMesh, bloom, autoExposure off
//   skybox + mesh
//   + bloom
//   + auto-exposure
//   full frame (+ split screen)      HDR | LDR split at 0.5
//   previewer frame (+ overlay)      and the ImGui overlay window (~20 lines, like drawOverlay)
//
// Each timed round renders every configuration twice, interleaved so that the machine's noise
// falls on all of them alike: once with profiling off and a single glFinish() at the end of the
// frame (the "frame ms" column: what the previewer pays), once with Renderer::setProfiling(true),
// which brackets each pass with glFinish() (the pass columns; their sum exceeds the frame, since
// every glFinish drains llvmpipe's pipeline). The overlay pass is timed with glFinish() before and
// after. Medians over the timed rounds after the warm-up rounds.
//
// The ImGui OpenGL 3 backend of Debian's imgui 1.86 loads GL through its own imgl3w loader
// (dlopen libGL.so.1, glXGetProcAddressARB). With glvnd, those entry points are libGLdispatch
// stubs that dispatch to whichever context is current on the thread, EGL's included, so the
// overlay runs on the same headless context as the renderer: no window, no X server.
#include <backends/imgui_impl_opengl3.h>
#include <epoxy/gl.h>
#include <imgui.h>

#include <array>
#include <cstdio>
#include <cstdlib>
#include <ctime>
#include <filesystem>
#include <string>
#include <utility>
#include <vector>

#include "bench_common.h"
#include "preview/environment.h"
#include "preview/gl/headless_context.h"
#include "preview/gl/objects.h"
#include "preview/mesh.h"
#include "preview/renderer.h"
#include "probe/core/error.h"
#include "support/paths.h"

namespace probe::bench {
namespace fs = std::filesystem;
namespace {

using preview::OutputKind;
using preview::RenderSettings;

struct Config {
  const char* name;
  bool mesh, bloom, autoExposure, split, overlay;
  bool streaks = false, flare = false,
       dof = false;  // off by default in the previewer: rows of their own
};

constexpr std::array<Config, 9> kConfigs{{
    {"skybox only", false, false, false, false, false},
    {"skybox + mesh", true, false, false, false, false},
    {"+ bloom", true, true, false, false, false},
    {"+ auto-exposure", true, true, true, false, false},
    {"full frame (+ split screen)", true, true, true, true, false},
    {"previewer frame (+ overlay)", true, true, true, true, true},
    {"skybox + streaks (4 directions)", false, false, false, false, false, true, false},
    {"skybox + lens flare (4 ghosts, halo)", false, false, false, false, false, false, true},
    {"skybox + depth of field (f/2.8)", false, false, false, false, false, false, false, true},
}};
constexpr std::size_t kFull = 4, kPreviewer = 5, kStreaks = 6, kFlare = 7, kDof = 8;

// Pass columns, in PassTimes order, then the overlay.
constexpr std::array<const char*, 9> kPassNames{{"skybox", "mesh", "bloom", "streaks", "flare",
                                                 "depth of field", "exposure", "tone map",
                                                 "overlay"}};

struct Case {
  std::string name;
  const preview::PreparedEnvironment* environment;
  const preview::MeshData* mesh;
};

struct Samples {
  std::vector<double> frame;
  std::array<std::vector<double>, kPassNames.size()> pass;
};

struct Result {
  double frame = 0;
  std::array<double, kPassNames.size()> pass{};
};

RenderSettings settingsFor(const Config& c) {
  RenderSettings s;  // the previewer's defaults: Fresnel material, ACES, default camera
  s.camera.yawDegrees = 30;
  s.camera.pitchDegrees = 10;
  s.showMesh = c.mesh;
  s.bloom = c.bloom;
  s.autoExposure = c.autoExposure;
  s.split = c.split;
  s.splitPosition = 0.5f;
  if (c.streaks) s.streaks.intensity = 0.1f;
  if (c.flare) s.flare.intensity = 0.1f;
  if (c.dof) s.dof.fNumber = 2.8f;
  return s;
}

// The previewer's overlay window (apps/preview/overlay.cpp, drawOverlay): 20 lines of text.
void drawOverlay(const RenderSettings& s, const Case& k, const preview::Renderer& renderer,
                 double frameMs, const std::string& glName) {
  const auto& m = s.materialParams;
  ImGui::SetNextWindowPos(ImVec2(10, 10), ImGuiCond_FirstUseEver);
  ImGui::SetNextWindowBgAlpha(0.6f);
  ImGui::Begin("probe preview", nullptr,
               ImGuiWindowFlags_AlwaysAutoResize | ImGuiWindowFlags_NoFocusOnAppearing);
  ImGui::Text("probe %d/%d: %s", 1, 2, fs::path(k.environment->path).filename().c_str());
  ImGui::Text("  %s, cube faces %d", k.environment->description.c_str(),
              k.environment->cube().size);
  ImGui::Text("mesh: %s (%zu triangles)", k.mesh->name.c_str(), k.mesh->triangleCount());
  ImGui::Separator();
  ImGui::Text("material (H): %s", display::materialName(s.material).data());
  ImGui::Text("colour (1 2 3): %.2f %.2f %.2f   reflect (R): %.2f", m.color.r, m.color.g, m.color.b,
              m.reflectFactor);
  ImGui::Text("eta (A): %.3f   eta rgb (5 6 7): %.3f %.3f %.3f", m.eta, m.etaRgb.r, m.etaRgb.g,
              m.etaRgb.b);
  ImGui::Text("fresnel bias/scale/power (B S P): %.2f %.2f %.2f", m.fresnelBias, m.fresnelScale,
              m.fresnelPower);
  ImGui::Separator();
  ImGui::Text("tone map (F2-F6): %s", display::toneMapName(s.toneMap).data());
  ImGui::Text("exposure (E): %+.2f stops%s", s.toneMapParams.exposureStops,
              s.autoExposure ? "  + auto (X)" : "  (auto off: X)");
  ImGui::Text("bloom (K O T): %s, intensity %.3f, threshold %.3g, %d levels",
              s.bloom ? "on" : "off", s.bloomIntensity, s.bloomThreshold, renderer.bloomLevels());
  ImGui::Text("streaks (U Y N): %s   lens flare (I 8 9): %s   depth of field (V Z F): %s",
              s.streaks.intensity > 0 ? "on" : "off", s.flare.intensity > 0 ? "on" : "off",
              s.dof.fNumber > 0 ? "on" : "off");
  ImGui::Text("split (D, Left/Right): %s at %.2f (HDR left, LDR right)", s.split ? "on" : "off",
              s.splitPosition);
  ImGui::Text("camera: yaw %.1f pitch %.1f distance %.2f", s.camera.yawDegrees,
              s.camera.pitchDegrees, s.camera.distance);
  ImGui::Text("field of view %.1f, near %.2f, far %.0f", s.camera.fovYDegrees, s.camera.nearPlane,
              s.camera.farPlane);
  ImGui::Separator();
  ImGui::Text("frame %.2f ms (%.0f fps)", frameMs, frameMs > 0 ? 1000.0 / frameMs : 0.0);
  ImGui::TextDisabled("%s", glName.c_str());
  ImGui::TextDisabled("F1 help, F12 screenshot");
  ImGui::TextDisabled("drag: orbit, right drag: zoom, wheel: distance");
  ImGui::TextDisabled("render_bench: headless EGL, no window");
  ImGui::End();
}

class Bench {
 public:
  Bench(preview::Renderer& renderer, std::string glName, int warmup, int frames)
      : renderer_(renderer), glName_(std::move(glName)), warmup_(warmup), frames_(frames) {}

  void use(const Case& k, int w, int h) {
    renderer_.setEnvironment(k.environment->cube(), k.environment->mips);
    if (k.environment->lighting) renderer_.setLighting(*k.environment->lighting);
    renderer_.setMesh(*k.mesh);
    target_.ensure(w, h, GL_RGBA8, false, GL_NEAREST);
  }

  // Pixels of the top-left 400 x 400 corner that the overlay changes: proof that ImGui drew.
  int overlayPixels(const Case& k, int w, int h) {
    use(k, w, h);
    const RenderSettings s = settingsFor(kConfigs[kFull]);
    const int n = std::min({400, w, h});
    auto corner = [&] {
      std::vector<unsigned char> rgba(static_cast<std::size_t>(n) * static_cast<std::size_t>(n) *
                                      4);
      glBindFramebuffer(GL_READ_FRAMEBUFFER, target_.framebuffer.get());
      glPixelStorei(GL_PACK_ALIGNMENT, 1);
      glReadPixels(0, h - n, n, n, GL_RGBA, GL_UNSIGNED_BYTE, rgba.data());
      glBindFramebuffer(GL_READ_FRAMEBUFFER, 0);
      return rgba;
    };
    renderer_.render(s, w, h, -1, target_.framebuffer.get(), OutputKind::Display);
    const auto without = corner();
    // An auto-resizing ImGui window is measured, not drawn, on its first frame: draw three.
    for (int i = 0; i < 3; ++i) {
      renderer_.render(s, w, h, -1, target_.framebuffer.get(), OutputKind::Display);
      overlay(s, k, w, h);
    }
    const auto with = corner();
    int changed = 0;
    for (std::size_t i = 0; i < with.size(); i += 4)
      if (with[i] != without[i] || with[i + 1] != without[i + 1] || with[i + 2] != without[i + 2])
        ++changed;
    return changed;
  }

  // The mesh pass alone (profiling on, "skybox + mesh") for each material.
  std::vector<double> meshPassByMaterial(const Case& k, int w, int h) {
    use(k, w, h);
    renderer_.setProfiling(true);
    const int count = static_cast<int>(display::Material::Count);
    std::vector<std::vector<double>> times(static_cast<std::size_t>(count));
    for (int round = 0; round < warmup_ + frames_; ++round)
      for (int m = 0; m < count; ++m) {
        RenderSettings s = settingsFor(kConfigs[1]);
        s.material = static_cast<display::Material>(m);
        renderer_.render(s, w, h, 1.0 / 60, target_.framebuffer.get(), OutputKind::Display);
        if (round >= warmup_)
          times[static_cast<std::size_t>(m)].push_back(renderer_.lastPassTimes().mesh);
      }
    renderer_.setProfiling(false);
    std::vector<double> out;
    for (auto& t : times) out.push_back(median(t));
    return out;
  }

  std::array<Result, kConfigs.size()> run(const Case& k, int w, int h) {
    use(k, w, h);
    std::array<Samples, kConfigs.size()> samples;
    for (int round = 0; round < warmup_ + frames_; ++round)
      for (std::size_t c = 0; c < kConfigs.size(); ++c) {
        const bool keep = round >= warmup_;
        const RenderSettings s = settingsFor(kConfigs[c]);
        // Profiling off: what the previewer pays, one glFinish at the end (the previewer's swap).
        renderer_.setProfiling(false);
        glFinish();
        const auto t0 = Clock::now();
        renderer_.render(s, w, h, 1.0 / 60, target_.framebuffer.get(), OutputKind::Display);
        if (kConfigs[c].overlay) overlay(s, k, w, h);
        glFinish();
        const double frameMs = secondsSince(t0) * 1e3;
        lastFrameMs_ = frameMs;
        // Profiling on: each pass between glFinish() calls.
        renderer_.setProfiling(true);
        renderer_.render(s, w, h, 1.0 / 60, target_.framebuffer.get(), OutputKind::Display);
        const preview::PassTimes p = renderer_.lastPassTimes();
        double overlayMs = 0;
        if (kConfigs[c].overlay) {
          glFinish();
          const auto t1 = Clock::now();
          overlay(s, k, w, h);
          glFinish();
          overlayMs = secondsSince(t1) * 1e3;
        }
        if (!keep) continue;
        Samples& d = samples[c];
        d.frame.push_back(frameMs);
        const std::array<double, kPassNames.size()> passes{
            p.skybox, p.mesh, p.bloom, p.streaks, p.flare, p.dof, p.exposure, p.toneMap, overlayMs};
        for (std::size_t i = 0; i < passes.size(); ++i) d.pass[i].push_back(passes[i]);
      }
    renderer_.setProfiling(false);
    preview::gl::checkError("benchmark frames");
    std::array<Result, kConfigs.size()> out;
    for (std::size_t c = 0; c < kConfigs.size(); ++c) {
      out[c].frame = median(samples[c].frame);
      for (std::size_t i = 0; i < kPassNames.size(); ++i)
        out[c].pass[i] = median(samples[c].pass[i]);
    }
    return out;
  }

 private:
  void overlay(const RenderSettings& s, const Case& k, int w, int h) {
    ImGuiIO& io = ImGui::GetIO();
    io.DisplaySize = ImVec2(static_cast<float>(w), static_cast<float>(h));
    io.DisplayFramebufferScale = ImVec2(1, 1);
    io.DeltaTime = 1.0f / 60;
    ImGui_ImplOpenGL3_NewFrame();
    ImGui::NewFrame();
    drawOverlay(s, k, renderer_, lastFrameMs_, glName_);
    ImGui::Render();
    glBindFramebuffer(GL_FRAMEBUFFER, target_.framebuffer.get());
    ImGui_ImplOpenGL3_RenderDrawData(ImGui::GetDrawData());
  }

  preview::Renderer& renderer_;
  std::string glName_;
  int warmup_, frames_;
  preview::gl::RenderTarget target_;
  double lastFrameMs_ = 0;
};

void printTable(const Case& k, int w, int h, const std::array<Result, kConfigs.size()>& r,
                int frames) {
  const double base = r[0].frame;
  std::printf(
      "\n%s at %d x %d (median of %d frames; frame: profiling off; passes: profiling on)\n\n",
      k.name.c_str(), w, h, frames);
  std::printf("| configuration | frame ms | x skybox only | fps |");
  for (const char* p : kPassNames) std::printf(" %s ms |", p);
  std::printf("\n|---|---:|---:|---:|");
  for (std::size_t i = 0; i < kPassNames.size(); ++i) std::printf("---:|");
  std::printf("\n");
  for (std::size_t c = 0; c < kConfigs.size(); ++c) {
    std::printf("| %s | %.2f | %.2f | %.1f |", kConfigs[c].name, r[c].frame, r[c].frame / base,
                1000.0 / r[c].frame);
    for (std::size_t i = 0; i < kPassNames.size(); ++i) std::printf(" %.2f |", r[c].pass[i]);
    std::printf("\n");
  }
  // The passes of the previewer's frame alone, against the skybox-only frame.
  std::printf(
      "\nPasses of the previewer frame (profiling on) against the skybox-only frame (%.2f ms):\n\n",
      base);
  std::printf("| pass | median ms | x skybox-only frame |\n|---|---:|---:|\n");
  double sum = 0;
  for (std::size_t i = 0; i < kPassNames.size(); ++i) {
    const double ms = r[kPreviewer].pass[i];
    sum += ms;
    std::printf("| %s | %.2f | %.2f |\n", kPassNames[i], ms, ms / base);
  }
  std::printf("| sum of passes | %.2f | %.2f |\n", sum, sum / base);
  const double full = r[kFull].frame / base, previewer = r[kPreviewer].frame / base;
  // Issue 14's rule: at most 2.5x a skybox-only frame, 4x with the 100k-triangle dragon.
  const double rule = k.mesh->triangleCount() >= 100000 ? 4.0 : 2.5;
  std::printf(
      "\nWhole frame / skybox-only frame: %.2fx without the overlay, %.2fx with it "
      "(%.1f fps); rule <= %.1fx: %s (mesh %s, back faces %s)\n",
      full, previewer, 1000.0 / r[kPreviewer].frame, rule,
      previewer <= rule ? "HOLDS" : (full <= rule ? "holds without the overlay only" : "FAILS"),
      k.mesh->closed ? "closed" : "open", k.mesh->closed ? "culled" : "drawn");
  // Issue 14: streaks, lens flare and depth of field each cost under 1x a skybox-only frame.
  for (std::size_t c : {kStreaks, kFlare, kDof}) {
    const double extra = r[c].frame - base;
    const double own = c == kDof ? r[c].pass[5] : r[c].pass[c == kStreaks ? 3 : 4] + r[c].pass[2];
    std::printf(
        "%s: +%.2f ms over the skybox-only frame = %.2fx it (its own passes %.2f ms%s); rule < 1x: "
        "%s\n",
        kConfigs[c].name, extra, extra / base, own,
        c == kDof ? "" : ", with their downsample of the bright pass, which the scene passes write",
        extra / base < 1.0 ? "HOLDS" : "FAILS");
  }
}

std::array<int, 2> parseSize(const std::string& text) {
  int w = 0, h = 0;
  if (std::sscanf(text.c_str(), "%dx%d", &w, &h) != 2 || w <= 0 || h <= 0)
    throw Error("--size " + text + ": WIDTHxHEIGHT");
  return {w, h};
}

}  // namespace
}  // namespace probe::bench

int main(int argc, char** argv) {
  using namespace probe;
  using namespace probe::bench;
  std::setvbuf(stdout, nullptr, _IOLBF, 0);  // a table at a time when piped into a file
  try {
    fs::path data = test::sharedData();
    fs::path samplesDir = fs::path(PROBE_SAMPLES_DIR) / "probes";
    int frames = 30, warmup = 5;
    std::vector<std::array<int, 2>> sizes;
    for (int i = 1; i < argc; ++i) {
      const std::string a = argv[i];
      if (a == "--data" && i + 1 < argc)
        data = argv[++i];
      else if (a == "--samples" && i + 1 < argc)
        samplesDir = argv[++i];
      else if (a == "--frames" && i + 1 < argc)
        frames = std::max(1, std::atoi(argv[++i]));
      else if (a == "--warmup" && i + 1 < argc)
        warmup = std::max(0, std::atoi(argv[++i]));
      else if (a == "--size" && i + 1 < argc)
        sizes.push_back(parseSize(argv[++i]));
      else if (a == "--quick") {
        frames = 7;
        warmup = 2;
      } else {
        std::fprintf(stderr,
                     "usage: render_bench [--data DIR] [--samples DIR] [--frames N] "
                     "[--warmup N] [--quick] [--size WxH]...\n");
        return 2;
      }
    }
    if (sizes.empty()) sizes = {{1280, 720}, {1920, 1080}};

    // Everything from files first (no GL), then the context.
    preview::EnvironmentOptions big;
    big.faceSize = 1024;  // what a 4096-wide lat-long gives (W / 4); the shared ones are 512 wide
    big.lighting = true;  // the pbr and chrome-grey rows
    const preview::PreparedEnvironment forest =
        preview::prepareEnvironment((data / "probes" / "latlong" / "forest.exr").string(), big);
    preview::EnvironmentOptions small;
    small.lighting = true;
    const preview::PreparedEnvironment sunset =
        preview::prepareEnvironment((samplesDir / "sunset.exr").string(), small);
    const preview::MeshData sphere = preview::meshByName("sphere");
    const preview::MeshData dragon =
        preview::loadMesh(data / "meshes" / "dragon.obj");  // closed: culled

    preview::gl::HeadlessContext context;
    const std::string glName = preview::gl::describeCurrentContext();
    std::time_t now = std::time(nullptr);
    char date[32];
    std::strftime(date, sizeof date, "%Y-%m-%d", std::localtime(&now));
    std::printf("render_bench, %s\nGL: %s\nEGL platform: %s\n", date, glName.c_str(),
                context.platform().c_str());
    if (const char* t = std::getenv("LP_NUM_THREADS")) std::printf("LP_NUM_THREADS=%s\n", t);

    preview::Renderer renderer;

    IMGUI_CHECKVERSION();
    ImGui::CreateContext();
    ImGui::GetIO().IniFilename = nullptr;
    ImGui::StyleColorsDark();
    if (!ImGui_ImplOpenGL3_Init("#version 330 core"))
      throw Error(
          "ImGui_ImplOpenGL3_Init failed on the EGL context (its imgl3w loader found no GL)");
    std::printf("overlay: Dear ImGui %s, OpenGL 3 backend on the same headless EGL context\n",
                ImGui::GetVersion());

    const std::vector<Case> cases{
        {"forest.exr (1024 faces) + sphere (" + std::to_string(sphere.triangleCount()) +
             " triangles)",
         &forest, &sphere},
        {"forest.exr (1024 faces) + dragon (" + std::to_string(dragon.triangleCount()) +
             " triangles)",
         &forest, &dragon},
        {"samples sunset.exr (" + std::to_string(sunset.cube().size) + " faces) + sphere", &sunset,
         &sphere},
    };
    std::printf("environments: %s -> %d faces, %zu mip levels; %s -> %d faces, %zu levels\n",
                forest.description.c_str(), forest.cube().size, forest.mips.size(),
                sunset.description.c_str(), sunset.cube().size, sunset.mips.size());
    std::printf(
        "warm-up %d rounds, %d timed rounds; each round renders every configuration with "
        "profiling off, then on\n",
        warmup, frames);

    Bench bench(renderer, glName, warmup, frames);
    bool first = true;
    for (const auto& [w, h] : sizes) {
      std::printf("\n## %d x %d\n", w, h);
      if (std::exchange(first, false))
        std::printf("\noverlay check: ImGui changed %d pixels of the top-left corner\n",
                    bench.overlayPixels(cases[0], w, h));
      for (const Case& k : cases) printTable(k, w, h, bench.run(k, w, h), frames);
      const std::vector<double> byMaterial = bench.meshPassByMaterial(cases[0], w, h);
      std::printf(
          "\nMesh pass by material, %s at %d x %d (profiling on, skybox + mesh):\n\n"
          "| material | cube-map taps per pixel | mesh ms |\n|---|---:|---:|\n",
          cases[0].name.c_str(), w, h);
      for (std::size_t m = 0; m < byMaterial.size(); ++m) {
        const auto material = static_cast<display::Material>(m);
        // pbr at its default roughness 0.3 reads the prefiltered chain (trilinear) and the DFG
        // table and sums 9 SH terms; chrome-grey draws two balls (the chrome also reads the probe).
        const char* taps = material == display::Material::Fresnel      ? "2"
                           : material == display::Material::Dispersion ? "4"
                           : material == display::Material::Pbr        ? "2 + SH"
                           : material == display::Material::ChromeGrey ? "3 / 2 + SH, two balls"
                                                                       : "1";
        std::printf("| %s | %s | %.2f |\n", display::materialName(material).data(), taps,
                    byMaterial[m]);
      }
    }

    ImGui_ImplOpenGL3_Shutdown();
    ImGui::DestroyContext();
    return 0;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "render_bench: %s\n", e.what());
    return 1;
  }
}
