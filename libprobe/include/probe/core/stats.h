// Statistics of an image that `probe info` reports and tests check: invalid-pixel counts,
// robust luminance statistics and dynamic range, and code-value ranges of LDR files.
#pragma once

#include <cstdint>
#include <vector>

#include "probe/core/image.h"

namespace probe {

// Rec. 709 / sRGB primaries, the usual assumption for scene-linear RGB probes.
inline float luminance(float r, float g, float b) noexcept {
  return 0.2126f * r + 0.7152f * g + 0.0722f * b;
}

// Pixels (not samples) with at least one channel that is NaN, +-Inf, or finite and below zero.
// A pixel can count in more than one column.
struct InvalidPixelCounts {
  std::uint64_t nan = 0;
  std::uint64_t inf = 0;
  std::uint64_t negative = 0;
};
InvalidPixelCounts countInvalidPixels(const Image& image);

// Luminance statistics over the pixels whose colour channels are all finite (and, when a mask
// is given, whose mask byte is non-zero). Percentiles and the dynamic range are taken over the
// pixels with positive luminance, so black borders and clipped-to-zero pixels do not make the
// range infinite. Luminance is Rec. 709 over R,G,B (found by name, else the first three
// channels), or the single channel of a grey image.
struct LuminanceStats {
  std::uint64_t pixels = 0;          // finite pixels considered
  std::uint64_t positivePixels = 0;  // of which luminance > 0
  double min = 0, max = 0, mean = 0, median = 0;
  double low = 0, high = 0;      // 0.1th and 99.9th percentiles of positive luminance
  double dynamicRangeStops = 0;  // log2(high / low); 0 when fewer than 2 positive pixels
};
LuminanceStats luminanceStats(const Image& image, const std::vector<std::uint8_t>* mask = nullptr);

// The luminance of every pixel (NaN where a colour channel is not finite).
std::vector<float> luminanceImage(const Image& image);

// Per channel code ranges of an LDR image and how much of it sits at the ends of the range.
// An alpha channel (image.alphaChannel) is coverage, not colour: the colour figures are over the
// pixels with alpha above 0 and the colour channels only; alpha's own range is over all pixels.
struct CodeStats {
  std::vector<int> min, max;     // per channel
  double fractionAtZero = 0;     // covered pixels with any colour channel at code 0
  double fractionAtMax = 0;      // covered pixels with any colour channel at the largest code
  int distinctCodes = 0;         // distinct code values over the colour channels
  double fractionUncovered = 0;  // pixels with alpha 0 (0 without alpha)
};
CodeStats codeStats(const CodeImage& image);

}  // namespace probe
