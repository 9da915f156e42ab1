#include "probe/ball/ball_camera.h"

#include <cmath>
#include <cstdio>

namespace probe {
namespace {

std::optional<double> positive(const Attributes& attributes, const char* name) {
  const std::optional<double> v = attributes.number(name);
  if (v && std::isfinite(*v) && *v > 0) return v;
  return std::nullopt;
}

std::string millimetres(double mm) {
  char text[32];
  std::snprintf(text, sizeof text, "%.3g mm", mm);
  return text;
}

}  // namespace

double ballDistanceFromFocal(double focalPixels, double ballRadiusPixels) {
  const double q = focalPixels / ballRadiusPixels;
  return 0.5 * std::sqrt(1 + q * q);
}

std::optional<BallDistance> ballDistanceFromExif(const Attributes& attributes, int width,
                                                 int height, const Circle& circle) {
  if (!(circle.radius > 0) || width <= 0 || height <= 0) return std::nullopt;
  const std::optional<double> focal = positive(attributes, "Exif:FocalLength");
  const std::optional<double> resolution = positive(attributes, "Exif:FocalPlaneXResolution");
  if (focal && resolution) {
    // TIFF/EXIF resolution units: 2 inch, 3 centimetre, 4 millimetre (1, none, is not a length).
    const std::optional<double> unit = attributes.number("Exif:FocalPlaneResolutionUnit");
    const int u = unit ? static_cast<int>(*unit) : 2;
    const double mmPerUnit = u == 3 ? 10.0 : u == 4 ? 1.0 : u == 5 ? 0.001 : 25.4;
    if (u != 1) {
      const double focalPixels = *focal * *resolution / mmPerUnit;
      return BallDistance{
          ballDistanceFromFocal(focalPixels, circle.radius),
          "from EXIF focal length " + millimetres(*focal) + " and the sensor's resolution"};
    }
  }
  if (const std::optional<double> f35 = positive(attributes, "Exif:FocalLengthIn35mmFilm")) {
    const double w = positive(attributes, "Exif:PixelXDimension").value_or(width);
    const double h = positive(attributes, "Exif:PixelYDimension").value_or(height);
    const double focalPixels = *f35 * std::hypot(w, h) / std::hypot(36.0, 24.0);
    return BallDistance{ballDistanceFromFocal(focalPixels, circle.radius),
                        "from EXIF focal length " + millimetres(*f35) + ", 35 mm equivalent"};
  }
  return std::nullopt;
}

}  // namespace probe
