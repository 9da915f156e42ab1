// Deliberate pixel samples for response recovery (see selectSamples in response.h).
#include <algorithm>
#include <cmath>
#include <numeric>
#include <opencv2/imgproc.hpp>
#include <type_traits>

#include "probe/assemble/response.h"
#include "response_detail.h"

namespace probe {
namespace {
// Rows per band of the roughness filters (see selectSamplesPerChannel).
constexpr int kBandRows = 128;
}  // namespace

namespace detail {

std::vector<std::vector<std::size_t>> selectSamplesPerChannel(const Bracket& bracket,
                                                              const FrameMasks& coverage,
                                                              const SensorLevels& levels, int knots,
                                                              int perCode, int threads) {
  const int width = bracket.width(), height = bracket.height(), channels = bracket.channels();
  const int exposures = static_cast<int>(bracket.size());
  const int codes = bracket.maxCode() + 1;
  const int codesPerBin = std::max(1, (codes + knots - 1) / knots);
  const int bins = (codes + codesPerBin - 1) / codesPerBin;

  auto valid = [&](const auto* p) { return detail::wellExposed(p, levels, channels); };
  // Candidates every other pixel (neighbouring patches overlap almost entirely), more sparsely
  // on very large images, so that the work stays near 2^18 candidates; none at the border,
  // where the patch does not fit.
  const std::size_t n = static_cast<std::size_t>(width) * height;
  const double pixels = static_cast<double>(n);
  const int stride = std::max(2, static_cast<int>(std::floor(std::sqrt(pixels / 262144.0))));
  std::vector<std::uint32_t> grid;
  for (int y = kSampleRadius; y + kSampleRadius < height; y += stride)
    for (int x = kSampleRadius; x + kSampleRadius < width; x += stride)
      grid.push_back(static_cast<std::uint32_t>(static_cast<std::size_t>(y) * width + x));

  // Roughness of a candidate: the largest local range over its patch (max - min, in codes) of
  // any channel in any exposure where it is well exposed. A pixel on an edge would bias g under
  // the slightest misregistration or blur; flat ones do not. (Dilate minus erode: OpenCV's SIMD
  // morphology.)
  // Exposures are scanned in parallel, each thread into its own maps, combined afterwards (max
  // and sum do not depend on the order).
  // (The per-thread maps are indexed by chunk: as many chunks as threads, at most one per
  // exposure.)
  const int chunks = std::max(1, std::min(exposures, resolveThreads(threads)));
  const std::size_t gridSize = grid.size();
  std::vector<std::vector<uint16_t>> roughnessOf(chunks, std::vector<uint16_t>(gridSize, 0));
  std::vector<std::vector<uint8_t>> usableOf(chunks, std::vector<uint8_t>(gridSize, 0));
  const cv::Mat kernel = cv::getStructuringElement(
      cv::MORPH_RECT, cv::Size(2 * kSampleRadius + 1, 2 * kSampleRadius + 1));
  // A candidate counts in a frame only where the frame covers its whole patch (alpha masks:
  // the mask eroded by the patch).
  std::vector<std::vector<std::uint8_t>> patchCoverage(coverage.size());
  for (std::size_t j = 0; j < coverage.size(); ++j) {
    if (coverage[j].empty()) continue;
    const cv::Mat mask(height, width, CV_8U, const_cast<std::uint8_t*>(coverage[j].data()));
    cv::Mat eroded;
    cv::erode(mask, eroded, kernel, cv::Point(-1, -1), 1, cv::BORDER_CONSTANT, cv::Scalar(0));
    patchCoverage[j].assign(eroded.datastart, eroded.dataend);
  }
  auto patchCovered = [&](int j, std::size_t p) {
    return static_cast<std::size_t>(j) >= patchCoverage.size() || patchCoverage[j].empty() ||
           patchCoverage[j][p] != 0;
  };
  detail::parallelFor(chunks, chunks, [&](int t) {
    cv::Mat high, low;
    std::vector<uint16_t>& rough = roughnessOf[t];
    std::vector<uint8_t>& use = usableOf[t];
    for (int j = t; j < exposures; j += chunks) {
      const CodeImage& im = bracket.images[j];
      visitCodes(im, [&](const auto* data) {
        using Code = std::remove_const_t<std::remove_pointer_t<decltype(data)>>;
        const int type = sizeof(Code) == 1 ? CV_8UC(channels) : CV_16UC(channels);
        const cv::Mat codesMat(height, width, type, const_cast<Code*>(data));
        // In bands of rows: a band of a matrix is a view whose filters still read the rows
        // around it (OpenCV takes the border from the parent), so the result is the whole
        // image's, without two more full-size frames per thread in memory.
        std::size_t k = 0;
        for (int y0 = 0; y0 < height; y0 += kBandRows) {
          const int y1 = std::min(height, y0 + kBandRows);
          const cv::Mat band = codesMat.rowRange(y0, y1);
          cv::dilate(band, high, kernel);
          cv::erode(band, low, kernel);
          const auto* hi = high.ptr<Code>();
          const auto* lo = low.ptr<Code>();
          const std::size_t bandStart = static_cast<std::size_t>(y0) * width;
          for (; k < gridSize && grid[k] < static_cast<std::size_t>(y1) * width; ++k) {
            const std::size_t p = grid[k];
            if (!valid(data + p * channels) || !patchCovered(j, p)) continue;
            use[k] = static_cast<uint8_t>(std::min(use[k] + 1, 255));
            const std::size_t q = (p - bandStart) * channels;
            for (int c = 0; c < channels; ++c)
              rough[k] = std::max<uint16_t>(rough[k], static_cast<uint16_t>(hi[q + c] - lo[q + c]));
          }
        }
      });
    }
  });
  // Per pixel, for the candidates (indexed by pixel below).
  std::vector<uint16_t> roughness(n);
  std::vector<uint8_t> usable(n, 0);
  for (std::size_t k = 0; k < gridSize; ++k) {
    uint16_t r = 0;
    int u = 0;
    for (int t = 0; t < chunks; ++t) {
      r = std::max(r, roughnessOf[t][k]);
      u += usableOf[t][k];
    }
    roughness[grid[k]] = r;
    usable[grid[k]] = static_cast<uint8_t>(std::min(u, 255));
  }
  // A pixel seen well in one exposure only tells nothing about g.
  std::vector<std::uint32_t> candidates;
  for (std::uint32_t p : grid)
    if (usable[p] >= 2) candidates.push_back(p);

  // Stratified: every (channel, code bin) cell the bracket covers keeps its perCode flattest
  // pixels (ties to the lower index, so the choice does not depend on visiting order). One
  // sequential pass per exposure: no random access into the images.
  struct Slot {
    std::uint16_t roughness;
    std::uint32_t pixel;
    bool operator<(const Slot& o) const {
      return roughness != o.roughness ? roughness < o.roughness : pixel < o.pixel;
    }
  };
  const std::size_t cells = static_cast<std::size_t>(channels) * bins;
  std::vector<Slot> best(cells * perCode);
  std::vector<int> filled(cells, 0);
  std::vector<int> worstOf(cells, 0);  // index of the worst slot of a full cell
  for (int j = 0; j < exposures; ++j) {
    visitCodes(bracket.images[j], [&](const auto* codesJ) {
      for (std::uint32_t p : candidates) {
        const auto* z = codesJ + static_cast<std::size_t>(p) * channels;
        if (!valid(z) || !patchCovered(j, p)) continue;
        const Slot slot{roughness[p], static_cast<std::uint32_t>(p)};
        for (int c = 0; c < channels; ++c) {
          const std::size_t cell = static_cast<std::size_t>(c) * bins + z[c] / codesPerBin;
          Slot* slots = best.data() + cell * perCode;
          int& count = filled[cell];
          // Most pixels of a full cell are no better than its worst: decided in one compare.
          if (count == perCode && !(slot < slots[worstOf[cell]])) continue;
          bool present = false;
          for (int k = 0; k < count; ++k) present |= slots[k].pixel == slot.pixel;
          if (present) continue;
          if (count < perCode) {
            slots[count++] = slot;
          } else {
            slots[worstOf[cell]] = slot;
          }
          if (count == perCode)
            worstOf[cell] = static_cast<int>(std::max_element(slots, slots + perCode) - slots);
        }
      }
    });
  }
  // Per channel: the pixels its cells chose, then a top-up to enough equations (N (P - 1) at
  // least three times the unknowns of g) with the flattest pixels not yet taken.
  const std::size_t minimum =
      static_cast<std::size_t>(std::ceil(3.0 * knots / std::max(1, exposures - 1)));
  std::vector<std::size_t> order;  // candidates by roughness, built on first need
  std::vector<std::vector<std::size_t>> result(channels);
  std::vector<std::uint8_t> taken(n, 0);
  for (int c = 0; c < channels; ++c) {
    std::vector<std::size_t>& samples = result[c];
    for (std::size_t cell = static_cast<std::size_t>(c) * bins;
         cell < static_cast<std::size_t>(c + 1) * bins; ++cell)
      for (int k = 0; k < filled[cell]; ++k) {
        const std::size_t p = best[cell * perCode + k].pixel;
        if (!taken[p]) {
          taken[p] = 1;
          samples.push_back(p);
        }
      }
    if (samples.size() < minimum && order.empty()) {
      std::vector<std::size_t> bucket(static_cast<std::size_t>(codes) + 1, 0);
      for (std::uint32_t p : candidates) ++bucket[roughness[p] + 1];
      for (int r = 0; r < codes; ++r) bucket[r + 1] += bucket[r];
      order.resize(bucket[codes]);
      for (std::uint32_t p : candidates) order[bucket[roughness[p]]++] = p;
    }
    for (std::size_t k = 0; k < order.size() && samples.size() < minimum; ++k)
      if (!taken[order[k]]) {
        taken[order[k]] = 1;
        samples.push_back(order[k]);
      }
    std::sort(samples.begin(), samples.end());
    for (std::size_t p : samples) taken[p] = 0;
  }
  return result;
}

}  // namespace detail

std::vector<std::vector<std::size_t>> selectSamplesPerChannel(const Bracket& bracket,
                                                              const SensorLevels& levels, int knots,
                                                              int perCode, int threads,
                                                              const FrameMasks& excluded) {
  const detail::SolveCoverage coverage(bracket, excluded);
  return detail::selectSamplesPerChannel(bracket, coverage.masks(), levels, knots, perCode,
                                         threads);
}

std::vector<std::size_t> selectSamples(const Bracket& bracket, const SensorLevels& levels,
                                       int knots, int perCode, int threads,
                                       const FrameMasks& excluded) {
  std::vector<std::size_t> samples;
  for (const auto& channel :
       selectSamplesPerChannel(bracket, levels, knots, perCode, threads, excluded))
    samples.insert(samples.end(), channel.begin(), channel.end());
  std::sort(samples.begin(), samples.end());
  samples.erase(std::unique(samples.begin(), samples.end()), samples.end());
  return samples;
}

}  // namespace probe
