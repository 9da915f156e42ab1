// Finding a chrome ball (issue 12): per hard case of tests/support/ball_cases.h, the true circle,
// the circle locateMirrorBall finds, its radius error (%), centre error (px) and time, beside
// OpenCV's cv::HoughCircles alone as probe used it before (log luminance to 8 bits, a 5x5
// Gaussian, HOUGH_GRADIENT dp 1.5, the first circle), run in the same process on the same photo.
// Usage: find_ball_bench [runs]   (runs per timing, median; default 3)
#include <opencv2/imgproc.hpp>

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <optional>
#include <string>

#include "bench_common.h"
#include "probe/core/error.h"
#include "probe/layout/detect.h"
#include "support/ball_cases.h"

namespace probe::bench {
namespace {

// The peer: the Hough-only finder probe shipped before issue 12, verbatim.
std::optional<Circle> houghAlone(const Image& image) {
  const int w = image.width, h = image.height, c = image.channels;
  cv::Mat lum(h, w, CV_32F);
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) {
      const float* p = image.pixel(x, y);
      float v = c >= 3 ? 0.2126f * p[0] + 0.7152f * p[1] + 0.0722f * p[2] : p[0];
      lum.at<float>(y, x) = std::log(std::max(std::isfinite(v) ? v : 0.0f, 1e-6f));
    }
  cv::Mat lum8;
  cv::normalize(lum, lum8, 0, 255, cv::NORM_MINMAX, CV_8U);
  cv::GaussianBlur(lum8, lum8, cv::Size(5, 5), 1.5);
  const int shortSide = std::min(w, h);
  std::vector<cv::Vec3f> circles;
  cv::HoughCircles(lum8, circles, cv::HOUGH_GRADIENT, 1.5, shortSide / 4.0, 120, 40, shortSide / 8, shortSide / 2);
  if (circles.empty()) return std::nullopt;
  return Circle{circles.front()[0], circles.front()[1], circles.front()[2]};
}

// "found | r err % | centre err px | ms" cells of one finder.
std::string cells(const std::optional<Circle>& found, const Circle& truth, double ms) {
  char text[160];
  if (!found) {
    std::snprintf(text, sizeof text, "none | - | - | %.0f", ms);
  } else {
    std::snprintf(text, sizeof text, "%.2f, %.2f, r %.2f | %.3f | %.2f | %.0f", found->cx, found->cy, found->radius,
                  100 * std::abs(found->radius - truth.radius) / truth.radius,
                  std::hypot(found->cx - truth.cx, found->cy - truth.cy), ms);
  }
  return text;
}

}  // namespace
}  // namespace probe::bench

int main(int argc, char** argv) {
  using namespace probe;
  const int runs = argc > 1 ? std::max(1, std::atoi(argv[1])) : 3;
  std::printf("Finding a chrome ball: 8-bit gamma-2.2 photos of the simulator's hard cases (4x4 rays per "
              "pixel), median of %d runs; none: no circle (probe refused, or Hough found none)\n\n",
              runs);
  std::printf("| case | photo | true circle | probe found | r err %% | centre err px | probe ms | Hough found | "
              "r err %% | centre err px | Hough ms |\n|---|---|---|---|---|---|---|---|---|---|---|\n");
  int probeWithin = 0, houghWithin = 0, total = 0;
  for (const test::BallCase& c : test::ballCases(4)) {
    const test::BallPhoto photo = test::photographBall(c);
    const Circle& t = photo.truth;
    std::optional<Circle> mine, peer;
    const double msMine = bench::medianMs(runs, [&] {
      try {
        mine = locateMirrorBall(photo.image, c.name).circle;
      } catch (const Error&) {
        mine.reset();
      }
    });
    const double msPeer = bench::medianMs(runs, [&] { peer = bench::houghAlone(photo.image); });
    std::printf("| %s | %dx%d | %.2f, %.2f, r %.2f | %s | %s |\n", c.name.c_str(), photo.image.width,
                photo.image.height, t.cx, t.cy, t.radius, bench::cells(mine, t, msMine).c_str(),
                bench::cells(peer, t, msPeer).c_str());
    std::fflush(stdout);
    auto within = [&](const std::optional<Circle>& f) {
      return f && std::abs(f->radius - t.radius) < 0.005 * t.radius && std::hypot(f->cx - t.cx, f->cy - t.cy) < 1.0;
    };
    probeWithin += within(mine);
    houghWithin += within(peer);
    ++total;
  }
  std::printf("\n");
  std::printf("within 0.5 %% of the radius and 1 px of the centre: probe %d of %d, HoughCircles alone %d of %d\n",
              probeWithin, total, houghWithin, total);
  return 0;
}
