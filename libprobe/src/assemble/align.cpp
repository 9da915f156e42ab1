#include "probe/assemble/align.h"

#include <algorithm>
#include <cstdlib>
#include <cassert>
#include <cmath>
#include <cstdio>
#include <exception>
#include <filesystem>
#include <string>
#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>
#include <opencv2/photo.hpp>
#include <opencv2/video/tracking.hpp>
#include <type_traits>

#include "probe/core/error.h"
#include "../core/parallel.h"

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

namespace {

// What both stages read of a frame, computed once: its 8-bit grey image and its noise.
struct FrameAnalysis {
  cv::Mat grey;
  double sigma = 0;
};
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

// One step's shift, b against a: `located` false where neither a balanced window's bitmaps nor
// phase correlation locates b.
struct PairShift {
  int dx = 0, dy = 0;
  bool located = true;
};
PairShift pairShift(const FrameAnalysis& fa, const FrameAnalysis& fb, const AlignOptions& options) {
  const cv::Mat &ga = fa.grey, &gb = fb.grey;
  // The band is three noise sigmas of the noisier frame (at least OpenCV's 4 codes).
  const int exclude = std::max(4, static_cast<int>(std::ceil(3.0 * std::max(fa.sigma, fb.sigma))));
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
  const int levels =
      std::clamp(static_cast<int>(std::floor(std::log2(shortSide / 16.0))), 1, std::max(1, options.maxBits));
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

}  // namespace

std::vector<Shift> findShifts(const Bracket& bracket, const AlignOptions& options, int threads) {
  validateBracket(bracket);
  return chainShifts(bracket, analyseFrames(bracket, threads), options, threads);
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

// ---------------------------------------------------------------------------------------------
// Registration beyond translation

std::array<double, 2> Homography::apply(double x, double y) const {
  const double w = m[6] * x + m[7] * y + m[8];
  return {(m[0] * x + m[1] * y + m[2]) / w, (m[3] * x + m[4] * y + m[5]) / w};
}

Homography Homography::inverse() const {
  const cv::Matx33d a(m.data());
  const cv::Matx33d inv = a.inv();
  Homography h;
  for (int i = 0; i < 9; ++i) h.m[i] = inv.val[i] / inv.val[8];
  return h;
}

Homography Homography::operator*(const Homography& b) const {
  const cv::Matx33d product = cv::Matx33d(m.data()) * cv::Matx33d(b.m.data());
  Homography h;
  for (int i = 0; i < 9; ++i) h.m[i] = product.val[i] / product.val[8];
  return h;
}

namespace {

constexpr int kGrid = 17;
template <typename F>
void forGrid(int width, int height, F&& f) {
  for (int i = 0; i < kGrid; ++i)
    for (int k = 0; k < kGrid; ++k)
      f((width - 1) * static_cast<double>(k) / (kGrid - 1), (height - 1) * static_cast<double>(i) / (kGrid - 1));
}

// The largest distance over the grid between where two transforms put a point.
double transformDistanceMax(const Homography& a, const Homography& b, int width, int height) {
  double worst = 0;
  forGrid(width, height, [&](double x, double y) {
    const auto p = a.apply(x, y), q = b.apply(x, y);
    worst = std::max(worst, std::hypot(p[0] - q[0], p[1] - q[1]));
  });
  return worst;
}

// A richer model must move some point of the frame this far from the simpler one's placement.
// A held-out residual this much lower (relative) is clearly better, beyond what the half of the
// pixels a model was not fitted on can tell apart.
constexpr double kClearlyBetter = 0.01;
constexpr double kModelMatters = 0.5;

// Pixel coordinates of pyramid level l (each level halves, cv::pyrDown) to full resolution:
// x0 = 2^l x + (2^l - 1) / 2.
Homography levelToFull(int level) {
  const double s = std::ldexp(1.0, level), o = (s - 1) / 2;
  return {{s, 0, o, 0, s, o, 0, 0, 1}};
}
Homography atLevel(const Homography& full, int level) {
  return levelToFull(level).inverse() * full * levelToFull(level);
}
Homography atFull(const Homography& h, int level) {
  return levelToFull(level) * h * levelToFull(level).inverse();
}

// The frame's exposure-invariant image: the gradient magnitude of the log of its luminance (on
// the 0..255 scale), per pyramid level. The log is offset by three noise sigmas so that the
// grain of a dark frame, which the log would otherwise magnify without bound, stays small.
// With it, per level, the mask of pixels away from clipping (any channel at the top code, grown
// by the reach of the Sobel kernel and a margin): the edge of a clipped area is where the code
// stopped, not an edge of the scene, and it lies elsewhere in the next exposure. ECC leaves the
// masked pixels of the frame it warps out of the correlation (zeroing them instead makes edges
// of its own, which pulled fits by pixels).
struct GradientPyramid {
  std::vector<cv::Mat> magnitude;
  std::vector<cv::Mat> unclipped;  // 255 where usable
  std::vector<cv::Mat> gradX, gradY;  // of the magnitude (central differences), for ECC
};
GradientPyramid gradientPyramid(const CodeImage& image, double sigma, int levels) {
  const int channels = image.channels;
  const double toByte = 255.0 / image.maxCode();
  const float offset = static_cast<float>(std::max(1.0, 3.0 * sigma));
  const uint16_t top = image.maxCode();
  cv::Mat logGrey(image.height, image.width, CV_32F), clipped(image.height, image.width, CV_8U);
  visitCodes(image, [&](const auto* codes) {
    for (int y = 0; y < image.height; ++y) {
      auto* row = logGrey.ptr<float>(y);
      auto* clip = clipped.ptr<std::uint8_t>(y);
      for (int x = 0; x < image.width; ++x) {
        const auto* p = codes + (static_cast<std::size_t>(y) * image.width + x) * channels;
        const double v = channels >= 3 ? 0.299 * p[0] + 0.587 * p[1] + 0.114 * p[2] : p[0];
        row[x] = std::log(static_cast<float>(v * toByte) + offset);
        clip[x] = *std::max_element(p, p + std::min(channels, 3)) >= top ? 255 : 0;
      }
    }
  });
  // Grown by the reach of the Sobel kernel and a margin for the bilinear sampling of the mask.
  cv::dilate(clipped, clipped, cv::getStructuringElement(cv::MORPH_RECT, {7, 7}));
  GradientPyramid pyramid;
  cv::Mat level = logGrey, mask = clipped;
  for (int l = 0; l < levels; ++l) {
    if (l > 0) {
      cv::pyrDown(level, level);
      cv::resize(mask, mask, level.size(), 0, 0, cv::INTER_AREA);
    }
    cv::Mat gx, gy, magnitude;
    cv::Sobel(level, gx, CV_32F, 1, 0);
    cv::Sobel(level, gy, CV_32F, 0, 1);
    cv::magnitude(gx, gy, magnitude);
    pyramid.magnitude.push_back(magnitude);
    cv::Sobel(magnitude, gx, CV_32F, 1, 0, 1, 0.5);
    cv::Sobel(magnitude, gy, CV_32F, 0, 1, 1, 0.5);
    pyramid.gradX.push_back(gx);
    pyramid.gradY.push_back(gy);
    pyramid.unclipped.push_back(mask == 0);
  }
  return pyramid;
}

// ECC (Evangelidis and Psarakis's enhanced correlation coefficient, forward additive, the
// iteration cv::findTransformECC runs) for the three models, in one pass over the template per
// iteration: each pixel's warped position, its bilinear samples of frame b's value and gradient,
// and its row of the Jacobian are used once and summed into the Hessian and the projections, as
// the zero-mean images are linear in the sums (OpenCV builds a warped image per gradient, one
// image per parameter and a dot product per Hessian entry: about 4 ms an iteration of a
// homography on 384 x 256 on both cores, against about 1 ms here on one). No pre-filter:
// findTransformECC's default 5 x 5 blur doubled the registration error on the simulated brackets
// (0.13 -> 0.24 px RMS mean on align_bench's cases), as it smears the clipping masks' edges into
// the fit.
//
// The parameters are increments on the entries of the transform in centred coordinates scaled
// to about [-1, 1] (xn = (x - c) / s), which keeps the Hessian well conditioned:
//   translation: tx, ty;  similarity: (1 + a, -b, tx; b, 1 + a, ty), p = (a, b, tx, ty), a
//   rotation, uniform scale and shift (OpenCV's motion types lack it);  homography: h0 .. h7.
// A simpler model's parameters are added to the transform it starts from, so a similarity
// started from a translation stays a similarity.

// Frame b at one level, packed for the sampling: value, the gradient (central differences, as
// ECC's own) and 1 where ECC may use it (the gradient is zeroed outside, as ECC pre-masks it).
struct EccSample {
  float value, gx, gy, usable;
};
struct EccBuffers {
  std::vector<EccSample> image;  // reused from fit to fit: fresh pages are slow to touch here
  int threads = 0;  // the fits' thread count (probe/core/parallel.h), the call's
};

template <int K>
struct EccSums {
  double n = 0, t = 0, tt = 0, i = 0, ii = 0, ti = 0;
  cv::Matx<double, K, K> hessian = cv::Matx<double, K, K>::zeros();  // upper triangle
  cv::Vec<double, K> g, gt, gi;  // sums of the Jacobian row, times T, times I
};

template <MotionModel M>
constexpr int kParameters = M == MotionModel::Translation ? 2 : M == MotionModel::Similarity ? 4 : 8;
// The rotation model's parameters: increments of the rotation (3, about the axes), ln zoom, ln f.
constexpr int kRotationParameters = 5;

// a . b0 .. a . b3 over n values, as four independent running sums (one would wait on its own
// additions), vectorised: the order of the additions within each sum is the vector lanes'. Not
// inlined: clang vectorises the loop on its own, not inside the pass's lambda.
__attribute__((noinline)) void fourDots(int n, const double* __restrict a, const double* __restrict b0,
                                        const double* __restrict b1, const double* __restrict b2,
                                        const double* __restrict b3, std::array<double, 4>& total) {
  double s0 = 0, s1 = 0, s2 = 0, s3 = 0;
#pragma omp simd reduction(+ : s0, s1, s2, s3)
  for (int m = 0; m < n; ++m) {
    const double v = a[m];
    s0 += v * b0[m];
    s1 += v * b1[m];
    s2 += v * b2[m];
    s3 += v * b3[m];
  }
  total = {s0, s1, s2, s3};
}

// One pass: the sums over the template's pixels whose warped position lands inside frame b on a
// usable pixel. h: the transform in scaled coordinates (h[8] = 1).
template <MotionModel M>
EccSums<kParameters<M>> eccPass(const cv::Mat& templ, const std::vector<EccSample>& image, int cols, int rows,
                                const double (&h)[9], double cx, double cy, double s, int threads) {
  constexpr int K = kParameters<M>;
  const double inv = 1 / s;
  // Rows in a fixed number of contiguous chunks, summed in chunk order: the sums do not depend
  // on how many threads ran them.
  constexpr int kChunks = 8;
  std::array<EccSums<K>, kChunks> parts;
  detail::parallelFor(kChunks, threads, [&](int chunk) {
    EccSums<K>& sums = parts[chunk];
    const int yBegin = templ.rows * chunk / kChunks, yEnd = templ.rows * (chunk + 1) / kChunks;
    // Per row: the pixels that count gathered first (their Jacobian rows, T and I, one array
    // each), then every sum over them as a loop of its own, which the compiler vectorises (the
    // sums' order within a row is the vector lanes'; rows and chunks add in a fixed order, so
    // the sums still do not depend on the thread count). Summed pixel by pixel into one struct,
    // the 66 running sums lived in memory: a load and a store each per pixel.
    thread_local std::vector<double> buffer;
    buffer.resize(static_cast<std::size_t>(K + 2) * templ.cols);
    double* const jac = buffer.data();                       // jac[k * cols + n]
    double* const tvs = jac + static_cast<std::size_t>(K) * templ.cols;
    double* const ivs = tvs + templ.cols;
    const std::size_t stride = static_cast<std::size_t>(templ.cols);
    for (int y = yBegin; y < yEnd; ++y) {
      const float* trow = templ.ptr<float>(y);
      const double yn = (y - cy) * inv;
      int n = 0;
      for (int x = 0; x < templ.cols; ++x) {
        const double xn = (x - cx) * inv;
        double d = 1, un, vn;
        if constexpr (M == MotionModel::Homography) {
          d = 1 / (h[6] * xn + h[7] * yn + 1);
          un = (h[0] * xn + h[1] * yn + h[2]) * d;
          vn = (h[3] * xn + h[4] * yn + h[5]) * d;
        } else {
          un = h[0] * xn + h[1] * yn + h[2];
          vn = h[3] * xn + h[4] * yn + h[5];
        }
        const double u = cx + s * un, v = cy + s * vn;
        if (!(u >= 0 && v >= 0 && u <= cols - 1 && v <= rows - 1)) continue;
        // The mask by its nearest pixel (as ECC warps it), the rest bilinearly.
        const int nu = static_cast<int>(u + 0.5), nv = static_cast<int>(v + 0.5);
        if (image[static_cast<std::size_t>(nv) * cols + nu].usable == 0) continue;
        const int x0 = std::min(static_cast<int>(u), cols - 2), y0 = std::min(static_cast<int>(v), rows - 2);
        const float fx = static_cast<float>(u - x0), fy = static_cast<float>(v - y0);
        const EccSample* p = &image[static_cast<std::size_t>(y0) * cols + x0];
        const EccSample &p00 = p[0], &p01 = p[1], &p10 = p[cols], &p11 = p[cols + 1];
        const float w00 = (1 - fx) * (1 - fy), w01 = fx * (1 - fy), w10 = (1 - fx) * fy, w11 = fx * fy;
        const double iv = w00 * p00.value + w01 * p01.value + w10 * p10.value + w11 * p11.value;
        const double gx = (w00 * p00.gx + w01 * p01.gx + w10 * p10.gx + w11 * p11.gx) * s * d;
        const double gy = (w00 * p00.gy + w01 * p01.gy + w10 * p10.gy + w11 * p11.gy) * s * d;
        double* j = jac + n;  // j[k * stride]: parameter k of this pixel
        if constexpr (M == MotionModel::Translation) {
          j[0] = gx, j[stride] = gy;
        } else if constexpr (M == MotionModel::Similarity) {
          j[0] = gx * xn + gy * yn, j[stride] = gy * xn - gx * yn, j[2 * stride] = gx, j[3 * stride] = gy;
        } else {
          const double q = -(gx * un + gy * vn);
          j[0] = gx * xn, j[stride] = gx * yn, j[2 * stride] = gx, j[3 * stride] = gy * xn, j[4 * stride] = gy * yn,
          j[5 * stride] = gy, j[6 * stride] = q * xn, j[7 * stride] = q * yn;
        }
        tvs[n] = trow[x];
        ivs[n] = iv;
        ++n;
      }
      if (n == 0) continue;
      // a . b for four b at once (four independent running sums: one would wait on its own
      // additions), a null b standing for all ones.
      auto dots = [n](const double* a, std::array<const double*, 4> b, std::array<double*, 4> into) {
        std::array<double, 4> total{};
        fourDots(n, a, b[0], b[1], b[2], b[3], total);
        for (int e = 0; e < 4; ++e) *into[e] += total[e];
      };
      // Each Jacobian row against the rows after it, T, I and ones (the plain sum), four a loop.
      thread_local std::vector<double> ones;
      if (ones.size() < stride) ones.assign(stride, 1.0);
      double scratch = 0;  // where a group's unused slots go
      for (int k = 0; k < K; ++k) {
        const double* jk = jac + k * stride;
        std::array<std::pair<const double*, double*>, K + 3> with;
        std::size_t count = 0;
        for (int l = k; l < K; ++l) with[count++] = {jac + l * stride, &sums.hessian(k, l)};
        with[count++] = {tvs, &sums.gt[k]};
        with[count++] = {ivs, &sums.gi[k]};
        with[count++] = {ones.data(), &sums.g[k]};
        for (std::size_t q = 0; q < count; q += 4) {
          std::array<const double*, 4> b;
          std::array<double*, 4> into;
          for (std::size_t e = 0; e < 4; ++e) {
            const bool used = q + e < count;
            b[e] = used ? with[q + e].first : jk;
            into[e] = used ? with[q + e].second : &scratch;
          }
          dots(jk, b, into);
        }
      }
      std::array<double, 4> tSums{}, iSums{};
      dots(tvs, {tvs, ivs, ones.data(), ones.data()}, {&tSums[0], &tSums[1], &tSums[2], &scratch});
      dots(ivs, {ivs, ones.data(), ones.data(), ones.data()}, {&iSums[0], &iSums[1], &scratch, &scratch});
      sums.n += n, sums.t += tSums[2], sums.tt += tSums[0], sums.ti += tSums[1], sums.i += iSums[1], sums.ii += iSums[0];
    }
  });
  EccSums<K> sums;
  for (const EccSums<K>& part : parts) {
    sums.n += part.n, sums.t += part.t, sums.tt += part.tt, sums.i += part.i, sums.ii += part.ii, sums.ti += part.ti;
    sums.g += part.g, sums.gt += part.gt, sums.gi += part.gi, sums.hessian += part.hessian;
  }
  return sums;
}

// Scaled coordinates: xn = (x - c) / s, the same for both frames (one level, one size), centred
// and about [-1, 1].
struct ScaledCoordinates {
  double cx, cy, s;
  Homography toScaled;
  ScaledCoordinates(int cols, int rows)
      : cx((cols - 1) / 2.0), cy((rows - 1) / 2.0), s(std::max(cols, rows) / 2.0),
        toScaled{{1 / s, 0, -cx / s, 0, 1 / s, -cy / s, 0, 0, 1}} {}
};

// Frame b's level packed for eccPass (EccSample), into the reused buffer.
void packEccImage(const cv::Mat& image, const cv::Mat& gradX, const cv::Mat& gradY, const cv::Mat& mask,
                  EccBuffers& buffers) {
  const int cols = image.cols, rows = image.rows;
  buffers.image.resize(static_cast<std::size_t>(cols) * rows);
  for (int y = 0; y < rows; ++y) {
    const float *v = image.ptr<float>(y), *gx = gradX.ptr<float>(y), *gy = gradY.ptr<float>(y);
    const std::uint8_t* m = mask.ptr<std::uint8_t>(y);
    EccSample* out = &buffers.image[static_cast<std::size_t>(y) * cols];
    for (int x = 0; x < cols; ++x) {
      const float u = m[x] ? 1.0f : 0.0f;
      out[x] = {v[x], gx[x] * u, gy[x] * u, u};
    }
  }
}

// What both fits start with: frame b's level packed, and its scaled coordinates.
ScaledCoordinates prepareEcc(const cv::Mat& image, const cv::Mat& gradX, const cv::Mat& gradY, const cv::Mat& mask,
                             EccBuffers& buffers) {
  packEccImage(image, gradX, gradY, mask, buffers);
  return ScaledCoordinates(image.cols, image.rows);
}

// One ECC iteration from a pass's sums (the Hessian's upper triangle is read): the correlation
// of the transform they were taken at, into rho, and the parameters' increment.
template <int K>
cv::Vec<double, K> eccStep(const EccSums<K>& sums, double& rho) {
  if (sums.n < K + 1) CV_Error(cv::Error::StsNoConv, "no overlap");
  const double tMean = sums.t / sums.n, iMean = sums.i / sums.n;
  const double tNorm2 = sums.tt - sums.n * tMean * tMean, iNorm2 = sums.ii - sums.n * iMean * iMean;
  const double correlation = sums.ti - sums.n * tMean * iMean;
  rho = correlation / std::sqrt(tNorm2 * iNorm2);
  if (!std::isfinite(rho)) CV_Error(cv::Error::StsNoConv, "no overlap");
  cv::Matx<double, K, K> hessian = sums.hessian;
  for (int k = 0; k < K; ++k)
    for (int l = 0; l < k; ++l) hessian(k, l) = hessian(l, k);
  // Projections of the zero-mean images (masked) onto the Jacobian.
  const cv::Vec<double, K> iProj = sums.gi - iMean * sums.g, tProj = sums.gt - tMean * sums.g;
  const cv::Matx<double, K, K> inverse = hessian.inv(cv::DECOMP_CHOLESKY);
  const cv::Vec<double, K> iHessian = inverse * iProj;
  const double lambdaN = iNorm2 - iProj.dot(iHessian);
  const double lambdaD = correlation - tProj.dot(iHessian);
  if (lambdaD <= 0) CV_Error(cv::Error::StsNoConv, "the correlation is going to be minimised");
  const double lambda = lambdaN / lambdaD;
  // The error image lambda T - I, projected: linear in the projections above.
  return inverse * (lambda * tProj - iProj);
}

// How far a step from homography a to b (scaled coordinates, s level pixels a unit, the level's
// centre at (cx, cy)) moves the level's corners, in its pixels.
double cornerMove(const double* a, const double* b, double cx, double cy, double s) {
  Homography ha, hb;
  std::copy(a, a + 9, ha.m.begin());
  std::copy(b, b + 9, hb.m.begin());
  double most = 0;
  for (double x : {-cx / s, cx / s})
    for (double y : {-cy / s, cy / s}) {
      const auto p = ha.apply(x, y), q = hb.apply(x, y);
      most = std::max(most, std::hypot(q[0] - p[0], q[1] - p[1]) * s);
    }
  return most;
}
// ECC has converged when a step moves no corner of the level by more than this (pixels): its
// last steps polish the correlation's sixth digit and move nothing a merge can see.
constexpr double kConvergedPx = 0.01;

// ECC's Gauss-Newton steps often overshoot: near the optimum each step reverses the one before
// and is a fixed share r of it (r about -0.7 for Memorial's homographies at full resolution, on
// align_bench's brackets alike), so a fit crawls to kConvergedPx by oscillating. Where a step
// reverses the one before (r, its projection on that step, below -0.1), it is shortened to
// 1 / (1 - r) of itself: for an iteration x' - x* = r (x - x*) that lands on x* (the step is
// (r - 1)(x - x*)). The fixed point is unchanged: a zero step stays zero. r under -0.95 (steps
// that grow) is taken as -0.95: the step is about halved. It halved the homography fits'
// iterations on Memorial and left align_bench's errors as they were (within 0.001 px).
template <int K>
void damp(cv::Vec<double, K>& step, const cv::Vec<double, K>& before) {
  const double norm2 = before.dot(before);
  if (!(norm2 > 0)) return;
  const double r = step.dot(before) / norm2;
  if (r < -0.1) step *= 1 / (1 - std::max(r, -0.95));
}

// ECC of `templ` (frame a's level) against frame b's level (`image`, its gradients gx, gy and
// `mask`, 255 where usable, all in b's pixels). Updates `local` (a's pixel -> b's); returns the
// correlation of the last transform evaluated; throws cv::Exception, as findTransformECC does,
// when there is no overlap or the update would minimise the correlation instead.
template <MotionModel M>
double eccFit(const cv::Mat& templ, const cv::Mat& image, const cv::Mat& gradX, const cv::Mat& gradY,
              const cv::Mat& mask, Homography& local, const cv::TermCriteria& criteria, EccBuffers& buffers) {
  constexpr int K = kParameters<M>;
  const int cols = image.cols, rows = image.rows;
  const ScaledCoordinates sc = prepareEcc(image, gradX, gradY, mask, buffers);
  const double cx = sc.cx, cy = sc.cy, s = sc.s;
  const Homography scaled = sc.toScaled * local * sc.toScaled.inverse();
  double h[9];
  for (int k = 0; k < 9; ++k) h[k] = scaled.m[k];
  if constexpr (M != MotionModel::Homography) h[6] = h[7] = 0;  // an affine start stays affine
  double rho = -1, last = -2;
  cv::Vec<double, K> previous;
  for (int iteration = 0; iteration < criteria.maxCount && std::abs(rho - last) >= criteria.epsilon; ++iteration) {
    const EccSums<K> sums = eccPass<M>(templ, buffers.image, cols, rows, h, cx, cy, s, buffers.threads);
    last = rho;
    cv::Vec<double, K> delta = eccStep(sums, rho);
    if (iteration > 0) damp(delta, previous);
    previous = delta;
    double before[9];
    std::copy(h, h + 9, before);
    if constexpr (M == MotionModel::Translation) {
      h[2] += delta[0], h[5] += delta[1];
    } else if constexpr (M == MotionModel::Similarity) {
      h[0] += delta[0], h[4] += delta[0], h[1] -= delta[1], h[3] += delta[1], h[2] += delta[2], h[5] += delta[3];
    } else {
      for (int k = 0; k < 8; ++k) h[k] += delta[k];
    }

    if (cornerMove(before, h, cx, cy, s) < kConvergedPx) break;
  }
  Homography fitted;
  for (int k = 0; k < 9; ++k) fitted.m[k] = h[k];
  local = sc.toScaled.inverse() * fitted * sc.toScaled;

  return rho;
}

// The rotation model in scaled coordinates (principal point at the frame's centre, focal length
// f in units of half the long side): H = diag(z f, z f, 1) R diag(1 / f, 1 / f, 1), normalised to
// H[8] = 1.
struct CameraTurn {
  cv::Matx33d rotation = cv::Matx33d::eye();
  double logZoom = 0, logFocal = 0;

  std::array<double, 9> homography() const {
    const double f = std::exp(logFocal), zf = std::exp(logZoom) * f;
    const cv::Matx33d h = cv::Matx33d(zf, 0, 0, 0, zf, 0, 0, 0, 1) * rotation * cv::Matx33d(1 / f, 0, 0, 0, 1 / f, 0, 0, 0, 1);
    std::array<double, 9> out;
    for (int k = 0; k < 9; ++k) out[k] = h.val[k] / h.val[8];
    return out;
  }
  // The turn after an increment p (rotation about x, y, z; ln zoom; ln f).
  CameraTurn moved(const double* p) const {
    CameraTurn t = *this;
    // Rodrigues' formula: the rotation by |w| about w.
    const cv::Vec3d w(p[0], p[1], p[2]);
    const double angle = cv::norm(w);
    const cv::Matx33d cross(0, -w[2], w[1], w[2], 0, -w[0], -w[1], w[0], 0);
    const double a = angle > 1e-12 ? std::sin(angle) / angle : 1.0;
    const double b = angle > 1e-6 ? (1 - std::cos(angle)) / (angle * angle) : 0.5;
    const cv::Matx33d r = cv::Matx33d::eye() + a * cross + b * (cross * cross);
    t.rotation = r * rotation;
    t.logZoom += p[3];
    t.logFocal += p[4];
    return t;
  }
  // The nearest turn to homography h (scaled coordinates) for focal length exp(logFocal):
  // K^-1 h K is diag(z, z, 1) R up to scale; R is the nearest rotation to it (SVD). residual:
  // how far K^-1 h K, with the zoom taken out, is from that rotation (Frobenius).
  static CameraTurn from(const double (&h)[9], double logFocal, double* residual = nullptr) {
    CameraTurn t;
    t.logFocal = logFocal;
    const double f = std::exp(logFocal);
    cv::Matx33d m = cv::Matx33d(1 / f, 0, 0, 0, 1 / f, 0, 0, 0, 1) * cv::Matx33d(h) * cv::Matx33d(f, 0, 0, 0, f, 0, 0, 0, 1);
    auto rowNorm = [&](int r) { return std::sqrt(m(r, 0) * m(r, 0) + m(r, 1) * m(r, 1) + m(r, 2) * m(r, 2)); };
    const double lambda = rowNorm(2), z = 0.5 * (rowNorm(0) + rowNorm(1)) / lambda;
    t.logZoom = std::log(z);
    for (int c = 0; c < 3; ++c) {
      m(0, c) /= z * lambda;
      m(1, c) /= z * lambda;
      m(2, c) /= lambda;
    }
    cv::Matx33d u, vt;
    cv::Matx31d w;
    cv::SVD::compute(m, w, u, vt);
    cv::Matx33d r = u * vt;
    if (cv::determinant(r) < 0) {
      for (int k = 0; k < 3; ++k) u(k, 2) = -u(k, 2);
      r = u * vt;
    }
    t.rotation = r;
    if (residual) *residual = cv::norm(m - r);
    return t;
  }
  // The turn nearest to h over focal lengths too: the one whose K^-1 h K is most nearly a zoomed
  // rotation, searched in ln f over fields of view of 10 to 150 degrees (a grid, then a golden
  // section); `preferred` wins ties (a homography with no perspective fits every f alike).
  static CameraTurn fitted(const double (&h)[9], double preferred) {
    auto cost = [&](double logF) {
      double r = 0;
      from(h, logF, &r);
      return r + 1e-9 * (logF - preferred) * (logF - preferred);
    };
    const double lo = std::log(1 / std::tan(75.0 * CV_PI / 180.0)), hi = std::log(1 / std::tan(5.0 * CV_PI / 180.0));
    constexpr int kGrid = 48;
    double best = preferred, bestCost = cost(preferred);
    for (int i = 0; i <= kGrid; ++i) {
      const double x = lo + (hi - lo) * i / kGrid, c = cost(x);
      if (c < bestCost) best = x, bestCost = c;
    }
    double a = std::max(lo, best - (hi - lo) / kGrid), b = std::min(hi, best + (hi - lo) / kGrid);
    const double g = 0.5 * (std::sqrt(5.0) - 1);
    double x1 = b - g * (b - a), x2 = a + g * (b - a), c1 = cost(x1), c2 = cost(x2);
    for (int i = 0; i < 40; ++i) {
      if (c1 < c2) {
        b = x2, x2 = x1, c2 = c1, x1 = b - g * (b - a), c1 = cost(x1);
      } else {
        a = x1, x1 = x2, c1 = c2, x2 = a + g * (b - a), c2 = cost(x2);
      }
    }
    const double x = c1 < c2 ? x1 : x2;
    return from(h, (c1 < c2 ? c1 : c2) < bestCost ? x : best);
  }
};

// The focal length a rotation fit starts from, as a horizontal field of view: a phone's main
// camera or a standard zoom's wide end (about 65 degrees). It is fitted with the rest where the
// frames' perspective shows it; where it does not, the data do not depend on it.
constexpr double kStartFieldOfViewDegrees = 65.0;

// ECC for the rotation model: the homography's sums at the current turn, projected onto the
// turn's 5 parameters through the Jacobian of the normalised homography (by central
// differences): the sums are linear in each pixel's Jacobian row, so J_turn = J_h M gives
// Hessian M^T H M and projections M^T g. A small ridge on ln f keeps the step defined when the
// perspective is too weak to show the focal length (a pure roll).
double eccFitRotation(const cv::Mat& templ, const cv::Mat& image, const cv::Mat& gradX, const cv::Mat& gradY,
                      const cv::Mat& mask, Homography& local, const cv::TermCriteria& criteria, EccBuffers& buffers) {
  constexpr int K = kRotationParameters;
  const int cols = image.cols, rows = image.rows;
  const ScaledCoordinates sc = prepareEcc(image, gradX, gradY, mask, buffers);
  const double cx = sc.cx, cy = sc.cy, s = sc.s;
  const Homography scaled = sc.toScaled * local * sc.toScaled.inverse();
  double h0[9];
  for (int k = 0; k < 9; ++k) h0[k] = scaled.m[k] / scaled.m[8];
  // Half the long side over tan(half the field of view), in units of half the long side.
  const double startFocal = 1.0 / std::tan(0.5 * kStartFieldOfViewDegrees * CV_PI / 180.0);
  // The turn the start stands for, its focal length included: a rotation fit refined from a
  // coarser level's, or from its half-pixels fit, keeps the focal length it found.
  // An affine start (a translation's or a similarity's) shows no focal length (it fits a
  // telephoto best): it starts from the usual lens.
  CameraTurn turn = std::abs(h0[6]) + std::abs(h0[7]) < 1e-6 ? CameraTurn::from(h0, std::log(startFocal))
                                                              : CameraTurn::fitted(h0, std::log(startFocal));
  double rho = -1, last = -2;
  cv::Vec<double, K> previous;
  double h[9];
  for (int iteration = 0; iteration < criteria.maxCount && std::abs(rho - last) >= criteria.epsilon; ++iteration) {
    const std::array<double, 9> hc = turn.homography();
    for (int k = 0; k < 9; ++k) h[k] = hc[k];
    const EccSums<8> sums =
        eccPass<MotionModel::Homography>(templ, buffers.image, cols, rows, h, cx, cy, s, buffers.threads);
    if (sums.n < K + 1) CV_Error(cv::Error::StsNoConv, "no overlap");
    // M: d(h_k) / d(p_i), k < 8.
    cv::Matx<double, 8, K> jac;
    for (int i = 0; i < K; ++i) {
      constexpr double kStep = 1e-6;
      double p[K] = {0, 0, 0, 0, 0};
      p[i] = kStep;
      const std::array<double, 9> plus = turn.moved(p).homography();
      p[i] = -kStep;
      const std::array<double, 9> minus = turn.moved(p).homography();
      for (int k = 0; k < 8; ++k) jac(k, i) = (plus[k] - minus[k]) / (2 * kStep);
    }
    cv::Matx<double, 8, 8> hh = sums.hessian;
    for (int k = 0; k < 8; ++k)
      for (int l = 0; l < k; ++l) hh(k, l) = hh(l, k);
    EccSums<K> turnSums;
    turnSums.n = sums.n, turnSums.t = sums.t, turnSums.tt = sums.tt, turnSums.i = sums.i, turnSums.ii = sums.ii,
    turnSums.ti = sums.ti;
    turnSums.hessian = jac.t() * hh * jac;
    turnSums.g = jac.t() * sums.g, turnSums.gt = jac.t() * sums.gt, turnSums.gi = jac.t() * sums.gi;
    double trace = 0;
    for (int k = 0; k < K; ++k) trace += turnSums.hessian(k, k);
    turnSums.hessian(4, 4) += 1e-6 * trace;
    last = rho;
    cv::Vec<double, K> delta = eccStep(turnSums, rho);
    if (iteration > 0) damp(delta, previous);
    previous = delta;
    turn = turn.moved(delta.val);
    const std::array<double, 9> after = turn.homography();
    if (cornerMove(h, after.data(), cx, cy, s) < kConvergedPx) break;
  }

  const std::array<double, 9> hc = turn.homography();
  Homography fitted;
  for (int k = 0; k < 9; ++k) fitted.m[k] = hc[k];
  local = sc.toScaled.inverse() * fitted * sc.toScaled;
  return rho;
}

// One ECC fit of `model`, from `h` (full-resolution coordinates), coarse to fine over levels
// top .. bottom; returns false when ECC does not converge. rho: the last level's correlation.
// `refining`: h is already this model's fit at the level above (else a simpler model's, or the
// MTB shift). train: the half of b's pixels to fit on (all when null).
bool fitEcc(const GradientPyramid& a, const GradientPyramid& b, MotionModel model, int top, int bottom,
            Homography& h, double& rho, EccBuffers& buffers, bool refining = false,
            const std::vector<cv::Mat>* train = nullptr) {
  for (int l = top; l >= bottom; --l) {
    Homography local = atLevel(h, l);
    // The coarsest level converges from afar (60 iterations); a fit's first level, started from
    // a simpler model's estimate, has more to move (30: 15 there cost align_bench 0.05 px of its
    // mean error); the finer levels, and the refinement of a model fitted on the level above,
    // only polish (15: 30 at full resolution, from the chosen model's half-pixels fit one level
    // up, changed align_bench's mean error by under 0.002 px and cost a third of the time).
    const int iterations =
        l + 1 == static_cast<int>(a.magnitude.size()) ? 60 : l == top && !refining ? 30 : 15;
    const cv::TermCriteria criteria(cv::TermCriteria::COUNT | cv::TermCriteria::EPS, iterations, 1e-6);
    try {
      // ECC masks the warped frame only: frame a's clipping is carried into b's pixels through
      // the current estimate (a's pixel x is b's local(x)) and joined to b's own.
      cv::Mat fromA, mask;
      cv::Matx33d toB(local.m.data());
      cv::warpPerspective(a.unclipped[l], fromA, toB, b.unclipped[l].size(), cv::INTER_NEAREST, cv::BORDER_CONSTANT,
                          cv::Scalar(255));
      cv::bitwise_and(fromA, b.unclipped[l], mask);
      if (train) cv::bitwise_and(mask, (*train)[l], mask);
      const cv::Mat &templ = a.magnitude[l], &image = b.magnitude[l], &gx = b.gradX[l], &gy = b.gradY[l];
      switch (model) {
        case MotionModel::Translation:
          rho = eccFit<MotionModel::Translation>(templ, image, gx, gy, mask, local, criteria, buffers);
          break;
        case MotionModel::Similarity:
          rho = eccFit<MotionModel::Similarity>(templ, image, gx, gy, mask, local, criteria, buffers);
          break;
        case MotionModel::Rotation:
          rho = eccFitRotation(templ, image, gx, gy, mask, local, criteria, buffers);
          break;
        case MotionModel::Homography:
          rho = eccFit<MotionModel::Homography>(templ, image, gx, gy, mask, local, criteria, buffers);
          break;
      }
    } catch (const cv::Exception&) {
      // Not converging, or a singular update. A coarse level may hold too few unclipped edges to
      // converge (a sunset's sky): the next level starts from where this one started. The
      // finest level must converge.
      if (l > bottom) continue;
      return false;
    }
    if (!std::isfinite(rho)) return false;
    h = atFull(local, l);
  }
  return true;
}

// The held-out half for model selection: a checkerboard of blocks in frame b's pixels, per level
// (255 on the half the models are fitted on), blocks of `block` full-resolution pixels.
std::vector<cv::Mat> trainingHalf(const GradientPyramid& p, int block) {
  std::vector<cv::Mat> masks;
  for (std::size_t l = 0; l < p.magnitude.size(); ++l) {
    const int side = std::max(1, block >> l);
    cv::Mat m(p.magnitude[l].size(), CV_8U);
    for (int y = 0; y < m.rows; ++y)
      for (int x = 0; x < m.cols; ++x) m.at<std::uint8_t>(y, x) = ((x / side + y / side) % 2) ? 0 : 255;
    masks.push_back(m);
  }
  return masks;
}

// 1 - the correlation of a's gradients with b's warped by `h`, over the held-out half (b's
// pixels outside `train`, away from clipping in either frame) at `level`.
double heldOutResidual(const GradientPyramid& a, const GradientPyramid& b, const Homography& h, int level,
                       const std::vector<cv::Mat>& train) {
  const cv::Matx33d map(atLevel(h, level).m.data());
  const int flags = cv::WARP_INVERSE_MAP;
  cv::Mat warped, test, testA, mask;
  cv::warpPerspective(b.magnitude[level], warped, map, a.magnitude[level].size(), cv::INTER_LINEAR | flags);
  cv::bitwise_and(b.unclipped[level], ~train[level], test);
  cv::warpPerspective(test, testA, map, a.magnitude[level].size(), cv::INTER_NEAREST | flags, cv::BORDER_CONSTANT,
                      cv::Scalar(0));
  cv::bitwise_and(testA, a.unclipped[level], mask);
  cv::Scalar tMean, tStd, iMean, iStd;
  cv::meanStdDev(a.magnitude[level], tMean, tStd, mask);
  cv::meanStdDev(warped, iMean, iStd, mask);
  cv::Mat m;
  mask.convertTo(m, CV_32F, 1.0 / 255);
  const cv::Mat tz = (a.magnitude[level] - tMean[0]).mul(m), iz = (warped - iMean[0]).mul(m);
  const double rho = tz.dot(iz) / (cv::norm(tz) * cv::norm(iz));
  return std::isfinite(rho) ? 1 - rho : 1;
}

// What `registration.toFrame` does at the frame's centre, as the motion onto the reference.
void summarise(FrameRegistration& r, int width, int height) {
  const Homography g = r.toFrame.inverse();
  const double cx = (width - 1) / 2.0, cy = (height - 1) / 2.0;
  const auto c = g.apply(cx, cy);
  r.shiftX = c[0] - cx;
  r.shiftY = c[1] - cy;
  const auto px = g.apply(cx + 1, cy), mx = g.apply(cx - 1, cy);
  const auto py = g.apply(cx, cy + 1), my = g.apply(cx, cy - 1);
  const double j00 = (px[0] - mx[0]) / 2, j10 = (px[1] - mx[1]) / 2;
  const double j01 = (py[0] - my[0]) / 2, j11 = (py[1] - my[1]) / 2;
  constexpr double kDegrees = 57.29577951308232;
  r.rotationDegrees = std::atan2(j10 - j01, j00 + j11) * kDegrees;
  r.scale = std::sqrt(std::abs(j00 * j11 - j01 * j10));
}

// Share of frame a's grid that a step puts inside frame b.
double overlap(const Homography& step, int width, int height) {
  int inside = 0;
  forGrid(width, height, [&](double x, double y) {
    const auto p = step.apply(x, y);
    inside += p[0] >= 0 && p[0] <= width - 1 && p[1] >= 0 && p[1] <= height - 1;
  });
  return static_cast<double>(inside) / (kGrid * kGrid);
}

}  // namespace

double transformDistanceRms(const Homography& a, const Homography& b, int width, int height) {
  double sum = 0;
  forGrid(width, height, [&](double x, double y) {
    const auto p = a.apply(x, y), q = b.apply(x, y);
    sum += (p[0] - q[0]) * (p[0] - q[0]) + (p[1] - q[1]) * (p[1] - q[1]);
  });
  return std::sqrt(sum / (kGrid * kGrid));
}

const char* motionModelName(MotionModel model) {
  switch (model) {
    case MotionModel::Translation: return "translation";
    case MotionModel::Similarity: return "similarity";
    case MotionModel::Rotation: return "rotation";
    case MotionModel::Homography: return "homography";
  }
  return "?";
}

namespace {

// One step's registration, frame b (`to`) onto frame a (`from`), on its own: the local
// transform (a's pixel -> b's), its model and correlation; `fitted` false where b had too little
// structure to be fitted (it keeps its neighbour's transform); `failure` the error b cannot be
// registered with (thrown when the chain reaches b).
struct PairRegistration {
  Homography step;
  MotionModel model = MotionModel::Translation;
  double correlation = 0;
  bool fitted = false;
  std::exception_ptr failure;
};

struct StepContext {
  const Bracket& bracket;
  const RegistrationOptions& options;
  const std::vector<Shift>& shifts;
  const std::vector<GradientPyramid>& pyramid;
  const std::vector<bool>& structured;
  int levels, judge;
  int threads;  // each fit's, within the steps' own
};

PairRegistration registerPair(const StepContext& c, std::size_t a, std::size_t b) {
  const int width = c.bracket.width(), height = c.bracket.height();
  const std::vector<GradientPyramid>& pyramid = c.pyramid;
  const int levels = c.levels, judge = c.judge;
  PairRegistration out;
  // Too little structure in b: it keeps its neighbour's transform.
  if (!c.shifts[b].measured && !(c.structured[a] && c.structured[b])) return out;
  auto name = [&](std::size_t j) {
    return c.bracket.files.size() > j ? c.bracket.files[j] : std::filesystem::path("image " + std::to_string(j));
  };
  const auto fail = [&](const std::string& why) {
    throw Error(name(b), "cannot be registered to " + name(a).filename().string() + ": " + why +
                             " (shaken out of the frame, or a different scene?)");
  };
  thread_local EccBuffers buffers;  // reused from step to step: fresh pages are slow to touch here
  buffers.threads = c.threads;
  try {
    // The MTB shifts move a frame by (dx, dy): its pixel x shows the reference's x + d. A frame
    // they left in place starts from its neighbour's position.
    Homography current = c.shifts[b].measured ? Homography::translation(c.shifts[a].dx - c.shifts[b].dx,
                                                                          c.shifts[a].dy - c.shifts[b].dy)
                                              : Homography{};
    // Models are fitted on one half of frame b's pixels (a checkerboard of 16-pixel blocks at the
    // judging level) and compared on the other half; the one chosen is then refitted on all.
    const std::vector<cv::Mat> train = trainingHalf(pyramid[b], 16 << judge);
    double rho = 0;
    if (!fitEcc(pyramid[a], pyramid[b], MotionModel::Translation, levels - 1, judge, current, rho, buffers, false, &train))
      fail("the correlation of their gradients does not converge");
    MotionModel model = MotionModel::Translation;
    double residual = heldOutResidual(pyramid[a], pyramid[b], current, judge, train);
    for (MotionModel richer : {MotionModel::Similarity, MotionModel::Rotation, MotionModel::Homography}) {
      if (static_cast<int>(richer) > static_cast<int>(c.options.richestModel)) break;
      Homography candidate = current;
      double rhoRich = 0;
      // Perspective terms are ill-determined on a coarse level's few pixels (a homography
      // diverged there from a good start): the rotation and the homography start at the judging
      // level, from the simpler models' estimate (the rotation started coarsest gave the same
      // fits on align_bench, for a quarter more time).
      const int start = richer == MotionModel::Similarity ? levels - 1 : judge;
      if (!fitEcc(pyramid[a], pyramid[b], richer, start, judge, candidate, rhoRich, buffers, false, &train)) continue;
      const double residualRich = heldOutResidual(pyramid[a], pyramid[b], candidate, judge, train);
      if (transformDistanceMax(candidate, current, width, height) <= kModelMatters) continue;
      // The rotation model over a similarity unless the similarity is clearly better (a
      // similarity is a turn seen through an infinitely long lens: for a hand-held camera the
      // turn is the physics, and on the held-out half the two often differ by less than the
      // corners they disagree on can show); the general homography only when clearly better
      // than the model before it (its 3 more parameters bend the frame where it has little to
      // fit: 0.32 px at a clipped corner of align_bench's lobby, against 0.10 for the turn).
      const bool better = richer == MotionModel::Rotation && model == MotionModel::Similarity
                              ? residualRich < residual * (1 + kClearlyBetter)
                          : richer == MotionModel::Homography ? residualRich < residual * (1 - kClearlyBetter)
                                                              : residualRich < residual;
      if (better) {
        current = candidate;
        residual = residualRich;
        model = richer;
      }
      // A similarity that moves the frame by more than kModelMatters and still fits the held-out
      // half no better than the shift: the frame only slid, and the turn and the homography are
      // not tried. (A similarity that fails to fit, or changes nothing, goes on to them through
      // the `continue`s above: a turn's keystone is a motion no similarity can show.)
      if (richer == MotionModel::Similarity && model == MotionModel::Translation) break;
    }
    // The chosen model on all pixels, from its half-pixels fit: on the judging level, which only
    // polishes it (15 iterations), then on the finer ones.
    if (!fitEcc(pyramid[a], pyramid[b], model, judge, 0, current, rho, buffers, true))
      fail("the correlation of their gradients does not converge at full resolution");
    if (rho < c.options.minCorrelation) {
      char text[96];
      std::snprintf(text, sizeof text, "the correlation of their gradients is %.2f, under %.2f", rho,
                    c.options.minCorrelation);
      fail(text);
    }
    FrameRegistration stepOnly;
    stepOnly.toFrame = current;
    summarise(stepOnly, width, height);
    if (std::abs(stepOnly.rotationDegrees) > 15 || std::abs(stepOnly.scale - 1) > 0.15) {
      char text[96];
      std::snprintf(text, sizeof text, "an implausible step (rotation %.1f degrees, scale %.3f)",
                    stepOnly.rotationDegrees, stepOnly.scale);
      fail(text);
    }
    const double shared = overlap(current, width, height);
    if (shared < 0.5) fail("they overlap by only " + std::to_string(static_cast<int>(100 * shared)) + " %");
    out.step = current;
    out.model = model;
    out.correlation = rho;
    out.fitted = true;
  } catch (...) {
    out.failure = std::current_exception();
  }
  return out;
}

}  // namespace

std::vector<FrameRegistration> registerBracket(const Bracket& bracket, const RegistrationOptions& options,
                                               int threads) {
  validateBracket(bracket);
  const std::vector<FrameAnalysis> frames = analyseFrames(bracket, threads);
  const std::vector<Shift> shifts = coarseShifts(bracket, frames, options.shifts, threads);
  const std::vector<std::size_t> order = bracket.byExposure();
  const int width = bracket.width(), height = bracket.height();
  // Levels: down to a coarsest level of at least 48 pixels on its short side (ECC needs edges to
  // lock on to), at most 4. Models are fitted and judged at the finest level of at most 2^17
  // pixels; finer levels only refine the chosen one (they add precision, not evidence). Judged
  // coarser (fitted down to 2^15 pixels, 192 x 128 of align_bench's 384 x 256, and scored there
  // or one level finer) the choice went wrong: similarities for shaken 60 degree frames (0.6 px
  // left at the corners), a homography 18 px off for Memorial's darkest, grainy frame.
  int levels = 1;
  while (levels < 4 && (std::min(width, height) >> levels) >= 48) ++levels;
  int judge = 0;
  while (judge + 1 < levels && (static_cast<double>(width) * height) / std::ldexp(1.0, 2 * judge) > 131072.0) ++judge;
  // Per frame, its gradient pyramid and whether it has structure of its own: its whole-frame
  // bitmaps balanced (as in findShifts, with its band). findShifts leaves a frame unmeasured both
  // when it has too little structure and when the pair shares none (phase correlation finds no
  // peak): only the first keeps its neighbour's transform; the second is tried by ECC and,
  // failing, is an error.
  std::vector<GradientPyramid> pyramid(bracket.size());
  std::vector<bool> structured(bracket.size());
  std::vector<char> balanced(bracket.size());
  detail::parallelForEach(static_cast<int>(bracket.size()), threads, [&](int j) {
    pyramid[j] = gradientPyramid(bracket.images[j], frames[j].sigma, levels);
    cv::Ptr<cv::AlignMTB> mtb = cv::createAlignMTB(options.shifts.maxBits,
                                                   std::max(4, static_cast<int>(std::ceil(3.0 * frames[j].sigma))), true);
    balanced[j] = balance(mtb, frames[j].grey) >= kMinBalance;
  });
  for (std::size_t j = 0; j < bracket.size(); ++j) structured[j] = balanced[j] != 0;

  // Every step on its own (each fit is from the MTB shifts, not from the chain), on `threads`
  // threads; then chained in order, so that a step beyond a frame kept in place is not
  // registered and the first failure along the chain is the one reported.
  const auto steps = chainSteps(order.size());
  const StepContext context{bracket, options, shifts, pyramid, structured, levels, judge, threads};
  std::vector<PairRegistration> pairs(steps.size());
  detail::parallelForEach(static_cast<int>(steps.size()), threads, [&](int k) {
    pairs[k] = registerPair(context, order[steps[k].first], order[steps[k].second]);
  });
  std::vector<FrameRegistration> result(bracket.size());
  for (std::size_t k = 0; k < steps.size(); ++k) {
    const std::size_t a = order[steps[k].first], b = order[steps[k].second];
    FrameRegistration r = result[a];
    const PairRegistration& p = pairs[k];
    if (!r.measured || (!p.fitted && !p.failure)) {
      // Too little structure here (or beyond a frame that had too little): keep the neighbour's.
      r.measured = false;
      result[b] = r;
      continue;
    }
    if (p.failure) std::rethrow_exception(p.failure);
    r.toFrame = p.step * result[a].toFrame;
    r.model = p.model;
    r.correlation = p.correlation;
    r.measured = true;
    result[b] = r;
  }
  for (FrameRegistration& r : result) summarise(r, width, height);
  return result;
}

void warpFrame(CodeImage& im, std::vector<std::uint8_t>& coverage, const Homography& toFrame, int outWidth,
               int outHeight) {
  assert(outWidth > 0 && outHeight > 0);
  assert(coverage.empty() || coverage.size() == im.pixelCount());
  const int width = im.width, height = im.height, channels = im.channels;
  const std::size_t outPixels = static_cast<std::size_t>(outWidth) * outHeight;
  const cv::Size outSize(outWidth, outHeight);
  const int top = im.maxCode();
  cv::Matx33d map(toFrame.m.data());
  // warpPerspective with WARP_INVERSE_MAP: out(x) = in(map(x)), map = output -> frame.
  const int flags = cv::WARP_INVERSE_MAP;
  // Coverage: the source mask shrunk by a pixel (bicubic reads one pixel before and two after
  // the sample point), warped bilinearly; covered where it stays whole.
  cv::Mat source(height, width, CV_8U, cv::Scalar(255));
  if (!coverage.empty())
    for (std::size_t p = 0; p < im.pixelCount(); ++p) source.data[p] = coverage[p] ? 255 : 0;
  cv::erode(source, source, cv::Mat(), cv::Point(-1, -1), 1, cv::BORDER_CONSTANT, cv::Scalar(0));
  cv::Mat covered;
  cv::warpPerspective(source, covered, map, outSize, cv::INTER_LINEAR | flags, cv::BORDER_CONSTANT, cv::Scalar(0));
  std::vector<std::uint8_t> mask(outPixels);
  for (std::size_t p = 0; p < mask.size(); ++p) mask[p] = covered.data[p] == 255;
  CodeImage warped(outWidth, outHeight, channels, im.bitsPerSample);
  if (im.packed()) {
    warped.bytes.assign(outPixels * channels, 0);
    std::vector<std::uint16_t>().swap(warped.codes);
  }
  for (int c = 0; c < channels; ++c) {
    cv::Mat plane(height, width, CV_32F), clipped(height, width, CV_8U);
    for (std::size_t p = 0; p < im.pixelCount(); ++p) {
      const uint16_t z = im.code(p * channels + c);
      plane.at<float>(static_cast<int>(p)) = z;
      clipped.data[p] = z >= top ? 255 : 0;
    }
    cv::Mat out, clippedOut;
    cv::warpPerspective(plane, out, map, outSize, cv::INTER_CUBIC | flags, cv::BORDER_REPLICATE);
    // A clipped code's irradiance is unknown: any sample whose 4 x 4 footprint reaches one is
    // marked clipped too (the footprint: the clipped mask grown by 2 px, sampled bilinearly).
    cv::dilate(clipped, clipped, cv::getStructuringElement(cv::MORPH_RECT, {5, 5}));
    cv::warpPerspective(clipped, clippedOut, map, outSize, cv::INTER_NEAREST | flags, cv::BORDER_REPLICATE);
    for (std::size_t p = 0; p < outPixels; ++p) {
      const float v = out.at<float>(static_cast<int>(p));
      uint16_t z = static_cast<uint16_t>(std::clamp(std::lround(v), 0L, static_cast<long>(top)));
      if (clippedOut.data[p]) z = static_cast<uint16_t>(top);
      const std::size_t i = p * channels + c;
      const uint16_t kept = mask[p] ? z : 0;  // uncovered: 0, as takeCoverage leaves it
      if (warped.packed()) {
        warped.bytes[i] = static_cast<std::uint8_t>(kept);
      } else {
        warped.codes[i] = kept;
      }
    }
  }
  im.width = outWidth;
  im.height = outHeight;
  im.codes.swap(warped.codes);
  im.bytes.swap(warped.bytes);
  coverage = std::move(mask);
}

void warpBracket(Bracket& bracket, const std::vector<FrameRegistration>& registration, int threads) {
  validateBracket(bracket);
  const int width = bracket.width(), height = bracket.height();
  const Homography identity;
  bool anyCoverage = !bracket.coverage.empty();
  for (std::size_t j = 0; j < bracket.size(); ++j)
    anyCoverage |= transformDistanceMax(registration[j].toFrame, identity, width, height) > 1e-6;
  if (!anyCoverage) return;
  bracket.coverage.resize(bracket.size());
  detail::parallelForEach(static_cast<int>(bracket.size()), threads, [&](int j) {
    if (transformDistanceMax(registration[j].toFrame, identity, width, height) <= 1e-6) return;
    warpFrame(bracket.images[j], bracket.coverage[j], registration[j].toFrame, width, height);
  });
}

PixelRect cropToCommonCoverage(Bracket& bracket) {
  validateBracket(bracket);
  const int width = bracket.width(), height = bracket.height();
  PixelRect best{0, 0, width, height};
  if (bracket.coverage.empty()) return best;
  // The largest rectangle of ones in the intersection mask: per row, the run of covered pixels
  // above each column is a histogram, whose largest rectangle a stack finds in one pass.
  std::vector<int> run(width + 1, 0);
  long bestArea = -1;
  for (int y = 0; y < height; ++y) {
    for (int x = 0; x < width; ++x) {
      bool all = true;
      const std::size_t p = static_cast<std::size_t>(y) * width + x;
      for (std::size_t j = 0; j < bracket.size() && all; ++j) all = bracket.covered(j, p);
      run[x] = all ? run[x] + 1 : 0;
    }
    std::vector<int> stack;
    for (int x = 0; x <= width; ++x) {
      const int h = x < width ? run[x] : 0;
      while (!stack.empty() && run[stack.back()] >= h) {
        const int height0 = run[stack.back()];
        stack.pop_back();
        const int left = stack.empty() ? 0 : stack.back() + 1;
        const long area = static_cast<long>(height0) * (x - left);
        if (area > bestArea) {
          bestArea = area;
          best = {left, y - height0 + 1, x - left, height0};
        }
      }
      if (x < width) stack.push_back(x);
    }
  }
  if (bestArea <= 0) throw Error("no pixel is covered by every frame of the bracket: nothing to crop to");
  const int channels = bracket.channels();
  for (CodeImage& im : bracket.images) {
    CodeImage crop(best.width, best.height, channels, im.bitsPerSample);
    crop.channelNames = im.channelNames;
    crop.attributes = im.attributes;
    const std::size_t row = static_cast<std::size_t>(best.width) * channels;
    auto cropRows = [&](const auto& from, auto& to) {
      to.resize(row * best.height);
      for (int y = 0; y < best.height; ++y)
        std::copy_n(from.begin() + static_cast<std::ptrdiff_t>((static_cast<std::size_t>(best.y + y) * im.width + best.x) * channels),
                    row, to.begin() + static_cast<std::ptrdiff_t>(row * y));
    };
    if (im.packed()) {
      crop.codes.clear();
      cropRows(im.bytes, crop.bytes);  // compact frames stay compact
    } else {
      cropRows(im.codes, crop.codes);
    }
    im = std::move(crop);
  }
  bracket.coverage.clear();
  return best;
}

}  // namespace probe
