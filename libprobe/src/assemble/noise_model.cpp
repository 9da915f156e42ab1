// The noise model of a bracket and the choice of its reference (deghost.h).
#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <opencv2/imgproc.hpp>
#include <string>

#include "deghost_detail.h"
#include "opening.h"
#include "probe/assemble/deghost.h"

namespace probe {

using namespace detail::deghost;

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

namespace detail::deghost {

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
int chooseReferenceFrom(const std::vector<double>& exposures,
                        const std::vector<std::uint64_t>& counts) {
  const std::vector<std::size_t> order = byExposure(exposures);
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

}  // namespace detail::deghost

NoiseModel estimateNoise(const Bracket& bracket, const ResponseCurve& curve,
                         const SensorLevels& levels, int reference, int threads) {
  validateBracket(bracket);
  checkCurve(bracket, curve);
  const int frames = static_cast<int>(bracket.size());
  if (reference < 0 || reference >= frames)
    throw Error("deghosting: reference exposure " + std::to_string(reference) +
                " is not in the bracket (0 .. " + std::to_string(frames - 1) + ")");
  const DetectionGrid grid(bracket.width(), bracket.height());
  return estimateNoiseOn(bracket, grid, GridCodes(bracket, grid, threads),
                         Response(curve, bracket.exposures), levels, reference, threads);
}

int chooseReference(const Bracket& bracket, const SensorLevels& levels) {
  validateBracket(bracket);
  checkChannels(bracket);
  const DetectionGrid grid(bracket.width(), bracket.height());
  return chooseReferenceFrom(
      bracket.exposures,
      countWellExposed(GridCodes(bracket, grid, 0), levels, static_cast<int>(bracket.size()), 0));
}

}  // namespace probe
