// Registration of simulated hand-held brackets (probe simulate --shake: per-frame camera
// rotations of up to 1.5 % of the width in yaw and pitch, 1 degree of roll each, so up to 3 % and
// 2 degrees between frames, 0.3 % scale, a 60 degree lens) against the true transforms:
// probe's registerBracket, today's translation-only findShifts, and Hugin's align_image_stack
// (scripts/bench-peers.sh) run as a subprocess on the same files (written under a temporary
// folder), timed as a whole process with -p (estimation only, no remapping), told the true field
// of view (-f 60). The scenes are 384 x 256 windows of the lat-long probes: a camera's 3:2 (at 2:1
// align_image_stack takes an image without EXIF for an equirectangular panorama).
//
// align_image_stack's transforms are read without re-implementing panotools' conventions: Hugin's
// own remapper (nona) applies its .pto to coordinate images (16-bit, R = 64 x, G = 64 y of each
// frame's pixel), which gives, per pixel of its output (the first frame's grid), the point of each
// frame it takes; a homography fitted to those (a camera rotation is one) is its estimate. The
// fit's residual is checked (the encoding's 1/64 px and nona's cubic on linear ramps).
//
//   build/release/bin/align_bench [--per-frame] [DATA_DIR]
//
// Prints Markdown (the table in docs/benchmarks.md comes from it). Error: RMS over a 17 x 17 grid
// of where each non-reference frame's estimated and true transforms put the reference's pixels,
// averaged over the frames; "max" is the worst frame.
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <opencv2/core.hpp>
#include <sstream>
#include <string>
#include <vector>

#include "bench_common.h"
#include "probe/assemble/align.h"
#include "probe/core/error.h"
#include "probe/core/image_io.h"
#include "probe/simulate/simulate.h"
#include "support/paths.h"
#include "support/temp_dir.h"

namespace fs = std::filesystem;
using namespace probe;
using bench::Clock;
using bench::secondsSince;

namespace {

struct Errors {
  double mean = 0, worst = 0;
};

Errors errorsOf(const std::vector<Homography>& estimated, const SimulatedBracket& sim) {
  Errors e;
  int n = 0;
  for (std::size_t j = 0; j < estimated.size(); ++j) {
    const double d =
        transformDistanceRms(estimated[j], sim.truth[j], sim.bracket.width(), sim.bracket.height());
    if (j == sim.bracket.byExposure()[estimated.size() / 2]) continue;  // the reference
    e.mean += d;
    e.worst = std::max(e.worst, d);
    ++n;
  }
  e.mean /= std::max(n, 1);
  return e;
}

// A homography (first frame's pixel -> frame j's pixel) fitted by least squares to nona's remap of
// frame j's coordinate image; rms: the fit's residual in pixels.
Homography fitRemap(const CodeImage& remapped, double& rms) {
  std::vector<double> xs, ys, us, vs;
  const int top = remapped.maxCode();
  for (int y = 4; y < remapped.height - 4; y += 3)
    for (int x = 4; x < remapped.width - 4; x += 3) {
      const uint16_t* p = remapped.pixel(x, y);
      if (remapped.alphaChannel >= 0 && p[remapped.alphaChannel] < top) continue;
      xs.push_back(x);
      ys.push_back(y);
      us.push_back(p[0] / 64.0 - 1);
      vs.push_back(p[1] / 64.0 - 1);
    }
  // u (h6 x + h7 y + 1) = h0 x + h1 y + h2 and likewise v, on coordinates scaled by s to O(1).
  const double s = 1.0 / remapped.width;
  cv::Mat a(static_cast<int>(2 * xs.size()), 8, CV_64F, cv::Scalar(0)), b(a.rows, 1, CV_64F);
  for (std::size_t i = 0; i < xs.size(); ++i) {
    const double x = xs[i] * s, y = ys[i] * s, u = us[i] * s, v = vs[i] * s;
    double* r0 = a.ptr<double>(static_cast<int>(2 * i));
    double* r1 = a.ptr<double>(static_cast<int>(2 * i + 1));
    r0[0] = x, r0[1] = y, r0[2] = 1, r0[6] = -u * x, r0[7] = -u * y;
    r1[3] = x, r1[4] = y, r1[5] = 1, r1[6] = -v * x, r1[7] = -v * y;
    b.at<double>(static_cast<int>(2 * i)) = u;
    b.at<double>(static_cast<int>(2 * i + 1)) = v;
  }
  cv::Mat h;
  cv::solve(a, b, h, cv::DECOMP_QR);
  Homography scaled;
  for (int i = 0; i < 8; ++i) scaled.m[i] = h.at<double>(i);
  const Homography unscale{{s, 0, 0, 0, s, 0, 0, 0, 1}};
  const Homography fitted = unscale.inverse() * scaled * unscale;
  double sum = 0;
  for (std::size_t i = 0; i < xs.size(); ++i) {
    const auto q = fitted.apply(xs[i], ys[i]);
    sum += (q[0] - us[i]) * (q[0] - us[i]) + (q[1] - vs[i]) * (q[1] - vs[i]);
  }
  rms = std::sqrt(sum / std::max<std::size_t>(xs.size(), 1));
  return fitted;
}

// align_image_stack's transforms, reference pixel (the middle exposure's, as probe's) -> each
// frame's pixel, from the .pto it wrote; empty when nona fails.
std::vector<Homography> aisTransforms(const fs::path& dir, const Bracket& bracket) {
  std::ifstream in(dir / "ais.pto");
  std::stringstream pto;
  pto << in.rdbuf();
  std::string text = pto.str();
  for (std::size_t j = 0; j < bracket.size(); ++j) {
    CodeImage coords(bracket.width(), bracket.height(), 3, 16);
    for (int y = 0; y < coords.height; ++y)
      for (int x = 0; x < coords.width; ++x) {
        uint16_t* p = coords.pixel(x, y);
        p[0] = static_cast<uint16_t>(64 * (x + 1));
        p[1] = static_cast<uint16_t>(64 * (y + 1));
        p[2] = 0;
      }
    const std::string name = "coords" + std::to_string(j) + ".tif";
    writeCodeImage(dir / name, coords);
    const std::string from = "n\"" + (dir / bracket.files[j].filename()).string() + "\"";
    const std::size_t at = text.find(from);
    if (at == std::string::npos) return {};
    text.replace(at, from.size(), "n\"" + (dir / name).string() + "\"");
  }
  std::ofstream(dir / "coords.pto") << text;
  const std::string command = "nona -m TIFF_m -o " + (dir / "remap").string() + " " +
                              (dir / "coords.pto").string() + " >/dev/null 2>&1";
  if (std::system(command.c_str()) != 0) return {};
  std::vector<Homography> toFrame;  // first frame's (nona's output grid) pixel -> frame j's
  for (std::size_t j = 0; j < bracket.size(); ++j) {
    char name[32];
    std::snprintf(name, sizeof name, "remap%04zu.tif", j);
    double rms = 0;
    toFrame.push_back(fitRemap(readCodeImage(dir / name), rms));
    if (rms > 0.1)
      std::fprintf(
          stderr,
          "align_bench: the homography fit to nona's remap of frame %zu is off by %.3f px RMS\n", j,
          rms);
  }
  const std::vector<std::size_t> order = bracket.byExposure();
  const Homography reference = toFrame[order[order.size() / 2]];
  for (Homography& h : toFrame) h = h * reference.inverse();
  return toFrame;
}

}  // namespace

int main(int argc, char** argv) {
  // --per-frame: each frame's model, error over the frame, correlation and errors on a 5 x 5 grid
  // (corners included), to stderr.
  fs::path data = test::sharedData();
  bool perFrame = false;
  for (int i = 1; i < argc; ++i) {
    if (std::string(argv[i]) == "--per-frame")
      perFrame = true;
    else
      data = argv[i];
  }
  struct Case {
    const char* probe;
    std::vector<double> stops;
    std::uint32_t seed;
  };
  const std::vector<Case> cases = {{"city", {-2, 0, 2}, 1},   {"lobby", {-2, -1, 0, 1, 2}, 2},
                                   {"forest", {-1, 0, 1}, 3}, {"studio", {-2, 0, 2}, 4},
                                   {"sunset", {-1, 0, 1}, 5}, {"lobby", {-2, 0, 2}, 6},
                                   {"night", {-2, 0, 2}, 7},  {"city", {-1, 0, 1}, 8}};
  const bool haveAis = std::system("command -v align_image_stack >/dev/null 2>&1") == 0;
  std::printf(
      "| scene | stops | seed | probe error mean / max (px) | probe ms | findShifts error mean / "
      "max (px) | "
      "findShifts ms | align_image_stack error mean / max (px) | align_image_stack -p ms |\n"
      "|---|---|---|---|---|---|---|---|---|\n");
  for (const Case& c : cases) {
    const Image full = readImage(data / "probes/latlong" / (std::string(c.probe) + ".exr"));
    Image radiance(384, 256, full.channels);
    for (int y = 0; y < 256; ++y)
      std::copy_n(full.pixel(64, y), static_cast<std::size_t>(384) * full.channels,
                  radiance.pixel(0, y));
    SimulateOptions options;
    options.stops = c.stops;
    options.seed = c.seed;
    options.shake.maxShift = 0.015;
    options.shake.maxRollDegrees = 1.0;
    options.shake.maxScale = 0.003;
    const SimulatedBracket sim = simulateBracket(radiance, gammaCurve(2.2), options);

    auto t0 = Clock::now();
    std::string probeText;
    try {
      const std::vector<FrameRegistration> reg = registerBracket(sim.bracket);
      const double probeMs = secondsSince(t0) * 1e3;
      std::vector<Homography> estimated;
      for (const FrameRegistration& r : reg) estimated.push_back(r.toFrame);
      const Errors probeErrors = errorsOf(estimated, sim);
      if (perFrame)
        for (std::size_t j = 0; j < reg.size(); ++j)
          std::fprintf(stderr, "  frame %zu: %s, error %.3f px, rho %.3f\n", j,
                       motionModelName(reg[j].model),
                       transformDistanceRms(estimated[j], sim.truth[j], sim.bracket.width(),
                                            sim.bracket.height()),
                       reg[j].correlation);
      if (perFrame)
        for (std::size_t j = 0; j < reg.size(); ++j) {
          const int w = sim.bracket.width(), h = sim.bracket.height();
          std::fprintf(stderr, "   frame %zu grid errors:", j);
          for (int gy = 0; gy <= 4; ++gy) {
            for (int gx = 0; gx <= 4; ++gx) {
              const double x = (w - 1) * gx / 4.0, y = (h - 1) * gy / 4.0;
              const auto a = estimated[j].apply(x, y), b = sim.truth[j].apply(x, y);
              std::fprintf(stderr, " %.2f", std::hypot(a[0] - b[0], a[1] - b[1]));
            }
            std::fprintf(stderr, " /");
          }
          std::fprintf(stderr, "\n");
        }
      char text[64];
      std::snprintf(text, sizeof text, "%.3f / %.3f | %.0f", probeErrors.mean, probeErrors.worst,
                    probeMs);
      probeText = text;
    } catch (const Error& e) {
      probeText = std::string("refused: ") + e.what() + " | -";
    }

    t0 = Clock::now();
    const std::vector<Shift> shifts = findShifts(sim.bracket);
    const double shiftMs = secondsSince(t0) * 1e3;
    std::vector<Homography> translated;
    for (const Shift& s : shifts) translated.push_back(Homography::translation(-s.dx, -s.dy));
    const Errors shiftErrors = errorsOf(translated, sim);

    std::string aisText = "not installed | -";
    if (haveAis) {
      test::TempDir dir;
      writeBracket(dir.path(), sim.bracket);
      std::string command = "align_image_stack -f 60 -p " + (dir / "ais.pto").string();
      for (const fs::path& f : sim.bracket.files) command += " " + (dir / f.filename()).string();
      command += " >/dev/null 2>&1";
      t0 = Clock::now();
      const int rc = std::system(command.c_str());
      const double aisMs = secondsSince(t0) * 1e3;
      const std::vector<Homography> ais =
          rc == 0 ? aisTransforms(dir.path(), sim.bracket) : std::vector<Homography>{};
      char text[96];
      if (ais.empty()) {
        std::snprintf(text, sizeof text, "failed | %.0f", aisMs);
      } else {
        const Errors e = errorsOf(ais, sim);
        std::snprintf(text, sizeof text, "%.3f / %.3f | %.0f", e.mean, e.worst, aisMs);
      }
      aisText = text;
    }
    std::string stops;
    for (double s : c.stops)
      stops += (stops.empty() ? "" : ",") + std::to_string(static_cast<int>(s));
    std::printf("| %s | %s | %u | %s | %.2f / %.2f | %.0f | %s |\n", c.probe, stops.c_str(), c.seed,
                probeText.c_str(), shiftErrors.mean, shiftErrors.worst, shiftMs, aisText.c_str());
  }
  return 0;
}
