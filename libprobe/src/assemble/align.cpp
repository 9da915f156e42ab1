#include "probe/assemble/align.h"

#include <algorithm>
#include <cmath>
#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>
#include <opencv2/photo.hpp>

#include "probe/core/error.h"

namespace probe {
namespace {

cv::Mat greyOf(const CodeImage& image) {
  const int channels = image.channels;
  cv::Mat grey(image.height, image.width, CV_8UC1);
  const int shift = image.bitsPerSample - 8;
  for (int y = 0; y < image.height; ++y) {
    auto* row = grey.ptr<std::uint8_t>(y);
    for (int x = 0; x < image.width; ++x) {
      const uint16_t* p = image.pixel(x, y);
      // Rec. 601 weights on codes, as cv::cvtColor would.
      const double v = channels >= 3 ? 0.299 * p[0] + 0.587 * p[1] + 0.114 * p[2] : p[0];
      row[x] = static_cast<std::uint8_t>(std::clamp(std::lround(v) >> shift, 0L, 255L));
    }
  }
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

// Fraction of pixels outside the exclusion band round the median: what the bitmaps can use.
double usableFraction(cv::Ptr<cv::AlignMTB>& mtb, const cv::Mat& grey) {
  cv::Mat tb, eb;
  mtb->computeBitmaps(grey, tb, eb);
  return static_cast<double>(cv::countNonZero(eb)) / static_cast<double>(grey.total());
}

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
    // Bitmaps with under 2 % of pixels outside the band hold no structure worth trusting.
    if (usableFraction(mtb, grey[b]) < 0.02 || usableFraction(mtb, grey[a]) < 0.02 || !s.measured) {
      s.measured = false;
    } else {
      const cv::Point d = mtb->calculateShift(grey[a], grey[b]);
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
    CodeImage moved = im;
    const int channels = im.channels;
    for (int y = 0; y < im.height; ++y) {
      const int sy = std::clamp(y - s.dy, 0, im.height - 1);
      for (int x = 0; x < im.width; ++x) {
        const int sx = std::clamp(x - s.dx, 0, im.width - 1);
        std::copy_n(im.pixel(sx, sy), channels, moved.pixel(x, y));
      }
    }
    im.codes.swap(moved.codes);
  }
}

}  // namespace probe
