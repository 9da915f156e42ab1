// What deghost.cpp (the motion test) and noise_model.cpp (the noise model and the reference
// choice) share: predictions through the response, the agreement bands, the detection grid and
// its cells' codes, and the checks of the inputs. Internal to assemble/.
#pragma once

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <limits>
#include <opencv2/core.hpp>
#include <string>
#include <vector>

#include "probe/assemble/deghost.h"
#include "probe/core/error.h"
#include "response_detail.h"

namespace probe::detail::deghost {

// A bin needs this many residuals for its median to be trusted; fewer and it borrows.
constexpr std::uint64_t kMinBinSamples = 50;
// Residuals measured per frame at most (cells of a sub-grid): a median of that many is as good as
// one of all of them.
constexpr std::size_t kNoiseSamplesPerFrame = 65536;

// Predictions through the response: frame b's (fractional) code of the light that gave code z
// in frame a. Tabulated per pair of frames for up to 12-bit codes (a binary search per sample
// was most of the time), searched for deeper ones.
class Response {
 public:
  // exposures: the frames' relative exposures, one per frame.
  Response(const ResponseCurve& curve, const std::vector<double>& exposures)
      : curve_(curve),
        codes_(curve.codes()),
        channels_(curve.channels()),
        frames_(static_cast<int>(exposures.size())) {
    for (double t : exposures) logT_.push_back(std::log(t));
    if (codes_ > kMaxTabulated) return;
    table_.resize(static_cast<std::size_t>(frames_) * frames_ * channels_ * codes_);
    for (int c = 0; c < channels_; ++c) {
      const std::vector<double>& g = curve.logExposure[c];
      const bool sorted = std::is_sorted(g.begin(), g.end());
      for (int a = 0; a < frames_; ++a)
        for (int b = 0; b < frames_; ++b) {
          if (!sorted) {
            for (int z = 0; z < codes_; ++z)
              table_[index(a, b, c, z)] = static_cast<float>(search(a, b, c, z));
            continue;
          }
          // ResponseCurve::code's search, as one sweep: the values g(z) + shift rise with z, so
          // the first knot above each is found after the last one's.
          std::size_t hi = 0;
          for (int z = 0; z < codes_; ++z) {
            const double value = g[z] + logT_[b] - logT_[a];  // as search() adds it
            double code;
            if (value <= g.front()) {
              code = 0.0;
            } else if (value >= g.back()) {
              code = static_cast<double>(g.size() - 1);
            } else {
              while (g[hi] <= value) ++hi;  // upper_bound: the first knot above the value
              const std::size_t lo = hi - 1;
              const double span = g[hi] - g[lo];
              code = static_cast<double>(lo) + (span > 0 ? (value - g[lo]) / span : 0.0);
            }
            table_[index(a, b, c, z)] = static_cast<float>(code);
          }
        }
    }
  }
  int codes() const { return codes_; }
  double predict(int a, int b, int c, int z) const {
    return table_.empty() ? search(a, b, c, z) : table_[index(a, b, c, z)];
  }

 private:
  static constexpr int kMaxTabulated = 4096;
  std::size_t index(int a, int b, int c, int z) const {
    return ((static_cast<std::size_t>(a) * frames_ + b) * channels_ + c) * codes_ + z;
  }
  double search(int a, int b, int c, int z) const {
    return curve_.code(c, curve_.g(c, z) + logT_[b] - logT_[a]);
  }
  const ResponseCurve& curve_;
  int codes_, channels_, frames_;
  std::vector<double> logT_;
  std::vector<float> table_;
};

// The codes of a frame within `limit` of an expected code: [lo, hi], integers (codes are), so
// that a test of |z - expected| <= limit is two integer comparisons. lo > hi: none.
struct Band {
  int lo = 0, hi = -1;
  bool holds(int z) const { return z >= lo && z <= hi; }
};
inline Band bandAround(double expected, double limit, int top) {
  Band band;
  band.lo = std::max(0, static_cast<int>(std::ceil(expected - limit)));
  band.hi = std::min(top, static_cast<int>(std::floor(expected + limit)));
  return band;
}

// Frame b's codes in channel c that agree with code z of frame a (detectMotion's test, stated
// in deghost.h): tabulated per pair of frames for up to 12-bit codes, computed for deeper ones.
class Agreement {
 public:
  Agreement(const Response& response, const NoiseModel& noise, const SensorLevels& levels, double k,
            int frames, int channels, int top, int threads)
      : response_(response),
        noise_(noise),
        levels_(levels),
        k_(k),
        frames_(frames),
        channels_(channels),
        codes_(response.codes()),
        top_(top) {
    if (codes_ > kMaxTabulated) return;
    table_.resize(static_cast<std::size_t>(frames_) * frames_ * channels_ * codes_);
    detail::parallelFor(frames_, threads, [&](int a) {
      for (int b = 0; b < frames_; ++b) {
        if (noise_.sigma[b].empty()) continue;  // the reference: never compared
        for (int c = 0; c < channels_; ++c)
          for (int z = 0; z < codes_; ++z) table_[index(a, b, c, z)] = compute(a, b, c, z);
      }
    });
  }
  Band band(int a, int b, int c, int z) const {
    return table_.empty() ? compute(a, b, c, z) : table_[index(a, b, c, z)];
  }

 private:
  static constexpr int kMaxTabulated = 4096;
  std::size_t index(int a, int b, int c, int z) const {
    return ((static_cast<std::size_t>(a) * frames_ + b) * channels_ + c) * codes_ + z;
  }
  Band compute(int a, int b, int c, int z) const {
    const int black = levels_.black[c], saturation = levels_.saturation[c];
    // A clipped code is a bound at its level: the prediction is made from the level.
    const int from = std::clamp<int>(z, black, saturation);
    const double expected = std::clamp(response_.predict(a, b, c, from), static_cast<double>(black),
                                       static_cast<double>(saturation));
    if (z >= saturation || z <= black) {
      // A bound is exact (clipping happens at one light level), while the reference's own
      // codes next to it predict poorly (the response's shoulder and toe): the bound is held
      // to the frame's spread where the reference still measures well.
      const double limit = k_ * noise_.boundSigma(b, c, expected);
      Band band = bandAround(expected, limit, top_);
      if (z >= saturation)
        band.hi = top_;  // at least this bright
      else
        band.lo = 0;  // at most this dark
      return band;
    }
    return bandAround(expected, k_ * noise_.at(b, c, expected), top_);
  }
  const Response& response_;
  const NoiseModel& noise_;
  const SensorLevels& levels_;
  double k_;
  int frames_, channels_, codes_, top_;
  std::vector<Band> table_;
};

// Motion is looked for on a grid of every s-th pixel, s = floor(sqrt(pixels / 2^20)): every
// pixel up to about 2 MP, every third of a 12 MP phone frame. Moving things are people, cars
// and branches, tens of pixels across at that size, and their masks are closed, dilated and
// feathered over more than s pixels anyway: the full-resolution pass cost 20 s on nine 12 MP
// frames, the grid's under 2.
struct DetectionGrid {
  int step = 1, width = 0, height = 0;  // the grid's size
  int fullWidth = 0, fullHeight = 0;
  DetectionGrid(int w, int h) : fullWidth(w), fullHeight(h) {
    const double pixels = static_cast<double>(w) * h;
    step = std::max(1, static_cast<int>(std::floor(std::sqrt(pixels / 1048576.0))));
    width = (w + step - 1) / step;
    height = (h + step - 1) / step;
  }
  // The full-resolution pixel a grid cell samples: the centre of its step x step block.
  std::size_t pixel(int gx, int gy) const {
    const int x = std::min(gx * step + step / 2, fullWidth - 1);
    const int y = std::min(gy * step + step / 2, fullHeight - 1);
    return static_cast<std::size_t>(y) * fullWidth + x;
  }
};

// Each frame's codes (and coverage) at the detection grid's cells, in grid order: the frames'
// own storage when the grid is every pixel, compact copies otherwise, made in one pass. Every
// step below reads the grid several times per frame, and a 12 MP frame's grid pixels are spread
// over a third of its 36 MB (every third row): from the frames themselves the passes were bound
// by memory traffic, not arithmetic.
class GridCodes {
 public:
  GridCodes(const Bracket& bracket, const DetectionGrid& grid, int threads)
      : channels_(bracket.channels()), cells_(static_cast<std::size_t>(grid.width) * grid.height) {
    const int frames = static_cast<int>(bracket.size());
    byteView_.assign(frames, nullptr);
    wideView_.assign(frames, nullptr);
    coverageView_.assign(frames, nullptr);
    auto covers = [&](int j) {
      return j < static_cast<int>(bracket.coverage.size()) && !bracket.coverage[j].empty();
    };
    if (grid.step == 1) {
      for (int j = 0; j < frames; ++j) {
        const CodeImage& image = bracket.images[j];
        if (image.packed())
          byteView_[j] = image.bytes.data();
        else
          wideView_[j] = image.codes.data();
        if (covers(j)) coverageView_[j] = bracket.coverage[j].data();
      }
      return;
    }
    // One block per storage for all frames (36 MB for nine 12 MP frames): blocks this large are
    // mapped for themselves and go back to the system when freed, where one per frame was kept
    // in the heap through the merge that follows.
    const std::size_t values = cells_ * channels_;
    int packed = 0, wide = 0, covered = 0;
    for (int j = 0; j < frames; ++j) {
      (bracket.images[j].packed() ? packed : wide) += 1;
      covered += covers(j);
    }
    bytes_.resize(packed * values);
    wide_.resize(wide * values);
    coverage_.resize(covered * cells_);
    std::vector<std::uint8_t*> bytesOut(frames, nullptr), coverageOut(frames, nullptr);
    std::vector<uint16_t*> wideOut(frames, nullptr);
    packed = wide = covered = 0;
    for (int j = 0; j < frames; ++j) {
      if (bracket.images[j].packed())
        bytesOut[j] = bytes_.data() + values * packed++;
      else
        wideOut[j] = wide_.data() + values * wide++;
      if (covers(j)) coverageOut[j] = coverage_.data() + cells_ * covered++;
      byteView_[j] = bytesOut[j];
      wideView_[j] = wideOut[j];
      coverageView_[j] = coverageOut[j];
    }
    detail::parallelFor(grid.height, threads, [&](int gy) {
      for (int j = 0; j < frames; ++j) {
        const CodeImage& image = bracket.images[j];
        for (int gx = 0; gx < grid.width; ++gx) {
          const std::size_t cell = static_cast<std::size_t>(gy) * grid.width + gx;
          const std::size_t p = grid.pixel(gx, gy);
          if (bytesOut[j])
            std::copy_n(image.bytes.data() + p * channels_, channels_,
                        bytesOut[j] + cell * channels_);
          else
            std::copy_n(image.codes.data() + p * channels_, channels_,
                        wideOut[j] + cell * channels_);
          if (coverageOut[j]) coverageOut[j][cell] = bracket.coverage[j][p];
        }
      }
    });
  }
  std::size_t cells() const { return cells_; }
  bool covered(int j, std::size_t cell) const {
    return !coverageView_[j] || coverageView_[j][cell] != 0;
  }
  // Frame j's storage: its 8-bit codes (null when 16-bit), 16-bit codes (null when 8-bit), and
  // coverage (null: every cell covered); channels() codes a cell, in cell order.
  const std::uint8_t* bytes(int j) const { return byteView_[j]; }
  const uint16_t* wide(int j) const { return wideView_[j]; }
  const std::uint8_t* coverage(int j) const { return coverageView_[j]; }
  // Frame j's cells that are covered and well exposed (detail::wellExposed).
  std::uint64_t wellExposedCount(int j, const SensorLevels& levels) const {
    const int channels = channels_;
    std::uint64_t count = 0;
    const std::uint8_t* coverage = coverageView_[j];
    if (const std::uint8_t* bytes = byteView_[j]) {
      std::vector<std::array<std::uint8_t, 256>> inside(static_cast<std::size_t>(channels));
      for (int c = 0; c < channels; ++c)
        for (int z = 0; z < 256; ++z)
          inside[c][z] = z > levels.black[c] && z < levels.saturation[c];
      if (channels == 3 && !coverage) {  // the usual frame, unrolled
        const std::uint8_t *r = inside[0].data(), *g = inside[1].data(), *b = inside[2].data();
        for (std::size_t cell = 0; cell < cells_; ++cell, bytes += 3)
          count += r[bytes[0]] & g[bytes[1]] & b[bytes[2]];
        return count;
      }
      for (std::size_t cell = 0; cell < cells_; ++cell) {
        const std::uint8_t* z = bytes + cell * channels_;
        std::uint8_t ok = !coverage || coverage[cell] != 0;
        for (int c = 0; c < channels; ++c) ok &= inside[c][z[c]];
        count += ok;
      }
      return count;
    }
    std::array<uint16_t, detail::kMaxPixelChannels> z;
    for (std::size_t cell = 0; cell < cells_; ++cell) {
      if (!covered(j, cell)) continue;
      load(j, cell, z.data());
      count += detail::wellExposed(z.data(), levels, channels);
    }
    return count;
  }
  // Frame j's codes at the cell, as 16-bit, into out (channels values).
  void load(int j, std::size_t cell, uint16_t* out) const {
    if (byteView_[j])
      std::copy_n(byteView_[j] + cell * channels_, channels_, out);
    else
      std::copy_n(wideView_[j] + cell * channels_, channels_, out);
  }

 private:
  int channels_;
  std::size_t cells_;
  std::vector<std::uint8_t> bytes_;  // the copies, frame after frame
  std::vector<uint16_t> wide_;
  std::vector<std::uint8_t> coverage_;
  std::vector<const std::uint8_t*> byteView_;
  std::vector<const uint16_t*> wideView_;
  std::vector<const std::uint8_t*> coverageView_;
};

// detail::PixelCodes holds at most kMaxPixelChannels codes.
inline void checkChannels(const Bracket& bracket) {
  if (bracket.channels() > detail::kMaxPixelChannels)
    throw Error("deghosting handles images of up to " + std::to_string(detail::kMaxPixelChannels) +
                " channels, not " + std::to_string(bracket.channels()));
}

// The top of each channel's toe (detail::edgeBandCodes above black). A reference there carries
// almost no information, so it is not the measure of motion.
inline std::vector<int> toeLevels(const SensorLevels& levels) {
  std::vector<int> toe(levels.black.size());
  for (std::size_t c = 0; c < toe.size(); ++c)
    toe[c] = levels.black[c] + detail::edgeBandCodes(levels, static_cast<int>(c));
  return toe;
}
template <typename Code>
inline bool inToe(const Code* z, const std::vector<int>& toe, int channels) {
  for (int c = 0; c < channels; ++c)
    if (z[c] <= toe[c]) return true;
  return false;
}

inline void checkCurve(const Bracket& bracket, const ResponseCurve& curve) {
  checkChannels(bracket);
  if (curve.channels() != bracket.channels() || curve.bits != bracket.bits())
    throw Error("deghosting: the response is a " + std::to_string(curve.bits) + "-bit, " +
                std::to_string(curve.channels()) + "-channel curve; the images are " +
                std::to_string(bracket.bits()) + "-bit with " + std::to_string(bracket.channels()) +
                " channels");
}

// estimateNoise on the detection grid (the bracket and reference checked).
NoiseModel estimateNoiseOn(const Bracket& bracket, const DetectionGrid& grid,
                           const GridCodes& cells, const Response& response,
                           const SensorLevels& levels, int reference, int threads);
// Each frame's well-exposed cells.
std::vector<std::uint64_t> countWellExposed(const GridCodes& cells, const SensorLevels& levels,
                                            int frames, int threads);
// The frame with the most well-exposed cells, ties to the middle exposure.
int chooseReferenceFrom(const std::vector<double>& exposures,
                        const std::vector<std::uint64_t>& counts);

}  // namespace probe::detail::deghost
