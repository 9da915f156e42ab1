#include "probe/display/depth_of_field.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>

namespace probe::display {

float focalLengthMm(float fovYDegrees) {
  const double half =
      0.5 * std::clamp(static_cast<double>(fovYDegrees), 1.0, 179.0) * std::numbers::pi / 180;
  return static_cast<float>(0.5 * kSensorHeightMm / std::tan(half));
}

std::vector<glm::vec3> dofTaps() {
  std::vector<glm::vec3> taps;
  const double golden = std::numbers::pi * (3 - std::sqrt(5.0));
  for (int i = 0; i < kDofTaps; ++i) {
    const double r = std::sqrt((i + 0.5) / kDofTaps), a = i * golden;
    taps.emplace_back(static_cast<float>(r * std::cos(a)), static_cast<float>(r * std::sin(a)),
                      static_cast<float>(r));
  }
  return taps;
}

float viewDistance(float depth, float nearPlane, float farPlane) {
  if (!(depth < 1.0f)) return std::numeric_limits<float>::infinity();
  const float z = 2 * depth - 1;
  return 2 * nearPlane * farPlane / (farPlane + nearPlane - z * (farPlane - nearPlane));
}

float focusDistance(const DofParams& p, float cameraDistance, float fovYDegrees) {
  const float f = focalLengthMm(fovYDegrees) / kDofUnitMm;
  return std::max(p.focus > 0 ? p.focus : cameraDistance, 2 * f);
}

float circleOfConfusion(const DofParams& p, float focus, float distance, float fovYDegrees,
                        int imageHeight) {
  if (!(p.fNumber > 0)) return 0;
  const double f = focalLengthMm(fovYDegrees) / kDofUnitMm;  // scene units
  const double aperture = f / p.fNumber, s = std::max(static_cast<double>(focus), 2 * f);
  // c = A f (z - S) / (z (S - f)) = A f (1 - S / z) / (S - f); at infinity A f / (S - f).
  const double ratio =
      std::isinf(distance) ? 0.0 : s / std::max(static_cast<double>(distance), 1e-6);
  const double c = aperture * f * (1 - ratio) / (s - f);
  return static_cast<float>(c / (kSensorHeightMm / kDofUnitMm) * imageHeight);
}

}  // namespace probe::display
