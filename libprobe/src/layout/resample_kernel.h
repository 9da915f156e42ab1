// The resampling kernel: for one source and one target (samplers.h), every target texel from one
// bilinear tap or a solid-angle-weighted grid of taps, chosen per 16 x 16 tile from the source
// texels one target texel spans; rows of tiles in parallel, each texel independent of the
// thread count. Instantiated per source and target pair by convert.cpp.
#pragma once

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <type_traits>
#include <vector>

#include "../core/parallel.h"
#include "samplers.h"
#include "simd_latlong.h"

namespace probe::detail {

constexpr int kTile = 16;  // footprints are measured per tile; SIMD groups are 8 texels

struct Matrix {
  float m[9];
  bool identity;
  __attribute__((always_inline)) glm::vec3 apply(glm::vec3 v) const {
    if (identity) return v;
    return {m[0] * v.x + m[1] * v.y + m[2] * v.z, m[3] * v.x + m[4] * v.y + m[5] * v.z,
            m[6] * v.x + m[7] * v.y + m[8] * v.z};
  }
};

// Output of a kernel run: RGBA texels, alpha 1 where the target holds environment.
struct TileStats {
  std::uint64_t supersampled = 0;
  std::uint64_t samples = 0;
  std::uint64_t texels = 0;
  double clampedSolidAngle = 0;
  int maxK = 1;
};

// Samples per axis for one tile: the most source texels one target texel spans along each of its
// axes, over a 3 x 3 grid of the tile's texels.
template <class Src, class Dst>
void tileSampleCounts(const Src& src, const Dst& dst, const Matrix& m, int x0, int y0, int x1,
                      int y1, int cap, float above, int& ku, int& kv, int& level) {
  float spans[9][4];
  int np = 0;
  level = 64;
  for (int j = 0; j < 3; ++j)
    for (int i = 0; i < 3; ++i) {
      const float x = x0 + 0.5f + (x1 - x0 - 1) * 0.5f * i,
                  y = y0 + 0.5f + (y1 - y0 - 1) * 0.5f * j;
      glm::vec3 d, du, dv;
      if (!dst.dir(x, y, d)) continue;
      const float sx = x + 1 <= dst.width ? 1.0f : -1.0f, sy = y + 1 <= dst.height ? 1.0f : -1.0f;
      if (!dst.dir(x + sx, y, du)) du = d;
      if (!dst.dir(x, y + sy, dv)) dv = d;
      int l;
      footprintOf(src, m.apply(d), m.apply(du), m.apply(dv), spans[np], l);
      level = std::min(level, l);
      ++np;
    }
  if (level == 64 || above < 0) level = 0;  // unfiltered: every tap at full resolution
  // Spans at the tile's level (the lowest any point chose): columns are 2^level texels wide there.
  const float scale = 1.0f / static_cast<float>(1 << level);
  float lu = 0, lv = 0;
  for (int i = 0; i < np; ++i) {
    const float* p = spans[i];
    lu = std::max(lu, std::sqrt(p[0] * p[0] * scale * scale + p[1] * p[1]));
    lv = std::max(lv, std::sqrt(p[2] * p[2] * scale * scale + p[3] * p[3]));
  }
  if (above < 0 || (lu <= above && lv <= above)) {
    ku = kv = 1;
    return;
  }
  // Within 2 % of a texel counts as one: float noise must not double the work.
  ku = std::clamp(static_cast<int>(std::ceil(lu - 0.02f)), 1, cap);
  kv = std::clamp(static_cast<int>(std::ceil(lv - 0.02f)), 1, cap);
}

template <class Src, class Dst>
TileStats resampleInto(const Src& src, const Dst& dst, const Matrix& m, float* out, int cap,
                       float above, int threads) {
  const int tilesX = (dst.width + kTile - 1) / kTile, tilesY = (dst.height + kTile - 1) / kTile;
  std::vector<TileStats> rowStats(tilesY);
  parallelFor(tilesY, threads, [&](int ty) {
    TileStats& stats = rowStats[ty];
    const int y0 = ty * kTile, y1 = std::min(dst.height, y0 + kTile);
    for (int tx = 0; tx < tilesX; ++tx) {
      const int x0 = tx * kTile, x1 = std::min(dst.width, x0 + kTile);
      int ku, kv, level;
      tileSampleCounts(src, dst, m, x0, y0, x1, y1, cap, above, ku, kv, level);
      // One tap, at the reduced level where one was chosen (its texels already average the
      // columns the footprint spans), or a grid of taps.
      const bool filtered = ku > 1 || kv > 1 || level > 0;
      stats.maxK = std::max({stats.maxK, ku, kv});
      stats.samples += static_cast<std::uint64_t>(ku) * kv * (x1 - x0) * (y1 - y0);
      for (int y = y0; y < y1; ++y) {
        float* o = out + (static_cast<std::size_t>(y) * dst.width + x0) * 4;
        int x = x0;
#if defined(__x86_64__)
        if constexpr (std::is_same_v<Src, LatLongSource> &&
                      (std::is_same_v<Dst, CubeFaceTarget> || std::is_same_v<Dst, LatLongTarget>)) {
          // One tap per texel: eight at a time where the CPU allows (the same arithmetic).
          if (ku == 1 && kv == 1 && level == 0 && cpuHasAvx2Fma()) {
            while (x + 8 <= x1 && latLongTap8(src, dst, m.m, m.identity, x, y, o)) {
              stats.texels += 8;
              x += 8;
              o += 32;
            }
          }
        }
#endif
        for (; x < x1; ++x, o += 4) {
          glm::vec3 d;
          const float cx = x + 0.5f, cy = y + 0.5f;
          if (!dst.dir(cx, cy, d)) {
            o[0] = o[1] = o[2] = o[3] = 0;
            continue;
          }
          ++stats.texels;
          bool clamped;
          if (filtered) ++stats.supersampled;
          if (ku == 1 && kv == 1) {
            clamped = sampleAt(src, m.apply(d), o, level);
          } else {
            double acc[3] = {0, 0, 0}, wsum = 0;
            clamped = false;
            for (int j = 0; j < kv; ++j) {
              const float sy = y + (j + 0.5f) / kv;
              for (int i = 0; i < ku; ++i) {
                const float sx = x + (i + 0.5f) / ku;
                glm::vec3 e;
                if (!dst.dir(sx, sy, e)) continue;
                const float w = dst.solidAngle(sx, sy);
                float v[3];
                clamped |= sampleAt(src, m.apply(e), v, level);
                // In double: solid-angle weights exceed 1 for tiny targets, and weight x value
                // in float overflows for finite values near float's largest.
                const double wd = w;
                acc[0] += wd * v[0];
                acc[1] += wd * v[1];
                acc[2] += wd * v[2];
                wsum += wd;
              }
            }
            const double inv = wsum > 0 ? 1 / wsum : 0;
            // A weighted mean lies within its samples' range; the clamp only absorbs rounding at
            // float's largest value, which would otherwise become +Inf.
            for (int k = 0; k < 3; ++k)
              o[k] = static_cast<float>(std::min(acc[k] * inv, static_cast<double>(kFloatMax)));
          }
          o[3] = 1;
          if (clamped) stats.clampedSolidAngle += dst.solidAngle(cx, cy);
        }
      }
    }
  });
  TileStats total;
  for (const TileStats& s : rowStats) {
    total.supersampled += s.supersampled;
    total.samples += s.samples;
    total.texels += s.texels;
    total.clampedSolidAngle += s.clampedSolidAngle;
    total.maxK = std::max(total.maxK, s.maxK);
  }
  return total;
}

}  // namespace probe::detail
