#include "probe/assemble/merge.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <type_traits>

#include "probe/core/error.h"
#include "response_detail.h"

namespace probe {

double mergeWeight(const ResponseCurve& /*curve*/, const SensorLevels& levels, int channel,
                   int z) {
  // Debevec's hat between the levels found in the data. A precision weight (1 / g'(z)^2, which
  // is optimal for noise constant in code values) predicted held-out Memorial frames worse on
  // the darkest frames, where film grain is not constant in codes; the hat is robust to both.
  return detail::hat(z, levels.black[channel], levels.saturation[channel]);
}

Image mergeExposures(const Bracket& bracket, const ResponseCurve& curve,
                     const SensorLevels& levels, const MergeOptions& options,
                     MergeReport* report) {
  validateBracket(bracket);
  const int channels = bracket.channels();
  if (curve.channels() != channels)
    throw Error("the response has " + std::to_string(curve.channels()) + " channels, the images " +
                std::to_string(channels));
  if (curve.bits != bracket.bits())
    throw Error("the response is for " + std::to_string(curve.bits) + "-bit codes, the images are " +
                std::to_string(bracket.bits()) + "-bit");
  const int codes = bracket.maxCode() + 1;
  const int exposures = static_cast<int>(bracket.size());
  // Look-up tables: g and weight per channel and code, ln t per exposure.
  std::vector<float> g(static_cast<std::size_t>(channels) * codes), w(g.size());
  for (int c = 0; c < channels; ++c)
    for (int z = 0; z < codes; ++z) {
      g[c * codes + z] = static_cast<float>(curve.g(c, z));
      w[c * codes + z] = static_cast<float>(mergeWeight(curve, levels, c, z));
    }
  std::vector<float> logT(exposures);
  for (int j = 0; j < exposures; ++j) logT[j] = static_cast<float>(std::log(bracket.exposures[j]));
  const std::vector<std::size_t> order = bracket.byExposure();
  const std::vector<std::vector<std::uint8_t>>* motion = options.motion;
  if (motion) {
    if (motion->size() != bracket.size())
      throw Error("merge: " + std::to_string(motion->size()) + " motion masks for " +
                  std::to_string(bracket.size()) + " images");
    for (const std::vector<std::uint8_t>& m : *motion)
      if (!m.empty() && m.size() != bracket.images.front().pixelCount())
        throw Error("merge: a motion mask does not match the images' size");
  }
  // Coverage and motion as one weight per image and pixel (0 leaves the image out), read per
  // row: the rows of the frames' coverage and motion masks, null where a frame has none or its
  // row is all covered and still (then the row is merged as if unweighted, the common case).
  auto coverageRow = [&](std::size_t j, int y) -> const std::uint8_t* {
    if (j >= bracket.coverage.size() || bracket.coverage[j].empty()) return nullptr;
    const std::uint8_t* row = bracket.coverage[j].data() + static_cast<std::size_t>(y) * bracket.width();
    return std::all_of(row, row + bracket.width(), [](std::uint8_t v) { return v != 0; }) ? nullptr : row;
  };
  auto motionRow = [&](std::size_t j, int y) -> const std::uint8_t* {
    if (!motion || (*motion)[j].empty()) return nullptr;
    const std::uint8_t* row = (*motion)[j].data() + static_cast<std::size_t>(y) * bracket.width();
    return std::all_of(row, row + bracket.width(), [](std::uint8_t v) { return v == 0; }) ? nullptr : row;
  };
  // The top band: codes whose hat weight is at most kTopBandWeight, i.e. the top 5 % of the
  // black..saturation range the data shows (codes 243..254 of 0..255). There the response is
  // least reliable and a code a few levels under saturation is, in truth, clipped as well (the
  // camera's shoulder, JPEG rounding, white balance gains applied after clipping).
  constexpr double kTopBandWeight = 0.1;
  std::vector<int> topBand(channels);
  for (int c = 0; c < channels; ++c)
    topBand[c] = levels.saturation[c] -
                 static_cast<int>(std::floor(kTopBandWeight * 0.5 * (levels.saturation[c] - levels.black[c])));

  Image out(bracket.width(), bracket.height(), channels);
  const int height = bracket.height(), width = bracket.width();
  std::vector<std::uint64_t> saturatedRows(height, 0), darkRows(height, 0), neutralRows(height, 0),
      uncoveredRows(height, 0);
  // The largest ln E a float holds with room to spare.
  const float maxLog = std::log(std::numeric_limits<float>::max()) - 1.0f;
  const std::size_t rowSamples = static_cast<std::size_t>(width) * channels;
  // The pixel loop, compiled for three channels (nearly every bracket: the loops over channels
  // unroll) and for any count.
  auto mergeRows = [&](auto fixed) {
    constexpr int kFixed = decltype(fixed)::value;
    const int nc = kFixed > 0 ? kFixed : channels;
    detail::parallelFor(height, options.threads, [&](int y) {
      // The row's codes of every frame as 16-bit: packed frames widened into a buffer of the
      // thread's own (reused: fresh memory is what costs here), wide ones in place.
      thread_local std::vector<uint16_t> widened;
      widened.resize(static_cast<std::size_t>(exposures) * rowSamples);
      std::vector<const uint16_t*> rowCodes(exposures);
      for (int j = 0; j < exposures; ++j) {
        const CodeImage& image = bracket.images[j];
        const std::size_t first = static_cast<std::size_t>(y) * rowSamples;
        if (image.packed()) {
          uint16_t* dst = widened.data() + static_cast<std::size_t>(j) * rowSamples;
          std::copy(image.bytes.begin() + first, image.bytes.begin() + first + rowSamples, dst);
          rowCodes[j] = dst;
        } else {
          rowCodes[j] = image.codes.data() + first;
        }
      }
      auto codesAt = [&](std::size_t j, int x) { return rowCodes[j] + static_cast<std::size_t>(x) * nc; };
      std::vector<const std::uint8_t*> coverRow(exposures), motionAt(exposures);
      bool weighted = false;
      for (int j = 0; j < exposures; ++j) {
        coverRow[j] = coverageRow(j, y);
        motionAt[j] = motionRow(j, y);
        weighted |= coverRow[j] || motionAt[j];
      }
      auto frameWeight = [&](std::size_t j, int x) -> float {
        if (coverRow[j] && !coverRow[j][x]) return 0.0f;
        return motionAt[j] ? 1.0f - static_cast<float>(motionAt[j][x]) / 255.0f : 1.0f;
      };
      // Per-pixel accumulators: registers for three channels, a vector for any count.
      using Floats = std::conditional_t<(kFixed > 0), std::array<float, (kFixed > 0 ? kFixed : 1)>, std::vector<float>>;
      using Ints = std::conditional_t<(kFixed > 0), std::array<int, (kFixed > 0 ? kFixed : 1)>, std::vector<int>>;
      Floats num{}, den{};
      Ints lowest{};  // the lowest code each channel was measured at
      if constexpr (kFixed == 0) {
        num.resize(nc);
        den.resize(nc);
        lowest.resize(nc);
      }
      for (int x = 0; x < width; ++x) {
        std::fill(num.begin(), num.end(), 0.0f);
        std::fill(den.begin(), den.end(), 0.0f);
        std::fill(lowest.begin(), lowest.end(), std::numeric_limits<int>::max());
        float* o = out.pixel(x, y);
        // The shortest and longest exposures that cover the pixel (alpha masks); none: 0.
        std::size_t shortest = order.front(), longest = order.back();
        if (weighted) {
          std::size_t first = 0, last = order.size();
          while (first < order.size() && frameWeight(order[first], x) == 0.0f) ++first;
          if (first == order.size()) {
            std::fill(o, o + nc, 0.0f);
            ++uncoveredRows[y];
            continue;
          }
          while (frameWeight(order[last - 1], x) == 0.0f) --last;
          shortest = order[first];
          longest = order[last - 1];
        }
        bool any = false;
        for (int j = 0; j < exposures; ++j) {
          const float wf = weighted ? frameWeight(j, x) : 1.0f;
          if (wf == 0.0f) continue;
          const uint16_t* z = codesAt(j, x);
          // Clipped in any channel: dropped for all channels.
          if (!detail::wellExposed(z, levels, nc)) continue;
          any = true;
          for (int c = 0; c < nc; ++c) {
            const float wz = wf * w[c * codes + z[c]];
            num[c] += wz * (g[c * codes + z[c]] - logT[j]);
            den[c] += wz;
          }
        }
        if (!any) {
          // No frame has every channel in range, which happens for strongly coloured light (a
          // sun whose blue is 10 stops under its red is black in blue where red is unclipped):
          // merge each channel over the frames where it alone is in range, leaving out frames
          // where another channel is saturated (clipping can bleed across channels); a channel
          // at black there carries no information about the others.
          for (int j = 0; j < exposures; ++j) {
            const float wf = weighted ? frameWeight(j, x) : 1.0f;
            if (wf == 0.0f) continue;
            const uint16_t* z = codesAt(j, x);
            bool clipped = false;
            for (int c = 0; c < nc; ++c) clipped |= z[c] >= levels.saturation[c];
            if (clipped) continue;
            for (int c = 0; c < nc; ++c) {
              if (z[c] <= levels.black[c]) continue;
              const float wz = wf * w[c * codes + z[c]];
              num[c] += wz * (g[c * codes + z[c]] - logT[j]);
              den[c] += wz;
              lowest[c] = std::min<int>(lowest[c], z[c]);
            }
          }
        }
        bool measured = true;
        for (int c = 0; c < nc; ++c) measured &= den[c] > 0;
        std::size_t fallback = longest;
        if (!measured) {
          // Not measured anywhere: saturated in the shortest exposure gives its (lower-bound)
          // value, otherwise it is dark everywhere and the longest exposure's value stands.
          const uint16_t* zs = codesAt(shortest, x);
          bool saturated = false;
          for (int c = 0; c < nc; ++c) saturated |= zs[c] >= levels.saturation[c];
          fallback = saturated ? shortest : longest;
          ++(saturated ? saturatedRows : darkRows)[y];
        }
        // Clipped in the shortest exposure (so in every one): each channel is a lower bound when
        // it is clipped or measured only in the top band; when every channel is, the pixel (a
        // lamp's core) is a lower bound whose hue is unknown, and it is given the largest of the
        // channels' bounds in each channel (neutral) instead of the tint that the bounds' ratios
        // would invent. A channel measured below the top band (a sun's blue under its clipped
        // red) is a real measurement: the pixel keeps its per-channel values.
        bool allBounds = false;
        if (!any) {
          const uint16_t* zs = codesAt(shortest, x);
          bool clipped = false;
          for (int c = 0; c < nc; ++c) clipped |= zs[c] >= levels.saturation[c];
          allBounds = clipped;
          for (int c = 0; c < nc && allBounds; ++c)
            allBounds = (den[c] > 0 ? lowest[c] : zs[c]) >= topBand[c];
        }
        float bound = -maxLog;
        for (int c = 0; c < nc; ++c) {
          float logE;
          if (den[c] > 0) {
            logE = num[c] / den[c];
          } else {
            const uint16_t zc = codesAt(fallback, x)[c];
            logE = g[c * codes + zc] - logT[fallback];
          }
          o[c] = std::exp(std::clamp(logE, -maxLog, maxLog));
          bound = std::max(bound, std::clamp(logE, -maxLog, maxLog));
        }
        if (allBounds) {
          for (int c = 0; c < nc; ++c) o[c] = std::exp(bound);
          ++neutralRows[y];
        }
      }
    });
  };
  if (channels == 3) {
    mergeRows(std::integral_constant<int, 3>{});
  } else {
    mergeRows(std::integral_constant<int, 0>{});
  }
  if (report) {
    report->saturatedEverywhere = 0;
    report->darkEverywhere = 0;
    report->neutralLowerBounds = 0;
    report->uncovered = 0;
    for (int y = 0; y < height; ++y) {
      report->uncovered += uncoveredRows[y];
      report->neutralLowerBounds += neutralRows[y];
      report->saturatedEverywhere += saturatedRows[y];
      report->darkEverywhere += darkRows[y];
    }
  }
  return out;
}

}  // namespace probe
