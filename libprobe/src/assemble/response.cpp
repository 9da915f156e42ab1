#include "probe/assemble/response.h"

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <sstream>

#include "probe/core/atomic_file.h"
#include "probe/core/error.h"
#include "response_detail.h"

namespace probe {

namespace detail {

std::vector<std::uint8_t> constantPixels(const Bracket& bracket, const SampledRows& rows,
                                         int threads) {
  const int width = bracket.width(), channels = bracket.channels();
  const std::size_t rowSamples = static_cast<std::size_t>(width) * channels;
  std::vector<std::uint8_t> constant(static_cast<std::size_t>(rows.count) * width, 1);
  parallelFor(rows.count, threads, [&](int i) {
    std::uint8_t* flags = constant.data() + static_cast<std::size_t>(i) * width;
    const std::size_t first = static_cast<std::size_t>(rows.row(i)) * rowSamples;
    visitCodes(bracket.images.front(), [&](const auto* a0) {
      const auto* a = a0 + first;
      for (std::size_t j = 1; j < bracket.size(); ++j)
        visitCodes(bracket.images[j], [&](const auto* b0) {
          const auto* b = b0 + first;
          for (int x = 0; x < width; ++x) {
            if (!flags[x]) continue;
            for (int c = 0; c < channels; ++c)
              if (a[x * channels + c] != b[x * channels + c]) {
                flags[x] = 0;
                break;
              }
          }
        });
    });
  });
  return constant;
}

void setGauge(std::vector<double>& g, int black, int saturation) {
  const int mid = (black + saturation) / 2;
  const double offset = g[static_cast<std::size_t>(mid)];
  for (double& v : g) v -= offset;
}

double hat(double z, int black, int saturation) {
  if (z <= black || z >= saturation) return 0.0;
  const double half = 0.5 * (saturation - black);
  return std::min(z - black, saturation - z) / half;
}

}  // namespace detail

namespace {

// The codes round a clipped area of a JPEG frame ring under the clip level: every channel that
// clips (some of its samples at its level) in a bracket with lossy frames has its saturation
// lowered by the ringing, measured as one more than the 99th percentile of how far under the clip
// the pixels inside clipped areas lie (a pixel under the clip with 6 or more of its 8 neighbours
// at it), 2 to 8 codes (scaled to 16-bit codes), kDefaultJpegRinging when fewer than
// kMinRingingSamples such pixels show it. Lossless frames keep their levels: near a film scan's or
// a raw's clip the codes are measurements (Memorial's 9 to 23 codes "under" the clip in clipped
// areas are grain).
void applyJpegRinging(const Bracket& bracket, const detail::SampledRows& rows,
                      const std::vector<std::vector<std::uint64_t>>& high, SensorLevels& levels) {
  const int channels = bracket.channels(), width = bracket.width(), height = bracket.height();
  if (std::none_of(bracket.images.begin(), bracket.images.end(),
                   [](const CodeImage& im) { return im.lossy; }))
    return;
  const int top = bracket.maxCode();
  const double scale = top / 255.0;
  std::vector<char> clips(static_cast<std::size_t>(channels), 0);
  for (int c = 0; c < channels; ++c) {
    std::uint64_t at = 0;
    for (int z = levels.saturation[c]; z <= top; ++z) at += high[c][z];
    clips[c] = at >= 20;
  }
  if (std::none_of(clips.begin(), clips.end(), [](char v) { return v != 0; })) return;
  constexpr int kMaxDeficit = 32;
  std::vector<std::uint64_t> deficits(kMaxDeficit + 1, 0);
  std::uint64_t count = 0;
  for (std::size_t j = 0; j < bracket.size(); ++j) {
    const CodeImage& im = bracket.images[j];
    if (!im.lossy) continue;
    visitCodes(im, [&](const auto* data) {
      auto at = [&](int x, int y, int c) {
        return static_cast<int>(data[(static_cast<std::size_t>(y) * width + x) * channels + c]);
      };
      for (int i = 0; i < rows.count; ++i) {
        const int y = rows.row(i);
        if (y < 1 || y + 1 >= height) continue;
        for (int x = 1; x + 1 < width; ++x)
          for (int c = 0; c < channels; ++c) {
            const int s = levels.saturation[c];
            const int z = at(x, y, c);
            if (!clips[c] || z >= s || s - z > kMaxDeficit * scale) continue;
            int around = 0;
            for (int dy = -1; dy <= 1; ++dy)
              for (int dx = -1; dx <= 1; ++dx) around += (dx || dy) && at(x + dx, y + dy, c) >= s;
            if (around < 6) continue;
            ++deficits[static_cast<std::size_t>(std::lround((s - z) / scale))];
            ++count;
          }
      }
    });
  }
  int ringing = kDefaultJpegRinging;
  if (count >= static_cast<std::uint64_t>(kMinRingingSamples)) {
    std::uint64_t below = 0;
    int p99 = kMaxDeficit;
    for (int d = 0; d <= kMaxDeficit; ++d) {
      below += deficits[static_cast<std::size_t>(d)];
      if (below >= 0.99 * static_cast<double>(count)) {
        p99 = d;
        break;
      }
    }
    ringing = std::clamp(p99 + 1, 2, 8);
  }
  levels.ringing = static_cast<int>(std::lround(ringing * scale));
  levels.ringingSamples = static_cast<int>(std::min<std::uint64_t>(count, 1u << 30));
  for (int c = 0; c < channels; ++c)
    if (clips[c])
      levels.saturation[c] = std::max(levels.black[c] + 4, levels.saturation[c] - levels.ringing);
}

}  // namespace

SensorLevels estimateLevels(const Bracket& bracket, int threads) {
  validateBracket(bracket);
  const int channels = bracket.channels();
  const int codes = bracket.maxCode() + 1;
  // Frames above 2^20 pixels are read on every s-th row, s = pixels >> 20 (every 11th row of a
  // 12 MP frame, at least 2^20 pixels): the levels are tails of 1e-4 of the samples, still a
  // thousand samples per frame at that size, and a full pass over a bracket of phone frames
  // costs more than the response solve.
  const int width = bracket.width();
  const detail::SampledRows rows(
      bracket.height(),
      static_cast<int>((static_cast<std::size_t>(width) * bracket.height()) >> 20));
  // Pixels with the very same codes in every exposure are not measurements (borders, dead
  // pixels, the Memorial scans' pure-blue shifted areas): they do not vote.
  const std::vector<std::uint8_t> constant = detail::constantPixels(bracket, rows, threads);
  // Separate histograms for the black and the saturation level. A code at the bottom beside a
  // channel at the very top (or the reverse) is an impossible colour, not a measurement of
  // either level: the Memorial scans' pure-blue (0, 0, 255) border areas move from frame to
  // frame and would otherwise pin black at 0.
  const int top = codes - 1;
  const int images = static_cast<int>(bracket.size());
  // One pair of histograms per image, filled in parallel, then summed.
  std::vector<std::vector<std::uint64_t>> lowPer(images), highPer(images);
  std::vector<std::uint64_t> countPer(images, 0);
  detail::parallelFor(images, threads, [&](int j) {
    std::vector<std::uint64_t>& lowJ = lowPer[j];
    std::vector<std::uint64_t>& highJ = highPer[j];
    // Four interleaved copies, summed below: flat areas hit one bin over and over, and each
    // increment would otherwise wait on the one before it.
    constexpr std::size_t kCopies = 4;
    const std::size_t copy = static_cast<std::size_t>(channels) * codes;
    lowJ.assign(kCopies * copy, 0);
    highJ.assign(kCopies * copy, 0);
    const std::uint8_t* cover =
        static_cast<std::size_t>(j) < bracket.coverage.size() && !bracket.coverage[j].empty()
            ? bracket.coverage[j].data()
            : nullptr;
    std::uint64_t count = 0;
    visitCodes(bracket.images[j], [&](const auto* data) {
      for (int i = 0; i < rows.count; ++i) {
        const std::size_t rowStart = static_cast<std::size_t>(rows.row(i)) * width;
        const std::uint8_t* flags = constant.data() + static_cast<std::size_t>(i) * width;
        for (int x = 0; x < width; ++x) {
          const std::size_t p = rowStart + x;
          if (flags[x] || (cover && !cover[p])) continue;
          ++count;
          const auto* z = data + p * channels;
          bool anyTop = false, anyZero = false;
          for (int c = 0; c < channels; ++c) {
            anyTop |= z[c] == top;
            anyZero |= z[c] == 0;
          }
          const std::size_t base = (count & (kCopies - 1)) * copy;
          for (int c = 0; c < channels; ++c) {
            lowJ[base + c * codes + z[c]] += !(anyTop && z[c] != top);
            highJ[base + c * codes + z[c]] += !(anyZero && z[c] != 0);
          }
        }
      }
    });
    for (std::size_t k = 1; k < kCopies; ++k)
      for (std::size_t i = 0; i < copy; ++i) {
        lowJ[i] += lowJ[k * copy + i];
        highJ[i] += highJ[k * copy + i];
      }
    lowJ.resize(copy);
    highJ.resize(copy);
    countPer[j] = count;
  });
  std::vector<std::vector<std::uint64_t>> low(channels, std::vector<std::uint64_t>(codes, 0));
  std::vector<std::vector<std::uint64_t>> high = low;
  for (int j = 0; j < images; ++j)
    for (int c = 0; c < channels; ++c)
      for (int z = 0; z < codes; ++z) {
        low[c][z] += lowPer[j][c * codes + z];
        high[c][z] += highPer[j][c * codes + z];
      }
  std::uint64_t total = 0;
  for (std::uint64_t c : countPer) total += c;
  SensorLevels levels;
  // A level is where the histogram's tail starts: the code below (above) which only a
  // negligible fraction, 1e-4 of all samples, lies. Film scans' black floors (about 13 on
  // Memorial) and cameras whose highlights stop short of the top code are found this way.
  const double tail = 1e-4 * static_cast<double>(total);
  for (int c = 0; c < channels; ++c) {
    double below = 0;
    int black = 0;
    for (int z = 0; z < codes; ++z) {
      below += static_cast<double>(low[c][z]);
      if (below > tail) {
        black = z;
        break;
      }
    }
    double above = 0;
    int saturation = codes - 1;
    for (int z = codes - 1; z >= 0; --z) {
      above += static_cast<double>(high[c][z]);
      if (above > tail) {
        saturation = z;
        break;
      }
    }
    // A level is a pile-up, not just the end of the data: at least 1 % of the samples within
    // 4 % of the code range from it. A bracket whose darkest pixels are mid-grey (heavily
    // over-exposed) has no black floor in view, and its black level is the bottom code; one
    // that never clips has its saturation at the top code.
    const int band = std::max(1, codes / 25);
    auto mass = [&](const std::vector<std::uint64_t>& h, int from, int to) {
      double m = 0;
      for (int z = std::max(0, from); z <= std::min(codes - 1, to); ++z)
        m += static_cast<double>(h[z]);
      return m;
    };
    const double pile = 0.01 * static_cast<double>(total);
    if (mass(low[c], black, black + band) < pile) black = 0;
    if (mass(high[c], saturation - band, saturation) < pile) saturation = codes - 1;
    if (total == 0 || saturation - black < 4) {
      // Nothing usable: the whole range, so that the caller's "no pixel well exposed" check
      // speaks rather than a degenerate level.
      black = 0;
      saturation = codes - 1;
    }
    levels.black.push_back(black);
    levels.saturation.push_back(saturation);
  }
  levels.clip = levels.saturation;
  applyJpegRinging(bracket, rows, high, levels);
  return levels;
}

ResponseCurve linearResponse(const SensorLevels& levels, int bits) {
  ResponseCurve curve;
  curve.bits = bits;
  curve.method = "linear";
  const int codes = 1 << bits;
  for (std::size_t c = 0; c < levels.black.size(); ++c) {
    const int black = levels.black[c], saturation = levels.saturation[c];
    std::vector<double> g(codes);
    const double range = std::max(1, saturation - black);
    for (int z = 0; z < codes; ++z) {
      // Half a code above black stands for "at or below black"; below it the curve keeps
      // falling slowly so that it stays strictly increasing.
      const double signal = z > black ? z - black : 0.5;
      g[z] = std::log(signal / range) - (z < black ? 1e-3 * (black - z) : 0.0);
    }
    detail::makeStrictlyIncreasing(g);
    detail::setGauge(g, black, saturation);
    curve.logExposure.push_back(std::move(g));
  }
  return curve;
}

}  // namespace probe
