#include "probe/assemble/merge.h"

#include <algorithm>
#include <cmath>
#include <limits>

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
  // Coverage and motion as one weight per image and pixel: 0 leaves the image out.
  auto frameWeight = [&](std::size_t j, std::size_t p) -> float {
    if (!bracket.covered(j, p)) return 0.0f;
    if (!motion || (*motion)[j].empty()) return 1.0f;
    return 1.0f - static_cast<float>((*motion)[j][p]) / 255.0f;
  };
  const bool weighted = !bracket.coverage.empty() || motion;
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
  detail::parallelFor(height, options.threads, [&](int y) {
    std::vector<float> num(channels), den(channels);
    std::vector<int> lowest(channels);  // the lowest code each channel was measured at
    for (int x = 0; x < width; ++x) {
      const std::size_t p = static_cast<std::size_t>(y) * width + x;
      std::fill(num.begin(), num.end(), 0.0f);
      std::fill(den.begin(), den.end(), 0.0f);
      std::fill(lowest.begin(), lowest.end(), std::numeric_limits<int>::max());
      float* o = out.pixel(x, y);
      // The shortest and longest exposures that cover the pixel (alpha masks); none: 0.
      std::size_t shortest = order.front(), longest = order.back();
      if (weighted) {
        std::size_t first = 0, last = order.size();
        while (first < order.size() && frameWeight(order[first], p) == 0.0f) ++first;
        if (first == order.size()) {
          std::fill(o, o + channels, 0.0f);
          ++uncoveredRows[y];
          continue;
        }
        while (frameWeight(order[last - 1], p) == 0.0f) --last;
        shortest = order[first];
        longest = order[last - 1];
      }
      bool any = false;
      for (int j = 0; j < exposures; ++j) {
        const float wf = frameWeight(j, p);
        if (wf == 0.0f) continue;
        const uint16_t* z = bracket.images[j].codes.data() + p * channels;
        // Clipped in any channel: dropped for all channels.
        if (!detail::wellExposed(z, levels, channels)) continue;
        any = true;
        for (int c = 0; c < channels; ++c) {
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
          const float wf = frameWeight(j, p);
          if (wf == 0.0f) continue;
          const uint16_t* z = bracket.images[j].codes.data() + p * channels;
          bool clipped = false;
          for (int c = 0; c < channels; ++c) clipped |= z[c] >= levels.saturation[c];
          if (clipped) continue;
          for (int c = 0; c < channels; ++c) {
            if (z[c] <= levels.black[c]) continue;
            const float wz = wf * w[c * codes + z[c]];
            num[c] += wz * (g[c * codes + z[c]] - logT[j]);
            den[c] += wz;
            lowest[c] = std::min<int>(lowest[c], z[c]);
          }
        }
      }
      bool measured = true;
      for (int c = 0; c < channels; ++c) measured &= den[c] > 0;
      std::size_t fallback = longest;
      if (!measured) {
        // Not measured anywhere: saturated in the shortest exposure gives its (lower-bound)
        // value, otherwise it is dark everywhere and the longest exposure's value stands.
        const uint16_t* zs = bracket.images[shortest].codes.data() + p * channels;
        bool saturated = false;
        for (int c = 0; c < channels; ++c) saturated |= zs[c] >= levels.saturation[c];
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
        const uint16_t* zs = bracket.images[shortest].codes.data() + p * channels;
        bool clipped = false;
        for (int c = 0; c < channels; ++c) clipped |= zs[c] >= levels.saturation[c];
        allBounds = clipped;
        for (int c = 0; c < channels && allBounds; ++c)
          allBounds = (den[c] > 0 ? lowest[c] : zs[c]) >= topBand[c];
      }
      float bound = -maxLog;
      for (int c = 0; c < channels; ++c) {
        float logE;
        if (den[c] > 0) {
          logE = num[c] / den[c];
        } else {
          const uint16_t zc = bracket.images[fallback].codes[p * channels + c];
          logE = g[c * codes + zc] - logT[fallback];
        }
        o[c] = std::exp(std::clamp(logE, -maxLog, maxLog));
        bound = std::max(bound, std::clamp(logE, -maxLog, maxLog));
      }
      if (allBounds) {
        for (int c = 0; c < channels; ++c) o[c] = std::exp(bound);
        ++neutralRows[y];
      }
    }
  });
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
