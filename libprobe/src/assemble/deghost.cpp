// Motion detection between the exposures of a bracket (deghost.h states the model).
#include "probe/assemble/deghost.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <map>
#include <opencv2/imgproc.hpp>
#include <string>
#include <tuple>

#include "opening.h"
#include "probe/core/error.h"
#include "response_detail.h"

namespace probe {
namespace {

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
  Response(const ResponseCurve& curve, const Bracket& bracket)
      : curve_(curve),
        codes_(curve.codes()),
        channels_(curve.channels()),
        frames_(static_cast<int>(bracket.size())) {
    for (double t : bracket.exposures) logT_.push_back(std::log(t));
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
Band bandAround(double expected, double limit, int top) {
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
void checkChannels(const Bracket& bracket) {
  if (bracket.channels() > detail::kMaxPixelChannels)
    throw Error("deghosting handles images of up to " + std::to_string(detail::kMaxPixelChannels) +
                " channels, not " + std::to_string(bracket.channels()));
}

// The top of each channel's toe (detail::edgeBandCodes above black). A reference there carries
// almost no information, so it is not the measure of motion.
std::vector<int> toeLevels(const SensorLevels& levels) {
  std::vector<int> toe(levels.black.size());
  for (std::size_t c = 0; c < toe.size(); ++c)
    toe[c] = levels.black[c] + detail::edgeBandCodes(levels, static_cast<int>(c));
  return toe;
}
template <typename Code>
bool inToe(const Code* z, const std::vector<int>& toe, int channels) {
  for (int c = 0; c < channels; ++c)
    if (z[c] <= toe[c]) return true;
  return false;
}

void checkCurve(const Bracket& bracket, const ResponseCurve& curve) {
  checkChannels(bracket);
  if (curve.channels() != bracket.channels() || curve.bits != bracket.bits())
    throw Error("deghosting: the response is a " + std::to_string(curve.bits) + "-bit, " +
                std::to_string(curve.channels()) + "-channel curve; the images are " +
                std::to_string(bracket.bits()) + "-bit with " + std::to_string(bracket.channels()) +
                " channels");
}

}  // namespace

double NoiseModel::at(int frame, int channel, double code) const {
  const std::vector<double>& s = sigma[frame][channel];
  const int bin = std::clamp(static_cast<int>(code) / binWidth, 0, static_cast<int>(s.size()) - 1);
  return s[bin];
}

double NoiseModel::boundSigma(int frame, int channel, double code) const {
  const std::vector<double>& s = sigma[frame][channel];
  const std::vector<std::uint64_t>& n = samples[frame][channel];
  const int last = static_cast<int>(s.size()) - 1;
  const int bin = std::clamp(static_cast<int>(code) / binWidth, 0, last);
  // The least measured spread within kBoundBins bins of the bound's, on either side.
  constexpr int kBoundBins = 3;
  double best = std::numeric_limits<double>::infinity();
  for (int b = std::max(0, bin - kBoundBins); b <= std::min(last, bin + kBoundBins); ++b)
    if (n[b] >= kMinBinSamples) best = std::min(best, s[b]);
  return std::isfinite(best) ? best : s[bin];
}

namespace {

// The points in groups such that points of different groups are more than `distance` apart
// (in both x and y: Chebyshev distance). Points are bucketed into squares of that side, and
// buckets that touch (8-neighbours) joined; groups may hold points farther apart than that.
std::vector<std::vector<cv::Point>> separateGroups(const std::vector<cv::Point>& points,
                                                   int distance) {
  const int side = std::max(1, distance);
  std::map<std::pair<int, int>, int> buckets;  // bucket -> its index
  std::vector<int> bucketOf(points.size());
  for (std::size_t i = 0; i < points.size(); ++i) {
    const std::pair<int, int> key(points[i].x / side, points[i].y / side);
    const auto it = buckets.emplace(key, static_cast<int>(buckets.size())).first;
    bucketOf[i] = it->second;
  }
  std::vector<int> parent(buckets.size());
  for (std::size_t i = 0; i < parent.size(); ++i) parent[i] = static_cast<int>(i);
  auto find = [&](int i) {
    while (parent[i] != i) i = parent[i] = parent[parent[i]];
    return i;
  };
  for (const auto& [key, index] : buckets)
    for (int dy = -1; dy <= 1; ++dy)
      for (int dx = -1; dx <= 1; ++dx) {
        const auto it = buckets.find({key.first + dx, key.second + dy});
        if (it != buckets.end()) parent[find(index)] = find(it->second);
      }
  std::map<int, std::vector<cv::Point>> groups;
  for (std::size_t i = 0; i < points.size(); ++i) groups[find(bucketOf[i])].push_back(points[i]);
  std::vector<std::vector<cv::Point>> out;
  for (auto& [root, group] : groups) out.push_back(std::move(group));
  return out;
}

// estimateNoise on the detection grid (the bracket and reference checked).
NoiseModel estimateNoiseOn(const Bracket& bracket, const DetectionGrid& grid,
                           const GridCodes& cells, const Response& response,
                           const SensorLevels& levels, int reference, int threads) {
  const int frames = static_cast<int>(bracket.size());
  const int channels = bracket.channels(), width = bracket.width(), height = bracket.height();
  const int codes = response.codes(), top = bracket.maxCode();
  const int binWidth = std::max(1, codes / kNoiseBins);
  // Residuals on a sub-grid of the grid's cells, every ms-th cell of every ms-th row (at most
  // about kNoiseSamplesPerFrame of them); the exclusion of the second pass is mapped on it too.
  const int ms = std::max(1, static_cast<int>(std::floor(std::sqrt(
                                 static_cast<double>(cells.cells()) / kNoiseSamplesPerFrame))));
  const int subWidth = (grid.width + ms - 1) / ms, subHeight = (grid.height + ms - 1) / ms;
  auto binOf = [&](int z) { return std::min(z / binWidth, kNoiseBins - 1); };
  // Frame j's codes at a cell minus those the reference predicts, binned by the prediction, not
  // the observation: a bright object that moved into a dark background would fill bins that no
  // still pixel of j can reach (codes whose light clips the reference). Only where the pixel is
  // well exposed in both. The predictions and their bins per channel and reference code, for the
  // frame being modelled (a division per sample for the bin was a sixth of the model's time).
  // Frames are modelled in parallel, each by one thread (in bands of one frame, each a few
  // hundred microseconds, waking the other thread for every pass cost more than the passes), in
  // a workspace of that thread's: the histograms, made once and cleared as they are summed, and
  // the tables of predictions.
  struct Workspace {
    std::vector<std::uint32_t> histograms;
    std::vector<double> predictedCode;
    std::vector<int> predictedBin;
  };
  // |residual| is counted into a histogram per channel and bin, kResidualSteps steps per code up to
  // kResidualCodes codes (the rest in an overflow bin, which the median never reaches while the
  // bin has a normal frame's noise): its median to an eighth of a code, without a vector per bin
  // (the vectors and their nth_element were most of a still bracket's deghosting).
  constexpr int kResidualSteps = 8, kResidualCodes = 64;
  constexpr int kHist = kResidualSteps * kResidualCodes + 1;
  // The sub-grid's cells where the reference is covered and well exposed (the only ones any
  // frame's residuals come from), row by row: found once, not again for every frame.
  std::vector<int> refColumns;                          // their sx, rows one after another
  std::vector<std::size_t> refRowStart(subHeight + 1);  // where row sy's begin in refColumns
  {
    std::array<uint16_t, detail::kMaxPixelChannels> zr;
    for (int sy = 0; sy < subHeight; ++sy) {
      refRowStart[sy] = refColumns.size();
      for (int sx = 0; sx < subWidth; ++sx) {
        const std::size_t cell =
            static_cast<std::size_t>(sy) * ms * grid.width + static_cast<std::size_t>(sx) * ms;
        if (!cells.covered(reference, cell)) continue;
        cells.load(reference, cell, zr.data());
        if (detail::wellExposed(zr.data(), levels, channels)) refColumns.push_back(sx);
      }
    }
    refRowStart[subHeight] = refColumns.size();
  }
  // Frame j's model from its residuals, leaving out the cells `excluded` marks (when not empty).
  auto model = [&](int j, const cv::Mat& excluded, Workspace& ws) {
    std::vector<double>& predictedCode = ws.predictedCode;
    std::vector<int>& predictedBin = ws.predictedBin;
    predictedCode.resize(static_cast<std::size_t>(channels) * codes);
    predictedBin.resize(predictedCode.size());
    for (int c = 0; c < channels; ++c)
      for (int z = 0; z < codes; ++z) {
        const std::size_t i = static_cast<std::size_t>(c) * codes + z;
        predictedCode[i] = response.predict(reference, j, c, z);
        predictedBin[i] = binOf(static_cast<int>(predictedCode[i]));
      }
    ws.histograms.resize(static_cast<std::size_t>(channels) * kNoiseBins * kHist,
                         0);  // zero between models
    // Everything the loop reads, in locals: its stores into the histograms (integers) could
    // otherwise alias every vector's and member's data, reloaded after each (most of the time,
    // before).
    std::uint32_t* const out = ws.histograms.data();
    const int nc = channels, nCodes = codes, step = ms, gridWidth = grid.width;
    const int* const columns = refColumns.data();
    const std::size_t* const rowStarts = refRowStart.data();
    std::array<int, detail::kMaxPixelChannels> black{}, saturation{};
    for (int c = 0; c < nc; ++c) black[c] = levels.black[c], saturation[c] = levels.saturation[c];
    const double* const predicted = predictedCode.data();
    const int* const bins = predictedBin.data();
    const std::uint8_t* const coverJ = cells.coverage(j);
    const bool exclude = !excluded.empty();
    auto run = [&](const auto* codesR, const auto* codesJ) {
      for (int sy = 0; sy < subHeight; ++sy) {
        const std::size_t rowStart = static_cast<std::size_t>(sy) * step * gridWidth;
        const std::uint8_t* excludedRow = exclude ? excluded.ptr<std::uint8_t>(sy) : nullptr;
        for (std::size_t k = rowStarts[sy]; k < rowStarts[sy + 1]; ++k) {
          const int sx = columns[k];  // the reference covered and well exposed there
          if (excludedRow && excludedRow[sx]) continue;
          const std::size_t cell = rowStart + static_cast<std::size_t>(sx) * step;
          if (coverJ && !coverJ[cell]) continue;
          const auto* zr = codesR + cell * nc;
          const auto* zj = codesJ + cell * nc;
          if (!detail::wellExposed(zj, black.data(), saturation.data(), nc)) continue;
          for (int c = 0; c < nc; ++c) {
            const std::size_t i = static_cast<std::size_t>(c) * nCodes + zr[c];
            const double r = zj[c] - predicted[i];
            const int at =
                static_cast<int>(std::min<double>(std::abs(r) * kResidualSteps, kHist - 1));
            ++out[(static_cast<std::size_t>(c) * kNoiseBins + bins[i]) * kHist + at];
          }
        }
      }
    };
    // Each storage pairing of the reference's and frame j's codes.
    if (cells.bytes(reference) && cells.bytes(j))
      run(cells.bytes(reference), cells.bytes(j));
    else if (cells.bytes(reference))
      run(cells.bytes(reference), cells.wide(j));
    else if (cells.bytes(j))
      run(cells.wide(reference), cells.bytes(j));
    else
      run(cells.wide(reference), cells.wide(j));
    std::vector<std::vector<double>> sigma(channels, std::vector<double>(kNoiseBins, 0.0));
    std::vector<std::vector<std::uint64_t>> samples(channels,
                                                    std::vector<std::uint64_t>(kNoiseBins, 0));
    std::vector<std::uint64_t> hist(kHist);
    for (int c = 0; c < channels; ++c) {
      std::vector<int> filled;
      for (int b = 0; b < kNoiseBins; ++b) {
        std::fill(hist.begin(), hist.end(), 0);
        std::uint64_t n = 0;
        const std::size_t base = (static_cast<std::size_t>(c) * kNoiseBins + b) * kHist;
        for (int k = 0; k < kHist; ++k) {
          hist[static_cast<std::size_t>(k)] = ws.histograms[base + k];
          ws.histograms[base + k] = 0;  // cleared for the next model
        }
        for (std::uint64_t v : hist) n += v;
        samples[c][b] = n;
        if (n < kMinBinSamples) continue;
        // The median step (the (n/2)-th value, 0-based, as nth_element took it), at its middle.
        std::uint64_t below = 0;
        int median = kHist - 1;
        for (int k = 0; k < kHist; ++k) {
          below += hist[static_cast<std::size_t>(k)];
          if (below > n / 2) {
            median = k;
            break;
          }
        }
        sigma[c][b] = std::max(kNoiseFloor, 1.4826 * (median + 0.5) / kResidualSteps);
        filled.push_back(b);
      }
      for (int b = 0; b < kNoiseBins; ++b) {
        if (samples[c][b] >= kMinBinSamples) continue;
        if (filled.empty()) {
          // The frame shares (almost) no well-exposed pixel with the reference: nothing can be
          // compared, and nothing is called motion.
          sigma[c][b] = std::numeric_limits<double>::infinity();
          continue;
        }
        int nearest = filled.front();
        for (int f : filled)
          if (std::abs(f - b) < std::abs(nearest - b)) nearest = f;
        sigma[c][b] = sigma[c][nearest];
      }
    }
    return std::make_pair(sigma, samples);
  };
  // The median is robust to a few moving pixels, but where motion fills a bin (dark objects in
  // a bright scene hold most of its darkest codes) it is not: a second pass leaves out what the
  // first calls motion, the pixels beyond kExclusionSigmas of the first model, opened (isolated
  // noise stays in) and dilated (an object's low-contrast parts go with its core).
  constexpr double kExclusionSigmas = 3.0;
  const int r =
      std::max(1, 2 * std::max(1, static_cast<int>(std::lround(std::min(width, height) / 256.0))) /
                      (grid.step * ms));
  const cv::Mat disc = cv::getStructuringElement(cv::MORPH_ELLIPSE, {4 * r + 1, 4 * r + 1});
  NoiseModel result;
  result.binWidth = binWidth;
  result.reference = reference;
  result.sigma.resize(frames);
  result.samples.resize(frames);
  detail::parallelFor(frames, threads, [&](int j) {
    if (j == reference) return;
    thread_local Workspace ws;
    const auto first = model(j, cv::Mat(), ws);
    // Frame j's codes within kExclusionSigmas of the first model's prediction from each of the
    // reference's codes, per channel.
    std::vector<Band> kept(static_cast<std::size_t>(channels) * codes);
    for (int c = 0; c < channels; ++c)
      for (int z = 0; z < codes; ++z) {
        const double predicted = response.predict(reference, j, c, z);
        kept[static_cast<std::size_t>(c) * codes + z] = bandAround(
            predicted, kExclusionSigmas * first.first[c][binOf(static_cast<int>(predicted))], top);
      }
    // Whether sub-grid cell (x, y) lies beyond kExclusionSigmas.
    auto beyond = [&](int x, int y) {
      std::array<uint16_t, detail::kMaxPixelChannels> zr, zj;
      const std::size_t cell =
          static_cast<std::size_t>(y) * ms * grid.width + static_cast<std::size_t>(x) * ms;
      if (!cells.covered(reference, cell) || !cells.covered(j, cell)) return false;
      cells.load(reference, cell, zr.data());
      cells.load(j, cell, zj.data());
      if (!detail::wellExposed(zr.data(), levels, channels) ||
          !detail::wellExposed(zj.data(), levels, channels))
        return false;
      const Band* bands = kept.data();
      for (int c = 0; c < channels; ++c)
        if (!bands[static_cast<std::size_t>(c) * codes + zr[c]].holds(zj[c])) return true;
      return false;
    };
    // The cells beyond, opened (isolated noise stays in), computed only where the opening can
    // keep something (detail::openedCells): a still frame's cells are tested on a ninth of the
    // sub-grid.
    const std::vector<cv::Point> opened = detail::openedCells(
        subWidth, subHeight, 1, [&](int x, int y, std::uint8_t* flag) { flag[0] = beyond(x, y); },
        1)[0];
    if (opened.empty()) {
      // Nothing left out (a still frame): the second pass would repeat the first.
      std::tie(result.sigma[j], result.samples[j]) = first;
      return;
    }
    cv::Mat flags = cv::Mat::zeros(subHeight, subWidth, CV_8U);
    for (const cv::Point& p : opened) flags.at<std::uint8_t>(p) = 1;
    cv::dilate(flags, flags, disc);
    std::tie(result.sigma[j], result.samples[j]) = model(j, flags, ws);
  });
  return result;
}

// Each frame's well-exposed cells (covered, every channel strictly between black and
// saturation), frames in parallel: 8-bit frames through a table per channel.
std::vector<std::uint64_t> countWellExposed(const GridCodes& cells, const SensorLevels& levels,
                                            int frames, int threads) {
  std::vector<std::uint64_t> counts(frames, 0);
  detail::parallelFor(frames, threads,
                      [&](int j) { counts[j] = cells.wellExposedCount(j, levels); });
  return counts;
}

// chooseReference from the frames' well-exposed counts on the detection grid (every pixel up to
// about 2 MP).
int chooseReferenceFrom(const Bracket& bracket, const std::vector<std::uint64_t>& counts) {
  const std::vector<std::size_t> order = bracket.byExposure();
  const std::uint64_t best = *std::max_element(counts.begin(), counts.end());
  // Within 1 % of the best count is a tie: the middle exposure then sees both ends of the
  // bracket's range with the fewest stops to bridge.
  const double middle = 0.5 * static_cast<double>(order.size() - 1);
  int chosen = -1;
  double distance = std::numeric_limits<double>::infinity();
  for (std::size_t rank = 0; rank < order.size(); ++rank) {
    const std::size_t j = order[rank];
    if (static_cast<double>(counts[j]) < 0.99 * static_cast<double>(best)) continue;
    const double d = std::abs(static_cast<double>(rank) - middle);
    if (d < distance) {
      distance = d;
      chosen = static_cast<int>(j);
    }
  }
  return chosen;
}

}  // namespace

NoiseModel estimateNoise(const Bracket& bracket, const ResponseCurve& curve,
                         const SensorLevels& levels, int reference, int threads) {
  validateBracket(bracket);
  checkCurve(bracket, curve);
  const int frames = static_cast<int>(bracket.size());
  if (reference < 0 || reference >= frames)
    throw Error("deghosting: reference exposure " + std::to_string(reference) +
                " is not in the bracket (0 .. " + std::to_string(frames - 1) + ")");
  const DetectionGrid grid(bracket.width(), bracket.height());
  return estimateNoiseOn(bracket, grid, GridCodes(bracket, grid, threads), Response(curve, bracket),
                         levels, reference, threads);
}

int chooseReference(const Bracket& bracket, const SensorLevels& levels) {
  validateBracket(bracket);
  checkChannels(bracket);
  const DetectionGrid grid(bracket.width(), bracket.height());
  return chooseReferenceFrom(bracket, countWellExposed(GridCodes(bracket, grid, 0), levels,
                                                       static_cast<int>(bracket.size()), 0));
}

DeghostResult detectMotion(const Bracket& bracket, const ResponseCurve& curve,
                           const SensorLevels& levels, const DeghostOptions& options, int threads) {
  validateBracket(bracket);
  checkCurve(bracket, curve);
  const int frames = static_cast<int>(bracket.size());
  if (options.reference >= frames)
    throw Error("deghosting: reference exposure " + std::to_string(options.reference) +
                " is not in the bracket (0 .. " + std::to_string(frames - 1) + ")");
  if (!(options.k > 0)) throw Error("deghosting: the threshold k must be positive");
  DeghostResult result;
  const DetectionGrid grid(bracket.width(), bracket.height());
  const GridCodes cells(bracket, grid, threads);
  // Each frame's well-exposed cells: for choosing the reference, and for the share of a frame's
  // measurements that motion leaves out (counted when first needed).
  std::vector<std::uint64_t> wellExposedCells;
  if (options.reference < 0) wellExposedCells = countWellExposed(cells, levels, frames, threads);
  result.reference =
      options.reference >= 0 ? options.reference : chooseReferenceFrom(bracket, wellExposedCells);
  // One table of predictions for the noise model and the detection.
  const Response response(curve, bracket);
  result.noise = estimateNoiseOn(bracket, grid, cells, response, levels, result.reference, threads);
  const int ref = result.reference;
  const int channels = bracket.channels(), width = bracket.width(), height = bracket.height();
  const std::size_t pixels = static_cast<std::size_t>(width) * height;
  const NoiseModel& noise = result.noise;
  const double k = options.k;
  const std::vector<std::size_t> order = bracket.byExposure();
  std::vector<int> rank(frames);
  for (int r = 0; r < frames; ++r) rank[order[r]] = r;

  // Does frame b's pixel (codes zb) agree with frame a's (za), in every channel? (b is never
  // the reference.)
  const Agreement agreement(response, noise, levels, k, frames, channels, bracket.maxCode(),
                            threads);
  auto agrees = [&](int a, const uint16_t* za, int b, const uint16_t* zb) {
    for (int c = 0; c < channels; ++c)
      if (!agreement.band(a, b, c, za[c]).holds(zb[c])) return false;
    return true;
  };

  // A pixel with one channel at code 0 beside another at the top code is an impossible colour,
  // not a measurement (estimateLevels leaves it out too): the Memorial scans' pure-blue borders,
  // which move from frame to frame. It is never called motion, nor compared with: flagged, the
  // closing and feathering would spread a frame's border into its neighbouring pixels.
  const int top = bracket.maxCode();
  auto possible = [&](const uint16_t* z) { return detail::possibleColour(z, channels, top); };

  const std::vector<int> toe = toeLevels(levels);
  // The test of one cell: every frame's codes there read once, and `flag(j)` for each frame j
  // that disagrees with the reference (or the anchor that stands in for it). It depends on that
  // cell's codes alone.
  struct CellCodes {
    std::vector<uint16_t> codes;
    // ints, not chars: a store through a char may alias anything, and the compiler reloaded
    // every table's and frame's pointer after each
    std::vector<int> measured, flagged;
  };
  auto testCell = [&](CellCodes& scratch, std::size_t cell, auto&& flag) {
    std::vector<uint16_t>& codes = scratch.codes;
    std::vector<int>& measured = scratch.measured;
    std::vector<int>& flagged = scratch.flagged;  // by the anchor's search, at this cell
    auto at = [&](int j) { return codes.data() + static_cast<std::size_t>(j) * channels; };
    auto load = [&](int j) {
      measured[j] = cells.covered(j, cell);
      if (!measured[j]) return;
      cells.load(j, cell, at(j));
      measured[j] = possible(at(j));
    };
    load(ref);
    if (!measured[ref]) return;  // nothing to compare with
    for (int j = 0; j < frames; ++j)
      if (j != ref) load(j);
    const uint16_t* zr = at(ref);
    int anchor = ref;
    // The reference near black carries almost no information (its noise is quantisation and
    // the black level's clipping, not a normal's): a disagreement there is not motion, and the
    // pixel takes the frames that measured it.
    if (detail::wellExposed(zr, levels, channels) && inToe(zr, toe, channels)) return;
    std::fill(flagged.begin(), flagged.end(), 0);
    if (!detail::wellExposed(zr, levels, channels)) {
      // The reference holds a bound here: the nearest exposure that measures the pixel and
      // agrees with the bound stands in for it (shorter ones for a saturated pixel).
      bool saturated = false;
      for (int c = 0; c < channels; ++c) saturated |= zr[c] >= levels.saturation[c];
      const int step = saturated ? -1 : 1;
      anchor = -1;
      for (int r = rank[ref] + step; r >= 0 && r < frames; r += step) {
        const int j = static_cast<int>(order[r]);
        if (!measured[j]) continue;
        if (!agrees(ref, zr, j, at(j))) {
          flagged[j] = 1;
          flag(j);
          continue;
        }
        if (detail::wellExposed(at(j), levels, channels)) {
          anchor = j;
          break;
        }
      }
    }
    for (int j = 0; j < frames; ++j) {
      // A frame near black there is no measure of motion either (and the merge gives it
      // almost no weight).
      if (j == ref || j == anchor || !measured[j] || flagged[j] || inToe(at(j), toe, channels))
        continue;
      const bool ok = agrees(ref, zr, j, at(j)) &&
                      (anchor < 0 || anchor == ref || agrees(anchor, at(anchor), j, at(j)));
      if (!ok) flag(j);
    }
  };
  // Only what survives the opening (a 3 x 3 erosion, then a 3 x 3 dilation) is motion: every
  // frame's opening at once through detail::openedCells, which tests the cells on a lattice of
  // a ninth of the grid first and then only round the lattice cells some frame flagged (exactly
  // what the opening of the whole grid's flags would keep). The rest of the grid is never read,
  // and no frame-sized mask is made for a frame that did not move.
  const std::vector<std::vector<cv::Point>> opened = detail::openedCells(
      grid.width, grid.height, frames,
      [&](int x, int y, std::uint8_t* flags) {
        thread_local CellCodes scratch;  // one per thread: the test runs on the pool
        scratch.codes.resize(static_cast<std::size_t>(frames) * channels);
        scratch.measured.resize(frames);
        scratch.flagged.resize(frames);
        testCell(scratch, static_cast<std::size_t>(y) * grid.width + x,
                 [&](int j) { flags[j] = 1; });
      },
      threads);

  // Cleaning and feathering, sized to the image: r = 2 px per 256 px of the short side, on the
  // detection grid (r / step of its cells), the masks then scaled up to the frames' size.
  const int scale = std::max(1, static_cast<int>(std::lround(std::min(width, height) / 256.0)));
  const int r = std::max(1, 2 * scale / grid.step);
  const cv::Mat disc = cv::getStructuringElement(cv::MORPH_ELLIPSE, {2 * r + 1, 2 * r + 1});
  // A frame with no motion keeps an empty mask (the merge reads it as all 0): a static bracket
  // of phone frames would otherwise carry one more byte per pixel per frame.
  result.masks.assign(frames, {});
  result.motionFraction.assign(frames, 0.0);
  for (int j = 0; j < frames; ++j) {
    if (j == ref || opened[j].empty())
      continue;  // no motion: an empty mask, none of the frame left out
    // The closing, the dilation and the blur below reach at most r cells each beyond what they
    // are given. So each group of opened cells farther than 2 (3r + 2) from every other is worked
    // on alone, in its box grown by 3r + 2 (zero beyond it and at its edges, so that replicated
    // borders read what the whole grid would): no operation there sees another group's cells or
    // results, and each gives exactly what it would give on the whole grid, where the rest stays 0.
    const int margin = 3 * r + 2;
    if (wellExposedCells.empty())
      wellExposedCells = countWellExposed(cells, levels, frames, threads);
    struct Piece {
      cv::Rect roi;
      cv::Mat mask;  // the cleaned mask, 255 inside, and its feathering, as max(feathered, mask)
    };
    std::vector<Piece> pieces;
    std::size_t moved = 0;
    for (const std::vector<cv::Point>& group : separateGroups(opened[j], 2 * margin + 1)) {
      const cv::Rect box = cv::boundingRect(group);
      const cv::Rect roi = cv::Rect(box.x - margin, box.y - margin, box.width + 2 * margin,
                                    box.height + 2 * margin) &
                           cv::Rect(0, 0, grid.width, grid.height);
      cv::Mat m = cv::Mat::zeros(roi.size(),
                                 CV_8U);  // its own buffer: filters would read a parent past an ROI
      for (const cv::Point& p : group) m.at<std::uint8_t>(p.y - roi.y, p.x - roi.x) = 255;
      cv::morphologyEx(m, m, cv::MORPH_CLOSE, disc, {-1, -1}, 1, cv::BORDER_REPLICATE);
      // The share of the frame's measurements (well-exposed pixels) left out: motion over pixels
      // the merge would not use anyway (clipped, or a scan's blank border) changes nothing.
      std::array<uint16_t, detail::kMaxPixelChannels> z;
      for (int y = 0; y < roi.height; ++y)
        for (int x = 0; x < roi.width; ++x) {
          if (!m.at<std::uint8_t>(y, x)) continue;
          const std::size_t cell = static_cast<std::size_t>(roi.y + y) * grid.width + (roi.x + x);
          if (!cells.covered(j, cell)) continue;
          cells.load(j, cell, z.data());
          moved += detail::wellExposed(z.data(), levels, channels);
        }
      // Dilated by r then blurred over r: the cleaned mask stays at 255 (the frame is left out
      // entirely where it saw the object) and the weight returns over 2r pixels outside it.
      cv::Mat feathered;
      cv::dilate(m, feathered, disc, {-1, -1}, 1, cv::BORDER_REPLICATE);
      cv::GaussianBlur(feathered, feathered, {2 * r + 1, 2 * r + 1}, 0.5 * r, 0.5 * r,
                       cv::BORDER_REPLICATE);
      cv::max(feathered, m, m);  // exactly 255 on the cleaned mask, whatever the blur rounds to
      pieces.push_back({roi, m});
    }
    const std::uint64_t measured = wellExposedCells[j];
    result.motionFraction[j] =
        measured ? static_cast<double>(moved) / static_cast<double>(measured) : 0.0;
    result.masks[j].assign(pixels, 0);
    cv::Mat out(height, width, CV_8U, result.masks[j].data());
    cv::Mat onGrid = grid.step == 1 ? out : cv::Mat::zeros(grid.height, grid.width, CV_8U);
    for (const Piece& piece : pieces) {
      cv::Mat part = onGrid(piece.roi);
      cv::max(part, piece.mask, part);  // boxes may overlap; what each holds does not
    }
    if (grid.step > 1) cv::resize(onGrid, out, out.size(), 0, 0, cv::INTER_LINEAR);
  }

  // Where the reference holds only a bound and every frame that measures the pixel saw
  // something else, the merge falls back on the bound. (Only a full mask can say "something
  // else": with none, every measured pixel has a consistent source.)
  bool anyMask = false;
  for (const auto& m : result.masks) anyMask |= !m.empty();
  if (!anyMask) return result;
  std::vector<std::uint64_t> rowCounts(height, 0);
  detail::parallelFor(height, threads, [&](int y) {
    // Only a pixel that some frame leaves out entirely (255) can lack a consistent source: rows
    // with none (nearly all, and every row of a still frame) are skipped without reading a code.
    const std::size_t rowStart = static_cast<std::size_t>(y) * width;
    bool anyFull = false;
    for (int j = 0; j < frames && !anyFull; ++j) {
      const std::vector<std::uint8_t>& m = result.masks[j];
      anyFull = !m.empty() && std::find(m.begin() + rowStart, m.begin() + rowStart + width, 255) !=
                                  m.begin() + rowStart + width;
    }
    if (!anyFull) return;
    std::uint64_t count = 0;
    for (std::size_t p = rowStart; p < rowStart + width; ++p) {
      if (!bracket.covered(ref, p) ||
          detail::wellExposed(detail::PixelCodes(bracket.images[ref], p, channels).data(), levels,
                              channels))
        continue;
      bool measured = false, consistent = false;
      for (int j = 0; j < frames && !consistent; ++j) {
        if (j == ref || !bracket.covered(j, p) ||
            !detail::wellExposed(detail::PixelCodes(bracket.images[j], p, channels).data(), levels,
                                 channels))
          continue;
        measured = true;
        consistent = result.masks[j].empty() || result.masks[j][p] < 255;
      }
      count += measured && !consistent;
    }
    rowCounts[y] = count;
  });
  for (std::uint64_t c : rowCounts) result.noConsistentSource += c;
  return result;
}

}  // namespace probe
