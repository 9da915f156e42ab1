// The hard cases of finding a chrome ball (issue 12), made with the simulator so the true circle
// is known: shared by tests/unit/find_ball_test.cpp and tests/bench/find_ball_bench.cpp. Each
// case is one 8-bit photo (gamma 2.2 camera, one code of noise), read back as a PNG would be:
// codes / 255, not linearised.
#pragma once

#include <algorithm>
#include <cmath>
#include <string>
#include <vector>

#include "paths.h"
#include "probe/core/image_io.h"
#include "probe/simulate/simulate.h"

namespace probe::test {

struct BallCase {
  std::string name;
  std::string environment;  // a file of ../shared/data/probes/latlong
  std::string background;   // the same folder; empty: the environment itself
  ChromeBallOptions ball;
};

// Ball of `radius` pixels at `distance` diameters: the focal length that makes it so.
inline double focalFor(double radius, double distance) {
  const double L = 2 * distance;
  return radius * std::sqrt(L * L - 1);
}

inline std::vector<BallCase> ballCases(int supersample = 3) {
  std::vector<BallCase> cases;
  auto add = [&](std::string name, std::string env, std::string bg, ChromeBallOptions o) {
    o.supersample = supersample;
    cases.push_back({std::move(name), std::move(env), std::move(bg), o});
  };
  {  // A hand crop, 490x480, the ball's top and bottom on the frame's edges (issue 12's photo).
    ChromeBallOptions o;
    o.width = 900, o.height = 600, o.distance = 4, o.focalPixels = focalFor(240, 4);
    o.centerX = 450.37, o.centerY = 300.21;
    o.cropX = 205, o.cropY = 60, o.cropWidth = 490, o.cropHeight = 481;
    o.clutter = 12;
    add("tight crop 490x481", "lobby.exr", "", o);
  }
  {  // Cut by the right edge by 15 % of its radius, in a cluttered 3:2 frame.
    ChromeBallOptions o;
    o.width = 900, o.height = 600, o.distance = 5, o.focalPixels = focalFor(150, 5);
    o.centerX = 900 + 0.15 * 150 - 150, o.centerY = 280.3;
    o.clutter = 25;
    add("cut by the edge 15 %", "city.exr", "forest.exr", o);
  }
  {  // Off centre in an uncropped, cluttered 3:2 photo, another probe behind it.
    ChromeBallOptions o;
    o.width = 1200, o.height = 800, o.distance = 6, o.focalPixels = focalFor(110, 6);
    o.centerX = 380.6, o.centerY = 520.2;
    o.clutter = 45;
    add("off centre 3:2 cluttered", "studio.exr", "lobby.exr", o);
  }
  {  // A bright round lamp reflected near the ball's centre, 4:3.
    ChromeBallOptions o;
    o.width = 800, o.height = 600, o.distance = 4, o.focalPixels = focalFor(170, 4);
    o.centerX = 410.8, o.centerY = 290.4;
    o.clutter = 10;
    o.lampDegrees = 22, o.lampDirection = {0.05, 0.1, -1}, o.lampRadiance = 400;
    add("lamp reflection 4:3", "night.exr", "city.exr", o);
  }
  // Issue 26's phone crops: a ball nearly filling a 484 x 468 crop, its rim 2 px from the left
  // and right and cut by the bottom edge, a polished ball (reflectance 0.85) before the
  // environment itself (what the rim reflects is what lies beside it: little rim contrast) on a
  // speckled stone floor, and one with a lamp's bright circle inside the reflection.
  {
    ChromeBallOptions o;
    o.width = 900, o.height = 600, o.distance = 6, o.focalPixels = focalFor(238.4, 6);
    o.centerX = 450.31, o.centerY = 300.47, o.reflectance = 0.85, o.texture = 0.3;
    o.cropX = 208, o.cropY = 50, o.cropWidth = 484, o.cropHeight = 468;
    add("phone crop cut at the bottom", "city.exr", "", o);
    o.lampDegrees = 14, o.lampDirection = {-0.1, 0.15, -1}, o.lampRadiance = 300;
    add("phone crop with a lamp", "sunset.exr", "", o);
  }
  // Each probe of the shared data, off centre in a 4:3 frame with clutter, the next probe behind.
  const char* probes[] = {"city.exr",  "forest.exr", "lobby.exr",
                          "night.exr", "studio.exr", "sunset.exr"};
  for (int i = 0; i < 6; ++i) {
    ChromeBallOptions o;
    o.width = 800, o.height = 600, o.distance = 3 + i,
    o.focalPixels = focalFor(120 + 10 * i, 3 + i);
    o.centerX = 330.3 + 25 * i, o.centerY = 270.7 + 9 * i;
    o.clutter = 20;
    add(std::string("probe ") + probes[i], probes[i], probes[(i + 1) % 6], o);
  }
  return cases;
}

struct BallPhoto {
  Image image;  // codes / 255
  Circle truth;
};

inline BallPhoto photographBall(const BallCase& c, std::uint32_t seed = 7) {
  const std::filesystem::path folder = sharedData() / "probes/latlong";
  const Image env = readImage(folder / c.environment);
  Image background;
  ChromeBallOptions o = c.ball;
  if (!c.background.empty()) {
    background = readImage(folder / c.background);
    o.background = &background;
  }
  const ChromeBallFrame frame = renderChromeBall(env, o);
  SimulateOptions camera;
  camera.stops = {0, 1};
  camera.seed = seed;
  const SimulatedBracket sim = simulateBracket(frame.radiance, gammaCurve(2.2), camera);
  const CodeImage& codes = sim.bracket.images.front();
  BallPhoto photo{Image(codes.width, codes.height, codes.channels), frame.circle};
  for (int y = 0; y < codes.height; ++y)
    for (int x = 0; x < codes.width; ++x)
      for (int k = 0; k < codes.channels; ++k) photo.image.at(x, y, k) = codes.at(x, y, k) / 255.0f;
  return photo;
}

// The median relative luminance error inside 0.9 of the ball of `image` (circle `ball`) against
// `truth` (circle `tc`), bilinear in the truth at the same point of the ball; NaN when no pixel
// compares. The hand-cropped bracket's test and find_ball_bench share it.
inline double medianBallError(const Image& image, const Circle& ball, const Image& truth,
                              const Circle& tc) {
  auto lum = [](const float* p) { return 0.2126 * p[0] + 0.7152 * p[1] + 0.0722 * p[2]; };
  const double s = tc.radius / ball.radius;
  std::vector<double> errors;
  for (int v = 0; v < image.height; ++v)
    for (int u = 0; u < image.width; ++u) {
      const double dx = u + 0.5 - ball.cx, dy = v + 0.5 - ball.cy;
      if (std::hypot(dx, dy) > 0.9 * ball.radius) continue;
      const double x = tc.cx + dx * s - 0.5, y = tc.cy + dy * s - 0.5;
      const int x0 = static_cast<int>(std::floor(x)), y0 = static_cast<int>(std::floor(y));
      const double fx = x - x0, fy = y - y0;
      const double t =
          (1 - fy) * ((1 - fx) * lum(truth.pixel(x0, y0)) + fx * lum(truth.pixel(x0 + 1, y0))) +
          fy * ((1 - fx) * lum(truth.pixel(x0, y0 + 1)) + fx * lum(truth.pixel(x0 + 1, y0 + 1)));
      if (t > 0) errors.push_back(std::abs(lum(image.pixel(u, v)) / t - 1));
    }
  if (errors.empty()) return std::nan("");
  std::nth_element(errors.begin(), errors.begin() + errors.size() / 2, errors.end());
  return errors[errors.size() / 2];
}

}  // namespace probe::test
