#include "probe/assemble/align.h"

#include <algorithm>
#include <cmath>
#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>
#include <opencv2/photo.hpp>
#include <type_traits>

#include "probe/core/error.h"

namespace probe {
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

}  // namespace

std::vector<Shift> findShifts(const Bracket& bracket, const AlignOptions& options) {
  validateBracket(bracket);
  const std::vector<std::size_t> order = bracket.byExposure();
  std::vector<cv::Mat> grey;
  std::vector<double> sigma;
  for (const CodeImage& image : bracket.images) {
    grey.push_back(greyOf(image));
    sigma.push_back(noiseSigma(grey.back()));
  }
  std::vector<Shift> shifts(bracket.size());
  const std::size_t middle = order.size() / 2;
  // Chain outwards from the middle exposure: neighbours in exposure share most structure, and
  // each step's band is three noise sigmas of the noisier frame (at least OpenCV's 4 codes).
  auto step = [&](std::size_t from, std::size_t to) {
    const std::size_t a = order[from], b = order[to];
    const int exclude = std::max(4, static_cast<int>(std::ceil(3.0 * std::max(sigma[a], sigma[b]))));
    cv::Ptr<cv::AlignMTB> mtb = cv::createAlignMTB(options.maxBits, exclude, true);
    Shift s = shifts[a];
    // The whole frame, or else the window where both frames' bitmaps are best balanced: a dark frame's median sits on the black floor over the whole frame, but
    // not round its highlights. A pair that no window locates keeps the neighbour's shift (the
    // best guess for a tripod or a steady hand) and is reported as not measured.
    cv::Rect best(0, 0, grey[a].cols, grey[a].rows);
    double bestBalance = std::min(balance(mtb, grey[a]), balance(mtb, grey[b]));
    // Windows of a half and a quarter of the frame, overlapping by half, no smaller than twice
    // times the largest shift the pyramid can find.
    const int smallest = 2 << options.maxBits;
    for (int scale = 2; scale <= 4 && bestBalance < kMinBalance; scale *= 2) {
      const int w = grey[a].cols / scale, h = grey[a].rows / scale;
      if (std::min(w, h) < smallest) break;
      for (int y0 = 0; y0 + h <= grey[a].rows; y0 += h / 2)
        for (int x0 = 0; x0 + w <= grey[a].cols; x0 += w / 2) {
          const cv::Rect window(x0, y0, w, h);
          const double v = std::min(balance(mtb, grey[a](window)), balance(mtb, grey[b](window)));
          if (v > bestBalance) {
            bestBalance = v;
            best = window;
          }
        }
    }
    if (s.measured && bestBalance < kMinBalance) {
      double response = 0;
      const cv::Point d = correlate(grey[a], grey[b], response);
      const int limit = (1 << options.maxBits) - 1;
      if (response >= kMinResponse && std::abs(d.x) <= limit && std::abs(d.y) <= limit) {
        s.dx += d.x;
        s.dy += d.y;
      } else {
        s.measured = false;
      }
    } else if (!s.measured) {
      // beyond a frame that could not be located: keep its shift
    } else {
      // As many pyramid levels as the window holds: each level halves it, and a coarsest level
      // under 16 pixels on its short side has too few edges to score a shift, so the search
      // there drifts (a 128 x 64 frame with OpenCV's 6 levels found -63,31 for a tripod
      // bracket). The largest shift found is 2^levels - 1.
      const int shortSide = std::min(best.width, best.height);
      const int levels = std::clamp(static_cast<int>(std::floor(std::log2(shortSide / 16.0))), 1,
                                    std::max(1, options.maxBits));
      cv::Ptr<cv::AlignMTB> search = cv::createAlignMTB(levels, exclude, true);
      const cv::Point d = search->calculateShift(grey[a](best).clone(), grey[b](best).clone());
      s.dx += d.x;
      s.dy += d.y;
    }
    shifts[b] = s;
  };
  for (std::size_t k = middle; k + 1 < order.size(); ++k) step(k, k + 1);
  for (std::size_t k = middle; k > 0; --k) step(k, k - 1);
  return shifts;
}

void applyShifts(Bracket& bracket, const std::vector<Shift>& shifts) {
  for (std::size_t j = 0; j < bracket.size(); ++j) {
    const Shift s = shifts[j];
    if (s.dx == 0 && s.dy == 0) continue;
    CodeImage& im = bracket.images[j];
    const int channels = im.channels;
    auto move = [&](auto& codes) {
      std::remove_reference_t<decltype(codes)> moved(codes.size());
      auto at = [&](int x, int y) { return (static_cast<std::size_t>(y) * im.width + x) * channels; };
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
                  ? mask[static_cast<std::size_t>(sy) * im.width + sx] : 0;
        }
      mask.swap(shifted);
    }
  }
}

}  // namespace probe
