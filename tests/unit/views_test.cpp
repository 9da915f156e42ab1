// Two photos of a chrome ball 90 degrees apart merged into one lat-long (layout/views.h), against
// the environment the simulator photographed: more accurate than either view alone, the
// photographer gone, and the yaw between the views found from the images.
#include "probe/layout/views.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <glm/geometric.hpp>
#include <numbers>

#include "probe/core/error.h"
#include "probe/core/image_io.h"
#include "probe/layout/convert.h"
#include "probe/simulate/simulate.h"
#include "support/paths.h"
#include "support/two_views.h"

namespace probe {
namespace {

constexpr int kWidth = 256;      // the merged lat-long's width
constexpr double kDistance = 4;  // ball diameters

using test::BallView;
using test::relativeRms;

class TwoViews : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    const Image probe = readImage(test::sharedData() / "probes/latlong/city.exr");
    const LayoutGeometry source = LayoutGeometry::of(Layout::LatLong, probe.width, probe.height);
    environment_ = new Image(
        convertLayout(Environment(probe, source), LayoutGeometry::of(Layout::LatLong, 1024, 512)));
    truth_ = new Image(
        convertLayout(Environment(*environment_, LayoutGeometry::of(Layout::LatLong, 1024, 512)),
                      LayoutGeometry::of(Layout::LatLong, kWidth, kWidth / 2)));
    a_ = new BallView(test::photographBall(*environment_, 0, kDistance));
    b_ = new BallView(test::photographBall(*environment_, 90, kDistance));
    cleanA_ = new BallView(test::photographBall(*environment_, 0, kDistance, 2, false));
    cleanB_ = new BallView(test::photographBall(*environment_, 90, kDistance, 2, false));
  }
  static void TearDownTestSuite() {
    delete environment_;
    delete truth_;
    delete a_;
    delete b_;
    delete cleanA_;
    delete cleanB_;
  }
  static std::vector<Environment> views() {
    return {Environment(a_->image, a_->geometry), Environment(b_->image, b_->geometry)};
  }
  static Image single(const BallView& v, double yaw) { return test::unwrapView(v, yaw, kWidth); }
  static Image* environment_;
  static Image* truth_;
  static BallView* a_;
  static BallView* b_;
  static BallView* cleanA_;  // the same views photographed without the photographer
  static BallView* cleanB_;
};
Image* TwoViews::environment_ = nullptr;
Image* TwoViews::truth_ = nullptr;
BallView* TwoViews::a_ = nullptr;
BallView* TwoViews::b_ = nullptr;
BallView* TwoViews::cleanA_ = nullptr;
BallView* TwoViews::cleanB_ = nullptr;

TEST_F(TwoViews, TheMergeBeatsEitherViewAndLosesThePhotographer) {
  BallViewOptions options;
  options.refineYaw = false;
  BallViewReport report;
  const Image merged = mergeBallViews(views(), {0, 90}, kWidth, options, &report);
  ASSERT_EQ(merged.width, kWidth);
  ASSERT_EQ(merged.height, kWidth / 2);
  const Image onlyA = single(*a_, 0), onlyB = single(*b_, 90);
  auto all = [](const Vec3&) { return true; };
  const double em = relativeRms(merged, *truth_, all), ea = relativeRms(onlyA, *truth_, all),
               eb = relativeRms(onlyB, *truth_, all);
  // The photographers: every texel where either view differs from the same view photographed
  // without one (the camera, the head, and the body below them), and the merge of those views.
  std::vector<char> photographers;
  test::markPhotographer(*a_, *cleanA_, 0, kWidth, photographers);
  test::markPhotographer(*b_, *cleanB_, 90, kWidth, photographers);
  const Image clean = mergeBallViews({Environment(cleanA_->image, cleanA_->geometry),
                                      Environment(cleanB_->image, cleanB_->geometry)},
                                     {0, 90}, kWidth, options);
  const double pm = relativeRms(merged, *truth_, photographers),
               pc = relativeRms(clean, *truth_, photographers),
               pa = relativeRms(onlyA, *truth_, photographers),
               pb = relativeRms(onlyB, *truth_, photographers);
  std::printf(
      "relative RMS over the sphere: merged %.4f, view a %.4f, view b %.4f; where the "
      "photographers are: "
      "merged %.4f, merged without photographers %.4f, view a %.4f, view b %.4f; weight shares "
      "%.2f / %.2f\n",
      em, ea, eb, pm, pc, pa, pb, report.weightShare[0], report.weightShare[1]);
  EXPECT_LT(em, 0.8 * std::min(ea, eb)) << "two views must beat the better single view clearly";
  // Where the photographers are, the merge is what it would be without them: none is left (the
  // masks cover them, the body below the camera too; a cone round the centre alone gave 0.17:
  // 5x the clean merge's error here). 1 %: the photographers' antialiased edge.
  EXPECT_LT(pm, 1.01 * pc) << "a photographer is left in the merge";
  EXPECT_GT(std::min(pa, pb), 4 * pm) << "each view alone shows its photographer";
  EXPECT_NEAR(report.weightShare[0] + report.weightShare[1], 1.0, 1e-6);
  EXPECT_EQ(report.unmaskedOnly, 0.0) << "90 degrees apart, every direction has an unmasked view";
}

TEST_F(TwoViews, TheYawIsFoundFromTheImages) {
  BallViewReport near, anywhere;
  mergeBallViews(views(), {0, 80}, kWidth, {}, &near);  // given 10 degrees off
  mergeBallViews(views(), {}, kWidth, {}, &anywhere);   // not given
  std::printf("yaw from 80: %.3f (correlation %.3f); from nothing: %.3f (correlation %.3f)\n",
              near.yawDegrees[1], near.correlation[1], anywhere.yawDegrees[1],
              anywhere.correlation[1]);
  // A tenth of the 1.4-degree column of this 256-wide search... with margin: half a degree.
  EXPECT_NEAR(near.yawDegrees[1], 90.0, 0.5);
  EXPECT_NEAR(anywhere.yawDegrees[1], 90.0, 0.5);
  EXPECT_EQ(anywhere.yawDegrees[0], 0.0);
}

TEST_F(TwoViews, APitchAndRollBetweenTheViewsAreFoundFromTheImages) {
  // The second photo taken with the camera held higher and tilted: view b turned by pitch 4 and
  // roll -3 degrees besides its yaw of 90.
  const BallView tilted = test::photographBall(*environment_, 90, kDistance, 2, true, 4, -3);
  const std::vector<Environment> pair = {Environment(a_->image, a_->geometry),
                                         Environment(tilted.image, tilted.geometry)};
  BallViewReport found;
  const Image merged = mergeBallViews(pair, {0, 90}, kWidth, {}, &found);
  BallViewOptions yawOnly;
  yawOnly.refineTilt = false;
  const Image level = mergeBallViews(pair, {0, 90}, kWidth, yawOnly);
  auto all = [](const Vec3&) { return true; };
  const double em = relativeRms(merged, *truth_, all), el = relativeRms(level, *truth_, all);
  std::printf(
      "found yaw %.3f pitch %.3f roll %.3f (true 90, 4, -3; correlation %.4f); relative RMS %.4f, "
      "%.4f with "
      "the yaw alone refined\n",
      found.yawDegrees[1], found.pitchDegrees[1], found.rollDegrees[1], found.correlation[1], em,
      el);
  // A fifth of a 1.4-degree column of this 256-wide lat-long.
  EXPECT_NEAR(found.yawDegrees[1], 90.0, 0.3);
  EXPECT_NEAR(found.pitchDegrees[1], 4.0, 0.3);
  EXPECT_NEAR(found.rollDegrees[1], -3.0, 0.3);
  EXPECT_EQ(found.pitchDegrees[0], 0.0);
  EXPECT_EQ(found.rollDegrees[0], 0.0);
  EXPECT_LT(em, 0.8 * el) << "the tilt found must make the merge better";
}

TEST(Views, RefusesWhatCannotBeMerged) {
  Image ball(64, 64, 3);
  const LayoutGeometry g = LayoutGeometry::of(Layout::MirrorBall, 64, 64);
  const Image latlong(64, 32, 3);
  const std::vector<Environment> one = {Environment(ball, g)};
  EXPECT_THROW(mergeBallViews(one, {}, 64), Error);
  const std::vector<Environment> two = {Environment(ball, g), Environment(ball, g)};
  EXPECT_THROW(mergeBallViews(two, {0, 90, 180}, 64), Error);
  EXPECT_THROW(mergeBallViews(two, {0, 90}, 8), Error);
  const std::vector<Environment> mixed = {
      Environment(ball, g), Environment(latlong, LayoutGeometry::of(Layout::LatLong, 64, 32))};
  EXPECT_THROW(mergeBallViews(mixed, {0, 90}, 64), Error);
}

}  // namespace
}  // namespace probe
