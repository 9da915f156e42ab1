// What find_ball.cpp (the rim scan, the consensus and the public search) and ball_seeds.cpp (the
// coarse copy, its edges and the seeds' refinement) share: the search's constants and the coarse
// copy. Internal to ball/.
#pragma once

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <opencv2/core.hpp>
#include <vector>

#include "../core/bilinear.h"
#include "probe/ball/find_ball.h"
#include "probe/core/image.h"

namespace probe::detail::ball {

constexpr double kPi = 3.14159265358979323846;
// Seeds are looked for on a copy this long: Hough's cost grows with the area times the radius
// range, and a ball of a few hundred pixels is found as well at this size.
constexpr int kCoarseSide = 640;
// A candidate's rim is measured on a copy (a power of two smaller, area averages) where its radius
// is at most this many pixels: the soft rim of a large ball (the shared data's 4096-pixel room,
// radius 1980, spreads over 4 to 6 pixels, and the faint step of its grazing reflection against
// the wall over more) is a clear edge there and lies under the noise floor at full size (15 % of
// its rim supported, 62 % at a quarter size); 800 keeps a 1445-pixel ball at half size, where its
// centre comes within 3 px of the measured one (7 px at a quarter).
constexpr double kWorkRadius = 800;
// An edge point supports a circle through it when its gradient lies within acos(0.9) = 26
// degrees of the radius (a rim's gradient is radial; clutter's mostly is not).
constexpr double kRadialCos = 0.9;
// Log colour is floored at this fraction of the median code (display-encoded values; for
// scene-linear ones the fraction to the power 2.2, the same light): under it an 8-bit photo's
// codes are a few levels of noise, whose log would dominate the gradients. (A floor at a tenth
// lost the dark living room's faint rim in its shortest exposure.)
constexpr double kLogFloorOfMedian = 0.02;
constexpr double kDisplayGamma = 2.2;
// An edge votes with its strength over the noise floor, at most this: a circle's score then
// favours the rim's strongest consistent edge (a dark interior's step against a bright band)
// over a weaker one beside it, and a lamp's edge crossing the rim still counts as one edge.
constexpr double kMaxEdgeWeight = 10.0;
// A circle is a ball when edges (local maxima of the radial derivative over the noise floor, 1 px
// or nearer) support this much of its visible rim. The real balls of the shared data's real-balls
// measure 50 to 84 % (a steel ball's rim vanishes where the scene behind the ball matches what
// lies beside it, and bright reflections bleed over it in long exposures); circles through the
// clutter of photos with no ball (the sculpture garden, the two empty scenes beside the balls, a
// painted sphere on a book's cover among them) at most 47 %. The margin is thin: a ball whose rim
// shows on less than half its length is refused, and `--ball cx,cy,r` gives its circle. And at
// least half of its rim must lie inside the frame.
constexpr double kMinSupport = 0.5;
constexpr double kMinVisible = 0.5;
// The best seeds (by their score on the coarse copy) searched round there, and the best of those
// refined on the work copy.
constexpr std::size_t kCoarseSearched = 12;
constexpr std::size_t kRefined = 5;
// With a radius prior, the circles searched are those within this of it (relative).
constexpr double kPriorSearch = 0.1;

struct EdgePoint {
  float x, y, gx, gy;  // position (pixel centre) and unit gradient, coarse pixels
};

struct Coarse {
  double scale = 1;  // coarse pixels per full pixel
  Image lum;         // luminance, linear (or codes, as given)
  cv::Mat log8;      // log luminance, 8 bit, blurred
  std::vector<EdgePoint> edges;
};

// Luminance of the image on a copy at `scale` of its size (area averages of the clean values:
// NaN, infinite and negative pixels count as 0).
cv::Mat coarseLuminance(const Image& image, double scale);
// The floor of the log: kLogFloorOfMedian of the median luminance, through `gamma`.
float logFloor(const cv::Mat& lum, double gamma);
// The coarse copy's edges (Canny on its log luminance) with their gradients.
Coarse coarseEdges(const cv::Mat& lum, double scale, float floor);
// A seed refined on the coarse copy's edges.
Circle refineCoarse(const Coarse& coarse, Circle c);
// The image at 1 / 2^level of its size (area averages of the clean values; its first three
// channels, or its first).
Image reduceImage(const Image& image, int level);

// The image's log colour (log luminance for grey images) at continuous positions, floored at
// `floor`: the rim's edge is a step in log units whatever the scene's brightness.
class LogSampler {
 public:
  LogSampler(const Image& image, float floor, double gamma)
      : image_(image),
        channels_(image.channels >= 3 ? 3 : 1),
        logFloor_(std::log(floor)),
        floor_(floor),
        gamma_(gamma) {}
  double gamma() const noexcept { return gamma_; }  // the display gamma of the values
  int channels() const noexcept { return channels_; }
  int width() const noexcept { return image_.width; }
  int height() const noexcept { return image_.height; }
  void at(double x, double y, float* out) const {
    float v[3];
    detail::bilinear<detail::Edge::Clamp>(image_.pixels.data(), image_.width, image_.height,
                                          image_.channels, x, y, v);
    for (int k = 0; k < channels_; ++k)
      out[k] = std::isfinite(v[k]) && v[k] > floor_ ? std::log(v[k]) : logFloor_;
  }
  // The distance in log colour between two samples.
  double distance(const float* a, const float* b) const {
    double sum = 0;
    for (int k = 0; k < channels_; ++k) sum += static_cast<double>(a[k] - b[k]) * (a[k] - b[k]);
    return std::sqrt(sum);
  }

 private:
  const Image& image_;
  int channels_;
  float logFloor_, floor_;
  double gamma_;
};

// Three times the median gradient magnitude of the sampler's log colour (pixel differences on a
// grid of at most 2^18 pixels): the image's texture and noise, over which a rim's edge must rise.
double gradientFloor(const LogSampler& sampler, double minimum);

// The radii about centre (cx, cy) that the coarse edges support: local maxima of the fraction of
// visible 1-degree sectors holding a radial edge point within a pixel of the radius, at least
// `minSupport`, largest first.
std::vector<double> supportedRadii(const Coarse& coarse, double cx, double cy, double rMin,
                                   double rMax, double minSupport);
// Weighted least-squares circle through points, Gauss-Newton from `start`; `huber` > 0 scales
// the weights down beyond that residual (pixels), so that a few stray points pull it little.
Circle fitCircle(const std::vector<cv::Point2d>& points, const std::vector<double>* weights,
                 Circle c, double huber = 0);

}  // namespace probe::detail::ball
