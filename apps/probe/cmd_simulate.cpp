// `probe simulate`: photograph an HDR image with a simulated camera, writing a bracket.
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <string>
#include <vector>

#include "commands.h"
#include "number_list.h"
#include "probe/core/atomic_file.h"
#include "probe/core/error.h"
#include "probe/core/image_io.h"
#include "probe/simulate/simulate.h"
#include "view_options.h"

namespace probe::cli {
namespace {

struct SimulateCliOptions {
  std::string input;
  std::string response = "gamma:2.2";
  std::string stops = "-2,0,2";
  std::string crf;
  double noise = 1.0;
  double timeError = 0;
  int bits = 8;
  std::uint32_t seed = 1;
  std::string shake;  // "SHIFT,DEGREES[,SCALE]"
  double fov = ShakeOptions{}.fovDegrees;
  std::string output;
  bool motion = false;
  MotionOptions moving;
  bool chromeBall = false;
  ChromeBallOptions ball;
  std::string size = "900x600";
  double focalMm = 50, sensorMm = 36;
  std::string ballAt, crop, background;
  bool noPhotographer = false;
  int threads = 0;
};

// --size WxH, --ball-at X,Y, --crop X,Y,W,H into the ball's options.
void parseBallGeometry(const SimulateCliOptions& o, ChromeBallOptions& ball) {
  const auto [w, h] = parseSize(o.size);  // the photo's 8 .. 16384 is checked by the library
  ball.width = w;
  ball.height = h;
  if (!(o.sensorMm > 0 && o.focalMm > 0))
    throw Error("--focal and --sensor-width must be positive (mm)");
  ball.focalPixels = o.focalMm / o.sensorMm * w;
  if (!o.ballAt.empty()) {
    const std::vector<double> at = parseNumberList("--ball-at", o.ballAt, "450,300");
    if (at.size() != 2) throw Error("--ball-at " + o.ballAt + ": give X,Y in pixels, e.g. 450,300");
    ball.centerX = at[0];
    ball.centerY = at[1];
  }
  if (!o.crop.empty()) {
    const std::vector<double> c = parseNumberList("--crop", o.crop, "100,50,500,500");
    if (c.size() != 4)
      throw Error("--crop " + o.crop + ": give X,Y,WIDTH,HEIGHT in pixels, e.g. 100,50,500,500");
    ball.cropX = static_cast<int>(c[0]);
    ball.cropY = static_cast<int>(c[1]);
    ball.cropWidth = static_cast<int>(c[2]);
    ball.cropHeight = static_cast<int>(c[3]);
  }
  ball.photographer = !o.noPhotographer;
}

CameraCurve camera(const SimulateCliOptions& o) {
  const std::string& r = o.response;
  if (r.rfind("dorf:", 0) == 0) {
    const std::filesystem::path folder =
        o.crf.empty() ? std::filesystem::path("../shared/data/crf") : std::filesystem::path(o.crf);
    const std::vector<CameraCurve> curves = loadDorfCurves(folder);
    char* end = nullptr;
    const long n = std::strtol(r.c_str() + 5, &end, 10);
    if (*end != '\0' || n < 0 || n >= static_cast<long>(curves.size()))
      throw Error("--response " + r +
                  ": DoRF curves are dorf:0 .. dorf:" + std::to_string(curves.size() - 1));
    return curves[static_cast<std::size_t>(n)];
  }
  if (r.rfind("gamma:", 0) == 0) {
    char* end = nullptr;
    const double gamma = std::strtod(r.c_str() + 6, &end);
    if (*end != '\0' || !(gamma > 0)) throw Error("--response " + r + ": gamma must be positive");
    return gammaCurve(gamma);
  }
  if (r.size() > 4 && r.substr(r.size() - 4) == ".csv")
    return cameraFromResponse(loadResponseCsv(r));
  throw Error("--response " + r + ": use dorf:N, gamma:G or a response FILE.csv");
}

int runSimulate(const SimulateCliOptions& o) {
  const CameraCurve cam = camera(o);
  SimulateOptions options;
  options.stops = parseNumberList("--stops", o.stops, "-2,0,2");
  options.noise = o.noise;
  if (!(o.timeError >= 0 && o.timeError < 1))
    throw Error("--time-error must be at least 0 and below 1");
  options.timeError = o.timeError;
  options.bits = o.bits;
  options.seed = o.seed;
  if (o.motion && !o.shake.empty())
    throw Error(
        "--motion and --shake do not combine yet: simulate moving objects on a tripod, or a "
        "still scene hand-held");
  if (!o.shake.empty()) {
    const std::vector<double> shake = parseNumberList("--shake", o.shake, "0.02,1");
    if (shake.size() < 2 || shake.size() > 3)
      throw Error("--shake " + o.shake +
                  ": give SHIFT,DEGREES or SHIFT,DEGREES,SCALE, e.g. 0.02,1");
    options.shake.maxShift = shake[0];
    options.shake.maxRollDegrees = shake[1];
    options.shake.maxScale = shake.size() > 2 ? shake[2] : 0.0;
    options.shake.fovDegrees = o.fov;
  }
  if (o.chromeBall) {
    if (o.motion || !o.shake.empty())
      throw Error("--chrome-ball takes --jitter, not --motion or --shake");
    ChromeBallOptions ball = o.ball;
    parseBallGeometry(o, ball);
    const Image environment = readImage(o.input);
    Image background;
    if (!o.background.empty()) {
      background = readImage(o.background);
      ball.background = &background;
    }
    const ChromeBallBracket sim = simulateChromeBall(environment, cam, options, ball, o.threads);
    writeBracket(o.output, sim.simulated.bracket);
    try {
      writeBallTruth(o.output, sim);
    } catch (...) {
      std::error_code ec;
      for (const auto& f : sim.simulated.bracket.files)
        std::filesystem::remove(std::filesystem::path(o.output) / f, ec);
      std::filesystem::remove(std::filesystem::path(o.output) / "exposures.txt", ec);
      throw;
    }
    const Circle& c = sim.circles.front();
    std::printf(
        "simulated %zu exposures of a chrome ball (reflectance %g, %g diameters away, focal %g px) "
        "in "
        "%s with %s, noise %g, %d-bit, seed %u -> %s\n"
        "  ball at %.2f, %.2f, radius %.2f in %s; true circles of every frame in ball.txt\n",
        sim.simulated.bracket.size(), ball.reflectance, ball.distance, ball.focalPixels,
        o.input.c_str(), cam.name.c_str(), o.noise, o.bits, o.seed, o.output.c_str(), c.cx, c.cy,
        c.radius, sim.simulated.bracket.files.front().filename().string().c_str());
    return 0;
  }
  const Image radiance = readImage(o.input);
  const SimulatedBracket sim = o.motion ? simulateMotionBracket(radiance, cam, options, o.moving)
                                        : simulateBracket(radiance, cam, options, o.threads);
  writeBracket(o.output, sim.bracket);
  if (o.timeError > 0) {
    // The true times beside the listed ones, for checking --refine-times.
    char head[128];
    std::snprintf(
        head, sizeof head,
        "# the frames' true exposure times (exposures.txt lists them off by up to %g %%)\n",
        o.timeError * 100);
    std::string truth = head;
    for (std::size_t j = 0; j < sim.bracket.size(); ++j) {
      char line[128];
      std::snprintf(line, sizeof line, "%s %.9g\n",
                    sim.bracket.files[j].filename().string().c_str(), sim.trueExposures[j]);
      truth += line;
    }
    writeTextFile(std::filesystem::path(o.output) / "true_exposures.txt", truth);
  }
  if (o.motion) {
    // The truth of a moving scene is what the reference frame was photographed from.
    const std::filesystem::path truth = std::filesystem::path(o.output) / "truth.exr";
    try {
      writeImage(truth, sim.scenes[sim.reference]);
    } catch (...) {
      std::error_code ec;
      for (const auto& f : sim.bracket.files)
        std::filesystem::remove(std::filesystem::path(o.output) / f, ec);
      std::filesystem::remove(std::filesystem::path(o.output) / "exposures.txt", ec);
      throw;
    }
  }
  if (options.shake.active()) writeShakeTruth(o.output, sim);
  std::printf(
      "simulated %zu exposures of %s with %s, noise %g, %d-bit, seed %u -> %s "
      "(exposures.txt lists them)\n",
      sim.bracket.size(), o.input.c_str(), cam.name.c_str(), o.noise, o.bits, o.seed,
      o.output.c_str());
  if (o.motion)
    std::printf(
        "  motion     %d people, %d cars, %d leaf patches; truth.exr is the scene of %s, the "
        "reference frame\n",
        o.moving.people, o.moving.cars, o.moving.leaves,
        sim.bracket.files[sim.reference].filename().string().c_str());
  if (options.shake.active())
    std::printf(
        "  shaken by hand: up to %g of the width, %g degrees of roll, %g of scale, %g degree "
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
  sub->add_option("--stops", o->stops, "Exposures in stops from the base exposure")
      ->capture_default_str();
  sub->add_option("--noise", o->noise,
                  "Noise in code levels (read noise; shot noise of this size at full well)")
      ->capture_default_str()
      ->check(CLI::NonNegativeNumber);
  sub->add_option("--time-error", o->timeError,
                  "Nominal times off the true ones by up to this fraction (0.1: +-10 %), as real "
                  "shutters are; true_exposures.txt holds the true times")
      ->capture_default_str();
  sub->add_option("--bits", o->bits, "8 (PNG) or 16 (TIFF)")
      ->capture_default_str()
      ->check(CLI::IsMember({8, 16}));
  sub->add_option("--seed", o->seed, "Random seed: same seed, same files")->capture_default_str();
  sub->add_option("--threads", o->threads,
                  "Threads (0: one per core; the files do not depend on it)")
      ->capture_default_str()
      ->check(CLI::NonNegativeNumber);
  sub->add_option(
      "--shake", o->shake,
      "Hand-held: per frame a random camera rotation, SHIFT,DEGREES[,SCALE]: image shift "
      "up to SHIFT of the width (yaw, pitch), roll up to DEGREES, scale up to SCALE "
      "(e.g. 0.02,1); writes the true transforms to shake.txt");
  sub->add_option("--fov", o->fov,
                  "Horizontal field of view of the shaken lens, degrees (sets the perspective)")
      ->capture_default_str();
  sub->add_option("-o,--output", o->output, "Folder to write the bracket into")->required();
  CLI::Option* motion = sub->add_flag(
      "--motion", o->motion,
      "Things move while the bracket is shot: people and cars cross the frame (each frame "
      "sees them elsewhere), leaves flicker; writes truth.exr, the middle (reference) "
      "frame's scene");
  o->moving.leaves = 3;
  sub->add_option("--people", o->moving.people, "With --motion: people walking across")
      ->capture_default_str()
      ->check(CLI::NonNegativeNumber)
      ->needs(motion);
  sub->add_option("--cars", o->moving.cars, "With --motion: cars driving across")
      ->capture_default_str()
      ->check(CLI::NonNegativeNumber)
      ->needs(motion);
  sub->add_option("--leaves", o->moving.leaves, "With --motion: patches of flickering leaves")
      ->capture_default_str()
      ->check(CLI::NonNegativeNumber)
      ->needs(motion);
  CLI::Option* ball = sub->add_flag("--chrome-ball", o->chromeBall,
                                    "Photograph a chrome ball placed in INPUT (a lat-long probe) "
                                    "with a perspective camera; writes the "
                                    "bracket and ball.txt, each frame's true circle");
  sub->add_option("--size", o->size, "With --chrome-ball: the photo's size, WIDTHxHEIGHT")
      ->capture_default_str()
      ->needs(ball);
  sub->add_option("--distance", o->ball.distance,
                  "With --chrome-ball: camera to ball centre, in ball diameters")
      ->capture_default_str()
      ->needs(ball);
  sub->add_option("--focal", o->focalMm, "With --chrome-ball: focal length, mm")
      ->capture_default_str()
      ->needs(ball);
  sub->add_option("--sensor-width", o->sensorMm, "With --chrome-ball: sensor width, mm")
      ->capture_default_str()
      ->needs(ball);
  sub->add_option("--ball-at", o->ballAt,
                  "With --chrome-ball: the ball's centre in the photo, X,Y pixels "
                  "(default the middle)")
      ->needs(ball);
  sub->add_option("--reflectance", o->ball.reflectance,
                  "With --chrome-ball: the ball's reflectance")
      ->capture_default_str()
      ->needs(ball);
  sub->add_option("--background", o->background,
                  "With --chrome-ball: lat-long seen past the ball (default INPUT itself)")
      ->needs(ball);
  sub->add_option("--texture", o->ball.texture,
                  "With --chrome-ball: speckle over the background, in log units per pixel (0.3: a "
                  "speckled stone floor)")
      ->check(CLI::Range(0.0, 4.0));
  sub->add_option("--clutter", o->ball.clutter,
                  "With --chrome-ball: random shapes over the background")
      ->capture_default_str()
      ->check(CLI::NonNegativeNumber)
      ->needs(ball);
  sub->add_option(
         "--lamp", o->ball.lampDegrees,
         "With --chrome-ball: a round lamp of this angular radius (degrees) the ball reflects")
      ->needs(ball);
  sub->add_option("--jitter", o->ball.jitter,
                  "With --chrome-ball: per frame the ball moves up to this many pixels")
      ->capture_default_str()
      ->needs(ball);
  sub->add_option("--crop", o->crop, "With --chrome-ball: keep only X,Y,WIDTH,HEIGHT of the photo")
      ->needs(ball);
  sub->add_option("--hand-crop", o->ball.handCrop,
                  "With --chrome-ball: crop each frame round its ball with a margin of 0 to PIXELS "
                  "on each side, "
                  "drawn per frame (frames of different sizes, as hand crops are)")
      ->check(CLI::NonNegativeNumber)
      ->needs(ball);
  sub->add_flag("--no-photographer", o->noPhotographer,
                "With --chrome-ball: no photographer and camera reflected in the ball")
      ->needs(ball);
  return [o] { return runSimulate(*o); };
}

}  // namespace probe::cli
