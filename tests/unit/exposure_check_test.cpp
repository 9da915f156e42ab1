// The exposure-order check: consistent brackets (simulated over cameras, noise, bit depths and
// steps down to a third of a stop, and the real Memorial bracket) are never refused; inverted
// lists, out-of-order lists and frames of one brightness given different times are, with one
// line naming the two frames.
#include "probe/assemble/exposure_check.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>

#include "probe/assemble/assemble.h"
#include "probe/core/error.h"
#include "probe/simulate/simulate.h"
#include "support/brackets.h"
#include "support/paths.h"
#include "support/synthetic.h"

namespace probe {
namespace {

// The refusal threshold (exposure_check.cpp's kConsistent): consistent brackets must stay
// clear of it by this much, so that noise or a harder scene does not tip them over.
constexpr double kConsistent = 0.8;
constexpr double kMargin = 0.1;

SimulatedBracket simulateStops(const CameraCurve& camera, std::vector<double> stops, double noise,
                               int bits = 8) {
  return test::simulateStops(test::renderLatLong(test::LobeEnvironment(7), 192), camera,
                             std::move(stops), noise, bits);
}

std::string refusal(const Bracket& bracket) {
  try {
    checkExposureOrder(bracket, estimateLevels(bracket));
  } catch (const Error& e) {
    EXPECT_EQ(e.topic(), ErrorTopic::ExposureOrder);
    return e.what();
  }
  return "";
}

TEST(ExposureCheck, ConsistentSimulatedBracketsAreNeverRefused) {
  const std::vector<CameraCurve> dorf = loadDorfCurves(test::sharedData() / "crf");
  struct Case {
    CameraCurve camera;
    std::vector<double> stops;
    double noise;
    int bits;
  };
  const std::vector<Case> cases = {
      {gammaCurve(2.2), {-2, 0, 2}, 1.0, 8},
      {gammaCurve(2.2), {-1, -2.0 / 3, -1.0 / 3, 0, 1.0 / 3}, 2.0, 8},  // third-stop steps, noisy
      {gammaCurve(1.0), {-1, -2.0 / 3, -1.0 / 3, 0}, 1.0, 8},           // linear: flat shadows
      {dorf[20], {-3, -1.5, 0, 1.5, 3}, 1.0, 8},
      {dorf[50], {-1, -2.0 / 3, -1.0 / 3, 0}, 2.0, 8},
      {dorf[150], {-4, -2, 0, 2, 4}, 3.0, 8},
      {gammaCurve(2.2), {-1, -2.0 / 3, -1.0 / 3, 0}, 2.0, 16},
  };
  for (const Case& c : cases) {
    const SimulatedBracket sim = simulateStops(c.camera, c.stops, c.noise, c.bits);
    const ExposureCheck check = checkExposureOrder(sim.bracket, estimateLevels(sim.bracket));
    std::printf("[ measured ] %s, %zu stops, noise %g, %d-bit: lowest rising fraction %.4f\n",
                c.camera.name.c_str(), c.stops.size(), c.noise, c.bits, check.minRisingFraction());
    for (const ExposurePair& p : check.pairs) EXPECT_TRUE(p.judged) << c.camera.name;
    EXPECT_GE(check.minRisingFraction(), kConsistent + kMargin) << c.camera.name;
  }
}

// Above 2^20 pixels the levels and the order check read every s-th row, whole (s = 2 here):
// exactly what they find on a bracket of those rows alone, which is read in full.
TEST(ExposureCheck, BigFramesAreReadOnWholeSampledRows) {
  SimulatedBracket sim = test::simulateStops(test::renderLatLong(test::LobeEnvironment(3), 2048),
                                             gammaCurve(2.2), {-2, 0, 2}, 1.0, 8);
  Bracket& big = sim.bracket;
  ASSERT_GT(big.images.front().pixelCount(), std::size_t{1} << 20);
  Bracket rows = big;
  for (CodeImage& im : rows.images) {
    CodeImage half(im.width, (im.height + 1) / 2, im.channels, im.bitsPerSample);
    for (int y = 0; y < half.height; ++y)
      std::copy_n(im.pixel(0, 2 * y), im.width * im.channels, half.pixel(0, y));
    im = half;
  }
  ASSERT_LE(rows.images.front().pixelCount(), std::size_t{1} << 20);
  const SensorLevels a = estimateLevels(big), b = estimateLevels(rows);
  std::printf(
      "[ measured ] black %d, saturation %d on the sampled rows; %d, %d on the rows alone\n",
      a.black[0], a.saturation[0], b.black[0], b.saturation[0]);
  EXPECT_EQ(a.black, b.black);
  EXPECT_EQ(a.saturation, b.saturation);
  const ExposureCheck ca = measureExposureOrder(big, a), cb = measureExposureOrder(rows, b);
  ASSERT_EQ(ca.pairs.size(), cb.pairs.size());
  for (std::size_t k = 0; k < ca.pairs.size(); ++k) {
    EXPECT_EQ(ca.pairs[k].samples, cb.pairs[k].samples) << k;
    EXPECT_EQ(ca.pairs[k].risingFraction, cb.pairs[k].risingFraction) << k;
  }
}

TEST(ExposureCheck, MemorialIsConsistent) {
  const Bracket bracket = loadBracketFromList(test::sharedData() / "memorial/exposures.txt");
  const ExposureCheck check = measureExposureOrder(bracket, estimateLevels(bracket));
  ASSERT_EQ(check.pairs.size(), 15u);
  std::size_t judged = 0;
  for (const ExposurePair& p : check.pairs) judged += p.judged;
  for (const ExposurePair& p : check.pairs)
    std::printf("[ measured ] %s -> %s: rising fraction %.4f of %zu\n",
                bracket.files[p.shorter].filename().string().c_str(),
                bracket.files[p.longer].filename().string().c_str(), p.risingFraction, p.samples);
  std::printf("[ measured ] Memorial: %zu of 15 pairs judged, lowest rising fraction %.4f\n",
              judged, check.minRisingFraction());
  EXPECT_GE(judged, 13u);
  EXPECT_GE(check.minRisingFraction(), kConsistent + kMargin);
}

TEST(ExposureCheck, InvertedListIsRefusedNamingTheFrames) {
  SimulatedBracket sim = simulateStops(gammaCurve(2.2), {-2, 0, 2}, 1.0);
  Bracket& b = sim.bracket;
  std::reverse(b.exposures.begin(), b.exposures.end());  // longest time on the darkest frame
  // 2.png (the brightest, listed at 1/400 s) against 1.png (1/100 s): the first pair in time.
  EXPECT_EQ(refusal(b),
            "exposure times contradict the images: 2.png (1/400 s) is brighter than "
            "1.png (1/100 s)");
}

TEST(ExposureCheck, OneFrameOutOfOrderIsRefused) {
  SimulatedBracket sim = simulateStops(gammaCurve(2.2), {-3, -2, -1, 0, 1}, 1.0);
  Bracket& b = sim.bracket;
  std::swap(b.exposures[1], b.exposures[3]);
  const std::string why = refusal(b);
  EXPECT_NE(why.find("is brighter than"), std::string::npos) << why;
  EXPECT_NE(why.find("3.png"), std::string::npos) << why;
}

TEST(ExposureCheck, FramesOfOneBrightnessGivenDoublingTimesAreRefused) {
  // The tripod set: its list doubles the time from frame to frame, but four frames have
  // the same brightness (ratios 1.00 - 1.01).
  SimulatedBracket sim = simulateStops(gammaCurve(2.2), {-2, 0, 0.005, 0.01, 0.0144, 2}, 1.0);
  Bracket& b = sim.bracket;
  for (std::size_t j = 0; j < b.size(); ++j)
    b.exposures[j] = std::ldexp(1.0 / 64, static_cast<int>(j));
  const ExposureCheck measured = measureExposureOrder(b, estimateLevels(b));
  for (const ExposurePair& p : measured.pairs)
    std::printf("[ measured ] %zu -> %zu: rising fraction %.4f of %zu\n", p.shorter, p.longer,
                p.risingFraction, p.samples);
  EXPECT_EQ(refusal(b),
            "exposure times contradict the images: 1.png (1/32 s) is as bright as "
            "2.png (1/16 s)");
}

TEST(ExposureCheck, AssembleRefusesUnlessTheCheckIsOff) {
  SimulatedBracket sim = simulateStops(gammaCurve(2.2), {-2, 0, 2}, 1.0);
  std::reverse(sim.bracket.exposures.begin(), sim.bracket.exposures.end());
  AssembleOptions options;
  options.method = ResponseMethod::Linear;  // fast: the check runs for every method
  EXPECT_THROW(assemble(sim.bracket, options), Error);
  options.checkTimes = false;
  EXPECT_NO_THROW(assemble(sim.bracket, options));
}

}  // namespace
}  // namespace probe
