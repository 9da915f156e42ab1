// Finding a mirror ball in a photograph (detect.h states the method). Two scales: seeds and
// their radii on a copy at most kCoarseSide pixels long (Canny edges, Hough), then each candidate
// refined on the full-resolution log luminance, where the rim is the peak of the radial gradient
// along each rim normal, located to a fraction of a pixel by a parabola through the peak.
#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <vector>

#include "../core/bilinear.h"
#include "probe/core/error.h"
#include "probe/core/stats.h"
#include "probe/layout/detect.h"

namespace probe {
namespace {

constexpr double kPi = 3.14159265358979323846;
// Seeds are looked for on a copy this long: Hough's cost grows with the area times the radius
// range, and a ball of a few hundred pixels is found as well at this size.
constexpr int kCoarseSide = 640;
// An edge point supports a circle through it when its gradient lies within acos(0.9) = 26
// degrees of the radius (a rim's gradient is radial; clutter's mostly is not).
constexpr double kRadialCos = 0.9;
// A circle is a ball when edges support this much of its visible rim: the simulated balls of
// tests/support/ball_cases.h get 82 % and more (a rim loses a few percent where the background
// matches the reflection), circles through clutter or the arches of a real photo (the sculpture
// garden bracket of the shared data) under 50 %, and the Memorial church's dome, a real oblique
// circle, 46 to 72 % depending on the exposure. And at least half of its rim must lie inside
// the frame: a ball cut by 15 % of its radius on one side shows 82 % of its rim, on two sides
// 65 %; a circle of clutter mostly outside a linear-decoded frame (a third of it inside) found
// 71 % support there when a quarter was allowed.
constexpr double kMinSupport = 0.7;
constexpr double kMinVisible = 0.5;
// Rim points closer than this to the frame's edge are not looked at (the gradient's footprint).
constexpr double kEdgeMargin = 3.0;

struct EdgePoint {
  float x, y, gx, gy;  // position (pixel centre) and unit gradient, coarse pixels
};

struct Coarse {
  double scale = 1;  // coarse pixels per full pixel
  cv::Mat log8;      // log luminance, 8 bit, blurred
  std::vector<EdgePoint> edges;
};

// Natural log of luminance, floored at 2 % of the median (noise in the dark shadows of an 8-bit
// photo would otherwise dominate the gradients).
cv::Mat logLuminance(const Image& image) {
  const int w = image.width, h = image.height, c = image.channels;
  cv::Mat lum(h, w, CV_32F);
  std::vector<float> values;
  values.reserve(static_cast<std::size_t>(w) * h);
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) {
      const float* p = image.pixel(x, y);
      const float v = c >= 3 ? luminance(p[0], p[1], p[2]) : p[0];
      const float clean = std::isfinite(v) && v > 0 ? v : 0.0f;
      lum.at<float>(y, x) = clean;
      if (clean > 0) values.push_back(clean);
    }
  float floor = 1e-6f;
  if (!values.empty()) {
    auto mid = values.begin() + static_cast<std::ptrdiff_t>(values.size() / 2);
    std::nth_element(values.begin(), mid, values.end());
    floor = std::max(floor, 0.02f * *mid);
  }
  for (int y = 0; y < h; ++y)
    for (float* p = lum.ptr<float>(y), *end = p + w; p != end; ++p) *p = std::log(std::max(*p, floor));
  return lum;
}

Coarse coarseEdges(const cv::Mat& logFull) {
  Coarse coarse;
  const int longSide = std::max(logFull.cols, logFull.rows);
  coarse.scale = std::min(1.0, static_cast<double>(kCoarseSide) / longSide);
  cv::Mat small;
  if (coarse.scale < 1)
    cv::resize(logFull, small, cv::Size(), coarse.scale, coarse.scale, cv::INTER_AREA);
  else
    small = logFull.clone();
  // 8 bits over the 0.5th .. 99.5th percentiles: a lamp's glare or a black border does not
  // squeeze the rest into a few codes.
  std::vector<float> v(small.begin<float>(), small.end<float>());
  std::sort(v.begin(), v.end());
  const float lo = v[v.size() / 200], hi = v[v.size() - 1 - v.size() / 200];
  small.convertTo(coarse.log8, CV_8U, 255.0 / std::max(hi - lo, 1e-3f), -lo * 255.0 / std::max(hi - lo, 1e-3f));
  cv::GaussianBlur(coarse.log8, coarse.log8, cv::Size(5, 5), 1.2);
  cv::Mat dx, dy, edges;
  cv::Sobel(coarse.log8, dx, CV_16S, 1, 0, 3);
  cv::Sobel(coarse.log8, dy, CV_16S, 0, 1, 3);
  cv::Canny(dx, dy, edges, 40, 100, true);
  for (int y = 1; y + 1 < edges.rows; ++y)
    for (int x = 1; x + 1 < edges.cols; ++x) {
      if (!edges.at<std::uint8_t>(y, x)) continue;
      const float gx = dx.at<short>(y, x), gy = dy.at<short>(y, x);
      const float norm = std::hypot(gx, gy);
      if (norm <= 0) continue;
      coarse.edges.push_back({x + 0.5f, y + 0.5f, gx / norm, gy / norm});
    }
  return coarse;
}

// The radii about centre (cx, cy) that the coarse edges support: local maxima of the fraction of
// visible 1-degree sectors holding a radial edge point within a pixel of the radius, at least
// `minSupport`, largest first.
std::vector<double> supportedRadii(const Coarse& coarse, double cx, double cy, double rMin, double rMax,
                                   double minSupport) {
  const int bins = static_cast<int>(std::ceil(rMax)) + 2;
  std::vector<std::vector<std::uint8_t>> hit(static_cast<std::size_t>(bins), std::vector<std::uint8_t>(360, 0));
  for (const EdgePoint& e : coarse.edges) {
    const double rx = e.x - cx, ry = e.y - cy, d = std::hypot(rx, ry);
    if (d < rMin - 1 || d > rMax + 1 || d <= 0) continue;
    if (std::abs(rx * e.gx + ry * e.gy) < kRadialCos * d) continue;
    const int rb = static_cast<int>(std::lround(d));
    int ab = static_cast<int>(std::floor((std::atan2(ry, rx) + kPi) / (2 * kPi) * 360));
    ab = std::clamp(ab, 0, 359);
    if (rb >= 0 && rb < bins) hit[static_cast<std::size_t>(rb)][static_cast<std::size_t>(ab)] = 1;
  }
  const int w = coarse.log8.cols, h = coarse.log8.rows;
  std::vector<double> support(static_cast<std::size_t>(bins), 0.0);
  static const std::array<std::array<double, 2>, 360> sector = [] {
    std::array<std::array<double, 2>, 360> t{};
    for (int a = 0; a < 360; ++a) t[a] = {std::cos(2 * kPi * (a + 0.5) / 360 - kPi), std::sin(2 * kPi * (a + 0.5) / 360 - kPi)};
    return t;
  }();
  for (int r = static_cast<int>(std::floor(rMin)); r <= static_cast<int>(std::ceil(rMax)) && r + 1 < bins; ++r) {
    if (r < 1) continue;
    int visible = 0, supported = 0;
    for (int a = 0; a < 360; ++a) {
      const double x = cx + r * sector[static_cast<std::size_t>(a)][0], y = cy + r * sector[static_cast<std::size_t>(a)][1];
      if (x < 2 || y < 2 || x > w - 2 || y > h - 2) continue;
      ++visible;
      supported += hit[static_cast<std::size_t>(r - 1)][static_cast<std::size_t>(a)] |
                   hit[static_cast<std::size_t>(r)][static_cast<std::size_t>(a)] |
                   hit[static_cast<std::size_t>(r + 1)][static_cast<std::size_t>(a)];
    }
    if (visible >= 360 * kMinVisible) support[static_cast<std::size_t>(r)] = static_cast<double>(supported) / visible;
  }
  std::vector<double> radii;
  for (int r = bins - 2; r >= 1; --r) {
    const double s = support[static_cast<std::size_t>(r)];
    if (s >= minSupport && s >= support[static_cast<std::size_t>(r - 1)] && s >= support[static_cast<std::size_t>(r + 1)])
      radii.push_back(r);
  }
  return radii;
}

// Geometric least-squares circle through points, Gauss-Newton from `start` with Huber weights
// (`huber` pixels): a few stray points (a reflection's edge next to the rim) pull it little.
Circle fitCircle(const std::vector<cv::Point2d>& points, Circle start, double huber) {
  Circle c = start;
  for (int iteration = 0; iteration < 20; ++iteration) {
    double A[3][3] = {}, b[3] = {};
    for (const cv::Point2d& p : points) {
      const double dx = p.x - c.cx, dy = p.y - c.cy, d = std::hypot(dx, dy);
      if (d <= 1e-9) continue;
      const double res = d - c.radius;
      const double wgt = std::abs(res) <= huber ? 1.0 : huber / std::abs(res);
      const double J[3] = {-dx / d, -dy / d, -1.0};
      for (int i = 0; i < 3; ++i) {
        for (int j = 0; j < 3; ++j) A[i][j] += wgt * J[i] * J[j];
        b[i] -= wgt * J[i] * res;
      }
    }
    cv::Matx33d M(A[0][0], A[0][1], A[0][2], A[1][0], A[1][1], A[1][2], A[2][0], A[2][1], A[2][2]);
    cv::Vec3d step;
    if (!cv::solve(M, cv::Vec3d(b[0], b[1], b[2]), step, cv::DECOMP_SVD)) break;
    c.cx += step[0];
    c.cy += step[1];
    c.radius += step[2];
    if (std::abs(step[0]) + std::abs(step[1]) + std::abs(step[2]) < 1e-4) break;
  }
  return c;
}

// Refinement on the coarse edges: points within `band` of the circle and radial, refitted while
// the band shrinks.
Circle refineCoarse(const Coarse& coarse, Circle c) {
  double band = std::max(2.5, 0.02 * c.radius);
  for (int round = 0; round < 5; ++round) {
    std::vector<cv::Point2d> points;
    for (const EdgePoint& e : coarse.edges) {
      const double rx = e.x - c.cx, ry = e.y - c.cy, d = std::hypot(rx, ry);
      if (std::abs(d - c.radius) > band || d <= 0) continue;
      if (std::abs(rx * e.gx + ry * e.gy) < kRadialCos * d) continue;
      points.emplace_back(e.x, e.y);
    }
    if (points.size() < 12) return c;
    c = fitCircle(points, c, 1.0);
    band = std::max(1.5, 0.6 * band);
  }
  return c;
}

struct RimEdges {
  std::vector<cv::Point2d> points;  // sub-pixel rim edge points, full pixels
  int visible = 0;                  // normals looked along (inside the frame)
  int normals = 0;                  // normals in all
};

// Along each of the rim's normals inside the frame, the peak of |d log L / d r| within `reach`
// pixels of the circle, kept when it is above `floor` (log units per pixel).
RimEdges rimEdges(const cv::Mat& logFull, const Circle& c, double reach, double floor) {
  RimEdges rim;
  const int w = logFull.cols, h = logFull.rows;
  rim.normals = std::clamp(static_cast<int>(2 * kPi * c.radius / 1.5), 90, 2048);
  constexpr double kStep = 0.25;
  const int half = static_cast<int>(std::ceil(reach / kStep)) + 2;
  std::vector<double> profile(static_cast<std::size_t>(2 * half + 1));
  for (int i = 0; i < rim.normals; ++i) {
    const double a = 2 * kPi * (i + 0.5) / rim.normals, ca = std::cos(a), sa = std::sin(a);
    const double ex = c.cx + (c.radius + (half + 1) * kStep) * ca, ey = c.cy + (c.radius + (half + 1) * kStep) * sa;
    const double ix = c.cx + (c.radius - (half + 1) * kStep) * ca, iy = c.cy + (c.radius - (half + 1) * kStep) * sa;
    const double m = kEdgeMargin;
    if (std::min({ex, ix}) < m || std::min({ey, iy}) < m || std::max({ex, ix}) > w - m || std::max({ey, iy}) > h - m)
      continue;
    ++rim.visible;
    for (int k = -half; k <= half; ++k) {
      const double r = c.radius + k * kStep;
      float v[3];  // a one-channel texel is grey on all three
      detail::bilinear<detail::Edge::Clamp>(logFull.ptr<float>(0), w, h, 1, c.cx + r * ca, c.cy + r * sa, v);
      profile[static_cast<std::size_t>(k + half)] = std::exp(v[0]);
    }
    // Central differences two samples (half a pixel) apart, relative to the level there (so the
    // threshold is in log units per pixel), the peak of their magnitude.
    int best = -1;
    double bestValue = 0;
    auto derivative = [&](int k) {
      const double hi = profile[static_cast<std::size_t>(k + 2)], lo = profile[static_cast<std::size_t>(k - 2)];
      return (hi - lo) / (4 * kStep) / std::max(0.5 * (hi + lo), 1e-12);
    };
    for (int k = 3; k + 3 < static_cast<int>(profile.size()); ++k) {
      if (std::abs((k - half) * kStep) > reach) continue;
      const double g = std::abs(derivative(k));
      if (g > bestValue) bestValue = g, best = k;
    }
    if (best < 0 || bestValue < floor) continue;
    const double g0 = std::abs(derivative(best - 1)), g1 = bestValue, g2 = std::abs(derivative(best + 1));
    const double denom = g0 - 2 * g1 + g2;
    const double offset = denom < 0 ? std::clamp(0.5 * (g0 - g2) / denom, -0.5, 0.5) : 0.0;
    const double r = c.radius + (best - half + offset) * kStep;
    rim.points.emplace_back(c.cx + r * ca, c.cy + r * sa);
  }
  return rim;
}

// Sub-pixel refinement at full resolution and the circle's measures.
BallFit refineFull(const cv::Mat& logFull, Circle c, double reach, double floor) {
  BallFit fit;
  for (int round = 0; round < 4; ++round) {
    const RimEdges rim = rimEdges(logFull, c, reach, floor);
    if (rim.points.size() < 12) return fit;
    c = fitCircle(rim.points, c, 0.5);
    reach = std::max(1.5, 0.5 * reach);
  }
  const RimEdges rim = rimEdges(logFull, c, reach, floor);
  int near = 0;
  double sum2 = 0;
  std::vector<cv::Point2d> inliers;
  for (const cv::Point2d& p : rim.points) {
    const double res = std::hypot(p.x - c.cx, p.y - c.cy) - c.radius;
    if (std::abs(res) > 1.0) continue;
    ++near;
    sum2 += res * res;
    inliers.push_back(p);
  }
  if (inliers.size() >= 12) c = fitCircle(inliers, c, 0.5);
  fit.circle = c;
  fit.visible = rim.normals ? static_cast<double>(rim.visible) / rim.normals : 0;
  fit.support = rim.visible ? static_cast<double>(near) / rim.visible : 0;
  fit.rms = near ? std::sqrt(sum2 / near) : 0;
  return fit;
}

// Within a coarse pixel: refining both would find the same rim.
bool sameCircle(const Circle& a, const Circle& b) {
  return std::hypot(a.cx - b.cx, a.cy - b.cy) < 1.0 && std::abs(a.radius - b.radius) < 1.0;
}

}  // namespace

BallFit locateMirrorBall(const Image& image, const std::string& what, const BallRadiusPrior* prior) {
  const int w = image.width, h = image.height;
  if (w < 16 || h < 16) throw Error(what, "too small to find a mirror ball in");
  const cv::Mat logFull = logLuminance(image);
  const Coarse coarse = coarseEdges(logFull);
  const int cw = coarse.log8.cols, ch = coarse.log8.rows;
  const double shortSide = std::min(cw, ch);
  // A ball's radius is at least a tenth of the frame's short side; a tight crop cut by up to 15 %
  // of its radius on each side has a radius up to 0.5 / 0.85 of it, and a long frame's ball is
  // at most 0.6 of its long side.
  const double rMin = std::max(6.0, shortSide / 10), rMax = 0.6 * std::max(cw, ch);

  // Seeds: Hough's circles (centres a few pixels apart, so a reflection near the ball's centre
  // does not hide it) and the frame's inscribed circle.
  std::vector<cv::Vec3f> hough;
  cv::HoughCircles(coarse.log8, hough, cv::HOUGH_GRADIENT, 2, 4, 100, 30, static_cast<int>(rMin),
                   static_cast<int>(std::min(rMax, 0.5 * std::max(cw, ch))));
  if (hough.size() > 40) hough.resize(40);
  std::vector<Circle> seeds = {{0.5 * cw, 0.5 * ch, 0.5 * shortSide}};
  for (const cv::Vec3f& v : hough) seeds.push_back({v[0], v[1], v[2]});

  std::vector<Circle> candidates;
  for (const Circle& s : seeds) {
    std::vector<double> radii = supportedRadii(coarse, s.cx, s.cy, rMin, rMax, 0.3);
    if (radii.size() > 3) radii.resize(3);
    radii.push_back(s.radius);
    if (prior) radii.push_back(prior->radius * coarse.scale);  // the bracket's radius round every seed
    for (double r : radii) {
      // The seed itself and its coarse refinement (which edges inside the rim can pull off).
      for (const Circle& c : {Circle{s.cx, s.cy, r}, refineCoarse(coarse, {s.cx, s.cy, r})}) {
        if (!(c.radius >= rMin * 0.9 && c.radius <= rMax)) continue;
        if (std::none_of(candidates.begin(), candidates.end(), [&](const Circle& o) { return sameCircle(o, c); }))
          candidates.push_back(c);
      }
    }
  }

  // Gradient floor: three times the median gradient magnitude of the image (its texture and
  // noise), at least 0.02 log units per pixel.
  cv::Mat gx, gy, mag;
  cv::Sobel(logFull, gx, CV_32F, 1, 0, 3, 0.125);
  cv::Sobel(logFull, gy, CV_32F, 0, 1, 3, 0.125);
  cv::magnitude(gx, gy, mag);
  std::vector<float> g(mag.begin<float>(), mag.end<float>());
  std::nth_element(g.begin(), g.begin() + static_cast<std::ptrdiff_t>(g.size() / 2), g.end());
  const double floor = std::max(0.02, 3.0 * g[g.size() / 2]);

  BallFit best, closest;
  std::vector<BallFit> accepted;
  int considered = 0;
  // Largest first: once a circle convinces, only its near copies (and larger circles) can still
  // change the answer.
  std::sort(candidates.begin(), candidates.end(), [](const Circle& a, const Circle& b) { return a.radius > b.radius; });
  for (const Circle& c : candidates) {
    const Circle full{c.cx / coarse.scale, c.cy / coarse.scale, c.radius / coarse.scale};
    if (!accepted.empty() && full.radius < 0.9 * accepted.front().circle.radius) break;
    const BallFit fit = refineFull(logFull, full, std::max(2.0, 2.0 / coarse.scale), floor);
    ++considered;
    if (fit.circle.radius <= 0) continue;
    if (fit.support * std::min(1.0, fit.visible / 0.8) > closest.support * std::min(1.0, closest.visible / 0.8))
      closest = fit;
    const bool priorRadius = prior && std::abs(fit.circle.radius - prior->radius) <= prior->tolerance * prior->radius;
    if ((fit.support >= kMinSupport || (priorRadius && fit.support >= prior->minSupport)) && fit.visible >= kMinVisible)
      accepted.push_back(fit);
  }
  // The largest convincing circle; of its near copies (refined from other seeds) the best
  // supported one.
  for (const BallFit& fit : accepted)
    if (fit.circle.radius > best.circle.radius) best = fit;
  for (const BallFit& fit : accepted) {
    const double r = best.circle.radius;
    if (std::hypot(fit.circle.cx - best.circle.cx, fit.circle.cy - best.circle.cy) < 0.05 * r &&
        std::abs(fit.circle.radius - r) < 0.05 * r && fit.support > best.support)
      best = fit;
  }
  if (best.circle.radius <= 0) {
    char text[256];
    if (closest.circle.radius > 0)
      std::snprintf(text, sizeof text,
                    "no convincing mirror ball: the best circle (%.1f, %.1f, radius %.1f) has edge support "
                    "on %.0f %% of its visible rim, below %.0f %%",
                    closest.circle.cx, closest.circle.cy, closest.circle.radius, 100 * closest.support,
                    100 * kMinSupport);
    else
      std::snprintf(text, sizeof text, "no mirror ball found (no circle with an edge along its rim)");
    throw Error(what, text, ErrorTopic::MirrorBallCircle);
  }
  best.candidates = considered;
  return best;
}

Circle findMirrorBall(const Image& image, const std::string& what) { return locateMirrorBall(image, what).circle; }

std::string describe(const BallFit& fit) {
  char text[200];
  std::snprintf(text, sizeof text,
                "ball at %.1f, %.1f, radius %.1f (edge support on %.0f %% of the visible rim, %.0f %% of "
                "the rim in the frame, fit RMS %.2f px)",
                fit.circle.cx, fit.circle.cy, fit.circle.radius, 100 * fit.support, 100 * fit.visible, fit.rms);
  return text;
}

}  // namespace probe
