#include "probe/display/metering.h"

#include <algorithm>
#include <cmath>
#include <glm/glm.hpp>

#include "probe/display/eye_adaptation.h"
#include "probe/display/tonemap.h"
#include "probe/layout/cubemap.h"

namespace probe::display {
namespace {

constexpr int kMeteredSize = 64;  // texels a side, at most

// Every face's texel solid angles (cubeTexelSolidAngle), row by row: the same on all six faces.
std::vector<double> faceSolidAngles(int n) {
  std::vector<double> solidAngle;
  solidAngle.reserve(static_cast<std::size_t>(n) * n);
  for (int y = 0; y < n; ++y)
    for (int x = 0; x < n; ++x) solidAngle.push_back(cubeTexelSolidAngle(n, x, y));
  return solidAngle;
}

// A texel's luminance (a one-channel face's value).
float texelLuminance(const Image& face, int x, int y) {
  const float* p = face.pixel(x, y);
  return face.channels >= 3 ? luminance(glm::vec3(p[0], p[1], p[2])) : p[0];
}

float meterLevel(const Cubemap& level) {
  constexpr double kEpsilon = 1e-6;  // relative to the mean, below which a texel counts as black
  const int n = level.size;
  const std::vector<double> solidAngle = faceSolidAngles(n);
  double sum = 0, weights = 0, mean = 0, meanWeights = 0;
  for (int pass = 0; pass < 2; ++pass)
    for (const Image& face : level.faces)
      for (int y = 0; y < n; ++y)
        for (int x = 0; x < n; ++x) {
          const double w = solidAngle[static_cast<std::size_t>(y) * n + x];
          const double l = texelLuminance(face, x, y);
          const double v = std::isfinite(l) && l > 0 ? l : 0;
          if (pass == 0) {
            mean += w * v;
            meanWeights += w;
          } else {
            sum += w * std::log(kEpsilon * mean / meanWeights + v);
            weights += w;
          }
        }
  if (weights <= 0 || mean <= 0) return 0;
  return autoExposureStops(static_cast<float>(sum / weights), EyeAdaptationParams{});
}

}  // namespace

float meterEnvironment(const Cubemap& cube, int threads) {
  if (cube.size <= kMeteredSize) return meterLevel(cube);
  // cubemapMipChain's levels, one at a time, without holding the whole chain (or a copy of `cube`).
  Cubemap level = cubemapNextMip(cube, threads);
  while (level.size > kMeteredSize) level = cubemapNextMip(level, threads);
  return meterLevel(level);
}

float meterEnvironment(const std::vector<Cubemap>& mips) {
  if (mips.empty()) return 0;
  const Cubemap* level = &mips.front();
  for (const Cubemap& c : mips)
    if (c.size >= 1 && level->size > kMeteredSize) level = &c;
  return meterLevel(*level);
}

float LuminanceHistogram::position(float stops) const {
  if (fraction.empty() || hiStops <= loStops) return 0;
  return (stops - loStops) / (hiStops - loStops) * static_cast<float>(fraction.size());
}

LuminanceHistogram luminanceHistogram(const Cubemap& cube, int bins) {
  LuminanceHistogram h;
  bins = std::max(bins, 1);
  h.fraction.assign(static_cast<std::size_t>(bins), 0.0f);
  const int n = cube.size;
  if (n <= 0 || cube.faces.empty()) return h;
  const std::vector<double> solidAngle = faceSolidAngles(n);
  float lo = INFINITY, hi = -INFINITY;
  for (const Image& face : cube.faces)
    for (int y = 0; y < n; ++y)
      for (int x = 0; x < n; ++x) {
        const float l = texelLuminance(face, x, y);
        if (std::isfinite(l) && l > 0) lo = std::min(lo, l), hi = std::max(hi, l);
      }
  if (!(hi > 0)) {
    h.unlit = 1;
    return h;
  }
  h.hiStops = std::ceil(std::log2(hi));
  h.loStops = std::max(std::floor(std::log2(lo)), h.hiStops - 32.0f);
  if (h.hiStops <= h.loStops) h.hiStops = h.loStops + 1;
  std::vector<double> sums(static_cast<std::size_t>(bins), 0.0);
  double unlit = 0, total = 0;
  for (const Image& face : cube.faces)
    for (int y = 0; y < n; ++y)
      for (int x = 0; x < n; ++x) {
        const double w = solidAngle[static_cast<std::size_t>(y) * n + x];
        total += w;
        const float l = texelLuminance(face, x, y);
        if (!(std::isfinite(l) && l > 0)) {
          unlit += w;
          continue;
        }
        const int b =
            std::clamp(static_cast<int>(std::floor(h.position(std::log2(l)))), 0, bins - 1);
        sums[static_cast<std::size_t>(b)] += w;
      }
  for (int b = 0; b < bins; ++b)
    h.fraction[static_cast<std::size_t>(b)] =
        static_cast<float>(sums[static_cast<std::size_t>(b)] / total);
  h.unlit = static_cast<float>(unlit / total);
  return h;
}

}  // namespace probe::display
