// `probe render` (headless, EGL) and `probe preview` (a GLFW window under xvfb-run) end to end:
// outputs, the values synthetic key presses change, and one clear line for bad input.
#include <OpenColorIO/OpenColorIO.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <glm/vec3.hpp>
#include <map>
#include <nlohmann/json.hpp>
#include <optional>
#include <thread>

#include "probe/core/image_io.h"
#include "probe/display/metering.h"
#include "probe/display/tonemap.h"
#include "probe/layout/convert.h"
#include "probe/layout/cubemap.h"
#include "probe/layout/probe_file.h"
#include "support/paths.h"
#include "support/run.h"
#include "support/temp_dir.h"

namespace probe {
namespace {

namespace fs = std::filesystem;
using test::runProbe;

const std::string kSunset = std::string(PROBE_SOURCE_DIR) + "/samples/probes/sunset.exr";
// A window on a virtual display. The X authority file lives in the test's own directory: without
// -f, xvfb-run makes a temporary directory of its own, and its cleanup sometimes fails when runs
// overlap ("xvfb-run: error: problem while cleaning up temporary directory", exit 5), which is
// the wrapper's line, not probe's.
std::vector<std::string> xvfb(const test::TempDir& dir) {
  return {"xvfb-run", "-a", "-f", (dir / "Xauthority").string(), "-s", "-screen 0 1280x1024x24"};
}

// The screenshots a preview run wrote into `shots` with extension `ext`, in the order it took
// them (by the number their name ends with).
std::vector<fs::path> screenshots(const fs::path& shots, const std::string& ext = ".png") {
  std::map<int, fs::path> byNumber;
  for (const auto& e : fs::directory_iterator(shots))
    if (e.path().extension() == ext) {
      const std::string name = e.path().stem().string();
      byNumber[std::stoi(name.substr(name.rfind('-') + 1))] = e.path();
    }
  std::vector<fs::path> out;
  for (const auto& [n, path] : byNumber) out.push_back(path);
  return out;
}

// One bounded preview run's scratch directory: its screenshots folder, its state file, and the
// wrapper that runs it (a timeout, then a virtual display).
struct PreviewRun {
  test::TempDir dir;
  fs::path shots = dir / "shots";
  fs::path state = dir / "state.json";
  std::vector<std::string> wrapper;
  explicit PreviewRun(int seconds = 60) : wrapper{"timeout", std::to_string(seconds)} {
    fs::create_directories(shots);
    for (const std::string& a : xvfb(dir)) wrapper.push_back(a);
  }
  nlohmann::json stateJson() const {
    std::ifstream in(state);
    return nlohmann::json::parse(in);
  }
  // The sunset probe in a hidden 320 x 200 window for two frames after `script`, writing the
  // state file and screenshots here; `extra` adds options.
  test::RunResult play(const std::string& script,
                       const std::vector<std::string>& extra = {}) const {
    std::vector<std::string> args = {
        "preview",      kSunset,    "--hidden",     "--size",       "320x200",
        "--frames",     "2",        "--state-file", state.string(), "--screenshot-dir",
        shots.string(), "--script", script};
    args.insert(args.end(), extra.begin(), extra.end());
    return runProbe(args, wrapper);
  }
};

// `probe render` of the sunset probe to a 320 x 200 linear EXR named `name` in `dir`, with
// `args` added; the image it wrote.
Image renderSunsetExr(const test::TempDir& dir, const std::string& name,
                      const std::vector<std::string>& args) {
  const fs::path out = dir / (name + ".exr");
  std::vector<std::string> all = {"render", kSunset, "-o", out.string(), "--size", "320x200", "-q"};
  all.insert(all.end(), args.begin(), args.end());
  const auto r = runProbe(all);
  EXPECT_EQ(r.exitCode, 0) << r.err;
  return readImage(out);
}

// Samples whose codes differ between two screenshots of one size.
std::size_t differingSamples(const fs::path& x, const fs::path& y) {
  const CodeImage a = readCodeImage(x), b = readCodeImage(y);
  std::size_t n = 0;
  for (std::size_t i = 0; i < std::min(a.sampleCount(), b.sampleCount()); ++i)
    n += a.code(i) != b.code(i);
  return n;
}

void expectOneErrorLine(const test::RunResult& r, const std::string& mustContain) {
  EXPECT_NE(r.exitCode, 0);
  const auto lines = r.errLines();
  ASSERT_EQ(lines.size(), 1u) << r.err;
  EXPECT_NE(lines[0].find(mustContain), std::string::npos) << lines[0];
}

TEST(RenderCli, WritesATonemappedPngAndALinearExr) {
  test::TempDir dir;
  const fs::path png = dir / "view.png", exr = dir / "view.exr";
  auto r = runProbe(
      {"render", kSunset, "-o", png.string(), "--size", "320x180", "--material", "reflect"});
  ASSERT_EQ(r.exitCode, 0) << r.err;
  EXPECT_NE(r.out.find("320 x 180"), std::string::npos) << r.out;
  const Image shown = readImage(png);
  EXPECT_EQ(shown.width, 320);
  EXPECT_EQ(shown.height, 180);
  r = runProbe({"render", kSunset, "-o", exr.string(), "--size", "320x180", "--bloom", "0"});
  ASSERT_EQ(r.exitCode, 0) << r.err;
  const Image hdr = readImage(exr);
  float most = 0;
  for (float v : hdr.pixels) most = std::max(most, v);
  // The sunset's sun is about 10^3 over the median: the linear output keeps it.
  EXPECT_GT(most, 10.0f) << "the EXR was clipped";
  // Nothing but the outputs is left in the folder (no temporary files).
  int files = 0;
  for (const auto& e : fs::directory_iterator(dir.path())) {
    (void)e;
    ++files;
  }
  EXPECT_EQ(files, 2);
}

TEST(RenderCli, TheSplitScreenAndEveryToneMapRender) {
  test::TempDir dir;
  for (const char* op : {"seed", "reinhard", "aces", "neutral", "linear", "false-colour"}) {
    const fs::path out = dir / (std::string(op) + ".png");
    const auto r =
        runProbe({"render", kSunset, "-o", out.string(), "--size", "160x90", "--tonemap", op,
                  "--split", "0.4", "--mesh", "torus", "--camera", "30,20,3.5", "--auto-exposure"});
    EXPECT_EQ(r.exitCode, 0) << op << ": " << r.err;
    EXPECT_TRUE(fs::exists(out)) << op;
  }
  const fs::path ocio = dir / "ocio.png";
  const auto r =
      runProbe({"render", kSunset, "-o", ocio.string(), "--size", "160x90", "--tonemap", "ocio",
                "--ocio-config", std::string(PROBE_SOURCE_DIR) + "/samples/ocio/config.ocio",
                "--view", "Log"});
  EXPECT_EQ(r.exitCode, 0) << r.err;
  EXPECT_NE(r.out.find("sRGB / Log"), std::string::npos) << r.out;
}

TEST(RenderCli, EveryToneMapAndTheSplitScreenWriteTheirCpuTwinsPixels) {
  // A sky of 16 above the horizon and 1/16 below (values on both sides of 1, log-average 1),
  // rendered at --raw-exposure -2 with no bloom. Left of the divider (HDR) the corners are the
  // tone-mapped sky; right of it, the 8-bit photograph at the probe's metered exposure m: 16 2^m
  // clips to 1, 1/16 2^m rounds to a few codes, each divided by 2^m again, then tone-mapped. Every
  // corner's 8-bit code against display::applyToneMap and displayEncode, within 1 code.
  test::TempDir dir;
  const std::string sky = (dir / "sky.exr").string();
  Image latlong(256, 128, 3);
  for (int y = 0; y < 128; ++y)
    for (int x = 0; x < 256; ++x)
      for (int c = 0; c < 3; ++c) latlong.at(x, y, c) = y < 64 ? 16.0f : 1.0f / 16;
  writeImage(sky, latlong);
  // The metered exposure, made as the renderer's loader makes it.
  const LoadedProbe probe = loadProbe(sky);
  const float m = display::meterEnvironment(
      cubemapMipChain(convertToCubemap(probe.environment(), probe.defaultFaceSize())));
  auto photograph = [&](float v) {
    const float x = std::min(1.0f, v * std::exp2(m));
    return std::round(x * 255.0f) / 255.0f * std::exp2(-m);
  };
  std::printf("metered %.4f stops; the photograph holds %.4f and %.5f\n", m, photograph(16),
              photograph(1.0f / 16));
  EXPECT_LT(photograph(16), 8.0f);              // clipped
  EXPECT_NE(photograph(1.0f / 16), 1.0f / 16);  // quantised
  for (const char* op : {"seed", "reinhard", "aces", "neutral", "linear", "false-colour"}) {
    const fs::path out = dir / (std::string(op) + ".png");
    const auto r = runProbe({"render", sky, "-o", out.string(), "--size", "160x90", "--tonemap", op,
                             "--split", "0.5", "--raw-exposure", "--exposure", "-2", "--bloom", "0",
                             "--camera", "0,0,3", "--material", "reflect"});
    ASSERT_EQ(r.exitCode, 0) << op << ": " << r.err;
    const CodeImage codes = readCodeImage(out);
    display::ToneMapParams params;
    params.exposureStops = -2;
    const auto op_ = display::parseToneMap(op);
    ASSERT_TRUE(op_);
    auto expected = [&](float v) {
      return std::lround(
          255.0f * display::displayEncode(display::applyToneMap(*op_, params, glm::vec3(v))).g);
    };
    struct Corner {
      int x, y;
      float value;
      const char* what;
    };
    const int w = codes.width, h = codes.height;
    for (const Corner& c :
         {Corner{2, 2, 16.0f, "HDR sky"}, Corner{2, h - 3, 1.0f / 16, "HDR ground"},
          Corner{w - 3, 2, photograph(16.0f), "LDR sky"},
          Corner{w - 3, h - 3, photograph(1.0f / 16), "LDR ground"}}) {
      const long got = codes.at(c.x, c.y, 1), want = expected(c.value);
      EXPECT_LE(std::abs(got - want), 1)
          << op << " " << c.what << ": code " << got << ", want " << want;
    }
    // The two sides differ where the photograph clipped (the sky), unless the curve clips both.
    if (expected(16.0f) != expected(photograph(16.0f))) {
      EXPECT_NE(codes.at(2, 2, 1), codes.at(w - 3, 2, 1)) << op;
    }
  }
}

TEST(RenderCli, OcioViewsWriteWhatOpenColorIOsCpuProcessorGives) {
  // The same two-valued sky through the sample config's views: each corner's code is OCIO's own
  // CPU processor applied to the exposed value (clamped to the 8-bit target), within 1 code.
  namespace OCIO = OCIO_NAMESPACE;
  test::TempDir dir;
  const std::string sky = (dir / "sky.exr").string();
  Image latlong(64, 32, 3);
  for (int y = 0; y < 32; ++y)
    for (int x = 0; x < 64; ++x)
      for (int c = 0; c < 3; ++c) latlong.at(x, y, c) = y < 16 ? 3.0f : 0.05f;
  writeImage(sky, latlong);
  const std::string config = std::string(PROBE_SOURCE_DIR) + "/samples/ocio/config.ocio";
  auto cfg = OCIO::Config::CreateFromFile(config.c_str());
  for (const char* view : {"Standard", "Log"}) {
    const fs::path out = dir / (std::string(view) + ".png");
    const auto r = runProbe({"render",         sky,          "-o",
                             out.string(),     "--size",     "96x64",
                             "--tonemap",      "ocio",       "--ocio-config",
                             config,           "--view",     view,
                             "--raw-exposure", "--exposure", "-1",
                             "--bloom",        "0",          "--camera",
                             "0,0,3",          "--material", "reflect"});
    ASSERT_EQ(r.exitCode, 0) << view << ": " << r.err;
    auto transform = OCIO::DisplayViewTransform::Create();
    transform->setSrc(OCIO::ROLE_SCENE_LINEAR);
    transform->setDisplay("sRGB");
    transform->setView(view);
    auto cpu = cfg->getProcessor(transform)->getDefaultCPUProcessor();
    auto expected = [&](float v) {
      float rgb[3] = {v * 0.5f, v * 0.5f, v * 0.5f};  // exposure -1
      cpu->applyRGB(rgb);
      return std::lround(255.0f * std::clamp(rgb[1], 0.0f, 1.0f));
    };
    const CodeImage codes = readCodeImage(out);
    for (auto [y, v] : {std::pair{2, 3.0f}, std::pair{codes.height - 3, 0.05f}}) {
      const long got = codes.at(2, y, 1), want = expected(v);
      EXPECT_LE(std::abs(got - want), 1)
          << view << " value " << v << ": code " << got << ", want " << want;
    }
  }
}

TEST(RenderCli, EightBitProbeIsDecodedToLinear) {
  // A uniform 8-bit lat-long of code 128: the linear framebuffer's sky (the corner, away from the
  // object) is the decoded value, sRGB 0.2158605 by default and 128 / 255 with --input-transfer
  // linear. Tolerance: half output (2.4e-4 relative) and OCIO's continuous sRGB (2.5e-4).
  test::TempDir dir;
  CodeImage codes(64, 32, 3, 8);
  for (uint16_t& c : codes.codes) c = 128;
  writeCodeImage(dir / "grey.png", codes);
  struct Case {
    std::vector<std::string> extra;
    double want;
    std::string says;
  };
  const double srgb128 = std::pow((128 / 255.0 + 0.055) / 1.055, 2.4);
  const std::vector<Case> cases = {
      {{}, srgb128, "  input      8-bit codes decoded as sRGB (the default for integer files"},
      {{"--input-transfer", "linear"},
       128 / 255.0,
       "  input      8-bit codes decoded as linear (given)"},
  };
  for (const Case& c : cases) {
    std::vector<std::string> args = {"render",  (dir / "grey.png").string(),
                                     "-o",      (dir / "view.exr").string(),
                                     "--size",  "64x36",
                                     "--bloom", "0"};
    args.insert(args.end(), c.extra.begin(), c.extra.end());
    const auto r = runProbe(args);
    ASSERT_EQ(r.exitCode, 0) << r.err;
    EXPECT_NE(r.out.find(c.says), std::string::npos) << r.out;
    const Image hdr = readImage(dir / "view.exr");
    EXPECT_NEAR(hdr.at(0, 0, 1), c.want, 1e-3 * c.want) << r.out;
  }
  const auto r = runProbe({"render", (dir / "grey.png").string(), "-o", (dir / "bad.exr").string(),
                           "--input-transfer", "gamma:0"});
  expectOneErrorLine(r, "--input-transfer 'gamma:0': the gamma must be from 0.1 to 10");
  EXPECT_FALSE(fs::exists(dir / "bad.exr"));
}

TEST(RenderCli, AMirrorBallIsReadWithItsCameraModel) {
  // The sunset made into a ball photographed from 3 diameters (the file says so in
  // probe:ballDistance): rendered as read (perspective), the view is the sunset's own render;
  // read orthographically (--ball-distance 0), directions near the rim are degrees off.
  test::TempDir dir;
  const std::string ball = (dir / "ball.exr").string();
  ASSERT_EQ(runProbe({"convert", kSunset, "--to", "mirrorball", "--ball-distance", "3", "--size",
                      "512", "-o", ball})
                .exitCode,
            0);
  auto render = [&](const std::string& probe, std::vector<std::string> extra, std::string* report) {
    const std::string out = (dir / "view.exr").string();
    std::vector<std::string> args = {"render",   probe,     "-o",          out,
                                     "--size",   "160x90",  "--bloom",     "0",
                                     "--camera", "30,10,3", "--face-size", "128"};
    args.insert(args.end(), extra.begin(), extra.end());
    const auto r = runProbe(args);
    EXPECT_EQ(r.exitCode, 0) << r.err;
    if (report) *report = r.out;
    return readImage(out);
  };
  auto rms = [](const Image& a, const Image& b) {
    double num = 0, den = 0;
    for (std::size_t i = 0; i < a.pixels.size(); ++i) {
      if (i % 4 == 3) continue;
      num += (a.pixels[i] - b.pixels[i]) * (a.pixels[i] - b.pixels[i]);
      den += b.pixels[i] * b.pixels[i];
    }
    return std::sqrt(num / den);
  };
  std::string asRead, flat;
  const Image truth = render(kSunset, {}, nullptr);
  const Image perspective = render(ball, {}, &asRead);
  const Image orthographic = render(ball, {"--ball-distance", "0"}, &flat);
  EXPECT_NE(
      asRead.find(
          "mirror ball: perspective, camera at 3.0 ball diameters (the file's probe:ballDistance)"),
      std::string::npos)
      << asRead;
  EXPECT_NE(flat.find("mirror ball: orthographic (--ball-distance 0)"), std::string::npos) << flat;
  const double ep = rms(perspective, truth), eo = rms(orthographic, truth);
  std::printf(
      "relative RMS against the sunset's own render: %.4f read as a perspective ball, %.4f "
      "orthographic\n",
      ep, eo);
  // The ball holds the sunset at its resolution (512 px), the rest is resampling: a few percent.
  EXPECT_LT(ep, 0.05);
  EXPECT_GT(eo, 2 * ep);
  const auto r =
      runProbe({"render", kSunset, "-o", (dir / "x.exr").string(), "--ball-distance", "3"});
  expectOneErrorLine(r, "are for mirror balls");
}

TEST(RenderCli, PbrAndChromeGreyAreLitByThePrefilteredProbe) {
  // A uniform sky of radiance 2, rendered linear at exposure 0: a white rough metal vanishes
  // into it (the white furnace, end to end), and chrome-grey shows a ball of 0.6 x 2 at its
  // centre on the left and one of 0.18 x 2 on the right.
  test::TempDir dir;
  const std::string sky = (dir / "sky.exr").string();
  Image uniform(64, 32, 3);
  std::fill(uniform.pixels.begin(), uniform.pixels.end(), 2.0f);
  writeImage(sky, uniform);
  auto render = [&](std::vector<std::string> extra, std::string* report) {
    const std::string out = (dir / "view.exr").string();
    std::vector<std::string> args = {"render", sky,       "-o", out,        "--size",
                                     "192x96", "--bloom", "0",  "--camera", "0,0,3"};
    args.insert(args.end(), extra.begin(), extra.end());
    const auto r = runProbe(args);
    EXPECT_EQ(r.exitCode, 0) << r.err;
    if (report) *report = r.out;
    return readImage(out);
  };
  std::string report;
  const Image furnace = render(
      {"--material", "pbr", "--roughness", "0.6", "--metallic", "1", "--color", "1,1,1"}, &report);
  EXPECT_NE(report.find("lighting   GGX chain of 2 levels from 16-texel faces"), std::string::npos)
      << report;
  double worst = 0;
  for (std::size_t i = 0; i < furnace.pixels.size(); ++i)
    if (furnace.channels < 4 || i % 4 != 3)
      worst = std::max(worst, std::abs(double(furnace.pixels[i]) - 2.0));
  std::printf("white furnace: worst |value - 2| %.5f\n", worst);
  EXPECT_LT(worst, 2 * 3.0 / 1024);  // half-float rounding of values near 2

  const Image balls = render({"--material", "chrome-grey"}, nullptr);
  const int row = balls.height / 2;
  int chromeAt = -1, greyAt = -1;
  for (int x = 0; x < balls.width; ++x) {
    const float v = balls.at(x, row, 1);
    if (std::abs(v - 1.2f) < 0.02f && chromeAt < 0) chromeAt = x;
    if (std::abs(v - 0.36f) < 0.004f && greyAt < 0) greyAt = x;
  }
  std::printf("chrome ball from x %d, grey ball from x %d (of %d)\n", chromeAt, greyAt,
              balls.width);
  EXPECT_GE(chromeAt, 0);
  EXPECT_GT(greyAt, chromeAt);
  EXPECT_GT(greyAt, balls.width / 2);
}

TEST(RenderCli, BadInputGetsOneLineAndNoOutput) {
  test::TempDir dir;
  const fs::path out = dir / "out.png";
  const fs::path corrupt = dir / "corrupt.exr";
  std::ofstream(corrupt) << "this is not an OpenEXR file at all";
  const fs::path badMesh = dir / "bad.obj";
  std::ofstream(badMesh) << "v 1 2\nf 1 2 9 9\nthis is nonsense\n";
  const fs::path badGlb = dir / "bad.glb";
  std::ofstream(badGlb) << "glTF\x02garbage";

  expectOneErrorLine(runProbe({"render", (dir / "missing.exr").string(), "-o", out.string()}),
                     "missing.exr");
  expectOneErrorLine(runProbe({"render", corrupt.string(), "-o", out.string()}), "corrupt.exr");
  expectOneErrorLine(
      runProbe({"render", kSunset, "-o", out.string(), "--mesh", (dir / "none.obj").string()}),
      "none.obj");
  expectOneErrorLine(runProbe({"render", kSunset, "-o", out.string(), "--mesh", badMesh.string()}),
                     "bad.obj");
  expectOneErrorLine(runProbe({"render", kSunset, "-o", out.string(), "--mesh", badGlb.string()}),
                     "bad.glb");
  expectOneErrorLine(runProbe({"render", kSunset, "-o", out.string(), "--tonemap", "filmic"}),
                     "aces");
  expectOneErrorLine(runProbe({"render", kSunset, "-o", out.string(), "--material", "gold"}),
                     "chrome-grey");
  expectOneErrorLine(
      runProbe({"render", kSunset, "-o", out.string(), "--material", "pbr", "--roughness", "1.5"}),
      "--roughness");
  expectOneErrorLine(runProbe({"render", kSunset, "-o", out.string(), "--streak-count", "1"}),
                     "--streak-count");
  expectOneErrorLine(runProbe({"render", kSunset, "-o", out.string(), "--streaks", "-1"}),
                     "--streaks");
  expectOneErrorLine(runProbe({"render", kSunset, "-o", out.string(), "--flare-ghosts", "9"}),
                     "--flare-ghosts");
  expectOneErrorLine(runProbe({"render", kSunset, "-o", out.string(), "--flare-halo", "2"}),
                     "--flare-halo");
  expectOneErrorLine(runProbe({"render", kSunset, "-o", out.string(), "--aperture", "0.2"}),
                     "--aperture");
  expectOneErrorLine(
      runProbe({"render", kSunset, "-o", out.string(), "--aperture", "2", "--focus", "-1"}),
      "--focus");
  expectOneErrorLine(runProbe({"render", kSunset, "-o", (dir / "out.bmp").string()}), "out.bmp");
  expectOneErrorLine(runProbe({"render", kSunset, "-o", out.string(), "--size", "0x5"}), "--size");
  expectOneErrorLine(runProbe({"render", kSunset, "-o", out.string(), "--tonemap", "ocio",
                               "--ocio-config", (dir / "none.ocio").string()}),
                     "none.ocio");
  // The read limits every reading command takes (issue 27): a probe over them is refused by name.
  expectOneErrorLine(runProbe({"render", kSunset, "-o", out.string(), "--max-pixels", "1000"}),
                     "sunset.exr");
  expectOneErrorLine(runProbe({"render", kSunset, "-o", out.string(), "--max-memory", "1K"}),
                     "sunset.exr");
  expectOneErrorLine(runProbe({"render", kSunset, "-o", out.string(), "--from", "globe"}),
                     "latlong, angular, mirrorball, vcross, hcross, cube, hstrip, faces or ktx2");
  EXPECT_FALSE(fs::exists(out));
  // And preview: the only probe refused, the window closes with that one line.
  std::vector<std::string> bounded = {"timeout", "60"};
  for (const std::string& a : xvfb(dir)) bounded.push_back(a);
  expectOneErrorLine(runProbe({"preview", kSunset, "--hidden", "--size", "160x100", "--frames", "2",
                               "--max-pixels", "1000"},
                              bounded),
                     "sunset.exr");
}

TEST(PreviewCli, SyntheticKeyPressesChangeTheValues) {
  test::TempDir dir;
  const fs::path state = dir / "state.json";
  const std::string studio = std::string(PROBE_SOURCE_DIR) + "/samples/probes/studio.exr";
  const auto r =
      runProbe({"preview", kSunset, studio, "--hidden", "--size", "320x200", "--frames", "3",
                "--state-file", state.string(), "--screenshot-dir", dir.path().string(), "--script",
                "E, E, Ctrl+E, H, M, C, R, Ctrl+R, Ctrl+R, A, B, S, P, 1, Ctrl+2, 5, Ctrl+7, "
                "O, T, D, Right, F3, X, F1, drag:left:100:-20, scroll:2, F12"},
               xvfb(dir));
  ASSERT_EQ(r.exitCode, 0) << r.err;
  std::ifstream in(state);
  const nlohmann::json s = nlohmann::json::parse(in);
  EXPECT_DOUBLE_EQ(s["exposure"].get<double>(), 0.25) << s.dump();  // +0.25 +0.25 -0.25
  EXPECT_EQ(s["material"], "dispersion");                           // fresnel -> dispersion
  EXPECT_EQ(s["mesh"], 1);
  EXPECT_EQ(s["probe"], 1);
  EXPECT_NEAR(s["reflect"].get<double>(), 0.90, 1e-6);  // 1 (clamped at 1), -0.05, -0.05
  EXPECT_NEAR(s["eta"].get<double>(), 0.67, 1e-6);
  EXPECT_NEAR(s["fresnel"][0].get<double>(), 0.15, 1e-6);
  EXPECT_NEAR(s["fresnel"][1].get<double>(), 1.1, 1e-6);
  EXPECT_NEAR(s["fresnel"][2].get<double>(), 2.25, 1e-6);
  EXPECT_NEAR(s["color"][0].get<double>(), 1.0, 1e-6);  // clamped at 1
  EXPECT_NEAR(s["color"][1].get<double>(), 0.95, 1e-6);
  EXPECT_NEAR(s["eta_rgb"][0].get<double>(), 0.675, 1e-6);
  EXPECT_NEAR(s["eta_rgb"][2].get<double>(), 0.645, 1e-6);
  EXPECT_NEAR(s["bloom_intensity"].get<double>(), 0.05, 1e-6);
  EXPECT_NEAR(s["threshold"].get<double>(), 2.5, 1e-6);
  EXPECT_EQ(s["split"], true);
  EXPECT_NEAR(s["split_position"].get<double>(), 0.52, 1e-6);
  EXPECT_EQ(s["tonemap"], "reinhard");
  EXPECT_EQ(s["auto_exposure"], true);
  EXPECT_EQ(s["help"], true);
  EXPECT_NEAR(s["camera"][0].get<double>(), -30.0, 1e-4);  // 100 px x 0.3 degrees
  EXPECT_NEAR(s["camera"][1].get<double>(), -6.0, 1e-4);
  EXPECT_LT(s["camera"][2].get<double>(), 3.0);
  // F12 wrote the screen and the HDR buffer.
  int pngs = 0, exrs = 0;
  for (const auto& e : fs::directory_iterator(dir.path())) {
    if (e.path().extension() == ".png") ++pngs;
    if (e.path().extension() == ".exr") ++exrs;
  }
  EXPECT_EQ(pngs, 1);
  EXPECT_EQ(exrs, 1);
  EXPECT_NE(r.out.find("screenshot:"), std::string::npos) << r.out;
}

TEST(PreviewCli, PbrKeysStepRoughnessAndMetallicAndTheLightingIsMadeForIt) {
  // The script runs only once the pbr lighting is made and shown (until then the object is drawn
  // as reflect), so the keys act on the lit material and F12 saves it.
  test::TempDir dir;
  const fs::path state = dir / "state.json";
  const auto r = runProbe({"preview", kSunset, "--hidden", "--size", "160x100", "--frames", "2",
                           "--material", "pbr", "--state-file", state.string(), "--screenshot-dir",
                           dir.path().string(), "--script", "G, Ctrl+G, Ctrl+G, Ctrl+J, F12"},
                          xvfb(dir));
  ASSERT_EQ(r.exitCode, 0) << r.err;
  std::ifstream in(state);
  const nlohmann::json s = nlohmann::json::parse(in);
  EXPECT_EQ(s["material"], "pbr");
  EXPECT_NEAR(s["roughness"].get<double>(), 0.25, 1e-6) << s.dump();  // 0.3 + 0.05 - 0.05 - 0.05
  EXPECT_NEAR(s["metallic"].get<double>(), 0.9, 1e-6);                // 1 - 0.1
  int exrs = 0;
  for (const auto& e : fs::directory_iterator(dir.path()))
    if (e.path().extension() == ".exr") ++exrs;
  EXPECT_EQ(exrs, 1);
}

TEST(PreviewCli, TheRestOfTheKeyTableGoesThroughTheCallbacksAndChangesThePixels) {
  // The script is played through the callbacks installed on the window (ImGui's, chaining to the
  // viewer's), as real input is. First the values: D twice, K, Left twice, F10, Shift+E, a right
  // drag and F7 (with an OCIO config).
  test::TempDir dir;
  const fs::path state = dir / "state.json";
  const std::string config = std::string(PROBE_SOURCE_DIR) + "/samples/ocio/config.ocio";
  auto r = runProbe({"preview", kSunset, "--hidden", "--size", "640x400", "--frames", "2",
                     "--state-file", state.string(), "--ocio-config", config, "--script",
                     "D, D, K, Left, Left, F10, Shift+E, drag:right:0:60, F7"},
                    xvfb(dir));
  ASSERT_EQ(r.exitCode, 0) << r.err;
  {
    std::ifstream in(state);
    const nlohmann::json s = nlohmann::json::parse(in);
    EXPECT_EQ(s["bloom"], false) << s.dump();                    // K
    EXPECT_EQ(s["split"], true);                                 // D, D, then Left turns it on
    EXPECT_NEAR(s["split_position"].get<double>(), 0.46, 1e-6);  // Left, Left
    EXPECT_EQ(s["overlay"], false);                              // F10
    EXPECT_NEAR(s["exposure"].get<double>(), -0.25, 1e-6);       // Shift+E steps back
    EXPECT_NEAR(s["camera"][2].get<double>(), 3.0 * std::exp(60 * 0.005),
                1e-3);           // right drag zooms out
    EXPECT_EQ(s["ocio"], true);  // F7
  }
  // Q and Esc quit at once, though --frames asks for a million frames (a window that does not quit
  // is stopped after 30 s, exit code 124).
  std::vector<std::string> bounded = {"timeout", "30"};
  for (const std::string& a : xvfb(dir)) bounded.push_back(a);
  for (const char* key : {"Q", "Esc"}) {
    r = runProbe({"preview", kSunset, "--hidden", "--size", "160x100", "--frames", "1000000",
                  "--script", key},
                 bounded);
    EXPECT_EQ(r.exitCode, 0) << key << ": " << r.err;
  }
  // Then the pixels: a screenshot after each tone map key (F2-F6), after D (split) and after E.
  const fs::path shots = dir / "shots";
  fs::create_directories(shots);
  r = runProbe({"preview", kSunset, "--hidden", "--size", "320x200", "--frames", "2",
                "--screenshot-dir", shots.string(), "--script",
                "F10, F2, F12, F3, F12, F4, F12, F5, F12, F6, F12, D, F12, E, F12"},
               xvfb(dir));
  ASSERT_EQ(r.exitCode, 0) << r.err;
  const auto pngs = screenshots(shots);
  ASSERT_EQ(pngs.size(), 7u);
  const char* what[7] = {"seed", "reinhard", "aces", "neutral", "linear", "split", "exposure"};
  std::optional<CodeImage> previous;
  int step = 0;
  for (const fs::path& path : pngs) {
    const CodeImage shot = readCodeImage(path);
    if (previous) {
      std::size_t differ = 0;
      for (std::size_t i = 0; i < shot.sampleCount(); ++i)
        differ += shot.code(i) != previous->code(i);
      EXPECT_GT(differ, shot.sampleCount() / 20)
          << what[step] << " changed too little of the picture";
    }
    previous = shot;
    ++step;
  }
}

TEST(RenderCli, StreaksAndLensFlareAreOffByDefaultAndAddLightWhereTheSunIs) {
  // The sunset's sun is in the default view. Linear EXR outputs: each effect only adds light
  // (its image is non-negative), somewhere it changes a good part of the picture, and with
  // intensity 0 it is off (the default render, bit for bit).
  test::TempDir dir;
  auto render = [&](const std::string& name, std::vector<std::string> extra) {
    extra.insert(extra.begin(), {"--bloom", "0"});
    return renderSunsetExr(dir, name, extra);
  };
  const Image plain = render("plain", {});
  const Image zero = render("zero", {"--streaks", "0", "--flare", "0"});
  EXPECT_EQ(plain.pixels, zero.pixels);
  for (const auto& [name, extra] : std::vector<std::pair<std::string, std::vector<std::string>>>{
           {"streaks", {"--streaks", "0.3", "--streak-count", "6", "--streak-angle", "10"}},
           {"flare", {"--flare", "0.5", "--flare-ghosts", "5", "--flare-halo", "0.4"}}}) {
    const Image with = render(name, extra);
    ASSERT_EQ(with.pixels.size(), plain.pixels.size());
    std::size_t brighter = 0, darker = 0;
    for (std::size_t i = 0; i < plain.pixels.size(); ++i) {
      // Half-float output: 1e-3 relative.
      if (with.pixels[i] > plain.pixels[i] * 1.001f + 1e-6f) ++brighter;
      if (with.pixels[i] < plain.pixels[i] * 0.999f - 1e-6f) ++darker;
    }
    std::printf("%s: %zu of %zu values brighter, %zu darker\n", name.c_str(), brighter,
                plain.pixels.size(), darker);
    EXPECT_GT(brighter, plain.pixels.size() / 50) << name;
    EXPECT_EQ(darker, 0u) << name;
  }
}

TEST(RenderCli, DepthOfFieldIsOffByDefaultAndBlursWhatIsOutOfFocus) {
  // The sunset behind the default sphere: focused on the sphere's front, the sky is blurred and
  // the middle of the sphere is not; without --aperture the render is the plain one, bit for bit.
  test::TempDir dir;
  auto render = [&](const std::string& name, std::vector<std::string> extra) {
    extra.insert(extra.begin(), {"--material", "reflect", "--camera", "0,0,3"});
    return renderSunsetExr(dir, name, extra);
  };
  const Image plain = render("plain", {}), off = render("off", {"--aperture", "0", "--focus", "2"});
  EXPECT_EQ(plain.pixels, off.pixels);
  const Image blurred = render("dof", {"--aperture", "2", "--focus", "2"});
  double middle = 0, corner = 0;
  for (int y = 0; y < plain.height; ++y)
    for (int x = 0; x < plain.width; ++x)
      for (int c = 0; c < 3; ++c) {
        const double d =
            std::abs(blurred.at(x, y, c) - plain.at(x, y, c)) / std::max(1e-3f, plain.at(x, y, c));
        if (std::hypot(x - 160.0, y - 100.0) < 8) middle = std::max(middle, d);
        if (x < 40 && y < 40) corner = std::max(corner, d);
      }
  std::printf(
      "depth of field: the sphere's middle changed by at most %.2g, the sky's corner by up to "
      "%.2g\n",
      middle, corner);
  EXPECT_LE(middle, 2e-3);
  EXPECT_GT(corner, 0.02);
}

TEST(PreviewCli, DepthOfFieldKeysAndClickToFocusGoThroughTheCallbacks) {
  // V opens the aperture (f/2.8 from off, then a stop wider), Ctrl+V closes it a stop; Z steps
  // the focus from the camera's distance (3); F and a middle click focus on what the cursor
  // shows: the sphere's front, 2 units away, at the window's centre.
  PreviewRun run;
  auto r = run.play("V, V, Ctrl+V, Z");
  ASSERT_EQ(r.exitCode, 0) << r.err;
  nlohmann::json s = run.stateJson();
  EXPECT_NEAR(s["dof"]["aperture"].get<double>(), 2.8, 1e-4) << s.dump();
  EXPECT_NEAR(s["dof"]["focus"].get<double>(), 3.3, 1e-4);
  for (const char* focusOn : {"F", "click:middle"}) {
    r = run.play(std::string("Z, move:160:100, ") + focusOn, {"--aperture", "2.8"});
    ASSERT_EQ(r.exitCode, 0) << r.err;
    s = run.stateJson();
    EXPECT_NEAR(s["dof"]["focus"].get<double>(), 2.0, 0.02) << focusOn << ": " << s.dump();
  }
  // The pixels: a screenshot before and after V.
  r = run.play("F10, F12, V, F12");
  ASSERT_EQ(r.exitCode, 0) << r.err;
  const auto pngs = screenshots(run.shots);
  ASSERT_EQ(pngs.size(), 2u);
  const std::size_t changed = differingSamples(pngs[0], pngs[1]),
                    samples = readCodeImage(pngs[0]).sampleCount();
  std::printf("V changed %zu of %zu samples\n", changed, samples);
  EXPECT_GT(changed, samples / 10);
}

TEST(PreviewCli, StreakAndFlareKeysGoThroughTheCallbacksAndChangeThePixels) {
  PreviewRun run;
  auto r = run.play("U, U, Ctrl+U, Y, N, Ctrl+N, Ctrl+N, I, I, 8, Ctrl+8, Ctrl+8, 9");
  ASSERT_EQ(r.exitCode, 0) << r.err;
  const nlohmann::json s = run.stateJson();
  EXPECT_NEAR(s["streaks"]["intensity"].get<double>(), 0.05, 1e-6)
      << s.dump();                                               // off -> 0.05 -> 0.0625 -> 0.05
  EXPECT_EQ(s["streaks"]["count"], 5);                           // 4 + 1
  EXPECT_NEAR(s["streaks"]["angle"].get<double>(), 30.0, 1e-4);  // 45 + 15 - 15 - 15
  EXPECT_NEAR(s["flare"]["intensity"].get<double>(), 0.0625, 1e-6);  // off -> 0.05 -> 0.0625
  EXPECT_EQ(s["flare"]["ghosts"], 3);                                // 4 + 1 - 1 - 1
  EXPECT_NEAR(s["flare"]["halo"].get<double>(), 0.5, 1e-6);          // 0.45 + 0.05
  // Pixels: a screenshot before, with streaks (U six times: 0.19), then with the flare too.
  r = run.play("F10, F12, U, U, U, U, U, U, F12, I, I, I, I, I, I, F12");
  ASSERT_EQ(r.exitCode, 0) << r.err;
  const auto pngs = screenshots(run.shots);
  ASSERT_EQ(pngs.size(), 3u);
  const std::size_t samples = readCodeImage(pngs[0]).sampleCount();
  const std::size_t streaks = differingSamples(pngs[0], pngs[1]),
                    flare = differingSamples(pngs[1], pngs[2]);
  std::printf("streaks changed %zu of %zu samples, the flare %zu more\n", streaks, samples, flare);
  EXPECT_GT(streaks, samples / 50);
  EXPECT_GT(flare, samples / 50);
}

TEST(PreviewCli, ACorruptSecondProbeIsReportedWhileTheFirstKeepsRendering) {
  // The second probe fails on the loader thread: one line names it, the exit code will be 1, and
  // the window goes on: a screenshot before and after switching to it (C), the first probe still
  // on screen in both.
  test::TempDir dir;
  const fs::path corrupt = dir / "corrupt.hdr";
  std::ofstream(corrupt) << "#?RADIANCE\nFORMAT=32-bit_rle_rgbe\n\n-Y 99999 +X 99999\nxx";
  const fs::path shots = dir / "shots";
  fs::create_directories(shots);
  const fs::path state = dir / "state.json";
  std::vector<std::string> bounded = {"timeout", "60"};
  for (const std::string& a : xvfb(dir)) bounded.push_back(a);
  const auto r = runProbe({"preview", kSunset, corrupt.string(), "--hidden", "--size", "160x100",
                           "--frames", "2", "--screenshot-dir", shots.string(), "--state-file",
                           state.string(), "--script", "F10, F12, C, F12"},
                          bounded);
  EXPECT_EQ(r.exitCode, 1) << r.err;
  const auto lines = r.errLines();
  ASSERT_EQ(lines.size(), 1u) << r.err;
  EXPECT_NE(lines[0].find("corrupt.hdr"), std::string::npos) << lines[0];
  std::ifstream in(state);
  EXPECT_EQ(nlohmann::json::parse(in)["probe"], 1);  // the failed probe was selected
  const auto pngs = screenshots(shots);
  ASSERT_EQ(pngs.size(), 2u);
  EXPECT_EQ(differingSamples(pngs[0], pngs[1]), 0u) << "the first probe stays on screen";
}

TEST(PreviewCli, DroppedProbesAndMeshesLoadAndShowThroughTheDropCallback) {
  // Files dropped on the window go through GLFW's drop callback: an EXR becomes probe 2 and is
  // shown (the screen changes), a mesh file becomes mesh 2 and is shown (it changes again), and a
  // corrupt file is reported while the window keeps rendering.
  PreviewRun run;
  const fs::path corrupt = run.dir / "corrupt.hdr";
  std::ofstream(corrupt) << "#?RADIANCE\nFORMAT=32-bit_rle_rgbe\n\n-Y 99999 +X 99999\nxx";
  const std::string city = (test::sharedData() / "probes/latlong/city.exr").string();
  const std::string bunny = (test::sharedData() / "meshes/bunny.obj").string();
  const auto r = runProbe(
      {"preview", kSunset, "--hidden", "--size", "160x100", "--frames", "2", "--screenshot-dir",
       run.shots.string(), "--state-file", run.state.string(), "--script",
       "F10, F12, drop:" + city + ", F12, drop:" + bunny + ", F12, drop:" + corrupt.string() +
           ", F12"},
      run.wrapper);
  EXPECT_EQ(r.exitCode, 1) << r.err;  // the corrupt file
  const auto lines = r.errLines();
  ASSERT_EQ(lines.size(), 1u) << r.err;
  EXPECT_NE(lines[0].find("corrupt.hdr"), std::string::npos) << lines[0];
  EXPECT_NE(r.out.find("dropped: " + city + " (probe)"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("dropped: " + bunny + " (mesh)"), std::string::npos) << r.out;
  const auto json = run.stateJson();
  EXPECT_EQ(json["probe"], 2) << "the corrupt drop is selected (it failed)";
  EXPECT_EQ(json["mesh"], 2) << "the bunny, after the two built-ins";
  const auto pngs = screenshots(run.shots);
  ASSERT_EQ(pngs.size(), 4u);
  EXPECT_GT(differingSamples(pngs[0], pngs[1]), 1000u) << "the dropped probe is shown";
  EXPECT_GT(differingSamples(pngs[1], pngs[2]), 300u) << "the dropped mesh is shown";
  EXPECT_EQ(differingSamples(pngs[2], pngs[3]), 0u)
      << "after the corrupt drop, the last good probe stays";
}

TEST(PreviewCli, WatchReloadsTheProbeWhenItsFileChanges) {
  // --watch: once the first probe is on screen (its screenshot exists), the file is replaced by
  // another probe (written aside and renamed over it, as probe's own outputs are); the script
  // waits for the reload (wait-reload) and the second screenshot shows the new probe.
  PreviewRun run(90);
  const fs::path sky = run.dir / "sky.exr";
  fs::copy_file(kSunset, sky);
  test::RunResult r;
  std::thread viewer([&] {
    r = runProbe({"preview", sky.string(), "--watch", "--hidden", "--size", "160x100", "--frames",
                  "2", "--screenshot-dir", run.shots.string(), "--state-file", run.state.string(),
                  "--script", "F10, F12, wait-reload, F12"},
                 run.wrapper);
  });
  for (int i = 0; i < 1200 && screenshots(run.shots).empty(); ++i)
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
  const bool shown = !screenshots(run.shots).empty();
  fs::copy_file(test::sharedData() / "probes/latlong/city.exr", run.dir / "sky.tmp.exr");
  fs::rename(run.dir / "sky.tmp.exr", sky);
  viewer.join();
  ASSERT_TRUE(shown) << "the first screenshot never came: " << r.err;
  EXPECT_EQ(r.exitCode, 0) << r.err;
  EXPECT_NE(r.out.find("reloaded: " + sky.string()), std::string::npos) << r.out;
  const auto json = run.stateJson();
  EXPECT_EQ(json["reloads"], 1);
  EXPECT_EQ(json["watch"], true);
  const auto shot = screenshots(run.shots);
  ASSERT_EQ(shot.size(), 2u);
  EXPECT_GT(differingSamples(shot[0], shot[1]), 1000u) << "the reloaded probe is on screen";
}

TEST(PreviewCli, TheValueUnderTheCursorIsTheHdrBuffersAndItsViewRay) {
  // The cursor moved (through the cursor callback) to a pixel of sky: the readout is that pixel
  // of the HDR scene buffer (the screenshot's EXR), and its direction is the pinhole camera's ray
  // through the pixel, computed here from the default view (yaw 0, pitch 0, 45 degree vertical
  // field of view, looking down -Z): where the probe's sky seen there comes from.
  PreviewRun run;
  const int width = 160, height = 100, px = 150, py = 12;
  const auto r =
      runProbe({"preview", kSunset, "--hidden", "--size", "160x100", "--frames", "2",
                "--screenshot-dir", run.shots.string(), "--state-file", run.state.string(),
                "--script", "F10, move:" + std::to_string(px) + ":" + std::to_string(py) + ", F12"},
               run.wrapper);
  ASSERT_EQ(r.exitCode, 0) << r.err;
  const auto cursor = run.stateJson()["cursor"];
  ASSERT_TRUE(cursor["valid"].get<bool>()) << cursor.dump();
  EXPECT_EQ(cursor["x"], px);
  EXPECT_EQ(cursor["y"], py);
  const auto exrs = screenshots(run.shots, ".exr");
  ASSERT_EQ(exrs.size(), 1u);
  const Image buffer = readImage(exrs[0]);
  ASSERT_EQ(buffer.width, width);
  for (int c = 0; c < 3; ++c)
    EXPECT_FLOAT_EQ(cursor["rgb"][c].get<float>(), buffer.at(px, py, c)) << "channel " << c;
  const float l = 0.2126f * buffer.at(px, py, 0) + 0.7152f * buffer.at(px, py, 1) +
                  0.0722f * buffer.at(px, py, 2);
  EXPECT_NEAR(cursor["luminance"].get<float>(), l, 1e-5f * std::max(1.0f, l));
  const double t = std::tan(22.5 * 3.14159265358979 / 180),
               aspect = static_cast<double>(width) / height;
  const double cx = ((px + 0.5) / width * 2 - 1) * t * aspect,
               cy = (1 - (py + 0.5) / height * 2) * t;
  const double n = std::sqrt(cx * cx + cy * cy + 1);
  const double expected[3] = {cx / n, cy / n, -1 / n};
  for (int c = 0; c < 3; ++c)
    EXPECT_NEAR(cursor["direction"][c].get<double>(), expected[c], 1e-4)
        << "direction component " << c;
}

TEST(PreviewCli, LShowsTheHistogramInTheOverlay) {
  // L through the key callback: the state says so and the overlay's pixels change (the overlay is
  // on: the histogram is drawn into it).
  PreviewRun run;
  const auto r = runProbe(
      {"preview", kSunset, "--hidden", "--size", "640x480", "--frames", "2", "--screenshot-dir",
       run.shots.string(), "--state-file", run.state.string(), "--script", "F12, L, F12, L, F12"},
      run.wrapper);
  ASSERT_EQ(r.exitCode, 0) << r.err;
  EXPECT_EQ(run.stateJson()["histogram"], false) << "L twice: off again";
  const auto pngs = screenshots(run.shots);
  ASSERT_EQ(pngs.size(), 3u);
  EXPECT_GT(differingSamples(pngs[0], pngs[1]), 2000u) << "the histogram is drawn";
  EXPECT_LT(differingSamples(pngs[0], pngs[2]), differingSamples(pngs[0], pngs[1]) / 4)
      << "and gone again (the frame time may differ)";
}

TEST(PreviewCli, BadInputGetsOneLine) {
  test::TempDir dir;
  expectOneErrorLine(
      runProbe({"preview", (dir / "missing.exr").string(), "--hidden", "--frames", "1"}),
      "missing.exr");
  const fs::path corrupt = dir / "corrupt.hdr";
  std::ofstream(corrupt) << "#?RADIANCE\nFORMAT=32-bit_rle_rgbe\n\n-Y 99999 +X 99999\nxx";
  expectOneErrorLine(
      runProbe({"preview", corrupt.string(), "--hidden", "--frames", "1"}, xvfb(dir)),
      "corrupt.hdr");
  const fs::path badMesh = dir / "bad.obj";
  std::ofstream(badMesh) << "garbage\n";
  expectOneErrorLine(
      runProbe({"preview", kSunset, "--mesh", badMesh.string(), "--hidden", "--frames", "1"},
               xvfb(dir)),
      "bad.obj");
  expectOneErrorLine(runProbe({"preview", kSunset, "--hidden", "--script", "Ctrl+Nope"}), "Nope");
  // --input-transfer: refused before a window opens, or by the loader (a response file).
  expectOneErrorLine(
      runProbe({"preview", kSunset, "--hidden", "--frames", "1", "--input-transfer", "foo"}),
      "--input-transfer 'foo': use srgb, linear");
  CodeImage grey(16, 8, 3, 8);
  writeCodeImage(dir / "grey.png", grey);
  expectOneErrorLine(runProbe({"preview", (dir / "grey.png").string(), "--hidden", "--frames", "1",
                               "--input-transfer", (dir / "missing.csv").string()},
                              xvfb(dir)),
                     "missing.csv");
}

}  // namespace
}  // namespace probe
