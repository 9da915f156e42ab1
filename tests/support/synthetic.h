// Analytic test environments and images, evaluated per texel, so tests know the truth exactly.
#pragma once

#include <array>
#include <cmath>
#include <cstdint>
#include <random>
#include <vector>

#include "probe/core/image.h"

namespace probe::test {

constexpr double kPi = 3.14159265358979323846;

using Vec3 = std::array<double, 3>;

inline double dot(const Vec3& a, const Vec3& b) { return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]; }

// A smooth, detailed environment: log radiance is a sum of random Gaussian lobes on the sphere
// (sizes 4..25 degrees) over a sky-to-ground gradient, so content has structure at every
// direction and scale, like a real probe.
class LobeEnvironment {
 public:
  explicit LobeEnvironment(std::uint32_t seed, int lobes = 60) {
    std::mt19937 rng(seed);
    std::normal_distribution<double> gauss;
    std::uniform_real_distribution<double> size(4.0, 25.0), amp(-1.5, 2.5);
    for (int i = 0; i < lobes; ++i) {
      Vec3 c{gauss(rng), gauss(rng), gauss(rng)};
      const double n = std::sqrt(dot(c, c));
      for (double& v : c) v /= n;
      const double s = size(rng) * kPi / 180.0;
      lobes_.push_back({c, 1.0 / (s * s), amp(rng)});
    }
  }

  // Radiance towards unit direction d (+Y up).
  std::array<float, 3> operator()(const Vec3& d) const {
    double logL = 0.8 * d[1];
    for (const Lobe& l : lobes_)
      logL += l.amplitude * std::exp(-2.0 * (1.0 - dot(d, l.centre)) * l.invSigma2);
    const double base = std::exp(logL);
    return {static_cast<float>(base * (1.0 + 0.1 * d[0])), static_cast<float>(base),
            static_cast<float>(base * (1.0 - 0.1 * d[0]))};
  }

 private:
  struct Lobe {
    Vec3 centre;
    double invSigma2;
    double amplitude;
  };
  std::vector<Lobe> lobes_;
};

// Renders a direction function into a square disc layout: angular map (theta = pi r) or an
// orthographic mirror ball (theta = 2 asin r); outside the disc stays black.
template <typename Env>
Image renderDisc(const Env& env, int size, bool mirrorBall) {
  Image image(size, size, 3);
  for (int y = 0; y < size; ++y) {
    for (int x = 0; x < size; ++x) {
      const double u = (x + 0.5) / size * 2 - 1, v = 1 - (y + 0.5) / size * 2;
      const double r = std::hypot(u, v);
      if (r > 1) continue;
      const double theta = mirrorBall ? 2 * std::asin(r) : kPi * r;
      const double phi = std::atan2(v, u);
      const Vec3 d{std::sin(theta) * std::cos(phi), std::sin(theta) * std::sin(phi),
                   -std::cos(theta)};
      const auto c = env(d);
      for (int k = 0; k < 3; ++k) image.at(x, y, k) = c[k];
    }
  }
  return image;
}

// Renders a direction function into a lat-long image (+Y up, centre column looking at -Z).
template <typename Env>
Image renderLatLong(const Env& env, int width) {
  const int height = width / 2;
  Image image(width, height, 3);
  for (int y = 0; y < height; ++y) {
    const double theta = kPi * (y + 0.5) / height;  // from +Y
    for (int x = 0; x < width; ++x) {
      const double phi = 2 * kPi * (x + 0.5) / width - kPi;
      const Vec3 d{std::sin(theta) * std::sin(phi), std::cos(theta),
                   -std::sin(theta) * std::cos(phi)};
      const auto c = env(d);
      for (int k = 0; k < 3; ++k) image.at(x, y, k) = c[k];
    }
  }
  return image;
}

// Deterministic pseudo-random float image in [lo, hi).
inline Image randomImage(int width, int height, int channels, std::uint32_t seed, float lo = 0.0f,
                         float hi = 1.0f) {
  Image image(width, height, channels);
  std::mt19937 rng(seed);
  std::uniform_real_distribution<float> dist(lo, hi);
  for (float& v : image.pixels) v = dist(rng);
  return image;
}

}  // namespace probe::test
