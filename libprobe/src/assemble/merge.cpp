#include "probe/assemble/merge.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <memory>
#include <string>
#include <type_traits>

#include "probe/core/error.h"
#include "response_detail.h"

namespace probe {

namespace {

// The merge weight of code z: Debevec's hat between the levels found in the data (0 at and
// beyond them). A precision weight (1 / g'(z)^2, which is optimal for noise constant in code
// values) predicted held-out Memorial frames worse on the darkest frames, where film grain is
// not constant in codes; the hat is robust to both.
double mergeWeight(const SensorLevels& levels, int channel, int z) {
  return detail::hat(z, levels.black[channel], levels.saturation[channel]);
}

}  // namespace

struct Merger::State {
  const Bracket& bracket;
  const SensorLevels& levels;
  const FrameMasks* motion;  // null: no masks
  int threads;
  int channels, codes, exposures, width, height;
  // Look-up tables: g and weight per channel and code, ln t per exposure.
  std::vector<float> g, w, logT;
  std::vector<std::size_t> order;  // the exposures, shortest first
  std::vector<int> topBand;
  bool allPacked = true, allWide = true;
  // Per row: the pixels counted in each of the report's classes.
  std::vector<std::uint64_t> saturatedRows, darkRows, neutralRows, sharedRows, uncoveredRows;

  State(const Bracket& b, const ResponseCurve& curve, const SensorLevels& l,
        const FrameMasks& masks, const std::vector<double>& times, int n)
      : bracket(b), levels(l), motion(masks.empty() ? nullptr : &masks), threads(n) {
    validateBracket(bracket);
    channels = bracket.channels();
    if (curve.channels() != channels)
      throw Error("the response has " + std::to_string(curve.channels()) +
                  " channels, the images " + std::to_string(channels));
    if (curve.bits != bracket.bits())
      throw Error("the response is for " + std::to_string(curve.bits) +
                  "-bit codes, the images are " + std::to_string(bracket.bits()) + "-bit");
    codes = bracket.maxCode() + 1;
    exposures = static_cast<int>(bracket.size());
    width = bracket.width();
    height = bracket.height();
    g.resize(static_cast<std::size_t>(channels) * codes);
    w.resize(g.size());
    for (int c = 0; c < channels; ++c)
      for (int z = 0; z < codes; ++z) {
        g[c * codes + z] = static_cast<float>(curve.g(c, z));
        w[c * codes + z] = static_cast<float>(mergeWeight(levels, c, z));
      }
    if (!times.empty() && times.size() != bracket.size())
      throw Error("merge: " + std::to_string(times.size()) + " exposures for " +
                  std::to_string(bracket.size()) + " images");
    const std::vector<double>& t = times.empty() ? bracket.exposures : times;
    logT.resize(exposures);
    for (int j = 0; j < exposures; ++j) logT[j] = static_cast<float>(std::log(t[j]));
    order = byExposure(t);
    if (motion) {
      if (motion->size() != bracket.size())
        throw Error("merge: " + std::to_string(motion->size()) + " motion masks for " +
                    std::to_string(bracket.size()) + " images");
      for (const std::vector<std::uint8_t>& m : *motion)
        if (!m.empty() && m.size() != bracket.images.front().pixelCount())
          throw Error("merge: a motion mask does not match the images' size");
    }
    // The top band (detail::edgeBandCodes): where a code is, in truth, clipped as well.
    topBand.resize(channels);
    for (int c = 0; c < channels; ++c)
      topBand[c] = levels.saturation[c] - detail::edgeBandCodes(levels, c);
    for (const CodeImage& image : bracket.images) {
      allPacked &= image.packed();
      allWide &= !image.packed();
    }
    saturatedRows.assign(height, 0);
    darkRows.assign(height, 0);
    neutralRows.assign(height, 0);
    sharedRows.assign(height, 0);
    uncoveredRows.assign(height, 0);
  }

  // Coverage and motion as one weight per image and pixel (0 leaves the image out), read per
  // row: the rows of the frames' coverage and motion masks, null where a frame has none or its
  // row is all covered and still (then the row is merged as if unweighted, the common case).
  const std::uint8_t* coverageRow(std::size_t j, int y) const {
    if (j >= bracket.coverage.size() || bracket.coverage[j].empty()) return nullptr;
    const std::uint8_t* row = bracket.coverage[j].data() + static_cast<std::size_t>(y) * width;
    return std::all_of(row, row + width, [](std::uint8_t v) { return v != 0; }) ? nullptr : row;
  }
  const std::uint8_t* motionRow(std::size_t j, int y) const {
    if (!motion || (*motion)[j].empty()) return nullptr;
    const std::uint8_t* row = (*motion)[j].data() + static_cast<std::size_t>(y) * width;
    return std::all_of(row, row + width, [](std::uint8_t v) { return v == 0; }) ? nullptr : row;
  }

  // One row, codes of type Code (the frames' own storage, or all widened to 16 bits when that is
  // mixed), kFixed channels (0: any count).
  template <int kFixed, typename Code>
  void mergeRow(int y, const std::vector<const Code*>& rowCodes, float* out);

  template <int kFixed>
  void mergeRows(int y0, int y1, float* out);
};

template <int kFixed, typename Code>
void Merger::State::mergeRow(int y, const std::vector<const Code*>& rowCodes, float* outRow) {
  const int nc = kFixed > 0 ? kFixed : channels;
  // The largest ln E a float holds with room to spare.
  const float maxLog = std::log(std::numeric_limits<float>::max()) - 1.0f;
  auto codesAt = [&](std::size_t j, int x) {
    return rowCodes[j] + static_cast<std::size_t>(x) * nc;
  };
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
  using Floats = std::conditional_t<(kFixed > 0), std::array<float, (kFixed > 0 ? kFixed : 1)>,
                                    std::vector<float>>;
  using Ints = std::conditional_t<(kFixed > 0), std::array<int, (kFixed > 0 ? kFixed : 1)>,
                                  std::vector<int>>;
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
    float* o = outRow + static_cast<std::size_t>(x) * nc;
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
    // Clipped in some channel in the shortest exposure that covers the pixel: clipped there in
    // every exposure (a longer one saw more light), and every longer frame is left out as the
    // rule below leaves out a frame with a clipped channel. Decided here, on the shortest frame:
    // JPEG's ringing round a clipped area dips a longer frame's codes under the level now and
    // then, which would let it in as a measurement. Not where the shortest frame's colour is
    // impossible (detail::possibleColour; estimateLevels and the deghosting leave it out too).
    const Code* zs = codesAt(shortest, x);
    bool saturatedShortest = false;
    for (int c = 0; c < nc; ++c) saturatedShortest |= zs[c] >= levels.saturation[c];
    const bool clippedShortest = saturatedShortest && detail::possibleColour(zs, nc, codes - 1);
    bool any = false;
    if (!clippedShortest) {
      for (int j = 0; j < exposures; ++j) {
        const float wf = weighted ? frameWeight(j, x) : 1.0f;
        if (wf == 0.0f) continue;
        const Code* z = codesAt(j, x);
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
          const Code* z = codesAt(j, x);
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
    }
    bool measured = true;
    for (int c = 0; c < nc; ++c) measured &= den[c] > 0;
    std::size_t fallback = longest;
    if (!measured) {
      // Not measured anywhere: saturated in the shortest exposure gives its (lower-bound)
      // value, otherwise it is dark everywhere and the longest exposure's value stands.
      fallback = saturatedShortest ? shortest : longest;
      ++(saturatedShortest ? saturatedRows : darkRows)[y];
    }
    // Clipped in the shortest exposure (so in every one): each channel is a lower bound when
    // it is clipped or measured only in the top band; when every channel is, the pixel (a
    // lamp's core) is a lower bound whose hue is unknown, and it is given the largest of the
    // channels' bounds in each channel (neutral) instead of the tint that the bounds' ratios
    // would invent. A channel measured below the top band (a sun's blue under its clipped
    // red) is a real measurement: the pixel keeps its per-channel values.
    bool allBounds = false, someBounds = false;
    if (!any) {
      allBounds = someBounds = saturatedShortest;
      for (int c = 0; c < nc && allBounds; ++c)
        allBounds = (den[c] > 0 ? lowest[c] : zs[c]) >= topBand[c];
    }
    float bound = -maxLog;
    for (int c = 0; c < nc; ++c) {
      float logE;
      if (den[c] > 0) {
        logE = num[c] / den[c];
      } else {
        const int zc = codesAt(fallback, x)[c];
        logE = g[c * codes + zc] - logT[fallback];
      }
      o[c] = std::exp(std::clamp(logE, -maxLog, maxLog));
      bound = std::max(bound, std::clamp(logE, -maxLog, maxLog));
    }
    if (allBounds) {
      for (int c = 0; c < nc; ++c) o[c] = std::exp(bound);
      ++neutralRows[y];
    } else if (someBounds) {
      // Some channels clipped (or only in the top band) in every exposure, others measured: the
      // clipped ones share one lower bound (their largest), and a measured channel is never above
      // a clipped one (a clipped channel is at least as bright as the light that clipped it, and
      // the channels clip at one light where the response's gauges agree), so the bound is at
      // least the largest measured value.
      float shared = 0;
      for (int c = 0; c < nc; ++c) shared = std::max(shared, o[c]);
      for (int c = 0; c < nc; ++c)
        if (zs[c] >= topBand[c]) o[c] = shared;
      ++sharedRows[y];
    }
  }
}

template <int kFixed>
void Merger::State::mergeRows(int y0, int y1, float* out) {
  const std::size_t rowSamples = static_cast<std::size_t>(width) * channels;
  detail::parallelFor(y1 - y0, threads, [&](int i) {
    const int y = y0 + i;
    const std::size_t first = static_cast<std::size_t>(y) * rowSamples;
    float* outRow = out + static_cast<std::size_t>(i) * rowSamples;
    // Every frame's codes read where they are, in their own type.
    if (allPacked) {
      std::vector<const std::uint8_t*> rowCodes(exposures);
      for (int j = 0; j < exposures; ++j) rowCodes[j] = bracket.images[j].bytes.data() + first;
      mergeRow<kFixed>(y, rowCodes, outRow);
      return;
    }
    if (allWide) {
      std::vector<const std::uint16_t*> rowCodes(exposures);
      for (int j = 0; j < exposures; ++j) rowCodes[j] = bracket.images[j].codes.data() + first;
      mergeRow<kFixed>(y, rowCodes, outRow);
      return;
    }
    // Packed and wide frames mixed: the row's packed codes widened into a buffer of the
    // thread's own (reused: fresh memory is what costs here), wide ones in place.
    thread_local std::vector<std::uint16_t> widened;
    widened.resize(static_cast<std::size_t>(exposures) * rowSamples);
    std::vector<const std::uint16_t*> rowCodes(exposures);
    for (int j = 0; j < exposures; ++j) {
      const CodeImage& image = bracket.images[j];
      if (image.packed()) {
        std::uint16_t* dst = widened.data() + static_cast<std::size_t>(j) * rowSamples;
        std::copy(image.bytes.begin() + first, image.bytes.begin() + first + rowSamples, dst);
        rowCodes[j] = dst;
      } else {
        rowCodes[j] = image.codes.data() + first;
      }
    }
    mergeRow<kFixed>(y, rowCodes, outRow);
  });
}

Merger::Merger(const Bracket& bracket, const ResponseCurve& curve, const SensorLevels& levels,
               const FrameMasks& motion, const std::vector<double>& exposures, int threads)
    : state_(std::make_unique<State>(bracket, curve, levels, motion, exposures, threads)) {}

Merger::~Merger() = default;

int Merger::width() const noexcept { return state_->width; }
int Merger::height() const noexcept { return state_->height; }
int Merger::channels() const noexcept { return state_->channels; }

void Merger::merge(int y0, int y1, float* out) {
  if (y0 < 0 || y1 > state_->height || y0 > y1)
    throw Error("merge: rows " + std::to_string(y0) + ".." + std::to_string(y1) + " outside 0.." +
                std::to_string(state_->height));
  // The pixel loop, compiled for three channels (nearly every bracket: the loops over channels
  // unroll) and for any count.
  if (state_->channels == 3) {
    state_->mergeRows<3>(y0, y1, out);
  } else {
    state_->mergeRows<0>(y0, y1, out);
  }
}

MergeReport Merger::report() const {
  MergeReport report;
  for (int y = 0; y < state_->height; ++y) {
    report.uncovered += state_->uncoveredRows[y];
    report.neutralLowerBounds += state_->neutralRows[y];
    report.sharedLowerBounds += state_->sharedRows[y];
    report.saturatedEverywhere += state_->saturatedRows[y];
    report.darkEverywhere += state_->darkRows[y];
  }
  return report;
}

Image mergeExposures(const Bracket& bracket, const ResponseCurve& curve, const SensorLevels& levels,
                     const FrameMasks& motion, MergeReport* report, int threads) {
  Merger merger(bracket, curve, levels, motion, {}, threads);
  Image out(merger.width(), merger.height(), merger.channels());
  merger.merge(0, merger.height(), out.pixels.data());
  if (report) *report = merger.report();
  return out;
}

}  // namespace probe
