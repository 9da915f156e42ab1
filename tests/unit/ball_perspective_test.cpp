// The perspective mirror ball (issue 12, "the camera model"): the layout's reflected directions
// against the chrome-ball simulator's exact ray tracing (simulate_ball.cpp renderChromeBall: a
// pinhole camera at the origin looking along +Z, the unit sphere at (0, 0, L), the ray through
// each pixel reflected about the normal where it hits), the inverse map, the solid angle, and a
// lat-long -> perspective mirror ball -> lat-long round trip.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <glm/geometric.hpp>
#include <numbers>

#include "probe/ball/ball_camera.h"
#include "probe/layout/convert.h"
#include "probe/layout/directions.h"
#include "support/analytic_env.h"

namespace probe {
namespace {

constexpr double kPi = std::numbers::pi;
constexpr double kDeg = 180 / kPi;

// Issue 12's target for the reflected directions at 3 to 10 ball diameters.
constexpr double kDirectionTolDeg = 0.5;

double angleDeg(const Vec3& a, const Vec3& b) {
  return kDeg * std::atan2(glm::length(glm::cross(a, b)), glm::dot(a, b));
}

// renderChromeBall's ray through image-plane point (X, Y) (X right, Y up, focal 1), reflected.
Vec3 rayTracedReflection(double X, double Y, double L) {
  const Vec3 d = glm::normalize(Vec3(X, Y, 1));
  const double b = d.z * L, disc = b * b - (L * L - 1);
  const Vec3 p = (b - std::sqrt(std::max(0.0, disc))) * d;
  const Vec3 n = p - Vec3(0, 0, L);
  return glm::normalize(d - 2 * glm::dot(d, n) * n);
}

LayoutGeometry ballGeometry(double diameters) {
  LayoutGeometry g = LayoutGeometry::of(Layout::MirrorBall, 1000, 1000);
  g.ballDistance = diameters;
  return g;
}

TEST(BallPerspective, ReflectedDirectionsMatchTheSimulatorsRayTracing) {
  for (double diameters : {3.0, 4.0, 5.0, 7.0, 10.0}) {
    const double L = 2 * diameters, apparent = 1 / std::sqrt(L * L - 1);
    const LayoutGeometry persp = ballGeometry(diameters);
    const LayoutGeometry ortho = LayoutGeometry::of(Layout::MirrorBall, 1000, 1000);
    double worst = 0, worstOrtho = 0;
    // Pixel positions over the disc, out to 0.999 of the radius (the rim's last pixel).
    for (int i = 0; i <= 200; ++i)
      for (int j = 0; j < 16; ++j) {
        const double rho = 0.999 * i / 200, phi = 2 * kPi * (j + 0.3) / 16;
        const double a = rho * std::cos(phi), b = rho * std::sin(phi);
        const double x = persp.disc.cx + persp.disc.radius * a,
                     y = persp.disc.cy - persp.disc.radius * b;
        const Vec3 truth = rayTracedReflection(a * apparent, b * apparent, L);
        const Vec3 got = *pixelToDirection(persp, x, y);
        const Vec3 orthographic = *pixelToDirection(ortho, x, y);
        worst = std::max(worst, angleDeg(got, truth));
        worstOrtho = std::max(worstOrtho, angleDeg(orthographic, truth));
      }
    std::printf("%4.0f diameters: perspective max error %.2e deg, orthographic %.2f deg\n",
                diameters, worst, worstOrtho);
    EXPECT_LT(worst, kDirectionTolDeg) << diameters << " diameters";
    // The exact map: nothing but rounding (the closed form and the ray tracing agree to ~1e-12
    // rad).
    EXPECT_LT(worst, 1e-6) << diameters << " diameters";
    // What the camera model is for: the orthographic map is off by degrees near the rim close up.
    if (diameters == 3.0) {
      EXPECT_GT(worstOrtho, 3.0);
    }
  }
}

TEST(BallPerspective, DirectionToPixelInvertsPixelToDirection) {
  constexpr double kTolPx = 1e-6;  // Newton to 1e-14 rad; a 1000-px ball
  for (double diameters : {0.6, 3.0, 10.0, 1000.0}) {
    const LayoutGeometry g = ballGeometry(diameters);
    double worst = 0;
    for (int i = 0; i < 400; ++i) {
      const double rho = 0.9999 * i / 399, phi = 0.7 + i;
      const double x = g.disc.cx + g.disc.radius * rho * std::cos(phi);
      const double y = g.disc.cy - g.disc.radius * rho * std::sin(phi);
      const auto p = directionToPixel(g, *pixelToDirection(g, x, y));
      worst = std::max(worst, std::hypot(p[0] - x, p[1] - y));
    }
    EXPECT_LT(worst, kTolPx) << diameters << " diameters";
  }
  // Hidden directions (between the rim's angle and straight back) go to the rim.
  const LayoutGeometry g = ballGeometry(2);
  const auto p = directionToPixel(g, glm::normalize(Vec3(0.01, 0, 1)));
  EXPECT_NEAR(std::hypot(p[0] - g.disc.cx, p[1] - g.disc.cy), g.disc.radius, 1e-6);
}

TEST(BallPerspective, SolidAngleCoversTheVisibleSphere) {
  for (double diameters : {1.0, 3.0, 10.0}) {
    const double L = 2 * diameters;
    const LayoutGeometry g = ballGeometry(diameters);
    // Visible: out to pi - asin(1 / L) from forward.
    const double visible = 2 * kPi * (1 + std::sqrt(1 - 1 / (L * L)));
    // Midpoint rule over rho in a substitution rho = 1 - u^2 that removes the rim's 1 / sqrt.
    constexpr int kSteps = 20000;
    double sum = 0;
    for (int i = 0; i < kSteps; ++i) {
      const double u = (i + 0.5) / kSteps, rho = 1 - u * u;
      const double perPixel = solidAnglePerPixel(g, g.disc.cx + g.disc.radius * rho, g.disc.cy);
      sum += 2 * kPi * rho * perPixel * g.disc.radius * g.disc.radius * 2 * u / kSteps;
    }
    EXPECT_NEAR(sum / visible, 1.0, 1e-3)
        << diameters << " diameters: " << sum << " sr of " << visible;
  }
}

TEST(BallPerspective, LatLongToPerspectiveBallAndBack) {
  test::AnalyticProbe sky;
  sky.withSun = false;
  const Image latLong = test::renderLayout(sky, LayoutGeometry::of(Layout::LatLong, 512, 256));
  LayoutGeometry ball = LayoutGeometry::of(Layout::MirrorBall, 512, 512);
  ball.ballDistance = 3;
  const Image mirror =
      convertLayout(Environment(latLong, LayoutGeometry::of(Layout::LatLong, 512, 256)), ball);
  const LayoutGeometry back = LayoutGeometry::of(Layout::LatLong, 256, 128);
  ConvertOptions options;
  const Image again = convertLayout(Environment(mirror, ball), back, options);
  LayoutGeometry wrong = ball;
  wrong.ballDistance = 0;  // the same ball read orthographically
  const Image orthographic = convertLayout(Environment(mirror, wrong), back, options);
  // Compared out to 140 degrees from forward (the ball's last ring, from 151 degrees, is clamped).
  const double keep = std::cos(140 / kDeg);
  double worst = 0, worstOrtho = 0;
  for (int y = 0; y < back.height; ++y)
    for (int x = 0; x < back.width; ++x) {
      const Vec3 d = *pixelToDirection(back, x + 0.5, y + 0.5);
      if (-d.z < keep) continue;
      const auto want = sky(d);
      for (int k = 0; k < 3; ++k) {
        worst = std::max(worst, std::abs(again.at(x, y, k) - want[k]));
        worstOrtho = std::max(worstOrtho, std::abs(orthographic.at(x, y, k) - want[k]));
      }
    }
  std::printf("round trip max error %.4f (read orthographically: %.4f)\n", worst, worstOrtho);
  // Bilinear twice over a smooth sky of values about 1, the ball's rim 4x coarser than its centre.
  constexpr double kRoundTripTol = 0.02;
  EXPECT_LT(worst, kRoundTripTol);
  EXPECT_GT(worstOrtho, 5 * worst);
}

// renderChromeBall's outline: radius f / sqrt(L^2 - 1); the distance follows back from it.
TEST(BallPerspective, DistanceFromExifFocalLength) {
  constexpr double kTol = 1e-9;  // closed forms both ways
  const double focalPixels = 2400, L = 8;
  const Circle ball{360, 360, focalPixels / std::sqrt(L * L - 1)};
  EXPECT_NEAR(ballDistanceFromFocal(focalPixels, ball.radius), 4.0, kTol);
  Attributes exif;
  EXPECT_FALSE(ballDistanceFromExif(exif, 720, 720, ball));
  // 35 mm equivalent: over the 36 x 24 mm frame's diagonal, against the original frame's.
  const double f35 = focalPixels * std::hypot(36.0, 24.0) / std::hypot(6000.0, 4000.0);
  exif.set("Exif:FocalLengthIn35mmFilm", static_cast<float>(f35));
  exif.set("Exif:PixelXDimension", 6000);
  exif.set("Exif:PixelYDimension", 4000);
  auto d = ballDistanceFromExif(exif, 720, 720, ball);  // a crop of the 6000 x 4000 frame
  ASSERT_TRUE(d);
  EXPECT_NEAR(d->diameters, 4.0, 1e-5) << d->source;  // the attribute is a float
  EXPECT_NE(d->source.find("35 mm equivalent"), std::string::npos) << d->source;
  // The focal length with the sensor's resolution wins (it needs no frame size).
  exif.set("Exif:FocalLength", 50.0f);
  exif.set("Exif:FocalPlaneXResolution", static_cast<float>(focalPixels / 50 * 10));  // per cm
  exif.set("Exif:FocalPlaneResolutionUnit", 3);
  d = ballDistanceFromExif(exif, 720, 720, ball);
  ASSERT_TRUE(d);
  EXPECT_NEAR(d->diameters, 4.0, 1e-5) << d->source;
  EXPECT_NE(d->source.find("sensor"), std::string::npos) << d->source;
}

}  // namespace
}  // namespace probe
