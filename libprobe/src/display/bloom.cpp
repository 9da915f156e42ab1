#include "probe/display/bloom.h"

#include <algorithm>
#include <bit>
#include <cmath>
#include <glm/gtc/type_ptr.hpp>
#include <string>

#include "../core/bilinear.h"
#include "probe/core/error.h"
#include "probe/display/tonemap.h"
#include "rgb_image.h"

namespace probe::display {
namespace {

using internal::requireRgb;
using internal::store;

glm::vec3 texel(const Image& image, int x, int y) {
  const float* p = image.pixel(x, y);
  return {p[0], p[1], p[2]};
}

// 13 taps at offsets in source texels around the destination texel's footprint centre: a 4x4
// box of four inner taps (weight 0.5 in all) and a 3x3 tent of nine outer ones (0.5 in all).
struct Tap {
  float dx, dy, weight;
};
constexpr Tap kDownsampleTaps[13] = {
    {-2, -2, 0.03125f}, {0, -2, 0.0625f}, {2, -2, 0.03125f},  // a b c
    {-1, -1, 0.125f},   {1, -1, 0.125f},                      // d e
    {-2, 0, 0.0625f},   {0, 0, 0.125f},   {2, 0, 0.0625f},    // f g h
    {-1, 1, 0.125f},    {1, 1, 0.125f},                       // i j
    {-2, 2, 0.03125f},  {0, 2, 0.0625f},  {2, 2, 0.03125f},   // k l m
};

}  // namespace

int bloomLevelCount(int width, int height) {
  const int shorter = std::max(1, std::min(width, height));
  const int floorLog2 = static_cast<int>(std::bit_width(static_cast<unsigned>(shorter))) - 1;
  return std::clamp(floorLog2 - 3, 1, 8);
}

std::vector<std::array<int, 2>> bloomLevelSizes(int width, int height) {
  std::vector<std::array<int, 2>> sizes;
  int w = width, h = height;
  for (int i = 0, n = bloomLevelCount(width, height); i < n; ++i) {
    w = std::max(1, w / 2);
    h = std::max(1, h / 2);
    sizes.push_back({w, h});
  }
  return sizes;
}

glm::vec3 brightPass(glm::vec3 c, float threshold) {
  const float l = luminance(c);
  // NaN fails every comparison, so !(l > threshold) also rejects it; the explicit tests keep the
  // GLSL twin honest under compilers that fold the negation.
  if (std::isnan(l) || std::isinf(l) || !(l > threshold)) return glm::vec3(0.0f);
  return c * ((l - threshold) / l);
}

Image brightPassImage(const Image& scene, float threshold) {
  requireRgb(scene, "bright pass");
  Image out(scene.width, scene.height, 3);
  for (int y = 0; y < scene.height; ++y)
    for (int x = 0; x < scene.width; ++x)
      store(out, x, y, brightPass(texel(scene, x, y), threshold));
  return out;
}

glm::vec3 sampleBilinear(const Image& image, float x, float y) {
  // Clamp to edge, as the GPU passes sample (GL_CLAMP_TO_EDGE, GL_LINEAR).
  glm::vec3 out;
  detail::bilinear<detail::Edge::Clamp>(image.pixels.data(), image.width, image.height,
                                        image.channels, x, y, glm::value_ptr(out));
  return out;
}

Image bloomDownsample(const Image& src, int dstWidth, int dstHeight, int columns) {
  requireRgb(src, "bloom downsample");
  Image dst(dstWidth, dstHeight, 3);
  const float sx = static_cast<float>(src.width) / static_cast<float>(dstWidth);
  const float sy = static_cast<float>(src.height) / static_cast<float>(dstHeight);
  const int n = columns < 0 ? dstWidth : std::min(columns, dstWidth);
  for (int j = 0; j < dstHeight; ++j)
    for (int i = 0; i < n; ++i) {
      const float px = (static_cast<float>(i) + 0.5f) * sx;
      const float py = (static_cast<float>(j) + 0.5f) * sy;
      glm::vec3 sum(0.0f);
      for (const Tap& t : kDownsampleTaps)
        sum += sampleBilinear(src, px + t.dx, py + t.dy) * t.weight;
      store(dst, i, j, sum);
    }
  return dst;
}

Image bloomUpsampleTent(const Image& coarse, int dstWidth, int dstHeight, int columns) {
  requireRgb(coarse, "bloom upsample");
  Image dst(dstWidth, dstHeight, 3);
  const int n = columns < 0 ? dstWidth : std::min(columns, dstWidth);
  // One destination texel in coarse texels: the tent spans the destination's own footprint.
  const float rx = static_cast<float>(coarse.width) / static_cast<float>(dstWidth);
  const float ry = static_cast<float>(coarse.height) / static_cast<float>(dstHeight);
  constexpr float kTent[3] = {1.0f, 2.0f, 1.0f};
  for (int j = 0; j < dstHeight; ++j)
    for (int i = 0; i < n; ++i) {
      const float px = (static_cast<float>(i) + 0.5f) * rx;
      const float py = (static_cast<float>(j) + 0.5f) * ry;
      glm::vec3 sum(0.0f);
      for (int b = 0; b < 3; ++b)
        for (int a = 0; a < 3; ++a)
          sum += sampleBilinear(coarse, px + static_cast<float>(a - 1) * rx,
                                py + static_cast<float>(b - 1) * ry) *
                 (kTent[a] * kTent[b] / 16.0f);
      store(dst, i, j, sum);
    }
  return dst;
}

int bloomSplitColumns(int width, int hdrWidth, int levelWidth) {
  if (hdrWidth < 0 || hdrWidth >= width) return levelWidth;
  const auto c = (static_cast<long long>(hdrWidth) * levelWidth + width - 1) / width;
  return static_cast<int>(std::min<long long>(levelWidth, c + kBloomSplitMargin));
}

std::vector<Image> bloomPyramid(const Image& level0, int hdrWidth) {
  requireRgb(level0, "bloom pyramid");
  std::vector<Image> levels;
  for (const auto& [w, h] : bloomLevelSizes(level0.width, level0.height))
    levels.push_back(bloomDownsample(levels.empty() ? level0 : levels.back(), w, h,
                                     bloomSplitColumns(level0.width, hdrWidth, w)));
  return levels;
}

Image computeBloom(const Image& scene, float threshold, int hdrWidth) {
  const bool split = hdrWidth >= 0 && hdrWidth < scene.width;
  Image level0 = brightPassImage(scene, threshold);
  if (split)  // the renderer's bright pass draws the HDR side only
    for (int y = 0; y < level0.height; ++y)
      for (int x = hdrWidth; x < level0.width; ++x) store(level0, x, y, glm::vec3(0.0f));
  std::vector<Image> levels = bloomPyramid(level0, hdrWidth);
  // Each level carries the bright pass's energy; summing all N and dividing by N keeps it.
  for (std::size_t i = levels.size() - 1; i-- > 0;) {
    const Image up = bloomUpsampleTent(levels[i + 1], levels[i].width, levels[i].height,
                                       bloomSplitColumns(scene.width, hdrWidth, levels[i].width));
    for (std::size_t k = 0; k < up.pixels.size(); ++k) levels[i].pixels[k] += up.pixels[k];
  }
  // The last step to full resolution is one bilinear tap (the composite pass does it at every
  // pixel: a 9-tap tent there cost as much as the rest of the display pass on llvmpipe); level
  // 1 is already smooth at that scale, and a bilinear 2:1 magnification keeps the energy too.
  Image bloom(scene.width, scene.height, 3);
  const float sx = static_cast<float>(levels.front().width) / static_cast<float>(scene.width);
  const float sy = static_cast<float>(levels.front().height) / static_cast<float>(scene.height);
  for (int y = 0; y < scene.height; ++y)
    for (int x = 0; x < (split ? hdrWidth : scene.width); ++x) {
      const glm::vec3 v = sampleBilinear(levels.front(), (static_cast<float>(x) + 0.5f) * sx,
                                         (static_cast<float>(y) + 0.5f) * sy);
      float* p = bloom.pixel(x, y);
      p[0] = v.x;
      p[1] = v.y;
      p[2] = v.z;
    }
  const float norm = 1.0f / static_cast<float>(levels.size());
  for (float& v : bloom.pixels) v *= norm;
  return bloom;
}

double imageEnergy(const Image& image, int channel, int fullWidth, int fullHeight) {
  double sum = 0;
  for (int y = 0; y < image.height; ++y)
    for (int x = 0; x < image.width; ++x) sum += image.at(x, y, channel);
  const double area = (static_cast<double>(fullWidth) / image.width) *
                      (static_cast<double>(fullHeight) / image.height);
  return sum * area;
}

}  // namespace probe::display
