#include "probe/layout/detect.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <limits>
#include <numeric>
#include <utility>

#include "../core/bilinear.h"
#include "probe/ball/ball_attribute.h"
#include "probe/core/error.h"
#include "probe/core/stats.h"

namespace probe {
namespace {

constexpr double kPi = 3.14159265358979323846;

// Aspect ratios match within 1 %: real files are exact, resized ones may be off by a pixel.
constexpr double kAspectTolerance = 0.01;
// A pixel is "black" below this fraction of the median luminance of the image's content;
// an empty cell or surround is mostly black (credits burned into the gallery crosses' empty
// cells cover a few percent of one cell).
constexpr double kBlackRelative = 1e-3;
constexpr double kEmptyFraction = 0.8;
// Angular map against mirror ball (see discEvidence): thresholds from analytic environments of
// random lobes rendered into both layouts (tests/unit/layout_detect_test.cpp), set so that none
// of them is called the wrong layout; in between the guess is "ambiguous".
constexpr double kAngularRatioBelow = 0.25;
constexpr double kAngularSlopeAbove = 0.8;
constexpr double kMirrorRatioAbove = 0.85;
constexpr double kMirrorSlopeBelow = 0.35;

bool near(double ratio, double target) {
  return std::abs(ratio - target) <= kAspectTolerance * target;
}

// Cells of a 3x4 / 4x3 grid that hold faces.
constexpr std::array<std::pair<int, int>, 6> kVCrossFaces = {
    {{1, 0}, {0, 1}, {1, 1}, {2, 1}, {1, 2}, {1, 3}}};
constexpr std::array<std::pair<int, int>, 6> kHCrossFaces = {
    {{1, 0}, {0, 1}, {1, 1}, {2, 1}, {3, 1}, {1, 2}}};

bool isFaceCell(Layout layout, int cx, int cy) {
  const auto& faces = layout == Layout::VCross ? kVCrossFaces : kHCrossFaces;
  return std::find(faces.begin(), faces.end(), std::make_pair(cx, cy)) != faces.end();
}

double medianPositive(const std::vector<float>& lum, const std::vector<std::uint8_t>& mask) {
  std::vector<float> values;
  for (std::size_t i = 0; i < lum.size(); ++i)
    if (mask[i] && std::isfinite(lum[i]) && lum[i] > 0) values.push_back(lum[i]);
  if (values.empty()) return 0.0;
  auto mid = values.begin() + static_cast<std::ptrdiff_t>(values.size() / 2);
  std::nth_element(values.begin(), mid, values.end());
  return *mid;
}

// Fraction of pixels in [x0,x1) x [y0,y1) for which `outside` holds that are black.
template <typename Select>
double blackFraction(const std::vector<float>& lum, int width, int height, double threshold,
                     Select&& select) {
  std::uint64_t total = 0, black = 0;
  for (int y = 0; y < height; ++y) {
    for (int x = 0; x < width; ++x) {
      if (!select(x, y)) continue;
      const float v = lum[static_cast<std::size_t>(y) * width + x];
      ++total;
      black += !(std::isfinite(v) && v > threshold);
    }
  }
  return total ? static_cast<double>(black) / static_cast<double>(total) : 1.0;
}

LayoutGuess decided(Layout layout, std::string reason) {
  return {layout, {layout}, std::move(reason)};
}

std::string aspectText(int width, int height) {
  const int g = std::gcd(width, height);
  const int a = width / std::max(g, 1), b = height / std::max(g, 1);
  if (a <= 64 && b <= 64) return std::to_string(a) + ":" + std::to_string(b);
  char buffer[32];
  std::snprintf(buffer, sizeof buffer, "%.3f:1", static_cast<double>(width) / height);
  return buffer;
}

LayoutGuess checkCross(const Image& image, const std::vector<float>& lum, Layout layout) {
  const int cols = layout == Layout::VCross ? 3 : 4;
  const int rows = layout == Layout::VCross ? 4 : 3;
  const int face = image.width / cols;
  const std::vector<std::uint8_t> mask = coverageMask(layout, image.width, image.height);
  const double median = medianPositive(lum, mask);
  const std::string shape = aspectText(image.width, image.height) + " aspect";
  if (median <= 0) return decided(layout, shape + "; the image is black, content cannot confirm");
  const double threshold = kBlackRelative * median;
  for (int cy = 0; cy < rows; ++cy) {
    for (int cx = 0; cx < cols; ++cx) {
      if (isFaceCell(layout, cx, cy)) continue;
      const double fraction =
          blackFraction(lum, image.width, image.height, threshold,
                        [&](int x, int y) { return x / face == cx && y / face == cy; });
      if (fraction < kEmptyFraction) {
        return {std::nullopt,
                {},
                shape + " as a " + std::string(layoutName(layout)) +
                    ", but the cross's empty cells hold image content"};
      }
    }
  }
  return decided(layout, shape + ", the six cells outside the cross are black");
}

LayoutGuess checkSquare(const Image& image, const std::vector<float>& lum) {
  const std::vector<std::uint8_t> disc = coverageMask(Layout::Angular, image.width, image.height);
  const double median = medianPositive(lum, disc);
  const LayoutGuess both = guessLayoutFromShape(image.width, image.height);
  if (median <= 0) return {std::nullopt, both.candidates, "square, and the image is black"};
  const double cx = 0.5 * image.width, cy = 0.5 * image.height;
  const double radius = 0.5 * std::min(image.width, image.height);
  const double outsideFraction = blackFraction(
      lum, image.width, image.height, kBlackRelative * median,
      [&](int x, int y) { return std::hypot(x + 0.5 - cx, y + 0.5 - cy) > radius + 1.0; });
  if (outsideFraction < kEmptyFraction) {
    return decided(Layout::MirrorBall,
                   "square with content outside the inscribed disc: a photographed ball, "
                   "not an angular map");
  }
  const DiscEvidence evidence = discEvidence(image);
  char buffer[200];
  if (!std::isfinite(evidence.rimRatio) || !std::isfinite(evidence.rimSlope)) {
    return {std::nullopt, both.candidates,
            "disc on black; too little detail to tell an angular map from a mirror ball"};
  }
  const double ratio = evidence.rimRatio, slope = evidence.rimSlope;
  if (ratio < kAngularRatioBelow && slope > kAngularSlopeAbove) {
    std::snprintf(buffer, sizeof buffer,
                  "disc on black; rim rings vary %.2fx as much as mid rings, falling with slope "
                  "%.2f towards the rim: angular map",
                  ratio, slope);
    return decided(Layout::Angular, buffer);
  }
  if (ratio > kMirrorRatioAbove && slope < kMirrorSlopeBelow) {
    std::snprintf(buffer, sizeof buffer,
                  "disc on black; rim rings vary %.2fx as much as mid rings, falling with slope "
                  "%.2f towards the rim: mirror ball",
                  ratio, slope);
    return decided(Layout::MirrorBall, buffer);
  }
  std::snprintf(buffer, sizeof buffer,
                "disc on black; rim variation %.2f (slope %.2f) does not decide between an "
                "angular map and a mirror ball",
                ratio, slope);
  return {std::nullopt, both.candidates, buffer};
}

float bilinear(const std::vector<float>& values, int width, int height, double x, double y) {
  float out[3];
  detail::bilinear<detail::Edge::Clamp>(values.data(), width, height, 1, x, y, out);
  return out[0];
}

}  // namespace

LayoutGuess guessLayoutFromShape(int width, int height) {
  if (width <= 0 || height <= 0) return {std::nullopt, {}, "empty image"};
  const double ratio = static_cast<double>(width) / height;
  const std::string shape = aspectText(width, height) + " aspect";
  if (near(ratio, 2.0)) return decided(Layout::LatLong, shape);
  if (near(ratio, 3.0 / 4.0)) return decided(Layout::VCross, shape);
  if (near(ratio, 4.0 / 3.0)) return decided(Layout::HCross, shape);
  if (near(ratio, 1.0 / 6.0)) return decided(Layout::Cube, shape);
  if (near(ratio, 6.0)) return decided(Layout::HStrip, shape);
  if (near(ratio, 1.0))
    return {
        std::nullopt, {Layout::Angular, Layout::MirrorBall}, "square: angular map or mirror ball"};
  return {std::nullopt, {}, shape + " matches no probe layout"};
}

LayoutGuess detectLayout(const Image& image) {
  // An OpenEXR environment map says what it is (OpenImageIO reports it as "textureformat").
  if (auto format = image.attributes.string("textureformat")) {
    if (*format == "LatLong Environment")
      return decided(Layout::LatLong, "OpenEXR envmap attribute: latlong");
    if (*format == "CubeFace Environment")
      return decided(Layout::Cube, "OpenEXR envmap attribute: cube");
  }
  // A file probe wrote says which layout it holds; trusted only when the shape fits it.
  if (auto written = image.attributes.string("probe:layout")) {
    if (auto layout = parseLayout(*written)) {
      const LayoutGuess shape = guessLayoutFromShape(image.width, image.height);
      const bool fits = shape.layout == *layout ||
                        std::find(shape.candidates.begin(), shape.candidates.end(), *layout) !=
                            shape.candidates.end();
      if (fits) return decided(*layout, "probe:layout attribute, written by probe convert");
    }
  }
  // A ball's circle that probe assemble --ball wrote: a mirror ball, when the circle lies in it.
  if (auto written = image.attributes.string(kBallAttribute)) {
    if (auto c = parseBallAttribute(*written);
        c && c->cx >= 0 && c->cx <= image.width && c->cy >= 0 && c->cy <= image.height)
      return decided(Layout::MirrorBall, "probe:ball attribute, written by probe assemble --ball");
  }
  LayoutGuess guess = guessLayoutFromShape(image.width, image.height);
  if (guess.unknown() || image.empty()) return guess;
  // Only crosses and squares need their content looked at.
  if (guess.layout == Layout::VCross || guess.layout == Layout::HCross)
    return checkCross(image, luminanceImage(image), *guess.layout);
  if (guess.ambiguous()) return checkSquare(image, luminanceImage(image));
  return guess;
}

std::string describe(const LayoutGuess& guess) {
  if (guess.layout) return std::string(layoutName(*guess.layout));
  if (guess.candidates.empty()) return "unknown";
  std::string out = "ambiguous (";
  for (std::size_t i = 0; i < guess.candidates.size(); ++i) {
    if (i) out += i + 1 == guess.candidates.size() ? " or " : ", ";
    out += layoutName(guess.candidates[i]);
  }
  return out + ")";
}

std::vector<std::uint8_t> coverageMask(Layout layout, int width, int height) {
  std::vector<std::uint8_t> mask(static_cast<std::size_t>(width) * height, 1);
  switch (layout) {
    case Layout::VCross:
    case Layout::HCross: {
      const int face = std::max(1, width / (layout == Layout::VCross ? 3 : 4));
      for (int y = 0; y < height; ++y)
        for (int x = 0; x < width; ++x)
          mask[static_cast<std::size_t>(y) * width + x] = isFaceCell(layout, x / face, y / face);
      break;
    }
    case Layout::Angular:
    case Layout::MirrorBall: {
      const double cx = 0.5 * width, cy = 0.5 * height, r = 0.5 * std::min(width, height);
      for (int y = 0; y < height; ++y)
        for (int x = 0; x < width; ++x)
          mask[static_cast<std::size_t>(y) * width + x] =
              std::hypot(x + 0.5 - cx, y + 0.5 - cy) <= r;
      break;
    }
    case Layout::LatLong:
    case Layout::Cube:
    case Layout::HStrip:
      break;
  }
  return mask;
}

DiscEvidence discEvidence(const Image& image) {
  constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
  std::vector<float> lum = luminanceImage(image);
  const std::vector<std::uint8_t> disc = coverageMask(Layout::Angular, image.width, image.height);
  const double median = medianPositive(lum, disc);
  if (median <= 0) return {kNaN, kNaN};
  const float floor = static_cast<float>(1e-3 * median);
  for (float& v : lum) v = std::log(std::max(std::isfinite(v) ? v : 0.0f, floor));

  const double cx = 0.5 * image.width, cy = 0.5 * image.height;
  const double radius = 0.5 * std::min(image.width, image.height);
  // Standard deviation of log luminance round the ring at rho * radius.
  auto ringDeviation = [&](double rho) {
    const int samples = std::max(90, static_cast<int>(2 * kPi * rho * radius));
    double sum = 0, sum2 = 0;
    for (int i = 0; i < samples; ++i) {
      const double phi = 2 * kPi * (i + 0.5) / samples;
      const double v = bilinear(lum, image.width, image.height, cx + rho * radius * std::cos(phi),
                                cy + rho * radius * std::sin(phi));
      sum += v;
      sum2 += v * v;
    }
    const double mean = sum / samples;
    return std::sqrt(std::max(0.0, sum2 / samples - mean * mean));
  };
  DiscEvidence evidence;
  const double rim = (ringDeviation(0.94) + ringDeviation(0.955) + ringDeviation(0.97)) / 3;
  const double mid = (ringDeviation(0.45) + ringDeviation(0.5) + ringDeviation(0.55)) / 3;
  // Rings closer to the rim than 1.5 pixels mix in the black surround.
  const double nearGap = std::max(0.015, 1.5 / radius);
  const double nearRim = ringDeviation(1 - nearGap), farRim = ringDeviation(1 - 4 * nearGap);
  if (mid < 1e-3 || nearRim < 1e-6) return {kNaN, kNaN};
  evidence.rimRatio = rim / mid;
  evidence.rimSlope = std::log(farRim / nearRim) / std::log(4.0);
  return evidence;
}

}  // namespace probe
