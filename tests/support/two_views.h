// Two photos of a chrome ball from different directions (issue 12, "two views"), made with the
// simulator so the environment is known: shared by tests/unit/views_test.cpp and
// tests/bench/views_bench.cpp.
#pragma once

#include <algorithm>
#include <cmath>
#include <glm/geometric.hpp>
#include <numbers>
#include <vector>

#include "probe/layout/convert.h"
#include "probe/layout/directions.h"
#include "probe/simulate/simulate.h"

namespace probe::test {

struct BallView {
  Image image;
  LayoutGeometry geometry;
};

// The environment (a lat-long) turned by `yaw` degrees (as `probe convert --rotate yaw,0,0` turns
// it; and by pitch and roll, as --rotate yaw,pitch,roll does: a camera held higher or tilted),
// photographed as a chrome ball of radius 200 px from `distance` diameters, reflectance 0.6, the
// photographer in its centre (unless `photographer` is false); the geometry holds the true circle
// and camera.
inline BallView photographBall(const Image& environment, double yaw, double distance,
                               int supersample = 2, bool photographer = true, double pitch = 0,
                               double roll = 0) {
  ConvertOptions turn;
  turn.rotation = Rotation::fromYawPitchRoll(yaw, pitch, roll);
  const LayoutGeometry latLong =
      LayoutGeometry::of(Layout::LatLong, environment.width, environment.height);
  const Image turned = convertLayout(Environment(environment, latLong), latLong, turn);
  ChromeBallOptions o;
  o.width = o.height = 440;
  o.distance = distance;
  o.focalPixels = 200 * std::sqrt(4 * distance * distance - 1);
  o.supersample = supersample;
  o.photographer = photographer;
  ChromeBallFrame frame = renderChromeBall(turned, o);
  BallView v;
  v.image = std::move(frame.radiance);
  v.geometry = LayoutGeometry::of(Layout::MirrorBall, v.image.width, v.image.height);
  v.geometry.disc = frame.circle;
  v.geometry.ballDistance = distance;
  v.geometry.ballReflectance = o.reflectance;
  return v;
}

// One view unwrapped alone into a lat-long of `width`, its turn undone.
inline Image unwrapView(const BallView& v, double yaw, int width, double pitch = 0,
                        double roll = 0) {
  ConvertOptions o;
  o.rotation = Rotation::fromYawPitchRoll(yaw, pitch, roll).transposed();
  return convertLayout(Environment(v.image, v.geometry),
                       LayoutGeometry::of(Layout::LatLong, width, width / 2), o);
}

// Solid-angle weighted relative RMS (RGB) of a lat-long against the truth over the texels whose
// direction `inside` accepts.
template <typename Inside>
double relativeRms(const Image& a, const Image& truth, Inside inside) {
  const LayoutGeometry g = LayoutGeometry::of(Layout::LatLong, truth.width, truth.height);
  double num = 0, den = 0;
  for (int y = 0; y < truth.height; ++y)
    for (int x = 0; x < truth.width; ++x) {
      if (!inside(*pixelToDirection(g, x + 0.5, y + 0.5))) continue;
      const double w = solidAnglePerPixel(g, x + 0.5, y + 0.5);
      for (int c = 0; c < 3; ++c) {
        const double d = a.pixel(x, y)[c] - truth.pixel(x, y)[c];
        num += w * d * d;
        den += w * truth.pixel(x, y)[c] * truth.pixel(x, y)[c];
      }
    }
  return std::sqrt(num / den);
}

// Solid-angle weighted relative RMS over the texels `mask` marks (one char per texel, row-major).
inline double relativeRms(const Image& a, const Image& truth, const std::vector<char>& mask) {
  const LayoutGeometry g = LayoutGeometry::of(Layout::LatLong, truth.width, truth.height);
  return relativeRms(a, truth, [&](const Vec3& d) {
    const auto p = directionToPixel(g, d);
    const int x = std::clamp(static_cast<int>(p[0]), 0, truth.width - 1);
    const int y = std::clamp(static_cast<int>(p[1]), 0, truth.height - 1);
    return mask[static_cast<std::size_t>(y) * truth.width + x] != 0;
  });
}

// Where the photographer shows in a view unwrapped to a lat-long of `width`: the texels where the
// view photographed with the photographer differs from the same view without one by over 1 %
// are marked in `mask` (sized on first use, so that calls for several views add up).
inline void markPhotographer(const BallView& with, const BallView& without, double yaw, int width,
                             std::vector<char>& mask) {
  const Image a = unwrapView(with, yaw, width), b = unwrapView(without, yaw, width);
  mask.resize(static_cast<std::size_t>(width) * (width / 2), 0);
  for (std::size_t p = 0; p < mask.size(); ++p)
    for (int c = 0; c < 3; ++c) {
      const float u = a.pixels[p * a.channels + c], v = b.pixels[p * b.channels + c];
      if (std::abs(u - v) > 0.01f * std::max(std::abs(v), 1e-6f)) mask[p] = 1;
    }
}

inline double angleBetweenDegrees(const Vec3& a, const Vec3& b) {
  return std::acos(std::clamp(glm::dot(glm::normalize(a), glm::normalize(b)), -1.0, 1.0)) * 180 /
         std::numbers::pi;
}

}  // namespace probe::test
