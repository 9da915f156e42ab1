#include "probe/core/exposure.h"

#include <cmath>
#include <cstdio>
#include <initializer_list>

namespace probe {
namespace {
// A metadata value is only an exposure value if it is finite and positive: cameras and
// converters write 0 for "not recorded".
std::optional<double> positive(const Attributes& attributes,
                               std::initializer_list<const char*> names) {
  for (const char* name : names) {
    if (auto v = attributes.number(name); v && std::isfinite(*v) && *v > 0) return v;
  }
  return std::nullopt;
}
}  // namespace

ExposureInfo exposureFromAttributes(const Attributes& attributes) {
  ExposureInfo info;
  info.exposureTime = positive(attributes, {"ExposureTime", "Exif:ExposureTime"});
  info.fNumber = positive(attributes, {"FNumber", "Exif:FNumber"});
  info.iso = positive(attributes, {"Exif:PhotographicSensitivity", "Exif:ISOSpeedRatings",
                                   "ISOSpeedRatings", "ISO"});
  return info;
}

std::string formatSeconds(double seconds) {
  char buffer[64];
  if (seconds > 0 && seconds < 1) {
    const double reciprocal = 1.0 / seconds;
    const double whole = std::round(reciprocal);
    if (std::abs(reciprocal - whole) < 0.01 * reciprocal) {
      std::snprintf(buffer, sizeof buffer, "1/%.0f", whole);
      return buffer;
    }
  }
  std::snprintf(buffer, sizeof buffer, "%g", seconds);
  return buffer;
}

std::string describe(const ExposureInfo& exposure) {
  if (exposure.empty()) return "unknown";
  std::string out;
  auto add = [&](const std::string& part) {
    if (!out.empty()) out += ", ";
    out += part;
  };
  char buffer[64];
  if (exposure.exposureTime) add(formatSeconds(*exposure.exposureTime) + " s");
  if (exposure.fNumber) {
    std::snprintf(buffer, sizeof buffer, "f/%g", *exposure.fNumber);
    add(buffer);
  }
  if (exposure.iso) {
    std::snprintf(buffer, sizeof buffer, "ISO %g", *exposure.iso);
    add(buffer);
  }
  return out;
}

}  // namespace probe
