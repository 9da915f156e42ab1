// Refined exposure times (--refine-times): nominal times off by up to +-10 %, as real shutters
// are, brought back from the images.
//
// What the images can tell: through a known curve (a linear camera, a saved response) the ratios
// themselves; jointly with the Debevec solve only up to one common power of all ln ratios (g,
// ln E and ln t scaled together fit equally well: Grossberg & Nayar's exponential ambiguity),
// which the nominal list then sets. The tests hold each part to what it can deliver.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>

#include "probe/assemble/align.h"
#include "probe/assemble/assemble.h"
#include "probe/assemble/exposure_check.h"
#include "probe/core/error.h"
#include "probe/simulate/simulate.h"
#include "support/paths.h"
#include "support/synthetic.h"

namespace probe {
namespace {

// The largest relative error of any frame's ratio to the reference.
double worstRatioError(const std::vector<double>& t, const std::vector<double>& truth,
                       std::size_t ref) {
  double worst = 0;
  for (std::size_t j = 0; j < t.size(); ++j)
    worst = std::max(worst, std::abs((t[j] / t[ref]) / (truth[j] / truth[ref]) - 1));
  return worst;
}

// The same after the best common power of the ln ratios (least squares) is taken out: what the
// images fix in a joint solve.
double shapeError(const std::vector<double>& t, const std::vector<double>& truth, std::size_t ref) {
  double num = 0, den = 0;
  for (std::size_t j = 0; j < t.size(); ++j) {
    const double lt = std::log(truth[j] / truth[ref]);
    num += lt * std::log(t[j] / t[ref]);
    den += lt * lt;
  }
  std::vector<double> unpowered(t.size());
  for (std::size_t j = 0; j < t.size(); ++j)
    unpowered[j] = std::exp(std::log(t[j] / t[ref]) * den / num);
  return worstRatioError(unpowered, truth, ref);
}

SimulatedBracket perturbedBracket(int frames, std::uint32_t seed, const CameraCurve& camera) {
  SimulateOptions options;
  options.stops.clear();
  for (int i = 0; i < frames; ++i) options.stops.push_back(i - frames / 2);
  options.noise = 1.0;
  options.seed = seed;
  options.timeError = 0.1;
  return simulateBracket(test::renderLatLong(test::LobeEnvironment(7), 192), camera, options);
}

TEST(RefineTimes, JointSolveRecoversTheRatiosUpToOnePower) {
  const std::vector<CameraCurve> dorf = loadDorfCurves(test::sharedData() / "crf");
  for (int frames : {5, 9}) {
    for (std::uint32_t seed = 1; seed <= 4; ++seed) {
      const SimulatedBracket sim =
          perturbedBracket(frames, seed, seed % 2 ? gammaCurve(2.2) : dorf[20 * seed]);
      const Bracket& b = sim.bracket;
      const std::size_t ref = b.byExposure()[b.size() / 2];
      DebevecOptions d;
      d.refineExposures = true;
      ResponseReport report;
      recoverResponseDebevec(b, estimateLevels(b), d, &report);
      ASSERT_EQ(report.refinedExposures.size(), b.size());
      const double before = worstRatioError(b.exposures, sim.trueExposures, ref);
      const double after = worstRatioError(report.refinedExposures, sim.trueExposures, ref);
      const double shape = shapeError(report.refinedExposures, sim.trueExposures, ref);
      std::printf(
          "[ measured ] %d frames, seed %u: worst ratio error %.4f -> %.4f; past the common "
          "power %.4f (power set by the list %.4f)\n",
          frames, seed, before, after, shape, report.refinePower);
      // Measured 0.0001-0.0013 on these cases; 0.004 leaves room for other noise draws. Without
      // the refinement it is the listed error itself, 0.07-0.16.
      EXPECT_LT(shape, 0.004) << frames << " frames, seed " << seed;
      // What remains is the power the nominal list sets, a statistic of the list's own errors
      // (measured 0.005-0.039 against 0.067-0.161 before): better than the list.
      EXPECT_LT(after, before) << frames << " frames, seed " << seed;
      EXPECT_DOUBLE_EQ(report.refinedExposures[ref], b.exposures[ref]);
    }
  }
}

TEST(RefineTimes, AKnownCurveFixesTheRatiosWithinOnePercent) {
  const std::vector<CameraCurve> dorf = loadDorfCurves(test::sharedData() / "crf");
  for (std::uint32_t seed = 1; seed <= 12; ++seed) {
    // A saved curve (the camera's own, as `--response FILE.csv` after a calibration) and a
    // linear camera (raw data, `--response linear`).
    const CameraCurve camera = seed % 2 ? dorf[(40 * seed) % 201] : gammaCurve(1.0);
    const SimulatedBracket sim = perturbedBracket(5, seed, camera);
    const Bracket& b = sim.bracket;
    const SensorLevels levels = estimateLevels(b);
    const ResponseCurve curve =
        seed % 2 ? trueResponse(camera, b.bits(), b.channels()) : linearResponse(levels, b.bits());
    const std::vector<double> refined = refineExposuresWithCurve(b, curve, levels);
    const std::size_t ref = b.byExposure()[b.size() / 2];
    const double before = worstRatioError(b.exposures, sim.trueExposures, ref);
    const double after = worstRatioError(refined, sim.trueExposures, ref);
    std::printf("[ measured ] %s, seed %u: worst ratio error %.4f -> %.4f\n", camera.name.c_str(),
                seed, before, after);
    // The bar is 1 %; measured 0.0001-0.0005 (the listed error 0.04-0.17).
    EXPECT_LT(after, 0.01) << camera.name << ", seed " << seed;
    EXPECT_DOUBLE_EQ(refined[ref], b.exposures[ref]);
  }
}

TEST(RefineTimes, TheMergeUsesTheRefinedTimes) {
  const Image scene = test::renderLatLong(test::LobeEnvironment(7), 192);
  SimulateOptions sim;
  sim.stops = {-2, -1, 0, 1, 2};
  sim.seed = 3;
  sim.timeError = 0.1;
  const SimulatedBracket shot = simulateBracket(scene, gammaCurve(1.0), sim);
  AssembleOptions options;
  options.method = ResponseMethod::Linear;
  const AssembleResult plain = assemble(shot.bracket, options);
  EXPECT_EQ(plain.exposures, shot.bracket.exposures);
  options.refineTimes = true;
  const AssembleResult fixed = assemble(shot.bracket, options);
  ASSERT_EQ(fixed.exposures.size(), shot.bracket.size());
  EXPECT_NE(fixed.exposures, shot.bracket.exposures);
  // The radiance against the scene, up to one gain: the RMS of ln(L / scene) about its mean.
  // With the listed times each frame's pixels are off by its own time's error, a few percent.
  auto logError = [&](const Image& im) {
    double sum = 0, squares = 0;
    std::size_t n = 0;
    for (std::size_t i = 0; i < im.pixels.size(); ++i) {
      if (i % im.channels == 3) continue;
      const double a = im.pixels[i],
                   b = scene.pixels[i / im.channels * scene.channels + i % im.channels];
      if (!(a > 0) || !(b > 0)) continue;
      const double d = std::log(a / b);
      sum += d;
      squares += d * d;
      ++n;
    }
    const double mean = sum / static_cast<double>(n);
    return std::sqrt(std::max(0.0, squares / static_cast<double>(n) - mean * mean));
  };
  const double before = logError(plain.radiance), after = logError(fixed.radiance);
  std::printf(
      "[ measured ] radiance error (RMS of ln, gain removed): %.4f with the listed times, "
      "%.4f refined\n",
      before, after);
  EXPECT_LT(after, 0.75 * before);
}

TEST(RefineTimes, AnAlignedRealBracketKeepsPlausibleTimes) {
  // sculpture_garden's list doubles the time from frame to frame, as its camera did to within a
  // few percent. Registered and warped (warpBracket marks the footprint around clipped codes
  // clipped), the long frames hold clipped codes whose truth is under saturation: read as values
  // they would inflate the longest frame's time 4x (the joint solve's 74 %, with a fit 54x the
  // noise). Measured: within 4 % of the list, both ways.
  Bracket b = loadBracketFromList(test::sharedData() / "brackets/sculpture_garden/exposures.txt");
  const std::vector<double> listed = b.exposures;
  warpBracket(b, registerBracket(b));
  const SensorLevels levels = estimateLevels(b);
  const std::vector<double> linear =
      refineExposuresWithCurve(b, recoverResponseDebevec(b, levels), levels);
  DebevecOptions d;
  d.refineExposures = true;
  ResponseReport report;
  recoverResponseDebevec(b, levels, d, &report);
  const std::size_t ref = b.byExposure()[b.size() / 2];
  for (std::size_t j = 0; j < b.size(); ++j) {
    const double a = (linear[j] / linear[ref]) / (listed[j] / listed[ref]) - 1;
    const double c =
        (report.refinedExposures[j] / report.refinedExposures[ref]) / (listed[j] / listed[ref]) - 1;
    std::printf("[ measured ] %s: %+.4f through the curve, %+.4f joint\n",
                b.files[j].filename().string().c_str(), a, c);
    EXPECT_LT(std::abs(a), 0.1) << b.files[j];
    EXPECT_LT(std::abs(c), 0.1) << b.files[j];
  }
}

TEST(RefineTimes, ACurveOfTheWrongShapeIsRefused) {
  const SimulatedBracket sim = perturbedBracket(3, 1, gammaCurve(2.2));
  const SensorLevels levels = estimateLevels(sim.bracket);
  EXPECT_THROW(refineExposuresWithCurve(sim.bracket, trueResponse(gammaCurve(2.2), 16, 3), levels),
               Error);
  EXPECT_THROW(refineExposuresWithCurve(sim.bracket, trueResponse(gammaCurve(2.2), 8, 1), levels),
               Error);
}

TEST(RefineTimes, RobertsonIsRefused) {
  const SimulatedBracket sim = perturbedBracket(3, 1, gammaCurve(2.2));
  AssembleOptions options;
  options.method = ResponseMethod::Robertson;
  options.refineTimes = true;
  EXPECT_THROW(assemble(sim.bracket, options), Error);
}

}  // namespace
}  // namespace probe
