// Assembly: exposure lists, bracket checks, levels, response recovery and merging, checked
// against simulated brackets whose true response and radiance are known, including the hard
// cases (few exposures, close exposures, heavy clipping, noise, few codes, 16 bit, a sun,
// an almost black bracket).
#include "probe/assemble/assemble.h"

#include <gtest/gtest.h>

#include <cmath>
#include <fstream>

#include "probe/assemble/deghost.h"
#include "probe/assemble/exposure_check.h"
#include "probe/core/error.h"
#include "probe/core/image_io.h"
#include "probe/core/stats.h"
#include "probe/simulate/simulate.h"
#include "support/brackets.h"
#include "support/clipping.h"
#include "support/paths.h"
#include "support/synthetic.h"
#include "support/temp_dir.h"

namespace probe {
namespace {

using test::TempDir;

// ---------------------------------------------------------------------------------------------
// Inputs

TEST(ExposureTimes, ParsesDecimalsAndFractions) {
  EXPECT_DOUBLE_EQ(parseSeconds("1/250"), 0.004);
  EXPECT_DOUBLE_EQ(parseSeconds(" 0.5 "), 0.5);
  EXPECT_DOUBLE_EQ(parseSeconds("32"), 32.0);
  EXPECT_DOUBLE_EQ(parseSeconds("1/3.2"), 1 / 3.2);
  for (const char* bad : {"", "abc", "0", "-1", "1/0", "1/", "/2", "1e999", "nan"})
    EXPECT_THROW(parseSeconds(bad), Error) << "'" << bad << "'";
  EXPECT_EQ(parseTimes("1/250,1/60,1/15").size(), 3u);
}

TEST(ExposureList, ReadsTheMemorialListRelativeToItsFolder) {
  const auto list = readExposureList(test::sharedData() / "memorial/exposures.txt");
  ASSERT_EQ(list.size(), 16u);
  EXPECT_EQ(list.front().file, test::sharedData() / "memorial/memorial0061.png");
  EXPECT_DOUBLE_EQ(list.front().seconds, 32.0);
  EXPECT_DOUBLE_EQ(list.back().seconds, 1.0 / 1024);
}

TEST(ExposureList, CommentsBlankLinesAndErrorsWithLineNumbers) {
  TempDir dir;
  test::writeBytes(dir / "ok.txt", "# a comment\n\na b.png 1/8   # trailing comment\nc.png 2\n");
  const auto list = readExposureList(dir / "ok.txt");
  ASSERT_EQ(list.size(), 2u);
  EXPECT_EQ(list[0].file, dir / "a b.png") << "names may hold spaces";
  EXPECT_DOUBLE_EQ(list[1].seconds, 2.0);
  test::writeBytes(dir / "bad.txt", "a.png 1/8\nb.png fast\n");
  try {
    readExposureList(dir / "bad.txt");
    FAIL();
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("line 2"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("bad.txt"), std::string::npos) << e.what();
  }
  test::writeBytes(dir / "empty.txt", "# nothing\n");
  EXPECT_THROW(readExposureList(dir / "empty.txt"), Error);
  EXPECT_THROW(readExposureList(dir / "missing.txt"), Error);
}

// A small, detailed scene: an analytic environment rendered as a lat-long.
Image scene(int width = 192) { return test::renderLatLong(test::LobeEnvironment(7), width); }

TEST(Bracket, RefusesWhatCannotBeMerged) {
  TempDir dir;
  const SimulatedBracket sim = test::simulateStops(scene(64), gammaCurve(2.2), {-1, 0, 1}, 0.5);
  writeBracket(dir.path(), sim.bracket);
  const std::vector<std::filesystem::path> files = {dir / "0.png", dir / "1.png", dir / "2.png"};
  EXPECT_NO_THROW(loadBracket(files, {0.01, 0.02, 0.04}));
  auto expectError = [](auto&& f, const std::string& part) {
    try {
      f();
      FAIL() << "no error, expected '" << part << "'";
    } catch (const Error& e) {
      EXPECT_NE(std::string(e.what()).find(part), std::string::npos) << e.what();
      EXPECT_EQ(std::string(e.what()).find('\n'), std::string::npos);
    }
  };
  expectError([&] { loadBracket({files[0]}, {0.01}); }, "at least 2 images");
  expectError([&] { loadBracket(files, {0.01, 0.02}); }, "2 exposure times for 3 images");
  expectError([&] { loadBracket(files, {0.01, 0.02, 0.01}); }, "same exposure");
  expectError([&] { loadBracket(files, {0.01, -0.02, 0.04}); }, "not positive");
  expectError([&] { loadBracket({files[0], dir / "none.png"}, {0.01, 0.02}); }, "none.png");
  expectError([&] { loadBracket(files, {}); }, "no exposure time in its metadata");
  CodeImage small(32, 16, 3, 8);
  writeCodeImage(dir / "small.png", small);
  expectError([&] { loadBracket({files[0], dir / "small.png"}, {0.01, 0.02}); }, "32 x 16");
  CodeImage grey(64, 32, 1, 8);
  writeCodeImage(dir / "grey.png", grey);
  expectError([&] { loadBracket({files[0], dir / "grey.png"}, {0.01, 0.02}); }, "channels");
}

TEST(Bracket, ExposureFromExifIncludesIsoAndAperture) {
  TempDir dir;
  const SimulatedBracket sim = test::simulateStops(scene(64), gammaCurve(2.2), {0, 1}, 0.5);
  CodeImage a = sim.bracket.images[0], b = sim.bracket.images[1];
  a.attributes.set("ExposureTime", 1.0f / 100);
  a.attributes.set("FNumber", 8.0f);
  a.attributes.set("Exif:ISOSpeedRatings", 100);
  b.attributes.set("ExposureTime", 1.0f / 100);  // same time, one stop more ISO
  b.attributes.set("FNumber", 8.0f);
  b.attributes.set("Exif:ISOSpeedRatings", 200);
  writeCodeImage(dir / "a.jpg", a);
  writeCodeImage(dir / "b.jpg", b);
  const Bracket bracket = loadBracket({dir / "a.jpg", dir / "b.jpg"}, {});
  EXPECT_EQ(bracket.exposureSource, "EXIF");
  EXPECT_NEAR(bracket.exposures[1] / bracket.exposures[0], 2.0, 1e-4);
}

// ---------------------------------------------------------------------------------------------
// Levels

TEST(Levels, MemorialBlackFloorAndBlueBorderIgnored) {
  const SensorLevels levels =
      estimateLevels(loadBracketFromList(test::sharedData() / "memorial/exposures.txt"));
  for (int c = 0; c < 3; ++c) {
    // The scans' black floor is near 13; the pure-blue (0,0,255) border must not pull it to 0.
    EXPECT_GE(levels.black[c], 10) << "channel " << c;
    EXPECT_LE(levels.black[c], 16) << "channel " << c;
    EXPECT_GE(levels.saturation[c], 240) << "channel " << c;
  }
}

// ---------------------------------------------------------------------------------------------
// Response and merge against ground truth

// Median |E - E_true| / E_true after one scale per channel, over pixels some exposure measures.
double radianceError(const Image& merged, const Image& radiance, const SimulatedBracket& sim,
                     const std::vector<double>& stops) {
  const int channels = merged.channels;
  std::vector<double> errors;
  for (int c = 0; c < channels; ++c) {
    std::vector<double> ratios;
    std::vector<std::size_t> used;
    for (std::size_t p = 0; p < merged.pixelCount(); ++p) {
      const double truth = radiance.pixels[p * radiance.channels + c] * sim.scale;
      bool measured = false;
      for (double s : stops) {
        bool all = true;
        for (int k = 0; k < channels; ++k) {
          const double x = radiance.pixels[p * radiance.channels + k] * sim.scale * std::exp2(s);
          all &= x > 0.01 && x < 0.9;
        }
        measured |= all;
      }
      if (!measured || !(truth > 0)) continue;
      ratios.push_back(truth / merged.pixels[p * channels + c]);
      used.push_back(p);
    }
    if (ratios.empty()) continue;
    std::vector<double> sorted = ratios;
    std::nth_element(sorted.begin(), sorted.begin() + sorted.size() / 2, sorted.end());
    const double scale = sorted[sorted.size() / 2];
    for (std::size_t k = 0; k < used.size(); ++k) errors.push_back(std::abs(scale / ratios[k] - 1));
  }
  if (errors.empty()) return std::nan("");
  std::nth_element(errors.begin(), errors.begin() + errors.size() / 2, errors.end());
  return errors[errors.size() / 2];
}

void expectUsableCurve(const ResponseCurve& curve, const SensorLevels& levels) {
  for (int c = 0; c < curve.channels(); ++c) {
    for (int z = 0; z < curve.codes(); ++z) {
      ASSERT_TRUE(std::isfinite(curve.g(c, z))) << "channel " << c << " code " << z;
      if (z > 0) {
        ASSERT_GT(curve.g(c, z), curve.g(c, z - 1)) << "not monotone at " << z;
      }
    }
    (void)levels;
  }
}

void expectCleanRadiance(const Image& merged) {
  const InvalidPixelCounts bad = countInvalidPixels(merged);
  EXPECT_EQ(bad.nan, 0u);
  EXPECT_EQ(bad.inf, 0u);
  EXPECT_EQ(bad.negative, 0u);
  for (float v : merged.pixels) ASSERT_GT(v, 0.0f);
}

struct HardCase {
  const char* name;
  std::vector<double> stops;
  double noise;
  int bits = 8;
  double medianIrradiance = 0.18;
  // Bound on the radiance error, relative to the true-response floor only (the error of the
  // same merge with the true curve: what noise and quantisation alone cost): error <= k x floor.
  // Measured on this build (error / floor): two exposures 1.07, clipped 1.25, noise 4 0.97,
  // few codes 1.13, sun 0.99; k = 1.4 leaves 12 % over the worst of them. Two cases carry
  // their own k (below): a third-stop bracket, where each pixel constrains only the slope of g
  // over a few codes, so the recovered curve adds its own error to the floor (1.66, k = 2);
  // and 16-bit codes, whose floor (0.0019) is nearly free of quantisation, so the curve's
  // piecewise-linear fit over 2790-code knots dominates (2.33, k = 3).
  double k = 1.4;
};

class HardCases : public ::testing::TestWithParam<HardCase> {};

TEST_P(HardCases, FiniteMonotoneCleanAndNearTheTrueResponseFloor) {
  const HardCase& hc = GetParam();
  Image radiance = scene();
  if (std::string(hc.name) == "sun") {
    // A sun 10^5 over the median: a small disc of very bright pixels.
    const double median = luminanceStats(radiance).median;
    for (int y = 20; y < 24; ++y)
      for (int x = 60; x < 64; ++x)
        for (int c = 0; c < 3; ++c) radiance.at(x, y, c) = static_cast<float>(1e5 * median);
  }
  if (std::string(hc.name) == "few codes") {
    // A nearly uniform scene: +-6 % around one level, so each exposure holds a few codes.
    for (std::size_t p = 0; p < radiance.pixelCount(); ++p)
      for (int c = 0; c < 3; ++c)
        radiance.pixels[p * 3 + c] = 1.0f + 0.06f * std::sin(0.37f * static_cast<float>(p % 97));
  }
  const CameraCurve camera = loadDorfCurves(test::sharedData() / "crf")[50];
  const SimulatedBracket sim =
      test::simulateStops(radiance, camera, hc.stops, hc.noise, hc.bits, hc.medianIrradiance);
  const Bracket& bracket = sim.bracket;
  const SensorLevels levels = estimateLevels(bracket);
  ResponseReport report;
  const ResponseCurve curve = recoverResponseDebevec(bracket, levels, {}, &report);
  expectUsableCurve(curve, levels);
  const Image merged = mergeExposures(bracket, curve, levels);
  expectCleanRadiance(merged);
  const Image floorMerge = mergeExposures(bracket, trueResponse(camera, hc.bits, 3), levels);
  const double error = radianceError(merged, radiance, sim, hc.stops);
  const double floorError = radianceError(floorMerge, radiance, sim, hc.stops);
  std::printf(
      "%-14s radiance error %.4f, true-response floor %.4f (ratio %.2f, bound %.1f), knots %d (%d "
      "codes "
      "each), %d samples\n",
      hc.name, error, floorError, error / floorError, hc.k, report.knots, report.codesPerKnot,
      report.samples);
  if (std::string(hc.name) == "almost black") {
    // Almost nothing is measured: only finiteness, monotonicity and cleanliness are promised.
    return;
  }
  ASSERT_TRUE(std::isfinite(error));
  ASSERT_GT(floorError, 0.0) << hc.name;
  EXPECT_LE(error, hc.k * floorError)
      << hc.name << ": radiance error " << error << " against a floor of " << floorError
      << " (ratio " << error / floorError << ", allowed " << hc.k << ")";
  if (hc.bits == 16) {
    EXPECT_LT(report.knots, 65536 / 16) << "16-bit data must not need 65536 unknowns";
    EXPECT_GT(report.codesPerKnot, 1);
  }
}

INSTANTIATE_TEST_SUITE_P(
    Assemble, HardCases,
    ::testing::Values(
        HardCase{"two exposures", {-1.5, 1.5}, 1.0},
        // Exposures a third of a stop apart: each pixel constrains only the slope of g over a
        // few codes.
        HardCase{"third stop", {-1.0 / 3, 0, 1.0 / 3}, 1.0, 8, 0.18, 2.0},
        // 60 % of the pixels clipped in the middle exposure (and no black floor in view: the
        // darkest pixels are mid-grey in the shortest exposure).
        HardCase{"clipped", {-2, 0, 2}, 1.0, 8, 1.6},
        // Heavy noise: sigma 4 code levels.
        HardCase{"noise 4", {-2, 0, 2}, 4.0}, HardCase{"few codes", {-1, 0, 1}, 1.0, 8, 0.3},
        // 16-bit codes, noise 16 codes (1/16 of an 8-bit code): 256 knots, not 65536 unknowns.
        HardCase{"16 bit", {-2, 0, 2}, 16.0, 16, 0.18, 3.0}, HardCase{"sun", {-4, -2, 0, 2}, 1.0},
        HardCase{"almost black", {-2, 0, 2}, 1.0, 8, 0.001}),
    [](const ::testing::TestParamInfo<HardCase>& param) {
      std::string name = param.param.name;
      for (char& ch : name)
        if (!std::isalnum(static_cast<unsigned char>(ch))) ch = '_';
      return name;
    });

TEST(Clipping, SixtyPercentClippedInTheMiddleExposure) {
  // The "clipped" hard case must really clip about 60 % of the middle exposure.
  const SimulatedBracket sim = test::simulateStops(
      scene(), loadDorfCurves(test::sharedData() / "crf")[50], {-2, 0, 2}, 1.0, 8, 1.6);
  const CodeImage& middle = sim.bracket.images[1];
  std::size_t clipped = 0;
  for (std::size_t p = 0; p < middle.pixelCount(); ++p) {
    bool any = false;
    for (int c = 0; c < 3; ++c) any |= middle.codes[p * 3 + c] == 255;
    clipped += any;
  }
  const double fraction = static_cast<double>(clipped) / static_cast<double>(middle.pixelCount());
  EXPECT_GT(fraction, 0.5) << fraction;
  EXPECT_LT(fraction, 0.7) << fraction;
}

TEST(Response, RecoversAGammaCameraClosely) {
  const Image radiance = scene();
  const CameraCurve camera = gammaCurve(2.2);
  const SimulatedBracket sim = test::simulateStops(radiance, camera, {-3, -1.5, 0, 1.5, 3}, 0.5);
  const SensorLevels levels = estimateLevels(sim.bracket);
  const ResponseCurve curve = recoverResponseDebevec(sim.bracket, levels);
  const ResponseCurve truth = trueResponse(camera, 8, 3);
  // Mid-range codes (32..224), gauge removed: within 0.05 ln units (5 %).
  for (int c = 0; c < 3; ++c) {
    double offset = 0;
    for (int z = 32; z <= 224; ++z) offset += curve.g(c, z) - truth.g(c, z);
    offset /= 193;
    double worst = 0;
    for (int z = 32; z <= 224; ++z)
      worst = std::max(worst, std::abs(curve.g(c, z) - truth.g(c, z) - offset));
    EXPECT_LT(worst, 0.05) << "channel " << c;
  }
}

TEST(Response, RobertsonIsFiniteAndMonotoneEvenWithTwoExposures) {
  const SimulatedBracket sim = test::simulateStops(scene(), gammaCurve(2.2), {-1.5, 1.5}, 1.0);
  const SensorLevels levels = estimateLevels(sim.bracket);
  ResponseReport report;
  const ResponseCurve curve = recoverResponseRobertson(sim.bracket, levels, {}, &report);
  expectUsableCurve(curve, levels);
  expectCleanRadiance(mergeExposures(sim.bracket, curve, levels));
  EXPECT_GT(report.iterations[0], 0);
}

TEST(Response, ResultDoesNotDependOnThreadCount) {
  const SimulatedBracket sim = test::simulateStops(scene(), gammaCurve(2.2), {-2, 0, 2}, 1.0);
  const SensorLevels levels = estimateLevels(sim.bracket);
  const ResponseCurve a = recoverResponseDebevec(sim.bracket, levels, {}, nullptr, 1);
  const ResponseCurve b = recoverResponseDebevec(sim.bracket, levels, {}, nullptr, 3);
  EXPECT_EQ(a.logExposure, b.logExposure);
  EXPECT_EQ(mergeExposures(sim.bracket, a, levels, {}, nullptr, 1).pixels,
            mergeExposures(sim.bracket, a, levels, {}, nullptr, 2).pixels);
}

TEST(Response, LinearCurveForRawData) {
  SensorLevels levels{{16, 16, 16}, {4000, 4000, 4000}, {}, 0, 0};
  const ResponseCurve curve = linearResponse(levels, 12 > 8 ? 16 : 8);
  expectUsableCurve(curve, levels);
  // Exposure proportional to code above black.
  EXPECT_NEAR(curve.g(0, 216) - curve.g(0, 116), std::log(200.0 / 100.0), 1e-9);
}

TEST(Response, CsvRoundTripAndBadFiles) {
  TempDir dir;
  const SimulatedBracket sim = test::simulateStops(scene(64), gammaCurve(2.2), {-2, 0, 2}, 1.0);
  const SensorLevels levels = estimateLevels(sim.bracket);
  const ResponseCurve curve = recoverResponseDebevec(sim.bracket, levels);
  saveResponseCsv(dir / "r.csv", curve);
  const std::string text = test::readBytes(dir / "r.csv");
  EXPECT_EQ(text.rfind("z,r,g,b\n0,", 0), 0u);
  const ResponseCurve back = loadResponseCsv(dir / "r.csv");
  ASSERT_EQ(back.channels(), 3);
  for (int c = 0; c < 3; ++c)
    for (int z = 0; z < 256; ++z)
      ASSERT_NEAR(back.g(c, z), curve.g(c, z), 1e-6 * (1 + std::abs(curve.g(c, z))));
  test::writeBytes(dir / "short.csv", "z,r,g,b\n0,1,1,1\n1,2,2,2\n");
  EXPECT_THROW(loadResponseCsv(dir / "short.csv"), Error);
  std::string falling = "z,r\n";
  for (int z = 0; z < 256; ++z)
    falling += std::to_string(z) + "," + std::to_string(z == 100 ? -5 : z) + "\n";
  test::writeBytes(dir / "falling.csv", falling);
  EXPECT_THROW(loadResponseCsv(dir / "falling.csv"), Error);
  plotResponseSvg(dir / "r.svg", curve);
  const std::string svg = test::readBytes(dir / "r.svg");
  EXPECT_NE(svg.find("<svg"), std::string::npos);
  EXPECT_NE(svg.find("pixel code z"), std::string::npos);
  EXPECT_NE(svg.find("ln exposure g(z)"), std::string::npos);
  EXPECT_EQ(std::count(svg.begin(), svg.end(), '\n') > 10, true);
}

// ---------------------------------------------------------------------------------------------
// Merge rules, on hand-made brackets

TEST(Merge, ClippedEverywhereAndOneChannelClippedRules) {
  // Two exposures, 1 s and 4 s, a linear camera: levels 0..255.
  Bracket bracket;
  bracket.images = {CodeImage(4, 1, 3, 8), CodeImage(4, 1, 3, 8)};
  bracket.exposures = {1.0, 4.0};
  auto set = [&](int image, int x, int r, int g, int b) {
    uint16_t* p = bracket.images[image].pixel(x, 0);
    p[0] = static_cast<uint16_t>(r);
    p[1] = static_cast<uint16_t>(g);
    p[2] = static_cast<uint16_t>(b);
  };
  set(0, 0, 255, 255, 255);  // saturated in both
  set(1, 0, 255, 255, 255);
  set(0, 1, 0, 0, 0);  // black in both
  set(1, 1, 0, 0, 0);
  set(0, 2, 50, 60, 70);  // fine in the short exposure; red clipped in the long one
  set(1, 2, 255, 240, 250);
  set(0, 3, 40, 40, 40);  // fine in both
  set(1, 3, 160, 160, 160);
  const SensorLevels levels{{0, 0, 0}, {255, 255, 255}, {}, 0, 0};
  const ResponseCurve curve = linearResponse(levels, 8);
  MergeReport report;
  const Image e = mergeExposures(bracket, curve, levels, {}, &report);
  EXPECT_EQ(report.saturatedEverywhere, 1u);
  EXPECT_EQ(report.darkEverywhere, 1u);
  auto expected = [&](int code, int image) {
    return std::exp(curve.g(0, code) - std::log(bracket.exposures[image]));
  };
  // Saturated everywhere: the shortest exposure's value, a lower bound.
  EXPECT_NEAR(e.at(0, 0, 0), expected(255, 0), 1e-3 * expected(255, 0));
  // Black everywhere: the longest exposure's value.
  EXPECT_NEAR(e.at(1, 0, 1), expected(0, 1), 1e-3 * expected(0, 1));
  // Red clipped in the long exposure: that exposure is dropped for all channels, so green and
  // blue come from the short one only (not a magenta mix).
  for (int c = 0; c < 3; ++c) {
    const int code = bracket.images[0].at(2, 0, c);
    EXPECT_NEAR(e.at(2, 0, c), expected(code, 0), 1e-4 * expected(code, 0)) << "channel " << c;
  }
  // Consistent exposures agree.
  EXPECT_NEAR(e.at(3, 0, 0), expected(40, 0), 1e-3 * expected(40, 0));
}

TEST(Assemble, RefusesABracketWithNothingWellExposed) {
  Bracket bracket;
  bracket.images = {CodeImage(8, 8, 3, 8), CodeImage(8, 8, 3, 8)};  // all black
  bracket.exposures = {1.0, 2.0};
  try {
    assemble(bracket, AssembleOptions{});
    FAIL() << "assembled a black bracket";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("no pixel is well exposed"), std::string::npos)
        << e.what();
  }
}

// ---------------------------------------------------------------------------------------------
// Simulator and alignment

TEST(Simulator, SameSeedSameFilesOtherSeedOtherNoise) {
  const Image radiance = scene(64);
  const auto a = test::simulateStops(radiance, gammaCurve(2.2), {-1, 1}, 1.0, 8, 0.18, 5);
  const auto b = test::simulateStops(radiance, gammaCurve(2.2), {-1, 1}, 1.0, 8, 0.18, 5);
  const auto c = test::simulateStops(radiance, gammaCurve(2.2), {-1, 1}, 1.0, 8, 0.18, 6);
  EXPECT_EQ(a.bracket.images[0].codes, b.bracket.images[0].codes);
  EXPECT_NE(a.bracket.images[0].codes, c.bracket.images[0].codes);
  EXPECT_NEAR(a.bracket.exposures[1] / a.bracket.exposures[0], 4.0, 1e-12);
}

TEST(Alignment, FindsAKnownShift) {
  const Image radiance = scene(256);
  SimulatedBracket sim = test::simulateStops(radiance, gammaCurve(2.2), {-1, 0, 1}, 0.5);
  Bracket& bracket = sim.bracket;
  // Move the last frame by (+5, -3) pixels.
  applyShifts(bracket, {{0, 0, true}, {0, 0, true}, {5, -3, true}});
  const std::vector<Shift> shifts = findShifts(bracket);
  ASSERT_EQ(shifts.size(), 3u);
  EXPECT_EQ(shifts[1].dx, 0);
  EXPECT_EQ(shifts[1].dy, 0);
  EXPECT_TRUE(shifts[2].measured);
  EXPECT_NEAR(shifts[2].dx, -5, 1) << "to undo +5";
  EXPECT_NEAR(shifts[2].dy, 3, 1);
}

// Compact storage (8-bit frames as bytes, as loadBracket reads them) is only a storage: every
// step gives bit-identical results on the same frames held as 16-bit codes.
TEST(CompactStorage, EveryStepMatchesWideCodes) {
  // Six Memorial frames, 1 s to 1/32 s (the whole bracket makes this test slow, not better).
  const std::filesystem::path m = test::sharedData() / "memorial";
  Bracket packed =
      loadBracket({m / "memorial0066.png", m / "memorial0067.png", m / "memorial0068.png",
                   m / "memorial0069.png", m / "memorial0070.png", m / "memorial0071.png"},
                  {1.0, 0.5, 0.25, 0.125, 1.0 / 16, 1.0 / 32});
  ASSERT_TRUE(packed.images.front().packed()) << "loadBracket keeps 8-bit frames as bytes";
  // Two frames moved, so that alignment has something to find.
  std::vector<Shift> move(packed.size());
  move[1] = {3, -2, true};
  move[4] = {-5, 4, true};
  applyShifts(packed, move);
  Bracket wide = packed;
  for (CodeImage& im : wide.images) {
    im.codes.assign(im.bytes.begin(), im.bytes.end());
    im.bytes.clear();
    ASSERT_FALSE(im.packed());
  }
  EXPECT_EQ(packed.images[4].code(1000), wide.images[4].code(1000));
  EXPECT_EQ(packed.images[4].at(100, 200, 1), wide.images[4].at(100, 200, 1));
  const SensorLevels lp = estimateLevels(packed), lw = estimateLevels(wide);
  EXPECT_EQ(lp.black, lw.black);
  EXPECT_EQ(lp.saturation, lw.saturation);
  EXPECT_EQ(selectSamplesPerChannel(packed, lp, 256, 6), selectSamplesPerChannel(wide, lw, 256, 6));
  const std::vector<Shift> sp = findShifts(packed), sw = findShifts(wide);
  for (std::size_t j = 0; j < sp.size(); ++j) {
    EXPECT_EQ(sp[j].dx, sw[j].dx) << j;
    EXPECT_EQ(sp[j].dy, sw[j].dy) << j;
  }
  EXPECT_EQ(measureExposureOrder(packed, lp).minRisingFraction(),
            measureExposureOrder(wide, lw).minRisingFraction());
  const ResponseCurve cp = recoverResponseDebevec(packed, lp),
                      cw = recoverResponseDebevec(wide, lw);
  EXPECT_EQ(cp.logExposure, cw.logExposure);
  const Image mp = mergeExposures(packed, cp, lp), mw = mergeExposures(wide, cw, lw);
  EXPECT_EQ(mp.pixels, mw.pixels);
  {  // Packed and wide frames mixed in one bracket (the merge widens the packed rows).
    Bracket mixed = packed;
    for (std::size_t j : {std::size_t{1}, std::size_t{4}}) {
      mixed.images[j].codes.assign(mixed.images[j].bytes.begin(), mixed.images[j].bytes.end());
      mixed.images[j].bytes.clear();
    }
    EXPECT_EQ(mergeExposures(mixed, cp, lp).pixels, mp.pixels);
  }
  EXPECT_EQ(refineExposuresWithCurve(packed, cp, lp), refineExposuresWithCurve(wide, cw, lw));
  // Registration, the warp and the crop, on copies (they change the frames).
  Bracket rp = packed, rw = wide;
  const std::vector<FrameRegistration> gp = registerBracket(rp), gw = registerBracket(rw);
  for (std::size_t j = 0; j < gp.size(); ++j) EXPECT_EQ(gp[j].toFrame.m, gw[j].toFrame.m) << j;
  warpBracket(rp, gp);
  warpBracket(rw, gw);
  cropToCommonCoverage(rp);
  cropToCommonCoverage(rw);
  ASSERT_TRUE(rp.images[1].packed());
  ASSERT_EQ(rp.images[1].sampleCount(), rw.images[1].sampleCount());
  for (std::size_t i = 0; i < rp.images[1].sampleCount(); i += 97)
    ASSERT_EQ(rp.images[1].code(i), rw.images[1].code(i)) << i;
  const DeghostResult dp = detectMotion(packed, cp, lp), dw = detectMotion(wide, cw, lw);
  EXPECT_EQ(dp.reference, dw.reference);
  EXPECT_EQ(dp.masks, dw.masks);
  const CodeStats a = codeStats(packed.images[3]), b = codeStats(wide.images[3]);
  EXPECT_EQ(a.min, b.min);
  EXPECT_EQ(a.max, b.max);
  EXPECT_EQ(a.distinctCodes, b.distinctCodes);
}

TEST(Alignment, MemorialIsAlreadyRegistered) {
  const Bracket bracket = loadBracketFromList(test::sharedData() / "memorial/exposures.txt");
  const std::vector<Shift> shifts = findShifts(bracket);
  int measured = 0;
  for (std::size_t j = 0; j < shifts.size(); ++j) {
    EXPECT_LE(std::abs(shifts[j].dx), 1) << bracket.files[j].filename();
    EXPECT_LE(std::abs(shifts[j].dy), 1) << bracket.files[j].filename();
    measured += shifts[j].measured;
  }
  EXPECT_EQ(measured, 16) << "every frame is measured, not just left in place";
}

TEST(Alignment, FindsAShiftOfADarkFrame) {
  // memorial0073 (1/128 s) is mostly black floor: its median threshold bitmap is one-sided, so
  // the shift comes from the fallback. Move it by (+7, -4) and expect the undoing shift.
  Bracket bracket = loadBracketFromList(test::sharedData() / "memorial/exposures.txt");
  std::vector<Shift> move(bracket.size());
  move[12] = {7, -4, true};
  applyShifts(bracket, move);
  const std::vector<Shift> shifts = findShifts(bracket);
  EXPECT_TRUE(shifts[12].measured);
  EXPECT_NEAR(shifts[12].dx, -7, 1) << bracket.files[12].filename();
  EXPECT_NEAR(shifts[12].dy, 4, 1) << bracket.files[12].filename();
  for (std::size_t j = 0; j < shifts.size(); ++j) {
    if (j == 12) continue;
    EXPECT_LE(std::abs(shifts[j].dx), 1) << bracket.files[j].filename();
    EXPECT_LE(std::abs(shifts[j].dy), 1) << bracket.files[j].filename();
  }
}

}  // namespace
}  // namespace probe

namespace probe {
namespace {

// The band-by-band merge (probe assemble streams it into the write) is the whole merge: any
// order of bands, any band height, the same bits and the same counts, with masks and coverage.
TEST(Merger, BandsInAnyOrderAreTheWholeMerge) {
  const std::filesystem::path m = test::sharedData() / "memorial";
  Bracket bracket = loadBracket({m / "memorial0061.png", m / "memorial0064.png",
                                 m / "memorial0067.png", m / "memorial0070.png"},
                                {32.0, 4.0, 0.5, 1.0 / 16});
  const int w = bracket.width(), h = bracket.height();
  // Coverage: frame 2 misses a band on the left; motion: frame 1 has a feathered square, frame 3
  // a solid one (left out there).
  bracket.coverage.assign(bracket.size(), {});
  bracket.coverage[2].assign(bracket.images[2].pixelCount(), 1);
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < 40; ++x) bracket.coverage[2][static_cast<std::size_t>(y) * w + x] = 0;
  std::vector<std::vector<std::uint8_t>> motion(bracket.size());
  motion[1].assign(bracket.images[1].pixelCount(), 0);
  motion[3].assign(bracket.images[3].pixelCount(), 0);
  for (int y = 100; y < 220; ++y)
    for (int x = 150; x < 300; ++x) {
      motion[1][static_cast<std::size_t>(y) * w + x] =
          static_cast<std::uint8_t>((x - 150) * 255 / 150);
      motion[3][static_cast<std::size_t>(y + 200) * w + x] = 255;
    }
  const SensorLevels levels = estimateLevels(bracket);
  const ResponseCurve curve = recoverResponseDebevec(bracket, levels);
  MergeReport whole;
  const Image full = mergeExposures(bracket, curve, levels, motion, &whole);
  ASSERT_GT(whole.saturatedEverywhere + whole.darkEverywhere, 0u)
      << "the bracket should exercise the fallbacks";

  Merger merger(bracket, curve, levels, motion);
  ASSERT_EQ(merger.width(), w);
  ASSERT_EQ(merger.height(), h);
  ASSERT_EQ(merger.channels(), 3);
  PixelBuffer pixels(full.pixels.size(), -1.0f);
  const std::size_t row = static_cast<std::size_t>(w) * 3;
  // Three bands out of order, of heights that divide nothing.
  for (auto [y0, y1] : {std::pair{h - 37, h}, std::pair{0, 51}, std::pair{51, h - 37}})
    merger.merge(y0, y1, pixels.data() + static_cast<std::size_t>(y0) * row);
  EXPECT_EQ(pixels, full.pixels);
  const MergeReport bands = merger.report();
  EXPECT_EQ(bands.saturatedEverywhere, whole.saturatedEverywhere);
  EXPECT_EQ(bands.darkEverywhere, whole.darkEverywhere);
  EXPECT_EQ(bands.neutralLowerBounds, whole.neutralLowerBounds);
  EXPECT_EQ(bands.uncovered, whole.uncovered);
  EXPECT_THROW(merger.merge(h - 1, h + 1, pixels.data()), Error);
  EXPECT_THROW(merger.merge(5, 4, pixels.data()), Error);
}

TEST(Merge, StronglyColouredLightIsMergedPerChannel) {
  // A sun-like pixel whose blue is ~10 stops under its red: in the one frame where red is in
  // range, blue is black; where blue is in range, red is saturated. No frame has every channel
  // in range, so each channel must come from the frames where it is measured.
  ResponseCurve linear;
  linear.bits = 8;
  linear.logExposure.assign(3, std::vector<double>(256));
  for (auto& channel : linear.logExposure)
    for (int z = 0; z < 256; ++z) channel[z] = std::log(std::max(z, 1) / 128.0);
  const SensorLevels levels{{0, 0, 0}, {255, 255, 255}, {}, 0, 0};
  const double radiance[3] = {1.5, 0.05, 0.002};
  Bracket bracket;
  for (double t : {1.0, 16.0, 256.0}) {
    CodeImage image(1, 1, 3, 8);
    for (int c = 0; c < 3; ++c)
      image.codes[c] =
          static_cast<uint16_t>(std::clamp(std::lround(128 * radiance[c] * t), 0L, 255L));
    bracket.images.push_back(image);
    bracket.files.push_back("frame" + std::to_string(bracket.size()) + ".png");
    bracket.exposures.push_back(t);
  }
  bracket.exposureSource = "list";
  MergeReport report;
  const Image merged = mergeExposures(bracket, linear, levels, {}, &report);
  // Quantisation: codes 192 (red, t = 1), 6 (green, t = 1), 66 (blue, t = 256, the fallback for
  // a channel with no unclipped frame): half a code relative.
  EXPECT_NEAR(merged.at(0, 0, 0), radiance[0], radiance[0] * 0.5 / 192) << "red";
  EXPECT_NEAR(merged.at(0, 0, 1), radiance[1], radiance[1] * 0.5 / 6) << "green";
  EXPECT_NEAR(merged.at(0, 0, 2), radiance[2], radiance[2] * 0.5 / 66) << "blue";
}

// A pixel clipped in every exposure: R and G at the top code in every frame, B a few codes
// under it in the shortest (t = 1) and clipped in the others, through a camera with a shoulder
// (DoRF curve 50). The pixel's hue is unknown; the per-channel values would tint it.
Bracket lampPixel(int blueInShortest) {
  Bracket bracket;
  for (double t : {1.0, 4.0, 16.0}) {
    CodeImage image(1, 1, 3, 8);
    image.codes = {255, 255, static_cast<uint16_t>(t == 1.0 ? blueInShortest : 255)};
    bracket.images.push_back(image);
    bracket.files.push_back("frame" + std::to_string(bracket.size()) + ".png");
    bracket.exposures.push_back(t);
  }
  bracket.exposureSource = "list";
  return bracket;
}

double offNeutral(const Image& image) {
  const double sum = image.at(0, 0, 0) + image.at(0, 0, 1) + image.at(0, 0, 2);
  double off = 0;
  for (int c = 0; c < 3; ++c) off = std::max(off, std::abs(image.at(0, 0, c) / sum - 1.0 / 3));
  return off;
}

// lampPixel(blue) merged through DoRF curve 50's true response, levels 0 and 255.
ResponseCurve lampCurve() {
  return trueResponse(loadDorfCurves(test::sharedData() / "crf")[50], 8, 3);
}
Image mergeLamp(int blueInShortest, const ResponseCurve& curve, MergeReport& report) {
  return mergeExposures(lampPixel(blueInShortest), curve,
                        SensorLevels{{0, 0, 0}, {255, 255, 255}, {}, 0, 0}, {}, &report);
}

TEST(Merge, ALampClippedInTwoChannelsAndNearTheTopInTheThirdStaysNeutral) {
  const ResponseCurve curve = lampCurve();
  MergeReport report;
  const Image lamp = mergeLamp(250, curve, report);
  EXPECT_LT(offNeutral(lamp), 0.02) << "blue 250 of 255 in the shortest frame: a lower bound";
  EXPECT_EQ(report.neutralLowerBounds, 1u);
  // The bound is the largest channel's: the clipped channels' value in the shortest frame.
  EXPECT_NEAR(lamp.at(0, 0, 2), std::exp(curve.g(0, 255)), 1e-3 * std::exp(curve.g(0, 255)));
}

TEST(Merge, AChannelWellInsideItsRangeUnderClippedOnesIsKept) {
  // The same pixel with blue at 150 in the shortest frame: blue is measured (a sun's blue under
  // its clipped red and green), so the pixel keeps its colour.
  const ResponseCurve curve = lampCurve();
  MergeReport report;
  const Image sun = mergeLamp(150, curve, report);
  EXPECT_EQ(report.neutralLowerBounds, 0u);
  EXPECT_NEAR(sun.at(0, 0, 2), std::exp(curve.g(2, 150)), 1e-4 * std::exp(curve.g(2, 150)));
  EXPECT_GT(offNeutral(sun), 0.05);
}

// Issue 26: channels clipped in every frame of a pixel share one lower bound, and a measured
// channel is never above a clipped one. Red and green clipped in every frame, blue measured at 150
// in the shortest; the curve's blue gauge lies 3 ln units over red's (a white balance the
// response solve cannot see), so blue's value would come out 20 times over the clipped channels'.
TEST(Merge, ClippedChannelsShareOneBoundNeverUnderAMeasuredOne) {
  ResponseCurve curve = lampCurve();
  for (double& g : curve.logExposure[2]) g += 3;
  MergeReport report;
  const Image pixel = mergeLamp(150, curve, report);
  std::printf("clipped R %.4g G %.4g, measured B %.4g\n", pixel.at(0, 0, 0), pixel.at(0, 0, 1),
              pixel.at(0, 0, 2));
  EXPECT_EQ(report.sharedLowerBounds, 1u);
  EXPECT_EQ(pixel.at(0, 0, 0), pixel.at(0, 0, 1)) << "one bound for the clipped channels";
  EXPECT_GE(pixel.at(0, 0, 0), pixel.at(0, 0, 2))
      << "a clipped channel is at least the measured one";
  EXPECT_NEAR(pixel.at(0, 0, 2), std::exp(curve.g(2, 150)), 1e-4 * std::exp(curve.g(2, 150)))
      << "blue kept";
}

// A pixel the shortest frame shows as pure blue (0, 0, 255: a scan's blank border, which moves
// from frame to frame) is no clip: it is merged from the frames that measure it.
TEST(Merge, AnImpossibleColourInTheShortestFrameIsNoClip) {
  Bracket bracket;
  for (double t : {1.0, 4.0, 16.0}) {
    CodeImage image(1, 1, 3, 8);
    const std::uint16_t v = static_cast<std::uint16_t>(20 * t);
    image.codes =
        t == 1.0 ? std::vector<std::uint16_t>{0, 0, 255} : std::vector<std::uint16_t>{v, v, v};
    bracket.images.push_back(image);
    bracket.files.push_back("frame" + std::to_string(bracket.size()) + ".png");
    bracket.exposures.push_back(t);
  }
  const ResponseCurve curve = lampCurve();
  MergeReport report;
  const Image merged = mergeExposures(
      bracket, curve, SensorLevels{{0, 0, 0}, {255, 255, 255}, {}, 0, 0}, {}, &report);
  EXPECT_EQ(report.saturatedEverywhere, 0u);
  EXPECT_EQ(report.sharedLowerBounds, 0u);
  EXPECT_NEAR(merged.at(0, 0, 0), merged.at(0, 0, 2), 1e-3 * merged.at(0, 0, 0))
      << "grey, as the other frames say";
}

// A bracket of two frames, a clipped square in each whose inside rings as a JPEG's does: a fifth
// of its pixels 1 to 5 codes under 255.
Bracket ringingBracket(bool lossy) {
  Bracket bracket;
  std::uint32_t seed = 7;
  for (double t : {1.0, 4.0}) {
    CodeImage image(96, 96, 3, 8);
    for (int y = 0; y < 96; ++y)
      for (int x = 0; x < 96; ++x)
        for (int c = 0; c < 3; ++c) {
          seed = seed * 1664525u + 1013904223u;
          const bool lamp = x >= 24 && x < 72 && y >= 24 && y < 72;
          const int ring = (seed >> 24) % 5 == 0 ? 1 + static_cast<int>((seed >> 16) % 5) : 0;
          image.codes[(static_cast<std::size_t>(y) * 96 + x) * 3 + c] = static_cast<std::uint16_t>(
              lamp ? 255 - ring : std::min(254.0, 20 + (x + y) * 0.6 * t));
        }
    image.lossy = lossy;
    bracket.images.push_back(image);
    bracket.files.push_back("frame" + std::to_string(bracket.size()) + (lossy ? ".jpg" : ".png"));
    bracket.exposures.push_back(t);
  }
  bracket.exposureSource = "list";
  return bracket;
}

TEST(Levels, JpegRingingLowersTheSaturationOfLossyFramesOnly) {
  const SensorLevels jpeg = estimateLevels(ringingBracket(true));
  const SensorLevels png = estimateLevels(ringingBracket(false));
  std::printf("lossy: clip %d, ringing %d (on %d pixels), saturation %d; lossless: saturation %d\n",
              jpeg.clip[0], jpeg.ringing, jpeg.ringingSamples, jpeg.saturation[0],
              png.saturation[0]);
  // Deficits 1..5 inside the square: the 99th percentile is 5, one more is 6.
  EXPECT_EQ(jpeg.ringing, 6);
  EXPECT_GE(jpeg.ringingSamples, 100);
  for (int c = 0; c < 3; ++c) {
    EXPECT_EQ(jpeg.clip[c], 255);
    EXPECT_EQ(jpeg.saturation[c], 255 - 6) << "channel " << c;
    EXPECT_EQ(png.saturation[c], 255) << "lossless frames keep their level";
  }
  EXPECT_EQ(png.ringing, 0);
}

// Issue 26's bar on a real JPEG bracket with clipped lamps (the gazing ball's phone bracket: the
// window and the ceiling fan's light clipped in its shortest frame): the channels clipped in every
// frame of a pixel at most 2 % apart (median; 5 % at the 90th percentile), a measured channel over
// a clipped one in at most 1 % of the pixels where both are.
TEST(Merge, RealJpegLampsClippedInEveryFrameStayOneColour) {
  Bracket bracket =
      loadBracketFromList(test::sharedData() / "real-balls/byeongkyupark-gazingball/exposures.txt");
  const AssembleResult result = assemble(bracket, AssembleOptions{});
  const test::ClippedLampStats stats = test::clippedLampStats(bracket, result.radiance);
  std::printf(
      "saturation %d %d %d (ringing %d); %llu pixels clipped in every channel, %llu in two or "
      "more: spread "
      "median %.2f %%, 90th percentile %.2f %%; %llu with clipped and measured channels: measured "
      "above a "
      "clipped one in %.2f %%\n",
      result.levels.saturation[0], result.levels.saturation[1], result.levels.saturation[2],
      result.levels.ringing, static_cast<unsigned long long>(stats.allClipped),
      static_cast<unsigned long long>(stats.someClipped), 100 * stats.spreadMedian,
      100 * stats.spreadP90, static_cast<unsigned long long>(stats.mixed),
      100 * stats.measuredAbove);
  ASSERT_GT(stats.someClipped, 100u) << "the bracket must clip in its shortest frame";
  EXPECT_LE(stats.spreadMedian, 0.02);
  EXPECT_LE(stats.spreadP90, 0.05);
  EXPECT_LE(stats.measuredAbove, 0.01);
}

}  // namespace
}  // namespace probe

namespace probe {
namespace {

// Frames aligned by Hugin's align_image_stack are RGBA TIFFs (8 or 16 bit as their inputs, alpha
// "A", unassociated): alpha at the top code where the warped frame covers the pixel, 0 (colour
// 0 too) outside. Here each frame of a simulated bracket covers a shifted rectangle whose last
// column has partial alpha (as an interpolating warp could write); row 0, column 0 and the last
// column are covered by none.
class AlphaCoverage : public ::testing::TestWithParam<int> {};

TEST_P(AlphaCoverage, IsAMaskNotAClippedChannel) {
  const int bits = GetParam();
  TempDir dir;
  const SimulatedBracket sim =
      test::simulateStops(scene(128), gammaCurve(2.2), {-2, 0, 2}, 0.5, bits);
  const Bracket& plain = sim.bracket;
  const int w = plain.width(), h = plain.height();
  const int x0[3] = {1, 5, 3}, y0[3] = {1, 2, 4}, x1[3] = {w - 4, w, w - 2},
            y1[3] = {h - 2, h - 5, h};
  std::vector<std::filesystem::path> files;
  for (int j = 0; j < 3; ++j) {
    CodeImage rgba(w, h, 4, bits);
    rgba.channelNames = {"R", "G", "B", "A"};
    for (int y = 0; y < h; ++y)
      for (int x = 0; x < w; ++x) {
        const bool inside = x >= x0[j] && x < x1[j] && y >= y0[j] && y < y1[j];
        for (int c = 0; c < 3; ++c)
          rgba.pixel(x, y)[c] = inside ? plain.images[j].pixel(x, y)[c] : 0;
        // A partial value on the rectangle's last column: not covered.
        rgba.pixel(x, y)[3] = !inside ? 0 : x == x1[j] - 1 ? rgba.maxCode() / 2 : rgba.maxCode();
      }
    files.push_back(dir / ("aligned" + std::to_string(j) + ".tif"));
    writeCodeImage(files.back(), rgba);
  }
  // probe info's code statistics: alpha is no clipped colour.
  const CodeImage read = readCodeImage(files[2]);
  EXPECT_EQ(read.alphaChannel, 3);
  const CodeStats stats = codeStats(read), plainStats = codeStats(plain.images[2]);
  EXPECT_NEAR(stats.fractionAtMax, plainStats.fractionAtMax, 0.05) << "alpha is not clipping";
  EXPECT_NEAR(stats.fractionUncovered, 1.0 - double(x1[2] - x0[2]) * (y1[2] - y0[2]) / (w * h),
              1e-9);

  Bracket bracket = loadBracket(files, plain.exposures);
  EXPECT_EQ(bracket.channels(), 3);
  ASSERT_EQ(bracket.coverage.size(), 3u);
  EXPECT_FALSE(bracket.covered(0, 0));
  EXPECT_FALSE(bracket.covered(0, static_cast<std::size_t>(5) * w + x1[0] - 1)) << "partial alpha";
  EXPECT_TRUE(bracket.covered(0, static_cast<std::size_t>(5) * w + 5));
  AssembleOptions options;
  const AssembleResult masked = assemble(bracket, options);
  std::uint64_t uncovered = 0;  // row 0, column 0, and the last column (partial alpha in frame 1)
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) {
      bool any = false;
      for (int j = 0; j < 3; ++j) any |= x >= x0[j] && x < x1[j] - 1 && y >= y0[j] && y < y1[j];
      uncovered += !any;
    }
  EXPECT_EQ(masked.merge.uncovered, uncovered);
  EXPECT_GT(uncovered, static_cast<std::uint64_t>(w + h - 1));
  for (int c = 0; c < 3; ++c) {
    EXPECT_EQ(masked.radiance.at(0, 0, c), 0.0f);
    EXPECT_EQ(masked.radiance.at(0, h / 2, c), 0.0f);
  }
  // Where every frame covers the pixel, the radiance of the whole frames, within the solve's
  // noise; where one or two do, the same within a few per cent (fewer exposures).
  Bracket whole = plain;
  const AssembleResult reference = assemble(whole, options);
  std::vector<double> allFrames, someFrames;
  for (int y = 1; y < h; ++y)
    for (int x = 1; x < w; ++x) {
      int coveredBy = 0;
      for (int j = 0; j < 3; ++j)
        coveredBy += bracket.covered(j, static_cast<std::size_t>(y) * w + x);
      if (coveredBy == 0) continue;
      double worst = 0;
      for (int c = 0; c < 3; ++c)
        worst = std::max(
            worst, std::abs(masked.radiance.at(x, y, c) / reference.radiance.at(x, y, c) - 1.0));
      (coveredBy == 3 ? allFrames : someFrames).push_back(worst);
    }
  auto median = [](std::vector<double> v) {
    std::nth_element(v.begin(), v.begin() + v.size() / 2, v.end());
    return v[v.size() / 2];
  };
  ASSERT_FALSE(allFrames.empty());
  ASSERT_FALSE(someFrames.empty());
  EXPECT_LT(median(allFrames), 0.02);
  EXPECT_LT(median(someFrames), 0.05);
}

INSTANTIATE_TEST_SUITE_P(Bits, AlphaCoverage, ::testing::Values(8, 16),
                         [](const auto& p) { return std::to_string(p.param) + "_bit"; });

}  // namespace
}  // namespace probe
