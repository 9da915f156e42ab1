#include "probe/display/lens.h"

#include <algorithm>
#include <cmath>
#include <glm/geometric.hpp>
#include <numbers>
#include <string>

#include "probe/core/error.h"
#include "probe/display/bloom.h"
#include "rgb_image.h"

namespace probe::display {
namespace {

using internal::requireRgb;
using internal::store;

// Chapman's falloff: 1 at the centre of the texture, 0 at its corners.
float falloff(glm::vec2 offset) {
  return std::max(0.0f, 1.0f - glm::length(glm::vec2(0.5f) - offset) / 0.70710678f);
}

// lensDownsample's taps per axis, in quarters of the scale (lib/lens.glsl has the same numbers).
constexpr float kLensTapOffsets[4] = {-2.75f, -11.0f / 12.0f, 11.0f / 12.0f, 2.75f};
constexpr float kLensTapWeights[4] = {2.0f / 16, 6.0f / 16, 6.0f / 16, 2.0f / 16};

bool inside(glm::vec2 t) { return t.x >= 0.0f && t.x <= 1.0f && t.y >= 0.0f && t.y <= 1.0f; }

// Red and blue `shift` apart along `direction` (normalised coordinates), green at `at`.
glm::vec3 chromaticSample(const Image& source, glm::vec2 at, glm::vec2 shift) {
  const float w = static_cast<float>(source.width), h = static_cast<float>(source.height);
  const glm::vec2 r = at + shift, b = at - shift;
  return {sampleBilinear(source, r.x * w, r.y * h).r, sampleBilinear(source, at.x * w, at.y * h).g,
          sampleBilinear(source, b.x * w, b.y * h).b};
}

}  // namespace

int streakSourceLevel(int levelCount) { return std::clamp(levelCount - 1, 0, 1); }
int flareSourceLevel(int levelCount) { return std::clamp(levelCount - 1, 0, 2); }

Image lensDownsample(const Image& bright, int dstWidth, int dstHeight) {
  requireRgb(bright, "lens downsample");
  Image dst(dstWidth, dstHeight, 3);
  const float sx = static_cast<float>(bright.width) / static_cast<float>(dstWidth);
  const float sy = static_cast<float>(bright.height) / static_cast<float>(dstHeight);
  for (int j = 0; j < dstHeight; ++j)
    for (int i = 0; i < dstWidth; ++i) {
      const float px = (static_cast<float>(i) + 0.5f) * sx,
                  py = (static_cast<float>(j) + 0.5f) * sy;
      glm::vec3 sum(0.0f);
      for (int b = 0; b < 4; ++b)
        for (int a = 0; a < 4; ++a)
          sum += sampleBilinear(bright, px + kLensTapOffsets[a] * sx * 0.25f,
                                py + kLensTapOffsets[b] * sy * 0.25f) *
                 (kLensTapWeights[a] * kLensTapWeights[b]);
      store(dst, i, j, sum);
    }
  return dst;
}

Image streakSource(const Image& bright) {
  requireRgb(bright, "streak source");
  const auto sizes = bloomLevelSizes(bright.width, bright.height);
  const auto& size =
      sizes[static_cast<std::size_t>(streakSourceLevel(static_cast<int>(sizes.size())))];
  return lensDownsample(bright, size[0], size[1]);
}

Image flareSource(const Image& bright) {
  const auto sizes = bloomLevelSizes(bright.width, bright.height);
  const int count = static_cast<int>(sizes.size());
  Image level = streakSource(bright);
  for (int i = streakSourceLevel(count) + 1; i <= flareSourceLevel(count); ++i)
    level = bloomDownsample(level, sizes[static_cast<std::size_t>(i)][0],
                            sizes[static_cast<std::size_t>(i)][1]);
  return level;
}

glm::vec2 streakDirection(const StreakParams& p, int k) {
  const double a = (p.angleDegrees + 360.0 * k / std::max(1, p.count)) * std::numbers::pi / 180;
  return {static_cast<float>(std::cos(a)), static_cast<float>(std::sin(a))};
}

std::array<float, kStreakTaps> streakWeights(float attenuation, int pass) {
  const float step = std::pow(static_cast<float>(kStreakTaps), static_cast<float>(pass));
  std::array<float, kStreakTaps> w{};
  float total = 0;
  for (int s = 0; s < kStreakTaps; ++s)
    total += w[static_cast<std::size_t>(s)] = std::pow(attenuation, step * static_cast<float>(s));
  for (float& v : w) v /= total;
  return w;
}

Image streakPass(const Image& source, glm::vec2 direction, int pass, float attenuation) {
  requireRgb(source, "streak pass");
  const float step = std::pow(static_cast<float>(kStreakTaps), static_cast<float>(pass));
  const std::array<float, kStreakTaps> weights = streakWeights(attenuation, pass);
  Image out(source.width, source.height, 3);
  for (int y = 0; y < source.height; ++y)
    for (int x = 0; x < source.width; ++x) {
      glm::vec3 sum(0.0f);
      for (int s = 0; s < kStreakTaps; ++s) {
        const glm::vec2 at = glm::vec2(static_cast<float>(x) + 0.5f, static_cast<float>(y) + 0.5f) -
                             direction * (step * static_cast<float>(s));
        sum += sampleBilinear(source, at.x, at.y) * weights[static_cast<std::size_t>(s)];
      }
      store(out, x, y, sum);
    }
  return out;
}

Image computeStreaks(const Image& source, const StreakParams& p) {
  requireRgb(source, "streaks");
  Image out(source.width, source.height, 3);
  const int count = std::max(1, p.count);
  for (int k = 0; k < count; ++k) {
    const glm::vec2 d = streakDirection(p, k);
    Image pass = source;
    for (int n = 0; n < kStreakPasses; ++n) pass = streakPass(pass, d, n, p.attenuation);
    for (std::size_t i = 0; i < out.pixels.size(); ++i)
      out.pixels[i] += pass.pixels[i] / static_cast<float>(count);
  }
  return out;
}

double streakKernel(float attenuation, int t) {
  if (t < 0 || t >= kStreakLength) return 0;
  double total = 0;
  for (int s = 0; s < kStreakLength; ++s) total += std::pow(static_cast<double>(attenuation), s);
  return std::pow(static_cast<double>(attenuation), t) / total;
}

Image computeFlare(const Image& source, int width, int height, const FlareParams& p, float aspect) {
  requireRgb(source, "lens flare");
  Image out(width, height, 3);
  const glm::vec2 texel(1.0f / static_cast<float>(source.width),
                        1.0f / static_cast<float>(source.height));
  for (int y = 0; y < height; ++y)
    for (int x = 0; x < width; ++x) {
      const glm::vec2 uv((static_cast<float>(x) + 0.5f) / static_cast<float>(width),
                         (static_cast<float>(y) + 0.5f) / static_cast<float>(height));
      glm::vec3 sum(0.0f);
      const glm::vec2 t = glm::vec2(1.0f) - uv;
      const glm::vec2 ghostVec = (glm::vec2(0.5f) - t) * p.dispersal;
      // The direction to the centre, on screen (aspect-corrected), back in texture units.
      const glm::vec2 onScreen(ghostVec.x * aspect, ghostVec.y);
      const float len = glm::length(onScreen);
      const glm::vec2 dir =
          len > 0 ? glm::vec2(onScreen.x / aspect, onScreen.y) / len : glm::vec2(0.0f);
      const glm::vec2 shift = dir * (p.chromatic * texel.y);
      for (int i = 0; i < p.ghosts; ++i) {
        const glm::vec2 offset = t + ghostVec * static_cast<float>(i);
        if (!inside(offset)) continue;
        sum +=
            chromaticSample(source, offset, shift) * std::pow(falloff(offset), kGhostFalloffPower);
      }
      if (p.haloWidth > 0 && len > 0) {
        const glm::vec2 offset = t + dir * p.haloWidth;
        if (inside(offset))
          sum +=
              chromaticSample(source, offset, shift) * std::pow(falloff(offset), kHaloFalloffPower);
      }
      store(out, x, y, sum);
    }
  return out;
}

glm::vec2 flareGhostPosition(glm::vec2 p, int i, float dispersal) {
  const float di = dispersal * static_cast<float>(i);
  return glm::vec2(1.0f) - (p - glm::vec2(0.5f * di)) / (1.0f - di);
}

Image magnify(const Image& effect, int width, int height, float weight) {
  requireRgb(effect, "magnify");
  Image out(width, height, 3);
  const float sx = static_cast<float>(effect.width) / static_cast<float>(width);
  const float sy = static_cast<float>(effect.height) / static_cast<float>(height);
  for (int y = 0; y < height; ++y)
    for (int x = 0; x < width; ++x)
      store(out, x, y,
            sampleBilinear(effect, (static_cast<float>(x) + 0.5f) * sx,
                           (static_cast<float>(y) + 0.5f) * sy) *
                weight);
  return out;
}

}  // namespace probe::display
