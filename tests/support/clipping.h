// Issue 26's measures of a merge at clipped lamps, on a real JPEG bracket: in each pixel, the
// channels clipped in every frame (at or above `clipCode` in the shortest exposure, as the issue
// counts them: JPEG rings 248..255 round a clip) and the channels measured under it. Shared by
// tests/unit/assemble_test.cpp and tests/bench/assemble_bench.cpp.
#pragma once

#include <algorithm>
#include <cstdint>
#include <vector>

#include "probe/assemble/bracket.h"
#include "probe/core/image.h"

namespace probe::test {

struct ClippedLampStats {
  std::uint64_t allClipped = 0;   // pixels clipped in every channel (in the shortest exposure)
  std::uint64_t someClipped = 0;  // pixels with two or more channels clipped
  std::uint64_t mixed = 0;        // pixels with some channels clipped and some measured
  double spreadMedian = 0;        // the clipped channels' max / min - 1 over `someClipped`
  double spreadP90 = 0;
  double measuredAbove = 0;  // share of `mixed` where a measured channel exceeds a clipped one
};

inline ClippedLampStats clippedLampStats(const Bracket& bracket, const Image& radiance,
                                         int clipCode = 250) {
  ClippedLampStats stats;
  const std::size_t shortest = bracket.byExposure().front();
  const CodeImage& codes = bracket.images[shortest];
  const int n = std::min(3, codes.channels);
  std::vector<double> spreads;
  std::uint64_t above = 0;
  for (std::size_t p = 0; p < codes.pixelCount(); ++p) {
    int clipped = 0;
    double lo = 0, hi = 0, measuredMax = 0;  // lo, hi: the clipped channels' least and largest
    bool first = true;
    for (int c = 0; c < n; ++c) {
      const double v = radiance.pixels[p * radiance.channels + c];
      if (codes.code(p * codes.channels + c) >= clipCode) {
        ++clipped;
        lo = first ? v : std::min(lo, v);
        hi = first ? v : std::max(hi, v);
        first = false;
      } else {
        measuredMax = std::max(measuredMax, v);
      }
    }
    if (clipped == n) ++stats.allClipped;
    if (clipped >= 2) {
      ++stats.someClipped;
      spreads.push_back(lo > 0 ? hi / lo - 1 : 0);
    }
    if (clipped > 0 && clipped < n) {
      ++stats.mixed;
      above += measuredMax > lo * (1 + 1e-6);
    }
  }
  if (!spreads.empty()) {
    std::sort(spreads.begin(), spreads.end());
    stats.spreadMedian = spreads[spreads.size() / 2];
    stats.spreadP90 = spreads[spreads.size() * 9 / 10];
  }
  stats.measuredAbove =
      stats.mixed ? static_cast<double>(above) / static_cast<double>(stats.mixed) : 0;
  return stats;
}

}  // namespace probe::test
