// Deghosting: the noise model, the reference, motion masks and the merge they weight, checked
// against simulated brackets whose moving objects and truth (the reference frame's scene) are
// known, and on real brackets: sculpture_garden (people walking) and Memorial (static).
#include "probe/assemble/deghost.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>

#include "probe/assemble/assemble.h"
#include "probe/core/error.h"
#include "probe/core/image_io.h"
#include "probe/simulate/simulate.h"
#include "support/paths.h"
#include "support/temp_dir.h"

namespace probe {
namespace {

// A static scene must not lose quality: deghosting changes it by at most this (radiance error,
// or the median pixel difference from the plain merge).
constexpr double kStaticTolerance = 0.02;
// Inside the moving regions the deghosted error is at most this many times the static floor
// (the same bracket without motion): there fewer frames agree with the reference, so more noise
// is expected, but no ghost.
constexpr double kMovingOverFloor = 2.0;
// Without deghosting the ghosts cost at least this many times the floor (the test would not
// show anything if the scene's objects were too faint to matter).
constexpr double kGhostOverFloor = 5.0;

const std::vector<double> kStops = {-2, -1, 0, 1, 2};

// A lat-long probe; "name*N" enlarges it N times (nearest neighbour), so that phone-sized frames
// take detectMotion's grid path (every s-th pixel above about 2 MP).
Image latLong(const std::string& spec) {
  const std::size_t star = spec.find('*');
  const Image image =
      readImage(test::sharedData() / "probes/latlong" / (spec.substr(0, star) + ".exr"));
  if (star == std::string::npos) return image;
  const int n = std::stoi(spec.substr(star + 1));
  Image big(image.width * n, image.height * n, image.channels);
  for (int y = 0; y < big.height; ++y)
    for (int x = 0; x < big.width; ++x)
      std::copy_n(image.pixel(x / n, y / n), image.channels, big.pixel(x, y));
  return big;
}

const CameraCurve& camera() {
  static const CameraCurve curve = loadDorfCurves(test::sharedData() / "crf")[50];
  return curve;
}

SimulatedBracket moving(const Image& background, MotionOptions motion = {},
                        std::uint32_t seed = 5) {
  SimulateOptions options;
  options.stops = kStops;
  options.noise = 1.0;
  options.seed = seed;
  return simulateMotionBracket(background, camera(), options, motion);
}

// 1 where any frame's scene differs from the reference's (where ghosts can be).
std::vector<std::uint8_t> movingRegion(const SimulatedBracket& sim) {
  std::vector<std::uint8_t> region(sim.motion.front().size(), 0);
  for (const auto& m : sim.motion)
    for (std::size_t p = 0; p < region.size(); ++p) region[p] |= m[p];
  return region;
}

struct RegionErrors {
  double moving = 0, still = 0;  // median |E / E_true - 1| in each region
};

// Errors against the truth after one gain per channel fitted on the still region (the
// response's gauge is arbitrary), over pixels the reference frame measures (irradiance 1 % ..
// 90 % of full scale in every channel).
RegionErrors regionErrors(const Image& merged, const SimulatedBracket& sim) {
  const Image& truth = sim.scenes[sim.reference];
  const std::vector<std::uint8_t> region = movingRegion(sim);
  const double factor = sim.scale * std::exp2(kStops[sim.reference]);
  const int channels = merged.channels;
  std::vector<double> moving, still;
  for (int c = 0; c < channels; ++c) {
    std::vector<std::size_t> used;
    std::vector<double> ratios;
    for (std::size_t p = 0; p < merged.pixelCount(); ++p) {
      bool measured = true;
      for (int k = 0; k < channels; ++k) {
        const double x = truth.pixels[p * truth.channels + k] * factor;
        measured &= x > 0.01 && x < 0.9;
      }
      if (!measured) continue;
      used.push_back(p);
      ratios.push_back(truth.pixels[p * truth.channels + c] / merged.pixels[p * channels + c]);
    }
    std::vector<double> stillRatios;
    for (std::size_t i = 0; i < used.size(); ++i)
      if (!region[used[i]]) stillRatios.push_back(ratios[i]);
    if (stillRatios.empty()) continue;
    std::nth_element(stillRatios.begin(), stillRatios.begin() + stillRatios.size() / 2,
                     stillRatios.end());
    const double gain = stillRatios[stillRatios.size() / 2];
    for (std::size_t i = 0; i < used.size(); ++i)
      (region[used[i]] ? moving : still).push_back(std::abs(gain / ratios[i] - 1));
  }
  auto median = [](std::vector<double> v) {
    if (v.empty()) return std::nan("");
    std::nth_element(v.begin(), v.begin() + v.size() / 2, v.end());
    return v[v.size() / 2];
  };
  return {median(moving), median(still)};
}

AssembleResult assembleWith(const Bracket& bracket, bool deghost, int reference = -1) {
  AssembleOptions options;
  options.deghost = deghost;
  options.deghosting.reference = reference;
  return assemble(bracket, options);
}

// Median and 99th percentile of the largest channel's |a / b - 1| over pixels positive in both.
std::pair<double, double> relativeDifference(const Image& a, const Image& b) {
  std::vector<double> d;
  for (std::size_t p = 0; p < a.pixelCount(); ++p) {
    double worst = 0;
    for (int c = 0; c < a.channels; ++c) {
      const double x = a.pixels[p * a.channels + c], y = b.pixels[p * b.channels + c];
      if (x > 0 && y > 0) worst = std::max(worst, std::abs(x / y - 1));
    }
    d.push_back(worst);
  }
  std::sort(d.begin(), d.end());
  return {d[d.size() / 2], d[d.size() * 99 / 100]};
}

std::string fractions(const DeghostResult& r) {
  std::string s;
  for (double f : r.motionFraction) s += (s.empty() ? "" : ", ") + std::to_string(f);
  return s;
}

// ---------------------------------------------------------------------------------------------
// Simulated motion against the truth

class SimulatedMotion : public ::testing::TestWithParam<const char*> {};

TEST_P(SimulatedMotion, MovingObjectsAppearOnceAsTheReferenceSawThem) {
  const Image background = latLong(GetParam());
  MotionOptions motion;
  motion.leaves = 3;
  const SimulatedBracket sim = moving(background, motion);
  MotionOptions frozen = motion;
  frozen.frozen = true;
  const SimulatedBracket still = moving(background, frozen);

  // The truth is the simulation's reference frame's scene: deghost against that frame.
  const AssembleResult deghosted = assembleWith(sim.bracket, true, sim.reference);
  const AssembleResult plain = assembleWith(sim.bracket, false);
  const AssembleResult floorMerge = assembleWith(still.bracket, false);
  // The floor is measured in the same regions as the moving bracket's (sim's masks).
  SimulatedBracket floorSim = still;
  floorSim.motion = sim.motion;
  const RegionErrors floor = regionErrors(floorMerge.radiance, floorSim);
  const RegionErrors withDeghost = regionErrors(deghosted.radiance, sim);
  const RegionErrors without = regionErrors(plain.radiance, sim);
  std::printf(
      "%s: moving-region error: deghosted %.4f, plain %.4f, static floor %.4f (ratios %.2f, %.2f); "
      "still-region error: deghosted %.4f, plain %.4f; motion per frame %s\n",
      GetParam(), withDeghost.moving, without.moving, floor.moving,
      withDeghost.moving / floor.moving, without.moving / floor.moving, withDeghost.still,
      without.still, fractions(deghosted.deghost).c_str());
  EXPECT_LE(withDeghost.moving, kMovingOverFloor * floor.moving)
      << "deghosted " << withDeghost.moving << ", floor " << floor.moving;
  EXPECT_GE(without.moving, kGhostOverFloor * floor.moving)
      << "plain " << without.moving << ", floor " << floor.moving;
  EXPECT_LE(withDeghost.still, (1 + kStaticTolerance) * without.still + 1e-4)
      << "the still region must not lose quality: " << withDeghost.still << " against "
      << without.still;

  // The masks find the objects: most of each frame's clearly moving pixels are left out of the
  // merge, and not much more than them.
  std::size_t allTruth = 0, allFound = 0;
  for (std::size_t j = 0; j < sim.bracket.size(); ++j) {
    if (static_cast<int>(j) == sim.reference) continue;
    std::size_t truth = 0, found = 0;
    // Counted where both frames measure the pixel well (the middle half of the codes, where the
    // frame weighs in the merge) and the light differs by more than 30 % (leaves flicker by
    // less, and parts of an object can match the background). scenes[j] has the input's
    // channels: lat-long EXRs are RGB.
    auto measures = [&](std::size_t frame, std::size_t p) {
      for (int c = 0; c < 3; ++c) {
        const int z = sim.bracket.images[frame].codes[p * 3 + c];
        if (z < 64 || z > 192) return false;
      }
      return true;
    };
    std::size_t moved = 0;
    for (std::size_t p = 0; p < sim.motion[j].size(); ++p) {
      moved += sim.motion[j][p];
      if (!sim.motion[j][p] || !measures(j, p) ||
          !measures(static_cast<std::size_t>(sim.reference), p))
        continue;
      bool large = false;
      for (int c = 0; c < 3; ++c) {
        const double a = sim.scenes[j].pixels[p * 3 + c],
                     b = sim.scenes[sim.reference].pixels[p * 3 + c];
        large |= a > 1.3 * b || b > 1.3 * a;
      }
      if (!large) continue;
      ++truth;
      found += !deghosted.deghost.masks[j].empty() && deghosted.deghost.masks[j][p] == 255;
    }
    std::printf("  frame %zu: %zu of %zu clearly moving pixels found\n", j, found, truth);
    allTruth += truth;
    allFound += found;
    // Two stops under the reference, the codes the reference predicts are dark ones, with 10-15
    // levels of noise in this camera: a change must be larger there to be seen (measured 0.55
    // of the pixels in the city, 0.84 in the forest, 0.48 in the 4.7 MP city on the detection
    // grid; the frames one stop away 0.94 - 0.98).
    EXPECT_GT(static_cast<double>(found), 0.4 * static_cast<double>(truth))
        << "frame " << j << ": " << found << " of " << truth;
    const double truthFraction =
        static_cast<double>(moved) / static_cast<double>(sim.motion[j].size());
    EXPECT_LT(deghosted.deghost.motionFraction[j], 2.0 * truthFraction + 0.01)
        << "frame " << j << ": motion " << deghosted.deghost.motionFraction[j] << ", truth "
        << truthFraction;
  }
  EXPECT_GT(static_cast<double>(allFound), 0.7 * static_cast<double>(allTruth))
      << allFound << " of " << allTruth;
}

// city*6: 3072 x 1536, 4.7 MP, where motion is looked for on every second pixel.
INSTANTIATE_TEST_SUITE_P(Deghost, SimulatedMotion, ::testing::Values("forest", "city", "city*6"));

TEST(Deghost, AStaticSceneIsLeftAlone) {
  const Image background = latLong("studio");
  MotionOptions frozen;
  frozen.frozen = true;
  const SimulatedBracket sim = moving(background, frozen);
  const AssembleResult deghosted = assembleWith(sim.bracket, true);
  const AssembleResult plain = assembleWith(sim.bracket, false);
  const RegionErrors a = regionErrors(deghosted.radiance, sim),
                     b = regionErrors(plain.radiance, sim);
  const auto [median, p99] = relativeDifference(deghosted.radiance, plain.radiance);
  std::printf(
      "static: error deghosted %.4f, plain %.4f; difference median %.5f, 99th percentile %.4f; "
      "motion %s\n",
      a.still, b.still, median, p99, fractions(deghosted.deghost).c_str());
  EXPECT_LE(a.still, (1 + kStaticTolerance) * b.still) << a.still << " against " << b.still;
  for (double f : deghosted.deghost.motionFraction)
    EXPECT_LT(f, 0.002) << fractions(deghosted.deghost);
  EXPECT_LT(p99, kStaticTolerance);
}

TEST(Deghost, NoMasksOrEmptyMasksMergeExactlyAsThePlainMerge) {
  const SimulatedBracket sim = moving(latLong("city"));
  const SensorLevels levels = estimateLevels(sim.bracket);
  const ResponseCurve curve = trueResponse(camera(), 8, 3);
  const Image plain = mergeExposures(sim.bracket, curve, levels);
  std::vector<std::vector<std::uint8_t>> masks(sim.bracket.size(),
                                               std::vector<std::uint8_t>(plain.pixelCount(), 0));
  EXPECT_EQ(mergeExposures(sim.bracket, curve, levels, masks).pixels, plain.pixels);
  masks.assign(sim.bracket.size(), {});
  EXPECT_EQ(mergeExposures(sim.bracket, curve, levels, masks).pixels, plain.pixels);
  EXPECT_EQ(mergeExposures(sim.bracket, curve, levels, FrameMasks{}).pixels, plain.pixels);
  masks.resize(2);
  EXPECT_THROW(mergeExposures(sim.bracket, curve, levels, masks), Error);
}

// Above about 2 MP every step reads compact copies of the frames' grid pixels (and their
// coverage), made once from either storage: 8-bit frames held as bytes and as 16-bit codes must
// give the same masks, motion and noise, and coverage must reach the grid: a frame left out
// where its scene differs from the reference's loses most of its motion (measured: 10.2 % of its
// measurements to 5.8 %; what stays is the objects' soft edges, under the simulation's 2 %
// threshold but over the noise, and the closing between them).
TEST(Deghost, TheDetectionGridReadsBytesCodesAndCoverageAlike) {
  const SimulatedBracket sim = moving(latLong("city*6"));
  const ResponseCurve curve = trueResponse(camera(), 8, 3);
  Bracket wide = sim.bracket;
  for (CodeImage& im : wide.images) {
    if (im.packed()) im.codes.assign(im.bytes.begin(), im.bytes.end());
    im.bytes.clear();
  }
  Bracket packed = wide;
  for (CodeImage& im : packed.images) {
    im.bytes.assign(im.codes.begin(), im.codes.end());
    im.codes.clear();
    ASSERT_TRUE(im.packed());
  }
  const SensorLevels levels = estimateLevels(wide);
  const DeghostResult w = detectMotion(wide, curve, levels),
                      b = detectMotion(packed, curve, levels);
  EXPECT_EQ(w.reference, b.reference);
  EXPECT_EQ(w.motionFraction, b.motionFraction) << fractions(w) << " against " << fractions(b);
  EXPECT_EQ(w.noise.sigma, b.noise.sigma);
  EXPECT_EQ(w.masks, b.masks);
  // Frame j, with motion, not covered where the simulation moved something in it.
  int j = -1;
  for (int f = 0; f < static_cast<int>(w.masks.size()); ++f)
    if (f != w.reference && w.motionFraction[f] > 0.001) j = f;
  ASSERT_GE(j, 0) << "no frame with motion: " << fractions(w);
  for (Bracket* bracket : {&wide, &packed}) {
    bracket->coverage.assign(bracket->size(), {});
    bracket->coverage[j].resize(sim.motion[j].size());
    for (std::size_t p = 0; p < sim.motion[j].size(); ++p)
      bracket->coverage[j][p] = sim.motion[j][p] ? 0 : 1;
  }
  const DeghostResult wc = detectMotion(wide, curve, levels),
                      bc = detectMotion(packed, curve, levels);
  std::printf("frame %d: motion %.4f, %.4f where the moving pixels are not covered\n", j,
              w.motionFraction[j], wc.motionFraction[j]);
  EXPECT_EQ(wc.masks, bc.masks);
  EXPECT_EQ(wc.motionFraction, bc.motionFraction);
  EXPECT_LT(wc.motionFraction[j], 0.7 * w.motionFraction[j]) << fractions(wc);
}

// Moving pixels are outliers of the response solve: with more than kResolveMotionShare of a
// frame moving, assemble solves again without them, and the curve comes out closer to the
// camera's (RMS of ln exposure over codes 10..245, the mean offset taken out: measured 0.23 ->
// 0.10, 0.73 -> 0.62, 0.15 -> 0.07, 0.54 -> 0.39 on city and forest, seeds 5 and 6; bound 0.9x;
// Robertson's 0.80x and 0.95x, bound: closer). The merge is then no worse: still regions
// 0.80-1.05x the first solve's error (bound 1.1x, the scatter of one 5-frame bracket), moving
// regions 0.69-0.98x (bound 1.05x).
TEST(Deghost, TheResponseIsSolvedAgainWithoutTheMovingPixels) {
  const ResponseCurve truth = trueResponse(camera(), 8, 3);
  auto curveError = [&](const ResponseCurve& r) {
    double sum = 0;
    int n = 0;
    for (int c = 0; c < 3; ++c) {
      double offset = 0;
      for (int z = 10; z <= 245; ++z) offset += (r.g(c, z) - truth.g(c, z)) / 236;
      for (int z = 10; z <= 245; ++z, ++n) sum += std::pow(r.g(c, z) - truth.g(c, z) - offset, 2);
    }
    return std::sqrt(sum / n);
  };
  struct Case {
    const char* scene;
    std::uint32_t seed;
    ResponseMethod method;
  };
  for (const Case& k :
       {Case{"city", 5, ResponseMethod::Debevec}, Case{"city", 6, ResponseMethod::Debevec},
        Case{"forest", 5, ResponseMethod::Debevec}, Case{"forest", 6, ResponseMethod::Debevec},
        Case{"city", 5, ResponseMethod::Robertson}, Case{"forest", 6, ResponseMethod::Robertson}}) {
    const char* scene = k.scene;
    const std::uint32_t seed = k.seed;
    const SimulatedBracket sim = moving(latLong(scene), {}, seed);
    AssembleOptions options;
    options.method = k.method;
    options.deghost = true;
    const AssembleResult again = assemble(sim.bracket, options);
    options.resolveWithoutMotion = false;
    const AssembleResult once = assemble(sim.bracket, options);
    const RegionErrors e2 = regionErrors(again.radiance, sim),
                       e1 = regionErrors(once.radiance, sim);
    const double c2 = curveError(again.curve), c1 = curveError(once.curve);
    std::printf(
        "%s, %s seed %u: curve error %.4f solved again, %.4f once; still error %.4f, %.4f; moving "
        "%.4f, "
        "%.4f; motion %s\n",
        k.method == ResponseMethod::Debevec ? "Debevec" : "Robertson", scene, seed, c2, c1,
        e2.still, e1.still, e2.moving, e1.moving, fractions(again.deghost).c_str());
    EXPECT_TRUE(again.resolvedWithoutMotion);
    EXPECT_FALSE(once.resolvedWithoutMotion);
    EXPECT_LT(c2, (k.method == ResponseMethod::Debevec ? 0.9 : 1.0) * c1)
        << scene << " seed " << seed;
    EXPECT_LT(e2.still, 1.1 * e1.still) << scene << " seed " << seed;
    EXPECT_LT(e2.moving, 1.05 * e1.moving) << scene << " seed " << seed;
  }
}

TEST(Deghost, TheNoiseModelIsNotInflatedByMotion) {
  const Image background = latLong("forest");
  MotionOptions motion;
  motion.people = 4;
  motion.cars = 2;
  motion.leaves = 4;
  const SimulatedBracket sim = moving(background, motion);
  motion.frozen = true;
  const SimulatedBracket still = moving(background, motion);
  const ResponseCurve curve = trueResponse(camera(), 8, 3);
  const NoiseModel a = estimateNoise(sim.bracket, curve, estimateLevels(sim.bracket), 2);
  const NoiseModel b = estimateNoise(still.bracket, curve, estimateLevels(still.bracket), 2);
  // Per frame, over the bins both measure well: the spread with motion over the spread without.
  // The bins' own scatter (a few hundred residuals each, different pixels) is +-30 %; motion
  // that got into the model (a first pass alone) doubles the darkest bins.
  for (int j : {0, 1, 3, 4}) {
    std::vector<double> ratios;
    for (int c = 0; c < 3; ++c)
      for (int bin = 0; bin < kNoiseBins; ++bin) {
        if (b.samples[j][c][bin] < 300 || a.samples[j][c][bin] < 300) continue;
        ratios.push_back(a.sigma[j][c][bin] / b.sigma[j][c][bin]);
        EXPECT_GE(a.sigma[j][c][bin], kNoiseFloor);
      }
    ASSERT_GT(ratios.size(), 20u) << "frame " << j;
    std::sort(ratios.begin(), ratios.end());
    const double median = ratios[ratios.size() / 2], worst = ratios.back();
    std::printf("frame %d: noise with motion / without: median %.3f, largest %.3f over %zu bins\n",
                j, median, worst, ratios.size());
    EXPECT_NEAR(median, 1.0, 0.1) << "frame " << j;
    EXPECT_LT(worst, 1.5) << "frame " << j;
  }
}

// Three frames of one flat grey patch with `wellExposed[j]` of its pixels in range (the rest
// clipped): chooseReference's counts.
Bracket counted(const std::vector<int>& wellExposed) {
  Bracket bracket;
  for (std::size_t j = 0; j < wellExposed.size(); ++j) {
    CodeImage image(100, 10, 3, 8);
    for (std::size_t p = 0; p < image.pixelCount(); ++p)
      for (int c = 0; c < 3; ++c)
        image.codes[p * 3 + c] = static_cast<int>(p) < wellExposed[j] ? 60 + 40 * j : 255;
    image.codes[0] = 0;  // a black level in view
    bracket.images.push_back(image);
    bracket.exposures.push_back(0.01 * static_cast<double>(j + 1));
    bracket.files.emplace_back(std::to_string(j) + ".png");
  }
  return bracket;
}

TEST(Deghost, ReferenceIsChosenFromTheDataOrGiven) {
  SensorLevels levels;
  levels.black = {0, 0, 0};
  levels.saturation = {255, 255, 255};
  EXPECT_EQ(chooseReference(counted({900, 500, 300}), levels), 0) << "most well-exposed pixels";
  EXPECT_EQ(chooseReference(counted({300, 500, 900}), levels), 2);
  EXPECT_EQ(chooseReference(counted({900, 895, 900}), levels), 1)
      << "within 1 %: a tie, to the middle";
  EXPECT_EQ(chooseReference(counted({900, 700, 900, 900}), levels), 2)
      << "the tie nearest the middle";
  const SimulatedBracket sim = moving(latLong("city"));
  levels = estimateLevels(sim.bracket);
  const ResponseCurve curve = trueResponse(camera(), 8, 3);
  DeghostOptions options;
  options.reference = 1;
  const DeghostResult r = detectMotion(sim.bracket, curve, levels, options);
  EXPECT_EQ(r.reference, 1);
  EXPECT_EQ(r.motionFraction[1], 0.0);
  for (std::uint8_t m : r.masks[1]) ASSERT_EQ(m, 0);
  options.reference = 5;
  try {
    detectMotion(sim.bracket, curve, levels, options);
    FAIL() << "reference 5 of 5 frames accepted";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("0 .. 4"), std::string::npos) << e.what();
  }
}

TEST(Deghost, SimulatedMotionIsDeterministicWithItsTruth) {
  const Image background = latLong("city");
  const SimulatedBracket a = moving(background), b = moving(background),
                         c = moving(background, {}, 6);
  ASSERT_EQ(a.bracket.size(), 5u);
  for (std::size_t j = 0; j < 5; ++j)
    EXPECT_EQ(a.bracket.images[j].codes, b.bracket.images[j].codes) << j;
  EXPECT_NE(a.bracket.images[0].codes, c.bracket.images[0].codes);
  EXPECT_EQ(a.reference, 2);
  ASSERT_EQ(a.scenes.size(), 5u);
  ASSERT_EQ(a.motion.size(), 5u);
  for (std::size_t j = 0; j < 5; ++j) {
    std::size_t moved = 0;
    for (std::uint8_t m : a.motion[j]) moved += m;
    const double fraction = static_cast<double>(moved) / static_cast<double>(a.motion[j].size());
    if (j == 2) {
      EXPECT_EQ(moved, 0u);
    } else {
      // Two people and a car, where they are and where they were: a few per cent of the frame.
      EXPECT_GT(fraction, 0.02) << j;
      EXPECT_LT(fraction, 0.2) << j;
    }
  }
}

// ---------------------------------------------------------------------------------------------
// The reference clipped under the moving object

TEST(Deghost, AnObjectClippedInTheReferenceKeepsTheReferencesBoundAndIsReported) {
  const Image background = latLong("forest");
  MotionOptions glint;
  glint.people = 0;
  glint.cars = 1;
  glint.brightness =
      12;  // a car body brighter than full scale in the reference, measured in the shortest frame
  const SimulatedBracket sim = moving(background, glint);
  const AssembleResult deghosted = assembleWith(sim.bracket, true, sim.reference);
  const AssembleResult plain = assembleWith(sim.bracket, false);
  const CodeImage& ref = sim.bracket.images[sim.reference];
  const SensorLevels& levels = deghosted.levels;
  // Pixels where the car is clipped in the reference (every channel) and the truth is the car.
  std::size_t clippedCar = 0, boundKept = 0, ghostPlain = 0;
  const double refBound = std::exp(deghosted.curve.g(1, levels.saturation[1]) -
                                   std::log(sim.bracket.exposures[sim.reference]));
  for (std::size_t p = 0; p < ref.pixelCount(); ++p) {
    bool clipped = true;
    for (int c = 0; c < 3; ++c) clipped &= ref.codes[p * 3 + c] >= levels.saturation[c];
    if (!clipped || !sim.motion[0][p]) continue;
    ++clippedCar;
    // Kept at least the reference's bound (a little under it: the curve's top knots), not the
    // background the other frames saw there.
    boundKept += deghosted.radiance.pixels[p * 3 + 1] >= 0.8 * refBound;
    ghostPlain += plain.radiance.pixels[p * 3 + 1] < 0.8 * refBound;
  }
  std::printf(
      "clipped car: %zu pixels clipped in the reference, %zu kept at its bound (plain merge: %zu "
      "below it); "
      "%llu pixels with no consistent source; motion %s\n",
      clippedCar, boundKept, ghostPlain,
      static_cast<unsigned long long>(deghosted.deghost.noConsistentSource),
      fractions(deghosted.deghost).c_str());
  ASSERT_GT(clippedCar, 200u) << "the car must be clipped in the reference";
  // Measured 0.90: the rest are the car's edges and pixels where the background the other
  // frames saw is itself at least as bright as the bound (consistent with it: merged).
  EXPECT_GT(static_cast<double>(boundKept), 0.85 * static_cast<double>(clippedCar));
  EXPECT_GT(static_cast<double>(ghostPlain), 0.5 * static_cast<double>(clippedCar))
      << "the plain merge ghosts there";
  EXPECT_GT(static_cast<double>(deghosted.deghost.noConsistentSource),
            0.5 * static_cast<double>(clippedCar));
  EXPECT_LT(static_cast<double>(deghosted.deghost.noConsistentSource),
            3.0 * static_cast<double>(clippedCar));
}

// ---------------------------------------------------------------------------------------------
// Real brackets

TEST(Deghost, SculptureGardenFindsThePeopleWalking) {
  Bracket bracket =
      loadBracketFromList(test::sharedData() / "brackets/sculpture_garden/exposures.txt");
  const AssembleResult r = assembleWith(bracket, true);
  std::printf("sculpture_garden: reference %d, motion per frame %s, no consistent source %llu\n",
              r.deghost.reference, fractions(r.deghost).c_str(),
              static_cast<unsigned long long>(r.deghost.noConsistentSource));
  int withMotion = 0;
  for (std::size_t j = 0; j < bracket.size(); ++j) {
    if (static_cast<int>(j) == r.deghost.reference) continue;
    withMotion += r.deghost.motionFraction[j] > 0.002;
    EXPECT_LT(r.deghost.motionFraction[j], 0.25) << "frame " << j << ": " << fractions(r.deghost);
  }
  EXPECT_GE(withMotion, 3) << fractions(r.deghost);
}

// Median |a / b - 1| over the pixels positive in both, after one gain per channel (median
// ratio): for merges whose scale is arbitrary.
double errorAfterGain(const Image& a, const Image& b) {
  std::vector<double> errors;
  for (int c = 0; c < 3; ++c) {
    std::vector<double> ratios;
    for (std::size_t p = 0; p < a.pixelCount(); ++p) {
      const double x = a.pixels[p * a.channels + c], y = b.pixels[p * b.channels + c];
      if (x > 0 && y > 0) ratios.push_back(x / y);
    }
    std::vector<double> sorted = ratios;
    std::nth_element(sorted.begin(), sorted.begin() + sorted.size() / 2, sorted.end());
    const double gain = sorted[sorted.size() / 2];
    for (double r : ratios) errors.push_back(std::abs(r / gain - 1));
  }
  std::nth_element(errors.begin(), errors.begin() + errors.size() / 2, errors.end());
  return errors[errors.size() / 2];
}

// Issue 26: a still night scene (the night probe, its lower half a hundred times darker: an unlit
// foreground whose codes lie within a few of black in the shorter frames), six frames two stops
// apart, one and a half levels of noise, written as JPEGs and read back: nothing moves, and
// nothing is called motion. (The simulator's noise is normal down to black; the false motion of
// real night scenes near black shows on Memorial's dark scans, below.)
TEST(Deghost, AStillDarkForegroundIsNotMotion) {
  Image scene = latLong("night");
  for (int y = scene.height / 2; y < scene.height; ++y)
    for (int x = 0; x < scene.width; ++x)
      for (int c = 0; c < scene.channels; ++c) scene.at(x, y, c) *= 0.01f;
  SimulateOptions options;
  options.stops = {-5, -3, -1, 1, 3, 5};
  options.noise = 1.5;
  options.seed = 3;
  const SimulatedBracket sim = simulateBracket(scene, camera(), options);
  test::TempDir dir;
  Bracket bracket;
  for (std::size_t j = 0; j < sim.bracket.size(); ++j) {
    const auto path = dir / (std::to_string(j) + ".jpg");
    WriteOptions write;
    write.jpegQuality = 90;
    writeCodeImage(path, sim.bracket.images[j], write);
    bracket.images.push_back(readCodeImage(path));
    bracket.files.push_back(path);
    bracket.exposures.push_back(sim.bracket.exposures[j]);
  }
  bracket.exposureSource = "list";
  const AssembleResult deghosted = assembleWith(bracket, true);
  std::printf("still night scene: reference %d, motion per frame %s\n", deghosted.deghost.reference,
              fractions(deghosted.deghost).c_str());
  for (std::size_t j = 0; j < bracket.size(); ++j)
    EXPECT_LT(deghosted.deghost.motionFraction[j], 0.002)
        << "frame " << j << ": " << fractions(deghosted.deghost);
}

TEST(Deghost, MemorialIsStaticAndLeftAlone) {
  Bracket bracket = loadBracketFromList(test::sharedData() / "memorial/exposures.txt");
  const AssembleResult deghosted = assembleWith(bracket, true);
  const AssembleResult plain = assembleWith(bracket, false);
  const auto [median, p99] = relativeDifference(deghosted.radiance, plain.radiance);
  // Against the authors' own map: where the two merges differ (the dark frames' scan fog, a
  // light band at the bottom of one frame), deghosting must not be the worse one.
  const Image authors = readImage(test::sharedData() / "memorial/memorial.hdr");
  const double errorDeghosted = errorAfterGain(deghosted.radiance, authors);
  const double errorPlain = errorAfterGain(plain.radiance, authors);
  std::printf(
      "memorial: reference %d, motion per frame %s; difference from the plain merge: median %.5f, "
      "99th "
      "percentile %.4f; against memorial.hdr: deghosted %.4f, plain %.4f\n",
      deghosted.deghost.reference, fractions(deghosted.deghost).c_str(), median, p99,
      errorDeghosted, errorPlain);
  // Measured at most 0.14 % (the shortest frame), the rest under 0.01 %. Before issue 26 the
  // frames' dark scan fog, where the reference lies within a few codes of its black floor, was
  // called motion: 1.7 % of frame 12, 1.5 % of frame 15, 0.8 % of frame 6 (issue 26: near black
  // a reference is not the measure of motion, deghost.h).
  for (std::size_t j = 0; j < bracket.size(); ++j)
    EXPECT_LT(deghosted.deghost.motionFraction[j], 0.005)
        << "frame " << j << ": " << fractions(deghosted.deghost);
  EXPECT_LT(median, 0.001);
  EXPECT_LE(errorDeghosted, (1 + kStaticTolerance) * errorPlain);
}

}  // namespace
}  // namespace probe
