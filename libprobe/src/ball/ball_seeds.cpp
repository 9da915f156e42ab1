// The coarse stage of finding a mirror ball (find_ball.cpp): the copy at most kCoarseSide pixels
// long, its edges, and the refinement of the seeds on it; and the reduced copies the rim is
// scanned on.
#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <opencv2/imgproc.hpp>
#include <vector>

#include "find_ball_detail.h"
#include "probe/core/stats.h"

namespace probe::detail::ball {

// Luminance of the image on a copy at most kCoarseSide pixels long (area averages of the clean
// values: NaN, infinite and negative pixels count as 0).
cv::Mat coarseLuminance(const Image& image, double scale) {
  const int w = image.width, h = image.height, c = image.channels;
  cv::Mat lum(h, w, CV_32F);
  for (int y = 0; y < h; ++y) {
    float* row = lum.ptr<float>(y);
    for (int x = 0; x < w; ++x) {
      const float* p = image.pixel(x, y);
      const float v = c >= 3 ? luminance(p[0], p[1], p[2]) : p[0];
      row[x] = std::isfinite(v) && v > 0 ? std::min(v, 1e30f) : 0.0f;
    }
  }
  if (scale >= 1) return lum;
  cv::Mat small;
  cv::resize(lum, small, cv::Size(), scale, scale, cv::INTER_AREA);
  return small;
}

// The floor under which log colour is held: kLogFloorOfMedian of the median positive luminance
// (in display codes).
float logFloor(const cv::Mat& lum, double gamma) {
  std::vector<float> values;
  values.reserve(lum.total());
  for (int y = 0; y < lum.rows; ++y)
    for (const float *p = lum.ptr<float>(y), *end = p + lum.cols; p != end; ++p)
      if (*p > 0) values.push_back(*p);
  if (values.empty()) return 1e-6f;
  auto mid = values.begin() + static_cast<std::ptrdiff_t>(values.size() / 2);
  std::nth_element(values.begin(), mid, values.end());
  return std::max(1e-6f, static_cast<float>(std::pow(kLogFloorOfMedian, gamma) * *mid));
}

Coarse coarseEdges(const cv::Mat& lum, double scale, float floor) {
  Coarse coarse;
  coarse.scale = scale;
  coarse.lum = Image(lum.cols, lum.rows, 1);
  cv::Mat small(lum.size(), CV_32F);
  for (int y = 0; y < lum.rows; ++y)
    for (int x = 0; x < lum.cols; ++x) {
      coarse.lum.at(x, y, 0) = lum.at<float>(y, x);
      small.at<float>(y, x) = std::log(std::max(lum.at<float>(y, x), floor));
    }
  // 8 bits over the 0.5th .. 99.5th percentiles: a lamp's glare or a black border does not
  // squeeze the rest into a few codes.
  std::vector<float> v(small.begin<float>(), small.end<float>());
  std::sort(v.begin(), v.end());
  const float lo = v[v.size() / 200], hi = v[v.size() - 1 - v.size() / 200];
  small.convertTo(coarse.log8, CV_8U, 255.0 / std::max(hi - lo, 1e-3f),
                  -lo * 255.0 / std::max(hi - lo, 1e-3f));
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
std::vector<double> supportedRadii(const Coarse& coarse, double cx, double cy, double rMin,
                                   double rMax, double minSupport) {
  const int bins = static_cast<int>(std::ceil(rMax)) + 2;
  std::vector<std::vector<std::uint8_t>> hit(static_cast<std::size_t>(bins),
                                             std::vector<std::uint8_t>(360, 0));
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
    for (int a = 0; a < 360; ++a)
      t[a] = {std::cos(2 * kPi * (a + 0.5) / 360 - kPi), std::sin(2 * kPi * (a + 0.5) / 360 - kPi)};
    return t;
  }();
  for (int r = static_cast<int>(std::floor(rMin));
       r <= static_cast<int>(std::ceil(rMax)) && r + 1 < bins; ++r) {
    if (r < 1) continue;
    int visible = 0, supported = 0;
    for (int a = 0; a < 360; ++a) {
      const double x = cx + r * sector[static_cast<std::size_t>(a)][0],
                   y = cy + r * sector[static_cast<std::size_t>(a)][1];
      if (x < 2 || y < 2 || x > w - 2 || y > h - 2) continue;
      ++visible;
      supported += hit[static_cast<std::size_t>(r - 1)][static_cast<std::size_t>(a)] |
                   hit[static_cast<std::size_t>(r)][static_cast<std::size_t>(a)] |
                   hit[static_cast<std::size_t>(r + 1)][static_cast<std::size_t>(a)];
    }
    if (visible >= 360 * kMinVisible)
      support[static_cast<std::size_t>(r)] = static_cast<double>(supported) / visible;
  }
  std::vector<double> radii;
  for (int r = bins - 2; r >= 1; --r) {
    const double s = support[static_cast<std::size_t>(r)];
    if (s >= minSupport && s >= support[static_cast<std::size_t>(r - 1)] &&
        s >= support[static_cast<std::size_t>(r + 1)])
      radii.push_back(r);
  }
  return radii;
}

// Weighted least-squares circle through points, Gauss-Newton from `start`; `huber` > 0 scales
// the weights down beyond that residual (pixels), so that a few stray points pull it little.
Circle fitCircle(const std::vector<cv::Point2d>& points, const std::vector<double>* weights,
                 Circle c, double huber) {
  for (int iteration = 0; iteration < 20; ++iteration) {
    double A[3][3] = {}, b[3] = {};
    for (std::size_t i = 0; i < points.size(); ++i) {
      const double dx = points[i].x - c.cx, dy = points[i].y - c.cy, d = std::hypot(dx, dy);
      if (d <= 1e-9) continue;
      const double res = d - c.radius;
      double wgt = weights ? (*weights)[i] : 1.0;
      if (huber > 0 && std::abs(res) > huber) wgt *= huber / std::abs(res);
      const double J[3] = {-dx / d, -dy / d, -1.0};
      for (int r = 0; r < 3; ++r) {
        for (int k = 0; k < 3; ++k) A[r][k] += wgt * J[r] * J[k];
        b[r] -= wgt * J[r] * res;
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
    c = fitCircle(points, nullptr, c, 1.0);
    band = std::max(1.5, 0.6 * band);
  }
  return c;
}

// The image at 1 / 2^level of its size (area averages of the clean values; its first three
// channels, or its first).
Image reduceImage(const Image& image, int level) {
  const int k = image.channels >= 3 ? 3 : 1;
  const int rw = image.width >> level, rh = image.height >> level, f = 1 << level;
  Image reduced(rw, rh, k);
  for (int y = 0; y < rh; ++y)
    for (int x = 0; x < rw; ++x) {
      double sum[3] = {0, 0, 0};
      for (int yy = y * f; yy < (y + 1) * f; ++yy)
        for (int xx = x * f; xx < (x + 1) * f; ++xx) {
          const float* p = image.pixel(xx, yy);
          for (int c = 0; c < k; ++c)
            sum[c] += std::isfinite(p[c]) && p[c] > 0 ? std::min(p[c], 1e30f) : 0.0f;
        }
      float* out = reduced.pixel(x, y);
      for (int c = 0; c < k; ++c) out[c] = static_cast<float>(sum[c] / (f * f));
    }
  return reduced;
}

// Three times the median gradient magnitude of the sampler's log colour (pixel differences on a
// grid of at most 2^18 pixels): the image's texture and noise, over which a rim's edge must rise.
double gradientFloor(const LogSampler& sampler, double minimum) {
  const int w = sampler.width(), h = sampler.height();
  const int stride =
      std::max(1, static_cast<int>(std::sqrt(static_cast<double>(w) * h / 262144.0)));
  std::vector<float> g;
  float p0[3], px[3], py[3];
  for (int y = 0; y + 1 < h; y += stride)
    for (int x = 0; x + 1 < w; x += stride) {
      sampler.at(x + 0.5, y + 0.5, p0);
      sampler.at(x + 1.5, y + 0.5, px);
      sampler.at(x + 0.5, y + 1.5, py);
      g.push_back(
          static_cast<float>(std::hypot(sampler.distance(px, p0), sampler.distance(py, p0))));
    }
  if (g.empty()) return minimum;
  std::nth_element(g.begin(), g.begin() + static_cast<std::ptrdiff_t>(g.size() / 2), g.end());
  return std::max(minimum, 3.0 * g[g.size() / 2]);
}

}  // namespace probe::detail::ball
