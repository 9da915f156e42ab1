// Finding a chrome ball in photographs (issue 12) against the simulator's true circles, and the
// simulator's own geometry.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>

#include "support/ball_cases.h"
#include "probe/core/error.h"
#include "probe/layout/detect.h"

namespace probe {
namespace {

// Issue 12's targets: within 0.5 % of the radius and 1 pixel of the centre.
constexpr double kRadiusTol = 0.005;
constexpr double kCentreTolPx = 1.0;

class FindBallCase : public ::testing::TestWithParam<int> {};

TEST_P(FindBallCase, CircleWithinHalfAPercentAndOnePixel) {
  const test::BallCase c = test::ballCases().at(static_cast<std::size_t>(GetParam()));
  const test::BallPhoto photo = test::photographBall(c);
  const BallFit fit = locateMirrorBall(photo.image, c.name);
  const Circle& t = photo.truth;
  const double radiusError = std::abs(fit.circle.radius - t.radius) / t.radius;
  const double centreError = std::hypot(fit.circle.cx - t.cx, fit.circle.cy - t.cy);
  std::printf("%-28s true %.2f, %.2f, r %.2f; %s; radius error %.3f %%, centre error %.3f px\n", c.name.c_str(),
              t.cx, t.cy, t.radius, describe(fit).c_str(), 100 * radiusError, centreError);
  EXPECT_LT(radiusError, kRadiusTol) << c.name << ": found r " << fit.circle.radius << ", true " << t.radius;
  EXPECT_LT(centreError, kCentreTolPx) << c.name << ": found " << fit.circle.cx << ", " << fit.circle.cy
                                       << ", true " << t.cx << ", " << t.cy;
}

INSTANTIATE_TEST_SUITE_P(HardCases, FindBallCase, ::testing::Range(0, static_cast<int>(test::ballCases().size())),
                         [](const ::testing::TestParamInfo<int>& param) {
                           std::string name = test::ballCases()[static_cast<std::size_t>(param.param)].name;
                           for (char& ch : name)
                             if (!std::isalnum(static_cast<unsigned char>(ch))) ch = '_';
                           return name;
                         });

TEST(FindBall, APhotoWithNoBallIsRefused) {
  // The cluttered background of the off-centre case without its ball: shapes, discs among them.
  test::BallCase c = test::ballCases().at(2);
  c.ball.distance = 1000;  // the ball is a speck
  c.ball.focalPixels = 1500;
  const test::BallPhoto photo = test::photographBall(c);
  try {
    const BallFit fit = locateMirrorBall(photo.image, "empty.png");
    ADD_FAILURE() << "found " << describe(fit);
  } catch (const Error& e) {
    std::printf("refused: %s\n", e.what());
    EXPECT_EQ(e.topic(), ErrorTopic::MirrorBallCircle);
    EXPECT_EQ(std::string(e.what()).find('\n'), std::string::npos) << "one line";
  }
  const Image flat(320, 240, 3);
  EXPECT_THROW(locateMirrorBall(flat, "flat"), Error);
}

TEST(FindBall, RealPhotosWithNoBallAreRefused) {
  // The sculpture garden bracket: trees, arches and people, no ball (its best circles get 32 to
  // 47 % of their rim supported, below the 70 % a ball needs).
  for (int i = 1; i <= 5; ++i) {
    const auto path = test::sharedData() / "brackets/sculpture_garden" / (std::to_string(i) + ".tif");
    const Image photo = readImage(path);
    try {
      const BallFit fit = locateMirrorBall(photo, path.string());
      ADD_FAILURE() << path.filename() << ": found " << describe(fit);
    } catch (const Error& e) {
      std::printf("refused: %s\n", e.what());
      EXPECT_EQ(e.topic(), ErrorTopic::MirrorBallCircle);
    }
  }
}

TEST(SimulateChromeBall, OutlineIsTheTangentConesCircle) {
  // Without supersampling, the pixels whose centre ray hits the sphere are exactly those whose
  // centre lies inside the reported circle (up to pixels within 0.01 px of it).
  Image env(64, 32, 3);
  for (float& v : env.pixels) v = 1.0f;
  ChromeBallOptions o;
  o.width = 200, o.height = 150, o.distance = 1.5, o.focalPixels = 120, o.centerX = 90.3, o.centerY = 70.6;
  o.supersample = 1, o.photographer = false, o.reflectance = 0.5;
  o.cropX = 10, o.cropY = 5, o.cropWidth = 170, o.cropHeight = 140;
  const ChromeBallFrame frame = renderChromeBall(env, o, 1.25, -0.5);
  const Circle& c = frame.circle;
  EXPECT_NEAR(c.cx, 90.3 + 1.25 - 10, 1e-12);
  EXPECT_NEAR(c.cy, 70.6 - 0.5 - 5, 1e-12);
  EXPECT_NEAR(c.radius, 120 / std::sqrt(9.0 - 1), 1e-12);  // L = 3 radii
  int wrong = 0;
  for (int y = 0; y < frame.radiance.height; ++y)
    for (int x = 0; x < frame.radiance.width; ++x) {
      const double d = std::hypot(x + 0.5 - c.cx, y + 0.5 - c.cy) - c.radius;
      if (std::abs(d) < 0.01) continue;
      const bool ball = frame.radiance.at(x, y, 0) < 0.75f;  // 0.5 on the ball, 1 off it
      wrong += ball != (d < 0);
    }
  EXPECT_EQ(wrong, 0);
}

}  // namespace
}  // namespace probe
