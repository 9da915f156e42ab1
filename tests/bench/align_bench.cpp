// Registration of simulated hand-held brackets (probe simulate --shake: per-frame camera
// rotations of up to 1.5 % of the width in yaw and pitch, 1 degree of roll each, so up to 3 % and
// 2 degrees between frames, 0.3 % scale, a 60 degree lens) against the true transforms:
// probe's registerBracket, today's translation-only findShifts, and Hugin's align_image_stack
// (scripts/bench-peers.sh) run as a subprocess on the same files (written under a temporary
// folder), timed as a whole process with -p (estimation only, no remapping).
//
//   build/release/bin/align_bench [DATA_DIR]
//
// Prints Markdown (the table in docs/benchmarks.md comes from it). Error: RMS over a 17 x 17 grid
// of where each non-reference frame's estimated and true transforms put the reference's pixels,
// averaged over the frames; "max" is the worst frame.
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <string>
#include <vector>

#include "bench_common.h"
#include "probe/assemble/align.h"
#include "probe/assemble/simulate.h"
#include "probe/core/error.h"
#include "probe/core/image_io.h"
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
    const double d = transformDistanceRms(estimated[j], sim.truth[j], sim.bracket.width(), sim.bracket.height());
    if (d == 0) continue;  // the reference
    e.mean += d;
    e.worst = std::max(e.worst, d);
    ++n;
  }
  e.mean /= std::max(n, 1);
  return e;
}

}  // namespace

int main(int argc, char** argv) {
  const fs::path data = argc > 1 ? fs::path(argv[1]) : test::sharedData();
  struct Case {
    const char* probe;
    std::vector<double> stops;
    std::uint32_t seed;
  };
  const std::vector<Case> cases = {{"city", {-2, -1, 0}, 1},   {"lobby", {-2, -1, 0, 1, 2}, 2},
                                   {"forest", {-1, 0, 1}, 3},  {"studio", {-2, 0, 2}, 4},
                                   {"sunset", {-1, 0, 1}, 5},  {"lobby", {-2, 0, 2}, 6}};
  const bool haveAis = std::system("command -v align_image_stack >/dev/null 2>&1") == 0;
  std::printf("| scene | stops | seed | probe error mean / max (px) | probe ms | findShifts error mean / max (px) | "
              "findShifts ms | align_image_stack -p ms |\n|---|---|---|---|---|---|---|---|\n");
  for (const Case& c : cases) {
    const Image radiance = readImage(data / "probes/latlong" / (std::string(c.probe) + ".exr"));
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
      char text[64];
      std::snprintf(text, sizeof text, "%.3f / %.3f | %.0f", probeErrors.mean, probeErrors.worst, probeMs);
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

    std::string aisMs = "not installed";
    if (haveAis) {
      test::TempDir dir;
      writeBracket(dir.path(), sim.bracket);
      std::string command = "align_image_stack -p " + (dir / "out.pto").string();
      for (const fs::path& f : sim.bracket.files) command += " " + (dir / f.filename()).string();
      command += " >/dev/null 2>&1";
      t0 = Clock::now();
      const int rc = std::system(command.c_str());
      char text[32];
      std::snprintf(text, sizeof text, rc == 0 ? "%.0f" : "%.0f (failed)", secondsSince(t0) * 1e3);
      aisMs = text;
    }
    std::string stops;
    for (double s : c.stops) stops += (stops.empty() ? "" : ",") + std::to_string(static_cast<int>(s));
    std::printf("| %s | %s | %u | %s | %.2f / %.2f | %.0f | %s |\n", c.probe, stops.c_str(), c.seed,
                probeText.c_str(), shiftErrors.mean, shiftErrors.worst, shiftMs,
                aisMs.c_str());
  }
  return 0;
}
