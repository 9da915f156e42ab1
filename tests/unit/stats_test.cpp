// Invalid-pixel counts, luminance statistics and code statistics on images whose answers are
// known by construction.
#include "probe/core/stats.h"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>

#include "support/synthetic.h"

namespace probe {
namespace {

constexpr float kNaN = std::numeric_limits<float>::quiet_NaN();
constexpr float kInf = std::numeric_limits<float>::infinity();

TEST(InvalidPixels, CountsPixelsNotSamples) {
  Image image(4, 1, 3);
  image.pixels = {kNaN,  kNaN, 0.5f,   // one NaN pixel, two NaN samples
                  -kInf, 1.0f, 1.0f,   // Inf
                  -0.5f, kNaN, 1.0f,   // negative and NaN
                  -0.0f, 0.0f, 1.0f};  // negative zero is not negative
  const InvalidPixelCounts counts = countInvalidPixels(image);
  EXPECT_EQ(counts.nan, 2u);
  EXPECT_EQ(counts.inf, 1u);
  EXPECT_EQ(counts.negative, 1u);
}

TEST(LuminanceStats, Rec709WeightsAndChannelNames) {
  Image image(1, 1, 3);
  image.pixels = {1.0f, 0.0f, 0.0f};
  EXPECT_NEAR(luminanceStats(image).mean, 0.2126, 1e-6);
  image.channelNames = {"B", "G", "R"};  // found by name, not position
  EXPECT_NEAR(luminanceStats(image).mean, 0.0722, 1e-6);
}

TEST(LuminanceStats, PercentilesAndRangeOfAKnownRamp) {
  // Grey image with luminance 2^(k/1000), k = 0..9999, shuffled: 9.999 stops in steps of
  // 0.001 stop, so every percentile is known.
  constexpr int kN = 10000;
  Image image(kN, 1, 1);
  for (int k = 0; k < kN; ++k) image.pixels[(k * 7919) % kN] = std::exp2(k / 1000.0f);
  const LuminanceStats s = luminanceStats(image);
  EXPECT_EQ(s.pixels, static_cast<std::uint64_t>(kN));
  EXPECT_FLOAT_EQ(static_cast<float>(s.min), 1.0f);
  EXPECT_NEAR(s.max, std::exp2(9.999), 1e-3);
  EXPECT_NEAR(std::log2(s.median), 5.0, 0.001) << "median of 0..9.999 stops";
  // 0.1 % and 99.9 % of 10000 sorted values: indices 10 and 9989, i.e. 0.010 and 9.989 stops.
  EXPECT_NEAR(std::log2(s.low), 0.010, 0.0011);
  EXPECT_NEAR(std::log2(s.high), 9.989, 0.0011);
  EXPECT_NEAR(s.dynamicRangeStops, 9.979, 0.002);
}

TEST(LuminanceStats, IgnoresNonFiniteAndKeepsRangeFiniteWithBlackPixels) {
  Image image(6, 1, 1);
  image.pixels = {0.0f, 0.0f, kNaN, kInf, 1.0f, 4.0f};
  const LuminanceStats s = luminanceStats(image);
  EXPECT_EQ(s.pixels, 4u);
  EXPECT_EQ(s.positivePixels, 2u);
  EXPECT_DOUBLE_EQ(s.mean, 1.25);
  EXPECT_DOUBLE_EQ(s.max, 4.0);
  EXPECT_TRUE(std::isfinite(s.dynamicRangeStops)) << "black pixels must not make it infinite";
  EXPECT_NEAR(s.dynamicRangeStops, 2.0, 1e-9);
}

TEST(LuminanceStats, MaskSelectsPixels) {
  Image image(4, 1, 1);
  image.pixels = {100.0f, 1.0f, 2.0f, 100.0f};
  const std::vector<std::uint8_t> mask = {0, 1, 1, 0};
  const LuminanceStats s = luminanceStats(image, &mask);
  EXPECT_EQ(s.pixels, 2u);
  EXPECT_DOUBLE_EQ(s.max, 2.0);
  EXPECT_DOUBLE_EQ(s.mean, 1.5);
}

TEST(CodeStats, RangesClippingAndDistinctCodes) {
  CodeImage codes(3, 1, 3, 8);
  codes.codes = {0,   10, 20,  // has a 0
                 255, 30, 40,  // has a 255
                 50,  60, 70};
  const CodeStats s = codeStats(codes);
  EXPECT_EQ(s.min, (std::vector<int>{0, 10, 20}));
  EXPECT_EQ(s.max, (std::vector<int>{255, 60, 70}));
  EXPECT_NEAR(s.fractionAtZero, 1.0 / 3.0, 1e-12);
  EXPECT_NEAR(s.fractionAtMax, 1.0 / 3.0, 1e-12);
  EXPECT_EQ(s.distinctCodes, 9);
}

}  // namespace
}  // namespace probe
