#include "probe/core/stats.h"

#include <algorithm>
#include <cmath>
#include <limits>

namespace probe {
namespace {

struct RgbIndices {
  int r = 0, g = 0, b = 0;
  bool grey = true;
};

// R, G, B by name when the names say so, else the first three channels; grey below three.
RgbIndices rgbIndices(const Image& image) {
  RgbIndices idx;
  if (image.channels < 3) return idx;
  idx.grey = false;
  idx.r = 0;
  idx.g = 1;
  idx.b = 2;
  auto find = [&](const char* name) {
    for (int c = 0; c < static_cast<int>(image.channelNames.size()); ++c)
      if (image.channelNames[c] == name) return c;
    return -1;
  };
  const int r = find("R"), g = find("G"), b = find("B");
  if (r >= 0 && g >= 0 && b >= 0) {
    idx.r = r;
    idx.g = g;
    idx.b = b;
  }
  return idx;
}

// The value at fraction q (0..1) of the sorted order, by selection (the vector is reordered).
double quantile(std::vector<float>& values, double q) {
  if (values.empty()) return 0.0;
  const auto k =
      static_cast<std::size_t>(std::clamp(q * static_cast<double>(values.size() - 1) + 0.5, 0.0,
                                          static_cast<double>(values.size() - 1)));
  std::nth_element(values.begin(), values.begin() + static_cast<std::ptrdiff_t>(k), values.end());
  return values[k];
}

}  // namespace

InvalidPixelCounts countInvalidPixels(const Image& image) {
  InvalidPixelCounts counts;
  const std::size_t n = image.pixelCount();
  for (std::size_t i = 0; i < n; ++i) {
    const float* p = image.pixels.data() + i * image.channels;
    bool nan = false, inf = false, negative = false;
    for (int c = 0; c < image.channels; ++c) {
      const float v = p[c];
      nan |= std::isnan(v);
      inf |= std::isinf(v);
      negative |= std::isfinite(v) && v < 0.0f;
    }
    counts.nan += nan;
    counts.inf += inf;
    counts.negative += negative;
  }
  return counts;
}

std::vector<float> luminanceImage(const Image& image) {
  const RgbIndices idx = rgbIndices(image);
  const std::size_t n = image.pixelCount();
  std::vector<float> lum(n);
  for (std::size_t i = 0; i < n; ++i) {
    const float* p = image.pixels.data() + i * image.channels;
    float y;
    if (idx.grey) {
      y = p[0];
    } else {
      const float r = p[idx.r], g = p[idx.g], b = p[idx.b];
      y = (std::isfinite(r) && std::isfinite(g) && std::isfinite(b))
              ? luminance(r, g, b)
              : std::numeric_limits<float>::quiet_NaN();
    }
    lum[i] = std::isfinite(y) ? y : std::numeric_limits<float>::quiet_NaN();
  }
  return lum;
}

LuminanceStats luminanceStats(const Image& image, const std::vector<std::uint8_t>* mask) {
  const std::vector<float> lum = luminanceImage(image);
  LuminanceStats stats;
  std::vector<float> all;
  std::vector<float> positive;
  all.reserve(lum.size());
  positive.reserve(lum.size());
  double sum = 0.0;
  double lo = std::numeric_limits<double>::infinity();
  double hi = -std::numeric_limits<double>::infinity();
  for (std::size_t i = 0; i < lum.size(); ++i) {
    if (mask && (*mask)[i] == 0) continue;
    const float y = lum[i];
    if (!std::isfinite(y)) continue;
    all.push_back(y);
    if (y > 0.0f) positive.push_back(y);
    sum += y;
    lo = std::min(lo, static_cast<double>(y));
    hi = std::max(hi, static_cast<double>(y));
  }
  stats.pixels = all.size();
  stats.positivePixels = positive.size();
  if (all.empty()) return stats;
  stats.min = lo;
  stats.max = hi;
  stats.mean = sum / static_cast<double>(all.size());
  stats.median = quantile(all, 0.5);
  if (positive.size() >= 2) {
    stats.low = quantile(positive, 0.001);
    stats.high = quantile(positive, 0.999);
    stats.dynamicRangeStops = std::log2(stats.high / stats.low);
  } else if (positive.size() == 1) {
    stats.low = stats.high = positive[0];
  }
  return stats;
}

CodeStats codeStats(const CodeImage& image) {
  CodeStats stats;
  stats.min.assign(image.channels, image.maxCode());
  stats.max.assign(image.channels, 0);
  std::vector<bool> seen(static_cast<std::size_t>(image.maxCode()) + 1, false);
  std::uint64_t atZero = 0, atMax = 0, uncovered = 0;
  const std::size_t n = image.pixelCount();
  const int alpha =
      image.alphaChannel >= 0 && image.alphaChannel < image.channels ? image.alphaChannel : -1;
  visitCodes(image, [&](const auto* codes) {
    for (std::size_t i = 0; i < n; ++i) {
      const auto* p = codes + i * image.channels;
      bool zero = false, full = false;
      if (alpha >= 0) {
        const int a = std::min<int>(p[alpha], image.maxCode());
        stats.min[alpha] = std::min(stats.min[alpha], a);
        stats.max[alpha] = std::max(stats.max[alpha], a);
        if (a == 0) {
          ++uncovered;
          continue;
        }
      }
      for (int c = 0; c < image.channels; ++c) {
        if (c == alpha) continue;
        const int v = std::min<int>(p[c], image.maxCode());
        stats.min[c] = std::min(stats.min[c], v);
        stats.max[c] = std::max(stats.max[c], v);
        zero |= v == 0;
        full |= v == image.maxCode();
        seen[v] = true;
      }
      atZero += zero;
      atMax += full;
    }
  });
  if (n > uncovered) {
    stats.fractionAtZero = static_cast<double>(atZero) / static_cast<double>(n - uncovered);
    stats.fractionAtMax = static_cast<double>(atMax) / static_cast<double>(n - uncovered);
  }
  if (n > 0) stats.fractionUncovered = static_cast<double>(uncovered) / static_cast<double>(n);
  stats.distinctCodes = static_cast<int>(std::count(seen.begin(), seen.end(), true));
  return stats;
}

}  // namespace probe
