#include "probe/display/eye_adaptation.h"

#include <algorithm>
#include <cmath>
#include <glm/vec3.hpp>
#include <numbers>

#include "probe/display/tonemap.h"

namespace probe::display {

float logAverageLuminance(const Image& image, float epsilon) {
  if (image.channels < 3) return epsilon;
  double sumLog = 0;
  std::size_t count = 0;
  for (int y = 0; y < image.height; ++y)
    for (int x = 0; x < image.width; ++x) {
      const float* p = image.pixel(x, y);
      if (!std::isfinite(p[0]) || !std::isfinite(p[1]) || !std::isfinite(p[2])) continue;
      const float l = luminance(glm::vec3(p[0], p[1], p[2]));
      if (!std::isfinite(l)) continue;  // finite channels can still overflow the sum
      sumLog += std::log(static_cast<double>(epsilon) + std::max(l, 0.0f));
      ++count;
    }
  if (count == 0) return epsilon;
  return static_cast<float>(std::exp(sumLog / static_cast<double>(count)));
}

float autoExposureStops(float logAverage, const EyeAdaptationParams& p) {
  const float stops =
      std::log2(p.key) - logAverage / std::numbers::ln2_v<float> + p.compensationStops;
  return std::clamp(stops, p.minStops, p.maxStops);
}

float adaptStops(float current, float target, float dtSeconds, float tauSeconds) {
  if (tauSeconds <= 0.0f) return target;
  return current + (target - current) * (1.0f - std::exp(-dtSeconds / tauSeconds));
}

}  // namespace probe::display
