// Helpers shared by the response solvers, the sampler and the merge (not public API).
#pragma once

#include <algorithm>
#include <array>
#include <cassert>
#include <cmath>
#include <cstdint>
#include <vector>

#include "../core/parallel.h"
#include "probe/assemble/bracket.h"
#include "probe/assemble/response.h"

namespace probe::detail {

// The rows a pass reads when it needs only a subset of a big frame's pixels (the levels, the
// exposure-order check): every rowStride-th row, whole. A regular stride of pixels within rows
// reads every cache line of the frame (every 11th pixel of a 12 MP frame is 33 bytes apart),
// so it costs a full pass; whole rows cost their share.
struct SampledRows {
  int rowStride = 1, count = 0;  // count rows: 0, rowStride, 2 rowStride, ...
  SampledRows(int height, int stride)
      : rowStride(std::max(1, stride)), count((height + rowStride - 1) / rowStride) {}
  int row(int i) const { return i * rowStride; }
};

// Per sampled row (in order) and pixel, 1 where the codes are identical in every exposure (not
// measurements), computed in parallel over the rows.
std::vector<std::uint8_t> constantPixels(const Bracket& bracket, const SampledRows& rows,
                                         int threads);

// The coverage a response solve reads: the bracket's (Bracket::coverage) less the pixels the
// caller excluded (recoverResponseDebevec's `excluded`). Without exclusions it refers to the
// bracket's masks; with them it holds the combined ones: for a frame with an exclusion mask, its
// coverage (all 1 where it has none) set to 0 wherever the mask is nonzero.
class SolveCoverage {
 public:
  SolveCoverage(const Bracket& bracket, const FrameMasks& excluded) : masks_(&bracket.coverage) {
    if (excluded.empty()) return;
    combined_ = bracket.coverage;
    combined_.resize(bracket.size());
    for (std::size_t j = 0; j < bracket.size() && j < excluded.size(); ++j) {
      const std::vector<std::uint8_t>& mask = excluded[j];
      if (mask.empty()) continue;
      if (combined_[j].empty()) combined_[j].assign(mask.size(), 1);
      for (std::size_t p = 0; p < mask.size(); ++p)
        if (mask[p]) combined_[j][p] = 0;
    }
    masks_ = &combined_;
  }
  SolveCoverage(const SolveCoverage&) = delete;
  SolveCoverage& operator=(const SolveCoverage&) = delete;
  const FrameMasks& masks() const { return *masks_; }
  // Whether frame j has a mask at all (else it covers every pixel).
  bool masked(std::size_t j) const { return j < masks_->size() && !(*masks_)[j].empty(); }
  bool covered(std::size_t j, std::size_t pixel) const {
    return !masked(j) || (*masks_)[j][pixel] != 0;
  }

 private:
  FrameMasks combined_;
  const FrameMasks* masks_;
};

// refineExposuresWithCurve on the coverage a solve reads, from `exposures` (one per image) in
// place of the bracket's.
std::vector<double> refineExposuresWithCurve(const Bracket& bracket, const SolveCoverage& coverage,
                                             const std::vector<double>& exposures,
                                             const ResponseCurve& curve,
                                             const SensorLevels& levels);

// selectSamplesPerChannel on the coverage a solve reads.
std::vector<std::vector<std::size_t>> selectSamplesPerChannel(const Bracket& bracket,
                                                              const FrameMasks& coverage,
                                                              const SensorLevels& levels, int knots,
                                                              int perCode, int threads);

// Shifts g so that it is 0 at the middle of the black..saturation range.
void setGauge(std::vector<double>& g, int black, int saturation);

// Debevec's hat: 0 at and beyond the levels, 1 at their middle (codes may be fractional: patch
// means).
double hat(double z, int black, int saturation);

// The edge bands of a channel's black..saturation range: codes whose hat weight is at most 0.1,
// the bottom and top 5 % of the range the data shows (codes 243..254 of 0..255 at the top). The
// response is least reliable there: the merge's top band (a code a few levels under saturation
// is, in truth, clipped as well: the camera's shoulder, JPEG rounding, white balance gains
// applied after clipping) and the deghosting's toe (noise that is quantisation and the black
// level's clipping, not a normal's). The band's width in codes, from either level.
inline int edgeBandCodes(const SensorLevels& levels, int channel) {
  constexpr double kEdgeBandWeight = 0.1;
  return static_cast<int>(
      std::floor(kEdgeBandWeight * 0.5 * (levels.saturation[channel] - levels.black[channel])));
}

// One channel at code 0 beside another at the top code: an impossible colour, not a
// measurement (the Memorial scans' pure-blue borders, which move from frame to frame).
template <typename Code>
inline bool possibleColour(const Code* z, int channels, int top) {
  bool zero = false, full = false;
  for (int c = 0; c < channels; ++c) {
    zero |= z[c] == 0;
    full |= z[c] == top;
  }
  return !(zero && full);
}

// Every channel of the pixel strictly between its black and saturation levels: the one test of
// "well exposed" that sampling, the merge and the bracket check share. The levels as plain
// arrays, for hot loops that keep them in locals (deghosting's noise model).
template <typename Code>
inline bool wellExposed(const Code* z, const int* black, const int* saturation, int channels) {
  for (int c = 0; c < channels; ++c)
    if (z[c] <= black[c] || z[c] >= saturation[c]) return false;
  return true;
}
template <typename Code>
inline bool wellExposed(const Code* z, const SensorLevels& levels, int channels) {
  return wellExposed(z, levels.black.data(), levels.saturation.data(), channels);
}

// One pixel's codes as 16-bit, whichever storage its frame has (CodeImage::packed): in place
// for wide frames, copied for packed ones. data() lives as long as the object (a temporary in a
// call's arguments lives through the call). At most kMaxPixelChannels channels (assert).
constexpr int kMaxPixelChannels = 16;
class PixelCodes {
 public:
  PixelCodes(const CodeImage& image, std::size_t pixel, int channels) {
    assert(channels <= kMaxPixelChannels);
    if (image.packed()) {
      for (int c = 0; c < channels; ++c) buffer_[c] = image.bytes[pixel * channels + c];
      data_ = buffer_.data();
    } else {
      data_ = image.codes.data() + pixel * channels;
    }
  }
  PixelCodes(const PixelCodes&) = delete;
  PixelCodes& operator=(const PixelCodes&) = delete;
  const uint16_t* data() const { return data_; }

 private:
  std::array<uint16_t, kMaxPixelChannels> buffer_;
  const uint16_t* data_ = nullptr;
};

}  // namespace probe::detail
