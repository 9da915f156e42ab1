// An analytic probe for conversion tests: a smooth sky (a low-order function of direction, a
// different one per channel) plus a small bright disc (a sun). Written into any layout by
// averaging it over each pixel's solid angle, so the reference is what a perfect converter
// would produce.
#pragma once

#include <array>
#include <cmath>

#include "probe/core/image.h"
#include "probe/layout/cubemap.h"
#include "probe/layout/directions.h"

namespace probe::test {

struct AnalyticProbe {
  Vec3 sun{0.5, 0.4, -0.7};                         // normalised in the constructor
  double sunRadius = 4.0 * 3.14159265358979 / 180;  // 4 degrees
  double sunValue = 200;
  bool withSun = true;

  AnalyticProbe() {
    const double n = std::sqrt(sun.x * sun.x + sun.y * sun.y + sun.z * sun.z);
    sun = {sun.x / n, sun.y / n, sun.z / n};
  }

  std::array<double, 3> smooth(const Vec3& d) const {
    return {1.0 + 0.6 * d.x + 0.3 * d.y + 0.2 * d.z * d.z, 1.0 + 0.5 * d.y - 0.3 * d.x * d.z,
            1.2 - 0.4 * d.z + 0.3 * d.x * d.y};
  }
  double sunAngle(const Vec3& d) const {
    const double c = d.x * sun.x + d.y * sun.y + d.z * sun.z;
    return std::acos(std::clamp(c, -1.0, 1.0));
  }
  std::array<double, 3> operator()(const Vec3& d) const {
    auto v = smooth(d);
    if (withSun && sunAngle(d) < sunRadius)
      for (double& c : v) c += sunValue;
    return v;
  }
  // Exact integrals over the sphere: the smooth part's (d.z^2 averages 1/3, odd terms vanish)
  // plus the sun's cap.
  std::array<double, 3> integral() const {
    const double sphere = 4 * 3.14159265358979;
    const double cap = withSun ? 2 * 3.14159265358979 * (1 - std::cos(sunRadius)) * sunValue : 0;
    return {sphere * (1.0 + 0.2 / 3) + cap, sphere + cap, sphere * 1.2 + cap};
  }
};

// The probe averaged over each pixel (sub x sub samples weighted by solid angle); RGBA with
// alpha 1 on covered pixels.
inline Image renderLayout(const AnalyticProbe& probe, const LayoutGeometry& g, int sub = 4) {
  Image image(g.width, g.height, 4);
  for (int y = 0; y < g.height; ++y)
    for (int x = 0; x < g.width; ++x) {
      double acc[3] = {0, 0, 0}, wsum = 0;
      for (int j = 0; j < sub; ++j)
        for (int i = 0; i < sub; ++i) {
          const double px = x + (i + 0.5) / sub, py = y + (j + 0.5) / sub;
          const auto d = pixelToDirection(g, px, py);
          if (!d) continue;
          const double w = solidAnglePerPixel(g, px, py);
          const auto v = probe(*d);
          for (int k = 0; k < 3; ++k) acc[k] += w * v[k];
          wsum += w;
        }
      if (!pixelToDirection(g, x + 0.5, y + 0.5) || wsum <= 0) continue;
      float* p = image.pixel(x, y);
      for (int k = 0; k < 3; ++k) p[k] = static_cast<float>(acc[k] / wsum);
      p[3] = 1;
    }
  return image;
}

inline Cubemap renderCubemap(const AnalyticProbe& probe, int n, int sub = 4) {
  Cubemap cube(n, 4);
  for (CubeFace f : kCubeFaces)
    for (int y = 0; y < n; ++y)
      for (int x = 0; x < n; ++x) {
        double acc[3] = {0, 0, 0}, wsum = 0;
        for (int j = 0; j < sub; ++j)
          for (int i = 0; i < sub; ++i) {
            const double s = (x + (i + 0.5) / sub) / n, t = (y + (j + 0.5) / sub) / n;
            const double a = 2 * s - 1, b = 2 * t - 1;
            const double w = 1 / std::pow(1 + a * a + b * b, 1.5);
            const auto v = probe(cubeDirection(f, s, t));
            for (int k = 0; k < 3; ++k) acc[k] += w * v[k];
            wsum += w;
          }
        float* p = cube.face(f).pixel(x, y);
        for (int k = 0; k < 3; ++k) p[k] = static_cast<float>(acc[k] / wsum);
        p[3] = 1;
      }
  return cube;
}

}  // namespace probe::test
