// Stage 2 of the alignment (align.h): per step the motion model the data choose, fitted by ECC
// (ecc.h) on half the pixels and judged on the other half, the steps chained to the reference.
#include "probe/assemble/align.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <exception>
#include <filesystem>
#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>
#include <string>
#include <vector>

#include "../core/parallel.h"
#include "align_detail.h"
#include "ecc.h"
#include "probe/core/error.h"

namespace probe {

using detail::atLevel;
using detail::EccBuffers;
using detail::fitEcc;
using detail::FrameAnalysis;
using detail::GradientPyramid;
using detail::gradientPyramid;
using detail::transformDistanceMax;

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
      f((width - 1) * static_cast<double>(k) / (kGrid - 1),
        (height - 1) * static_cast<double>(i) / (kGrid - 1));
}

}  // namespace

// The largest distance over the grid between where two transforms put a point.
double detail::transformDistanceMax(const Homography& a, const Homography& b, int width,
                                    int height) {
  double worst = 0;
  forGrid(width, height, [&](double x, double y) {
    const auto p = a.apply(x, y), q = b.apply(x, y);
    worst = std::max(worst, std::hypot(p[0] - q[0], p[1] - q[1]));
  });
  return worst;
}

namespace {

// A richer model must move some point of the frame this far from the simpler one's placement.
// A held-out residual this much lower (relative) is clearly better, beyond what the half of the
// pixels a model was not fitted on can tell apart.
constexpr double kClearlyBetter = 0.01;
constexpr double kModelMatters = 0.5;

// The held-out half for model selection: a checkerboard of blocks in frame b's pixels, per level
// (255 on the half the models are fitted on), blocks of `block` full-resolution pixels.
std::vector<cv::Mat> trainingHalf(const GradientPyramid& p, int block) {
  std::vector<cv::Mat> masks;
  for (std::size_t l = 0; l < p.magnitude.size(); ++l) {
    const int side = std::max(1, block >> l);
    cv::Mat m(p.magnitude[l].size(), CV_8U);
    for (int y = 0; y < m.rows; ++y)
      for (int x = 0; x < m.cols; ++x)
        m.at<std::uint8_t>(y, x) = ((x / side + y / side) % 2) ? 0 : 255;
    masks.push_back(m);
  }
  return masks;
}

// 1 - the correlation of a's gradients with b's warped by `h`, over the held-out half (b's
// pixels outside `train`, away from clipping in either frame) at `level`.
double heldOutResidual(const GradientPyramid& a, const GradientPyramid& b, const Homography& h,
                       int level, const std::vector<cv::Mat>& train) {
  const cv::Matx33d map(atLevel(h, level).m.data());
  const int flags = cv::WARP_INVERSE_MAP;
  cv::Mat warped, test, testA, mask;
  cv::warpPerspective(b.magnitude[level], warped, map, a.magnitude[level].size(),
                      cv::INTER_LINEAR | flags);
  cv::bitwise_and(b.unclipped[level], ~train[level], test);
  cv::warpPerspective(test, testA, map, a.magnitude[level].size(), cv::INTER_NEAREST | flags,
                      cv::BORDER_CONSTANT, cv::Scalar(0));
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
    case MotionModel::Translation:
      return "translation";
    case MotionModel::Similarity:
      return "similarity";
    case MotionModel::Rotation:
      return "rotation";
    case MotionModel::Homography:
      return "homography";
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
  const std::vector<char>& structured;  // detail::hasStructure, per frame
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
    return c.bracket.files.size() > j ? c.bracket.files[j]
                                      : std::filesystem::path("image " + std::to_string(j));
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
    Homography current = c.shifts[b].measured
                             ? Homography::translation(c.shifts[a].dx - c.shifts[b].dx,
                                                       c.shifts[a].dy - c.shifts[b].dy)
                             : Homography{};
    // Models are fitted on one half of frame b's pixels (a checkerboard of 16-pixel blocks at the
    // judging level) and compared on the other half; the one chosen is then refitted on all.
    const std::vector<cv::Mat> train = trainingHalf(pyramid[b], 16 << judge);
    double rho = 0;
    if (!fitEcc(pyramid[a], pyramid[b], MotionModel::Translation, levels - 1, judge, current, rho,
                buffers, false, &train))
      fail("the correlation of their gradients does not converge");
    MotionModel model = MotionModel::Translation;
    double residual = heldOutResidual(pyramid[a], pyramid[b], current, judge, train);
    for (MotionModel richer :
         {MotionModel::Similarity, MotionModel::Rotation, MotionModel::Homography}) {
      if (static_cast<int>(richer) > static_cast<int>(c.options.richestModel)) break;
      Homography candidate = current;
      double rhoRich = 0;
      // Perspective terms are ill-determined on a coarse level's few pixels (a homography
      // diverged there from a good start): the rotation and the homography start at the judging
      // level, from the simpler models' estimate (the rotation started coarsest gave the same
      // fits on align_bench, for a quarter more time).
      const int start = richer == MotionModel::Similarity ? levels - 1 : judge;
      if (!fitEcc(pyramid[a], pyramid[b], richer, start, judge, candidate, rhoRich, buffers, false,
                  &train))
        continue;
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
                          : richer == MotionModel::Homography
                              ? residualRich < residual * (1 - kClearlyBetter)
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
      std::snprintf(text, sizeof text, "the correlation of their gradients is %.2f, under %.2f",
                    rho, c.options.minCorrelation);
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
    if (shared < 0.5)
      fail("they overlap by only " + std::to_string(static_cast<int>(100 * shared)) + " %");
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

std::vector<FrameRegistration> registerBracket(const Bracket& bracket,
                                               const RegistrationOptions& options, int threads) {
  validateBracket(bracket);
  const std::vector<FrameAnalysis> frames = detail::analyseFrames(bracket, threads);
  const std::vector<Shift> shifts = detail::coarseShifts(bracket, frames, options.shifts, threads);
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
  while (judge + 1 < levels &&
         (static_cast<double>(width) * height) / std::ldexp(1.0, 2 * judge) > 131072.0)
    ++judge;
  // Per frame, its gradient pyramid and whether it has structure of its own: its whole-frame
  // bitmaps balanced (as in findShifts, with its band). findShifts leaves a frame unmeasured both
  // when it has too little structure and when the pair shares none (phase correlation finds no
  // peak): only the first keeps its neighbour's transform; the second is tried by ECC and,
  // failing, is an error.
  std::vector<GradientPyramid> pyramid(bracket.size());
  std::vector<char> structured(bracket.size());
  detail::parallelForEach(static_cast<int>(bracket.size()), threads, [&](int j) {
    pyramid[j] = gradientPyramid(bracket.images[j], frames[j].sigma, levels);
    structured[j] = detail::hasStructure(frames[j], options.shifts);
  });

  // Every step on its own (each fit is from the MTB shifts, not from the chain), on `threads`
  // threads; then chained in order, so that a step beyond a frame kept in place is not
  // registered and the first failure along the chain is the one reported.
  const auto steps = detail::chainSteps(order.size());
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

}  // namespace probe
