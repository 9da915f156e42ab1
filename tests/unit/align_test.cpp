// Registration of hand-held brackets (probe/assemble/align.h) against the simulator's true
// transforms (simulate --shake), on a tripod bracket (Memorial), and its refusals.
#include "probe/assemble/align.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <string>
#include <vector>

#include "probe/assemble/assemble.h"
#include "probe/core/error.h"
#include "probe/core/image_io.h"
#include "probe/simulate/simulate.h"
#include "support/paths.h"

namespace probe {
namespace {

// The bar: at most 0.3 px RMS over the frame (a 17 x 17 grid, corners included).
constexpr double kRegistrationTol = 0.3;

SimulatedBracket shaken(const std::string& probe, std::vector<double> stops, double shift,
                        double roll, double scale, double fov, std::uint32_t seed) {
  const Image radiance = readImage(test::sharedData() / "probes/latlong" / (probe + ".exr"));
  SimulateOptions options;
  options.stops = std::move(stops);
  options.noise = 1.0;
  options.seed = seed;
  options.shake.maxShift = shift;
  options.shake.maxRollDegrees = roll;
  options.shake.maxScale = scale;
  options.shake.fovDegrees = fov;
  return simulateBracket(radiance, gammaCurve(2.2), options);
}

std::string describe(const FrameRegistration& r) {
  char text[160];
  std::snprintf(text, sizeof text,
                "shift %.2f,%.2f px, rotation %.3f deg, scale %.4f, %s, rho %.3f%s", r.shiftX,
                r.shiftY, r.rotationDegrees, r.scale, motionModelName(r.model), r.correlation,
                r.measured ? "" : " (not measured)");
  return text;
}

// The true transform summarised as registerBracket summarises its own (on a one-frame bracket).
FrameRegistration summarised(const Homography& toFrame, const Bracket& bracket) {
  FrameRegistration r;
  r.toFrame = toFrame;
  const Homography g = toFrame.inverse();
  const double cx = (bracket.width() - 1) / 2.0, cy = (bracket.height() - 1) / 2.0;
  const auto c = g.apply(cx, cy), px = g.apply(cx + 1, cy), py = g.apply(cx, cy + 1);
  r.shiftX = c[0] - cx;
  r.shiftY = c[1] - cy;
  r.rotationDegrees =
      std::atan2(px[1] - c[1] - (py[0] - c[0]), px[0] - c[0] + py[1] - c[1]) * 57.29577951308232;
  r.scale = std::sqrt(std::abs((px[0] - c[0]) * (py[1] - c[1]) - (py[0] - c[0]) * (px[1] - c[1])));
  r.model = MotionModel::Homography;
  return r;
}

TEST(Registration, HandHeldBracketsWithinAThirdOfAPixel) {
  struct Case {
    const char* probe;
    std::vector<double> stops;
    std::uint32_t seed;
  };
  const std::vector<Case> cases = {{"city", {-2, 0, 2}, 1},
                                   {"lobby", {-2, -1, 0, 1, 2}, 2},
                                   {"forest", {-1, 0, 1}, 3},
                                   {"studio", {-2, 0, 2}, 4},
                                   {"sunset", {-1, 0, 1}, 5}};
  for (const Case& c : cases) {
    const SimulatedBracket sim = shaken(c.probe, c.stops, 0.015, 1.0, 0.003, 60, c.seed);
    const std::vector<FrameRegistration> reg = registerBracket(sim.bracket);
    for (std::size_t j = 0; j < reg.size(); ++j) {
      const double error = transformDistanceRms(reg[j].toFrame, sim.truth[j], sim.bracket.width(),
                                                sim.bracket.height());
      const double moved = transformDistanceRms(sim.truth[j], Homography{}, sim.bracket.width(),
                                                sim.bracket.height());
      std::printf("%s seed %u frame %zu: error %.3f px RMS (motion %.1f px RMS); %s; true %s\n",
                  c.probe, c.seed, j, error, moved, describe(reg[j]).c_str(),
                  describe(summarised(sim.truth[j], sim.bracket)).c_str());
      EXPECT_LE(error, kRegistrationTol)
          << c.probe << " seed " << c.seed << " frame " << j << ": " << describe(reg[j]);
      EXPECT_TRUE(reg[j].measured) << c.probe << " frame " << j;
    }
  }
}

// A hand-held camera turns about its centre: the rotation model (yaw, pitch, roll, zoom and the
// focal length, fitted) is chosen for such frames, whatever the lens, and holds the corners that
// the general homography bends where the frame has little to fit (the brightest frame's clipped
// corners: 0.32 px RMS with the homography on the lobby's +2 stop frame, 0.10 with the turn).
TEST(Registration, ACameraTurnIsFittedAsATurnWithItsFocalLength) {
  struct Case {
    const char* probe;
    std::vector<double> stops;
    double fov;
    std::uint32_t seed;
  };
  // Lenses of 40 and 90 degrees (the fit starts from 65) and the lobby's clipped +2 stop frame.
  const std::vector<Case> cases = {{"forest", {-1, 0, 1}, 40, 11},
                                   {"city", {-1, 0, 1}, 90, 12},
                                   {"lobby", {-2, -1, 0, 1, 2}, 60, 2}};
  for (const Case& c : cases) {
    const SimulatedBracket sim = shaken(c.probe, c.stops, 0.015, 1.0, 0.003, c.fov, c.seed);
    const std::vector<FrameRegistration> reg = registerBracket(sim.bracket);
    int turns = 0, moved = 0;
    for (std::size_t j = 0; j < reg.size(); ++j) {
      const double error = transformDistanceRms(reg[j].toFrame, sim.truth[j], sim.bracket.width(),
                                                sim.bracket.height());
      std::printf("%s %g deg frame %zu: error %.3f px RMS; %s\n", c.probe, c.fov, j, error,
                  describe(reg[j]).c_str());
      // Two thirds of the bar: the turn gives 0.02-0.15 px on these; the general
      // homography alone, up to 0.32 on align_bench's lobby.
      EXPECT_LE(error, 0.2) << c.probe << " " << c.fov << " deg frame " << j << ": "
                            << describe(reg[j]);
      if (j == sim.bracket.byExposure()[reg.size() / 2]) continue;
      ++moved;
      turns += reg[j].model == MotionModel::Rotation;
    }
    EXPECT_GE(2 * turns, moved) << c.probe << ": most moved frames are fitted as turns";
  }
}

}  // namespace
}  // namespace probe

namespace probe {
namespace {

TEST(Registration, TranslationOnlyShakeChoosesTheTranslation) {
  // A long lens (1 degree of field): a shaken camera's image only shifts (the perspective of a
  // 15 px yaw is under a thousandth of a pixel), so the richer models cannot matter.
  const SimulatedBracket sim = shaken("lobby", {-2, 0, 2}, 0.015, 0.0, 0.0, 1.0, 5);
  const std::vector<FrameRegistration> reg = registerBracket(sim.bracket);
  for (std::size_t j = 0; j < reg.size(); ++j) {
    const double error = transformDistanceRms(reg[j].toFrame, sim.truth[j], sim.bracket.width(),
                                              sim.bracket.height());
    EXPECT_EQ(reg[j].model, MotionModel::Translation) << "frame " << j << ": " << describe(reg[j]);
    EXPECT_LE(error, kRegistrationTol) << "frame " << j << ": " << describe(reg[j]);
  }
}

// The steps run side by side and each ECC pass sums in fixed chunks: the registration is the
// same, to the bit, on one thread and on several.
TEST(Registration, TheResultDoesNotDependOnTheThreadCount) {
  const SimulatedBracket sim = shaken("lobby", {-2, -1, 0, 1, 2}, 0.015, 1.0, 0.003, 60, 2);
  const std::vector<FrameRegistration> one = registerBracket(sim.bracket, {}, 1);
  for (int threads : {2, 3}) {
    const std::vector<FrameRegistration> many = registerBracket(sim.bracket, {}, threads);
    ASSERT_EQ(many.size(), one.size());
    for (std::size_t j = 0; j < one.size(); ++j) {
      EXPECT_EQ(many[j].toFrame.m, one[j].toFrame.m)
          << "frame " << j << ", threads " << threads << ": " << describe(many[j]) << " against "
          << describe(one[j]);
      EXPECT_EQ(many[j].model, one[j].model) << "frame " << j;
      EXPECT_EQ(many[j].correlation, one[j].correlation) << "frame " << j;
    }
  }
}

TEST(Registration, MemorialTripodBracketStaysNearIdentity) {
  // The authors registered the frames to about a pixel (assemble_test's MTB twin allows 1 px per
  // axis): every frame's centre within 1 px, its rotation under 0.1 degree and its scale within
  // 0.5 % (some steps between these film scans do choose a homography, at scales of 1.001 to
  // 1.003, which their corners show as 1 to 2.5 px), and every frame measured.
  const Bracket bracket = loadBracketFromList(test::sharedData() / "memorial/exposures.txt");
  const std::vector<FrameRegistration> reg = registerBracket(bracket);
  for (std::size_t j = 0; j < reg.size(); ++j) {
    const std::string what = bracket.files[j].filename().string() + ": " + describe(reg[j]);
    EXPECT_LE(std::abs(reg[j].shiftX), 1.0) << what;
    EXPECT_LE(std::abs(reg[j].shiftY), 1.0) << what;
    EXPECT_LE(std::abs(reg[j].rotationDegrees), 0.1) << what;
    EXPECT_LE(std::abs(reg[j].scale - 1), 0.005) << what;
    EXPECT_TRUE(reg[j].measured) << what;
  }
}

TEST(Registration, AFrameShakenOutOfTheFrameIsAnError) {
  // The middle frame of a tripod bracket, and two frames showing another part of the scene.
  const Image radiance = readImage(test::sharedData() / "probes/latlong/lobby.exr");
  SimulateOptions options;
  options.stops = {-2, 0, 2};
  SimulatedBracket sim = simulateBracket(radiance, gammaCurve(2.2), options);
  Bracket& bracket = sim.bracket;
  for (std::size_t j : {0u, 2u}) {
    CodeImage& im = bracket.images[j];
    CodeImage moved = im;
    for (int y = 0; y < im.height; ++y)
      for (int x = 0; x < im.width; ++x)
        std::copy_n(im.pixel((x + im.width / 2) % im.width, im.height - 1 - y), im.channels,
                    moved.pixel(x, y));
    im = moved;
  }
  try {
    const std::vector<FrameRegistration> reg = registerBracket(bracket);
    std::string all;
    for (const FrameRegistration& r : reg) all += describe(r) + "; ";
    FAIL() << "registered: " << all;
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("cannot be registered"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find(".png"), std::string::npos) << e.what();
  }
}

TEST(Registration, WarpSetsCoverageAndTheMergeFillsFromTheFramesThatCover) {
  const SimulatedBracket sim = shaken("forest", {-1, 0, 1}, 0.015, 1.0, 0.0, 60, 6);
  Bracket bracket = sim.bracket;
  const std::vector<FrameRegistration> reg = registerBracket(bracket);
  warpBracket(bracket, reg);
  ASSERT_EQ(bracket.coverage.size(), 3u);
  EXPECT_TRUE(bracket.coverage[1].empty()) << "the reference is not resampled";
  for (std::size_t j : {0u, 2u}) {
    std::size_t uncovered = 0;
    for (std::uint8_t c : bracket.coverage[j]) uncovered += c == 0;
    // The frames moved by several pixels: their borders bring in strips they do not cover.
    EXPECT_GT(uncovered, 0u) << "frame " << j;
    EXPECT_LT(uncovered, bracket.coverage[j].size() / 5) << "frame " << j;
  }
  Bracket cropped = bracket;
  const PixelRect rect = cropToCommonCoverage(cropped);
  EXPECT_GT(rect.width, bracket.width() * 8 / 10);
  EXPECT_GT(rect.height, bracket.height() * 8 / 10);
  EXPECT_TRUE(cropped.coverage.empty());
  EXPECT_EQ(cropped.width(), rect.width);
}

}  // namespace
}  // namespace probe
