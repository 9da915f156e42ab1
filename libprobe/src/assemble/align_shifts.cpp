// Stage 1 of the alignment (align.h): translations by median threshold bitmaps, and what both
// stages read of a frame (its grey image and noise, once).
#include <algorithm>
#include <cmath>
#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>
#include <opencv2/photo.hpp>
#include <string>
#include <vector>

#include "../core/parallel.h"
#include "align_detail.h"
#include "probe/assemble/align.h"

namespace probe {

using detail::chainSteps;
using detail::FrameAnalysis;

namespace {

cv::Mat greyOf(const CodeImage& image) {
  const int channels = image.channels;
  cv::Mat grey(image.height, image.width, CV_8UC1);
  const int shift = image.bitsPerSample - 8;
  visitCodes(image, [&](const auto* codes) {
    for (int y = 0; y < image.height; ++y) {
      auto* row = grey.ptr<std::uint8_t>(y);
      for (int x = 0; x < image.width; ++x) {
        const auto* p = codes + (static_cast<std::size_t>(y) * image.width + x) * channels;
        // Rec. 601 weights on codes, as cv::cvtColor would.
        const double v = channels >= 3 ? 0.299 * p[0] + 0.587 * p[1] + 0.114 * p[2] : p[0];
        row[x] = static_cast<std::uint8_t>(std::clamp(std::lround(v) >> shift, 0L, 255L));
      }
    }
  });
  return grey;
}

// Noise of a frame in codes: the median absolute deviation of the image from its 3x3 median,
// scaled to a Gaussian sigma. Film grain and sensor noise both show here; structure does not.
double noiseSigma(const cv::Mat& grey) {
  cv::Mat smooth, diff;
  cv::medianBlur(grey, smooth, 3);
  cv::absdiff(grey, smooth, diff);
  int histogram[256] = {0};
  for (int y = 0; y < diff.rows; ++y) {
    const auto* row = diff.ptr<std::uint8_t>(y);
    for (int x = 0; x < diff.cols; ++x) ++histogram[row[x]];
  }
  const long half = static_cast<long>(diff.total()) / 2;
  long seen = 0;
  int mad = 0;
  for (; mad < 255; ++mad) {
    seen += histogram[mad];
    if (seen > half) break;
  }
  return 1.4826 * std::max(mad, 1);
}

// Whether a frame's bitmaps can locate it: enough pixels outside the exclusion band round the
// median (2 %), and among those, both sides of the median well represented (5 % each). A frame
// whose median sits on the black floor (or on saturation) has only one side: every shift then
// scores the same and the "best" one is arbitrary; OpenCV's defaults return about 62 px there.
// The balance of a frame's bitmaps: the smaller share of the two sides of the median among the
// pixels outside the band (0.5 best), or 0 when under 2 % of the pixels are outside it.
double balance(cv::Ptr<cv::AlignMTB>& mtb, const cv::Mat& grey) {
  cv::Mat tb, eb;
  mtb->computeBitmaps(grey, tb, eb);
  const double total = static_cast<double>(grey.total());
  const double used = cv::countNonZero(eb);
  if (used < 0.02 * total) return 0.0;
  cv::Mat above;
  cv::bitwise_and(tb, eb, above);
  const double high = cv::countNonZero(above);
  return std::min(high, used - high) / used;
}
constexpr double kMinBalance = 0.05;

// The bitmaps' exclusion band round the median for a frame of noise `sigma` (codes): three
// sigmas, at least OpenCV's 4 codes.
int exclusionBand(double sigma) { return std::max(4, static_cast<int>(std::ceil(3.0 * sigma))); }

// Fallback for pairs whose bitmaps no window balances: phase correlation (cv::phaseCorrelate)
// of the gradient magnitude of log intensity, which both frames share wherever either has
// structure. Returns the shift to apply to b, and the correlation peak's strength.
cv::Point correlate(const cv::Mat& a, const cv::Mat& b, double& response) {
  auto edges = [](const cv::Mat& grey) {
    cv::Mat f, gx, gy, magnitude;
    grey.convertTo(f, CV_32F);
    f += 1.0f;
    cv::log(f, f);
    cv::Sobel(f, gx, CV_32F, 1, 0);
    cv::Sobel(f, gy, CV_32F, 0, 1);
    cv::magnitude(gx, gy, magnitude);
    return magnitude;
  };
  cv::Mat window;
  cv::createHanningWindow(window, a.size(), CV_32F);
  const cv::Point2d d = cv::phaseCorrelate(edges(a), edges(b), window, &response);
  return {-static_cast<int>(std::lround(d.x)), -static_cast<int>(std::lround(d.y))};
}
// A peak this strong stands clear of the noise floor of a frame of uncorrelated grain.
constexpr double kMinResponse = 0.05;

// One step's shift, b against a: `located` false where neither a balanced window's bitmaps nor
// phase correlation locates b.
struct PairShift {
  int dx = 0, dy = 0;
  bool located = true;
};
PairShift pairShift(const FrameAnalysis& fa, const FrameAnalysis& fb, const AlignOptions& options) {
  const cv::Mat &ga = fa.grey, &gb = fb.grey;
  // The band of the noisier frame.
  const int exclude = exclusionBand(std::max(fa.sigma, fb.sigma));
  cv::Ptr<cv::AlignMTB> mtb = cv::createAlignMTB(options.maxBits, exclude, true);
  // The whole frame, or else the window where both frames' bitmaps are best balanced: a dark
  // frame's median sits on the black floor over the whole frame, but not round its highlights.
  cv::Rect best(0, 0, ga.cols, ga.rows);
  double bestBalance = std::min(balance(mtb, ga), balance(mtb, gb));
  // Windows of a half and a quarter of the frame, overlapping by half, no smaller than twice
  // times the largest shift the pyramid can find.
  const int smallest = 2 << options.maxBits;
  for (int scale = 2; scale <= 4 && bestBalance < kMinBalance; scale *= 2) {
    const int w = ga.cols / scale, h = ga.rows / scale;
    if (std::min(w, h) < smallest) break;
    for (int y0 = 0; y0 + h <= ga.rows; y0 += h / 2)
      for (int x0 = 0; x0 + w <= ga.cols; x0 += w / 2) {
        const cv::Rect window(x0, y0, w, h);
        const double v = std::min(balance(mtb, ga(window)), balance(mtb, gb(window)));
        if (v > bestBalance) {
          bestBalance = v;
          best = window;
        }
      }
  }
  PairShift d;
  if (bestBalance < kMinBalance) {
    double response = 0;
    const cv::Point c = correlate(ga, gb, response);
    const int limit = (1 << options.maxBits) - 1;
    d.located = response >= kMinResponse && std::abs(c.x) <= limit && std::abs(c.y) <= limit;
    if (d.located) d.dx = c.x, d.dy = c.y;
    return d;
  }
  // As many pyramid levels as the window holds: each level halves it, and a coarsest level
  // under 16 pixels on its short side has too few edges to score a shift, so the search there
  // drifts (a 128 x 64 frame with OpenCV's 6 levels found -63,31 for a tripod bracket). The
  // largest shift found is 2^levels - 1.
  const int shortSide = std::min(best.width, best.height);
  const int levels = std::clamp(static_cast<int>(std::floor(std::log2(shortSide / 16.0))), 1,
                                std::max(1, options.maxBits));
  cv::Ptr<cv::AlignMTB> search = cv::createAlignMTB(levels, exclude, true);
  const cv::Point c = search->calculateShift(ga(best).clone(), gb(best).clone());
  d.dx = c.x, d.dy = c.y;
  return d;
}

// The shifts from the analysed frames: every step's pair shift (independent of the others, on
// `threads` threads), then chained. A pair that no window locates keeps the neighbour's shift
// (the best guess for a tripod or a steady hand) and is reported as not measured, as is every
// frame beyond it.
std::vector<Shift> chainShifts(const Bracket& bracket, const std::vector<FrameAnalysis>& frames,
                               const AlignOptions& options, int threads) {
  const std::vector<std::size_t> order = bracket.byExposure();
  const auto steps = chainSteps(order.size());
  std::vector<PairShift> pairs(steps.size());
  detail::parallelForEach(static_cast<int>(steps.size()), threads, [&](int k) {
    pairs[k] = pairShift(frames[order[steps[k].first]], frames[order[steps[k].second]], options);
  });
  std::vector<Shift> shifts(bracket.size());
  for (std::size_t k = 0; k < steps.size(); ++k) {
    Shift s = shifts[order[steps[k].first]];
    if (s.measured && pairs[k].located) {
      s.dx += pairs[k].dx;
      s.dy += pairs[k].dy;
    } else {
      s.measured = false;
    }
    shifts[order[steps[k].second]] = s;
  }
  return shifts;
}

}  // namespace

namespace detail {

std::vector<FrameAnalysis> analyseFrames(const Bracket& bracket, int threads) {
  std::vector<FrameAnalysis> frames(bracket.size());
  detail::parallelForEach(static_cast<int>(bracket.size()), threads, [&](int j) {
    frames[j].grey = greyOf(bracket.images[j]);
    frames[j].sigma = noiseSigma(frames[j].grey);
  });
  return frames;
}

// The steps of a chain outwards from the middle exposure (neighbours in exposure share most
// structure): pairs (from, to) of positions in exposure order, the first step of each side from
// the middle, each later one from the frame the step before reached.
std::vector<std::pair<std::size_t, std::size_t>> chainSteps(std::size_t count) {
  std::vector<std::pair<std::size_t, std::size_t>> steps;
  const std::size_t middle = count / 2;
  for (std::size_t k = middle; k + 1 < count; ++k) steps.emplace_back(k, k + 1);
  for (std::size_t k = middle; k > 0; --k) steps.emplace_back(k, k - 1);
  return steps;
}

// The shifts that start the registration: those of findShifts, found on the frames reduced
// 2^k times (cv::pyrDown) to a short side of at least 128 pixels, k at most 2, and scaled back.
// ECC's coarsest level (an eighth of the frame, or coarser) starts within half a pixel of them
// and refines them anyway; the bitmaps' search, whose cost is the frame's area, costs a
// sixteenth. The largest shift found stays 2^maxBits - 1 pixels of the full frame (the
// pyramid has k levels fewer), and each frame's band is its own reduced frame's noise.
std::vector<Shift> coarseShifts(const Bracket& bracket, const std::vector<FrameAnalysis>& frames,
                                const AlignOptions& options, int threads) {
  const int shortSide = std::min(bracket.width(), bracket.height());
  int k = 0;
  while (k < 2 && k + 1 < options.maxBits && (shortSide >> (k + 1)) >= 128) ++k;
  if (k == 0) return chainShifts(bracket, frames, options, threads);
  std::vector<FrameAnalysis> reduced(frames.size());
  detail::parallelForEach(static_cast<int>(frames.size()), threads, [&](int j) {
    reduced[j].grey = frames[j].grey;
    for (int i = 0; i < k; ++i) cv::pyrDown(reduced[j].grey, reduced[j].grey);
    reduced[j].sigma = noiseSigma(reduced[j].grey);
  });
  AlignOptions scaled = options;
  scaled.maxBits = options.maxBits - k;
  std::vector<Shift> shifts = chainShifts(bracket, reduced, scaled, threads);
  for (Shift& s : shifts) s.dx *= 1 << k, s.dy *= 1 << k;
  return shifts;
}

bool hasStructure(const FrameAnalysis& frame, const AlignOptions& options) {
  cv::Ptr<cv::AlignMTB> mtb = cv::createAlignMTB(options.maxBits, exclusionBand(frame.sigma), true);
  return balance(mtb, frame.grey) >= kMinBalance;
}

}  // namespace detail

std::vector<Shift> findShifts(const Bracket& bracket, const AlignOptions& options, int threads) {
  validateBracket(bracket);
  return chainShifts(bracket, detail::analyseFrames(bracket, threads), options, threads);
}

void applyShifts(Bracket& bracket, const std::vector<Shift>& shifts) {
  for (std::size_t j = 0; j < bracket.size(); ++j) {
    const Shift s = shifts[j];
    if (s.dx == 0 && s.dy == 0) continue;
    CodeImage& im = bracket.images[j];
    const int channels = im.channels;
    auto move = [&](auto& codes) {
      std::remove_reference_t<decltype(codes)> moved(codes.size());
      auto at = [&](int x, int y) {
        return (static_cast<std::size_t>(y) * im.width + x) * channels;
      };
      for (int y = 0; y < im.height; ++y) {
        const int sy = std::clamp(y - s.dy, 0, im.height - 1);
        for (int x = 0; x < im.width; ++x) {
          const int sx = std::clamp(x - s.dx, 0, im.width - 1);
          std::copy_n(codes.begin() + static_cast<std::ptrdiff_t>(at(sx, sy)), channels,
                      moved.begin() + static_cast<std::ptrdiff_t>(at(x, y)));
        }
      }
      codes.swap(moved);
    };
    if (im.packed()) {
      move(im.bytes);
    } else {
      move(im.codes);
    }
    if (j < bracket.coverage.size() && !bracket.coverage[j].empty()) {
      std::vector<std::uint8_t>& mask = bracket.coverage[j];
      std::vector<std::uint8_t> shifted(mask.size());
      for (int y = 0; y < im.height; ++y)
        for (int x = 0; x < im.width; ++x) {
          const int sx = x - s.dx, sy = y - s.dy;  // what the shift brings in is not covered
          shifted[static_cast<std::size_t>(y) * im.width + x] =
              sx >= 0 && sx < im.width && sy >= 0 && sy < im.height
                  ? mask[static_cast<std::size_t>(sy) * im.width + sx]
                  : 0;
        }
      mask.swap(shifted);
    }
  }
}

}  // namespace probe
