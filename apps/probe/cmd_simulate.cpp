// `probe simulate`: photograph an HDR image with a simulated camera, writing a bracket.
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <string>
#include <vector>

#include "commands.h"
#include "number_list.h"
#include "probe/assemble/simulate.h"
#include "probe/core/error.h"
#include "probe/core/image_io.h"

namespace probe::cli {
namespace {

struct SimulateCliOptions {
  std::string input;
  std::string response = "gamma:2.2";
  std::string stops = "-2,0,2";
  std::string crf;
  double noise = 1.0;
  int bits = 8;
  std::uint32_t seed = 1;
  std::string shake;  // "SHIFT,DEGREES[,SCALE]"
  double fov = ShakeOptions{}.fovDegrees;
  std::string output;
};

CameraCurve camera(const SimulateCliOptions& o) {
  const std::string& r = o.response;
  if (r.rfind("dorf:", 0) == 0) {
    const std::filesystem::path folder = o.crf.empty() ? std::filesystem::path("../shared/data/crf") : std::filesystem::path(o.crf);
    const std::vector<CameraCurve> curves = loadDorfCurves(folder);
    char* end = nullptr;
    const long n = std::strtol(r.c_str() + 5, &end, 10);
    if (*end != '\0' || n < 0 || n >= static_cast<long>(curves.size()))
      throw Error("--response " + r + ": DoRF curves are dorf:0 .. dorf:" + std::to_string(curves.size() - 1));
    return curves[static_cast<std::size_t>(n)];
  }
  if (r.rfind("gamma:", 0) == 0) {
    char* end = nullptr;
    const double gamma = std::strtod(r.c_str() + 6, &end);
    if (*end != '\0' || !(gamma > 0)) throw Error("--response " + r + ": gamma must be positive");
    return gammaCurve(gamma);
  }
  if (r.size() > 4 && r.substr(r.size() - 4) == ".csv") return cameraFromResponse(loadResponseCsv(r));
  throw Error("--response " + r + ": use dorf:N, gamma:G or a response FILE.csv");
}

int runSimulate(const SimulateCliOptions& o) {
  const CameraCurve cam = camera(o);
  SimulateOptions options;
  options.stops = parseNumberList("--stops", o.stops, "-2,0,2");
  options.noise = o.noise;
  options.bits = o.bits;
  options.seed = o.seed;
  if (!o.shake.empty()) {
    const std::vector<double> shake = parseNumberList("--shake", o.shake, "0.02,1");
    if (shake.size() < 2 || shake.size() > 3)
      throw Error("--shake " + o.shake + ": give SHIFT,DEGREES or SHIFT,DEGREES,SCALE, e.g. 0.02,1");
    options.shake.maxShift = shake[0];
    options.shake.maxRollDegrees = shake[1];
    options.shake.maxScale = shake.size() > 2 ? shake[2] : 0.0;
    options.shake.fovDegrees = o.fov;
  }
  const Image radiance = readImage(o.input);
  const SimulatedBracket sim = simulateBracket(radiance, cam, options);
  writeBracket(o.output, sim.bracket);
  if (options.shake.active()) writeShakeTruth(o.output, sim);
  std::printf("simulated %zu exposures of %s with %s, noise %g, %d-bit, seed %u -> %s "
              "(exposures.txt lists them)\n",
              sim.bracket.size(), o.input.c_str(), cam.name.c_str(), o.noise, o.bits, o.seed,
              o.output.c_str());
  if (options.shake.active())
    std::printf("  shaken by hand: up to %g of the width, %g degrees of roll, %g of scale, %g degree "
                "lens; true transforms in shake.txt\n",
                options.shake.maxShift, options.shake.maxRollDegrees, options.shake.maxScale,
                options.shake.fovDegrees);
  return 0;
}

}  // namespace

Command addSimulateCommand(CLI::App& app) {
  auto o = std::make_shared<SimulateCliOptions>();
  CLI::App* sub = app.add_subcommand(
      "simulate",
      "Photograph an HDR image with a simulated camera (response curve, shot and read noise, "
      "clipping, quantisation): writes a bracket and its exposures.txt");
  sub->add_option("input", o->input, "HDR image (scene-linear)")->required();
  sub->add_option("--response", o->response,
                  "Camera curve: dorf:N (DoRF database, 0..200), gamma:G, or a saved FILE.csv")
      ->capture_default_str();
  sub->add_option("--crf", o->crf, "Folder holding the DoRF files (default ../shared/data/crf)");
  sub->add_option("--stops", o->stops, "Exposures in stops from the base exposure")->capture_default_str();
  sub->add_option("--noise", o->noise, "Noise in code levels (read noise; shot noise of this size at full well)")
      ->capture_default_str()
      ->check(CLI::NonNegativeNumber);
  sub->add_option("--bits", o->bits, "8 (PNG) or 16 (TIFF)")->capture_default_str()->check(CLI::IsMember({8, 16}));
  sub->add_option("--seed", o->seed, "Random seed: same seed, same files")->capture_default_str();
  sub->add_option("--shake", o->shake,
                  "Hand-held: per frame a random camera rotation, SHIFT,DEGREES[,SCALE]: image shift "
                  "up to SHIFT of the width (yaw, pitch), roll up to DEGREES, scale up to SCALE "
                  "(e.g. 0.02,1); writes the true transforms to shake.txt");
  sub->add_option("--fov", o->fov, "Horizontal field of view of the shaken lens, degrees (sets the perspective)")
      ->capture_default_str();
  sub->add_option("-o,--output", o->output, "Folder to write the bracket into")->required();
  return [o] { return runSimulate(*o); };
}

}  // namespace probe::cli
