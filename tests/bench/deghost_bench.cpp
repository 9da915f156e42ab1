// Deghosting: `probe assemble` with and without it, beside OpenCV 4.6's photo module
// (CalibrateDebevec + MergeDebevec, no alignment, no ghost removal, run in this process) and
// Luminance HDR's command line with its anti-ghosting (`luminance-hdr-cli -t`, run as a
// process: its time is the whole process's, decode to written EXR), on the same data:
//
//   1. simulated motion brackets (simulateMotionBracket: two people, a car, three leaf patches
//      over the lat-long probes, DoRF camera 50, -2..2 stops, noise 1): error against the truth,
//      the reference frame's scene, in the moving regions (where any frame's scene differs from
//      the reference's) and the still ones;
//   2. sculpture_garden (people walking, no truth): error against the reference frame's own
//      radiance (its codes through probe's recovered response, where it is well exposed), in
//      the regions probe's masks call moving and the rest.
//
// Every output's scale is arbitrary (gauges, units): each is fitted to the truth with one
// least-squares gain per channel over the still region's measured pixels before its error,
// the median |E / E_true - 1|, is taken.
//
//   build/release/bin/deghost_bench [--seeds N] [--ag THRESHOLD] [DATA_DIR]
//
// Prints Markdown (the table in docs/benchmarks.md comes from it).
#include <sys/wait.h>

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <opencv2/photo.hpp>
#include <string>
#include <vector>

#include "bench_common.h"
#include "opencv_peer.h"
#include "probe/assemble/assemble.h"
#include "probe/core/image_io.h"
#include "probe/simulate/simulate.h"
#include "support/paths.h"
#include "support/temp_dir.h"

namespace fs = std::filesystem;
using namespace probe;
using bench::Clock;
using bench::secondsSince;
using bench::toOpenCv;

namespace {

// luminance-hdr-cli's anti-ghosting threshold (its -t, 0..1; --ag).
double antiGhostThreshold = 0.5;

Image fromOpenCv(const cv::Mat& hdr) {
  Image e(hdr.cols, hdr.rows, 3);
  for (int y = 0; y < hdr.rows; ++y)
    for (int x = 0; x < hdr.cols; ++x) {
      const cv::Vec3f v = hdr.at<cv::Vec3f>(y, x);
      for (int c = 0; c < 3; ++c) e.at(x, y, c) = v[2 - c];
    }
  return e;
}

struct Errors {
  double moving = std::nan(""), still = std::nan("");
};

// `region`: 1 moving, 0 still; `measured`: pixels the truth is known at.
Errors errors(const Image& e, const Image& truth, const std::vector<std::uint8_t>& region,
              const std::vector<std::uint8_t>& measured) {
  std::vector<double> moving, still;
  for (int c = 0; c < 3; ++c) {
    double te = 0, ee = 0;
    for (std::size_t p = 0; p < region.size(); ++p) {
      const double x = e.pixels[p * e.channels + c], t = truth.pixels[p * truth.channels + c];
      if (!measured[p] || region[p] || !std::isfinite(x)) continue;
      te += t * x;
      ee += x * x;
    }
    const double gain = ee > 0 ? te / ee : 1.0;
    for (std::size_t p = 0; p < region.size(); ++p) {
      if (!measured[p]) continue;
      const double x = e.pixels[p * e.channels + c], t = truth.pixels[p * truth.channels + c];
      if (!(t > 0)) continue;
      (region[p] ? moving : still).push_back(std::isfinite(x) ? std::abs(gain * x / t - 1) : 1.0);
    }
  }
  return {bench::median(moving), bench::median(still)};
}

struct Result {
  double ms = std::nan("");
  Errors error;
  std::string note;
};

Result runProbe(const Bracket& bracket, bool deghost, int reference,
                AssembleResult* keep = nullptr) {
  AssembleOptions options;
  options.deghost = deghost;
  options.deghosting.reference = reference;
  const auto t0 = Clock::now();
  AssembleResult r = assemble(bracket, options);
  Result out;
  out.ms = secondsSince(t0) * 1e3;
  if (keep) *keep = std::move(r);
  return out;
}

Image runOpenCv(const Bracket& bracket, double* ms) {
  const std::vector<cv::Mat> images = toOpenCv(bracket);
  std::vector<float> times;
  for (double t : bracket.exposures) times.push_back(static_cast<float>(t));
  const auto t0 = Clock::now();
  cv::Mat response, hdr;
  cv::createCalibrateDebevec()->process(images, response, times);
  cv::createMergeDebevec()->process(images, hdr, times, response);
  *ms = secondsSince(t0) * 1e3;
  return fromOpenCv(hdr);
}

// Luminance HDR's CLI on the files, EV per file (stops over the first), anti-ghosting at
// `threshold` (its -t, 0..1; negative: off). Empty when it is missing or fails.
Image runLuminance(const std::vector<fs::path>& files, const std::vector<double>& ev,
                   double threshold, const fs::path& out, double* ms, std::string* note) {
  std::string evs;
  for (double e : ev) {
    char b[32];
    std::snprintf(b, sizeof b, "%s%g", evs.empty() ? "" : ",", e);
    evs += b;
  }
  // Its own response recovery (robertsonauto): the default, a linear curve, is wrong for these
  // cameras by 20-40 % everywhere. On sculpture_garden robertsonauto aborts (an assertion in
  // its weights.h): the sRGB curve stands in, and the table says so.
  std::string command = "luminance-hdr-cli --hdrModel robertsonauto -e " + evs;
  if (threshold >= 0) command += " -t " + std::to_string(threshold);
  command += " -s '" + out.string() + "'";
  for (const fs::path& f : files) command += " '" + f.string() + "'";
  command += " >/dev/null 2>&1";
  const auto t0 = Clock::now();
  int status = std::system(command.c_str());
  *ms = secondsSince(t0) * 1e3;
  if (status != 0 || !fs::exists(out)) {
    const std::string srgb =
        "luminance-hdr-cli --hdrResponseCurve srgb" + command.substr(command.find(" -e "));
    const auto t1 = Clock::now();
    status = std::system(srgb.c_str());
    *ms = secondsSince(t1) * 1e3;
    if (status != 0 || !fs::exists(out)) {
      *note = "luminance-hdr-cli failed or is not installed (scripts/bench-peers.sh)";
      return {};
    }
    *note = "(robertsonauto aborted: sRGB curve)";
  }
  return readImage(out);
}

void row(const std::string& data, const std::string& method, const Result& r) {
  const std::string label = r.note.empty() ? method : method + " " + r.note;
  std::printf("| %s | %s | %.0f | %.4f | %.4f |\n", data.c_str(), label.c_str(), r.ms,
              r.error.moving, r.error.still);
}

void header() {
  std::printf("| data | method | time (ms) | error, moving regions | error, still regions |\n");
  std::printf("|---|---|---:|---:|---:|\n");
}

// Every method on one bracket against one truth; Luminance gets the files in `files`.
void compare(const std::string& name, const Bracket& bracket, int reference, const Image& truth,
             const std::vector<std::uint8_t>& region, const std::vector<std::uint8_t>& measured,
             const std::vector<fs::path>& files, const fs::path& work) {
  AssembleResult kept;
  Result ours = runProbe(bracket, true, reference, &kept);
  ours.error = errors(kept.radiance, truth, region, measured);
  row(name, "probe, deghosted (the truth's reference)", ours);
  Result plain = runProbe(bracket, false, -1, &kept);
  plain.error = errors(kept.radiance, truth, region, measured);
  row(name, "probe --no-deghost", plain);
  Result cv;
  const Image opencv = runOpenCv(bracket, &cv.ms);
  cv.error = errors(opencv, truth, region, measured);
  row(name, "OpenCV CalibrateDebevec + MergeDebevec", cv);
  std::vector<double> ev;
  for (double t : bracket.exposures) ev.push_back(std::log2(t / bracket.exposures.front()));
  for (const double threshold : {-1.0, antiGhostThreshold}) {
    Result lum;
    const Image l =
        runLuminance(files, ev, threshold, work / (name + std::to_string(threshold) + ".exr"),
                     &lum.ms, &lum.note);
    if (!l.empty()) lum.error = errors(l, truth, region, measured);
    char label[64];
    std::snprintf(label, sizeof label, "luminance-hdr-cli -t %g (anti-ghosting)", threshold);
    row(name, threshold < 0 ? "luminance-hdr-cli (no anti-ghosting)" : label, lum);
  }
}

void simulated(const fs::path& data, int seeds) {
  std::printf("## Simulated motion (truth: the reference frame's scene)\n\n");
  header();
  const CameraCurve camera = loadDorfCurves(data / "crf")[50];
  for (const char* scene : {"city", "forest", "sunset"}) {
    const Image background = readImage(data / "probes/latlong" / (std::string(scene) + ".exr"));
    for (int seed = 1; seed <= seeds; ++seed) {
      SimulateOptions options;
      options.stops = {-2, -1, 0, 1, 2};
      options.noise = 1.0;
      options.seed = static_cast<std::uint32_t>(seed);
      MotionOptions motion;
      motion.leaves = 3;
      const SimulatedBracket sim = simulateMotionBracket(background, camera, options, motion);
      const Image& truth = sim.scenes[sim.reference];
      std::vector<std::uint8_t> region(truth.pixelCount(), 0), measured(truth.pixelCount(), 0);
      const double factor = sim.scale * std::exp2(options.stops[sim.reference]);
      for (std::size_t p = 0; p < region.size(); ++p) {
        for (const auto& m : sim.motion) region[p] |= m[p];
        bool in = true;
        for (int c = 0; c < 3; ++c) {
          const double x = truth.pixels[p * truth.channels + c] * factor;
          in &= x > 0.01 && x < 0.9;
        }
        measured[p] = in;
      }
      // 8-bit TIFFs for Luminance HDR: its image loader (Qt's, as installed here) has no PNG
      // handler.
      test::TempDir work;
      std::vector<fs::path> files;
      for (std::size_t j = 0; j < sim.bracket.size(); ++j) {
        files.push_back(work / (std::to_string(j) + ".tif"));
        writeCodeImage(files.back(), sim.bracket.images[j]);
      }
      compare(std::string(scene) + " seed " + std::to_string(seed), sim.bracket, sim.reference,
              truth, region, measured, files, work.path());
    }
  }
  std::printf("\n");
}

void sculptureGarden(const fs::path& data) {
  std::printf(
      "## sculpture_garden (truth: the reference frame alone, through probe's response)\n\n");
  header();
  const fs::path list = data / "brackets/sculpture_garden/exposures.txt";
  Bracket bracket = loadBracketFromList(list);
  AssembleResult ours;
  runProbe(bracket, true, -1, &ours);
  const int ref = ours.deghost.reference;
  const CodeImage& z = bracket.images[ref];
  Image truth(bracket.width(), bracket.height(), 3);
  std::vector<std::uint8_t> region(z.pixelCount(), 0), measured(z.pixelCount(), 0);
  for (std::size_t p = 0; p < z.pixelCount(); ++p) {
    bool in = true;
    for (int c = 0; c < 3; ++c) {
      const int code = z.code(p * 3 + c);
      in &= code >= 20 && code <= 235;
      truth.pixels[p * 3 + c] =
          static_cast<float>(std::exp(ours.curve.g(c, code)) / bracket.exposures[ref]);
    }
    measured[p] = in;
    for (const auto& m : ours.deghost.masks) region[p] |= !m.empty() && m[p] >= 128;
  }
  test::TempDir work;
  compare("sculpture_garden", bracket, ref, truth, region, measured, bracket.files, work.path());
  std::printf(
      "\nReference %s (probe's choice: most well-exposed pixels); moving regions: %.1f %% of the "
      "pixels, %.1f %% of them measured in the reference.\n\n",
      bracket.files[ref].filename().string().c_str(),
      100.0 * static_cast<double>(std::count(region.begin(), region.end(), 1)) /
          static_cast<double>(region.size()),
      [&] {
        std::size_t n = 0, m = 0;
        for (std::size_t p = 0; p < region.size(); ++p) {
          n += region[p];
          m += region[p] && measured[p];
        }
        return n ? 100.0 * static_cast<double>(m) / static_cast<double>(n) : 0.0;
      }());
}

}  // namespace

int main(int argc, char** argv) {
  int seeds = 2;
  fs::path data = test::sharedData();
  for (int i = 1; i < argc; ++i) {
    const std::string arg = argv[i];
    if (arg == "--seeds" && i + 1 < argc)
      seeds = std::max(1, std::atoi(argv[++i]));
    else if (arg == "--ag" && i + 1 < argc)
      antiGhostThreshold = std::atof(argv[++i]);
    else
      data = arg;
  }
  cv::setRNGSeed(1);
  std::printf("# Deghosting: probe against OpenCV %s and luminance-hdr-cli\n\n", CV_VERSION);
  simulated(data, seeds);
  sculptureGarden(data);
  return 0;
}
