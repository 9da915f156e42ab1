// Finding a chrome ball (issue 12): per hard case of tests/support/ball_cases.h, the true circle,
// the circle locateMirrorBall finds, its radius error (%), centre error (px) and time, beside
// OpenCV's cv::HoughCircles alone as probe used it before (log luminance to 8 bits, a 5x5
// Gaussian, HOUGH_GRADIENT dp 1.5, the first circle), run in the same process on the same photo.
// Then a hand-cropped 3-frame ball bracket (`probe assemble --ball`): each frame cropped to its
// ball with other margins (other sizes), the ball moved up to 3 px: the time of centring and
// assembling it, and its merge's radiance error inside the ball against the same scene
// photographed uncropped and exactly aligned (both through the true response), beside the error of
// another aligned photograph of it (the noise floor).
// Usage: find_ball_bench [runs] [--real] [--file PHOTO]   (runs per timing, median; default 3;
// --real: the real photographs alone; --file PHOTO [RADIUS]: one photo's ball as `probe assemble
// --ball` finds it, knowing the bracket's radius when given)
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <opencv2/imgproc.hpp>
#include <optional>
#include <string>

#include "bench_common.h"
#include "probe/assemble/assemble.h"
#include "probe/assemble/ball_bracket.h"
#include "probe/ball/find_ball.h"
#include "probe/core/error.h"
#include "support/ball_cases.h"
#include "support/real_balls.h"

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
  cv::HoughCircles(lum8, circles, cv::HOUGH_GRADIENT, 1.5, shortSide / 4.0, 120, 40, shortSide / 8,
                   shortSide / 2);
  if (circles.empty()) return std::nullopt;
  return Circle{circles.front()[0], circles.front()[1], circles.front()[2]};
}

// "found | r err % | centre err px | ms" cells of one finder.
std::string cells(const std::optional<Circle>& found, const Circle& truth, double ms) {
  char text[160];
  if (!found) {
    std::snprintf(text, sizeof text, "none | - | - | %.0f", ms);
  } else {
    std::snprintf(text, sizeof text, "%.2f, %.2f, r %.2f | %.3f | %.2f | %.0f", found->cx,
                  found->cy, found->radius,
                  100 * std::abs(found->radius - truth.radius) / truth.radius,
                  std::hypot(found->cx - truth.cx, found->cy - truth.cy), ms);
  }
  return text;
}

}  // namespace
}  // namespace probe::bench

namespace probe::bench {
namespace {

void handCroppedBracket(int runs) {
  const Image env = readImage(test::sharedData() / "probes/latlong/lobby.exr");
  auto simulate = [&](double jitter, std::uint32_t seed) {
    ChromeBallOptions ball;
    ball.width = 900, ball.height = 600, ball.distance = 4,
    ball.focalPixels = test::focalFor(240, 4);
    ball.centerX = 450.3, ball.centerY = 300.6, ball.clutter = 12, ball.supersample = 3,
    ball.jitter = jitter;
    SimulateOptions camera;
    camera.stops = {-2, 0, 2};
    camera.seed = seed;
    return simulateChromeBall(env, gammaCurve(2.2), camera, ball);
  };
  const int margins[3][4] = {
      {6, 2, 9, 4}, {3, 8, 2, 7}, {10, 5, 4, 1}};  // left, top, right, bottom
  ChromeBallBracket moved = simulate(3, 5);
  std::string sizes;
  for (std::size_t j = 0; j < 3; ++j) {
    const Circle& c = moved.circles[j];
    const int x0 = static_cast<int>(std::floor(c.cx - c.radius)) - margins[j][0];
    const int y0 = static_cast<int>(std::floor(c.cy - c.radius)) - margins[j][1];
    const int w = static_cast<int>(std::ceil(c.cx + c.radius)) + margins[j][2] - x0;
    const int h = static_cast<int>(std::ceil(c.cy + c.radius)) + margins[j][3] - y0;
    const CodeImage& in = moved.simulated.bracket.images[j];
    CodeImage out(w, h, in.channels, in.bitsPerSample);
    for (int y = 0; y < h; ++y)
      for (int x = 0; x < w; ++x)
        for (int k = 0; k < in.channels; ++k)
          out.codes[(static_cast<std::size_t>(y) * w + x) * in.channels + k] =
              in.at(x0 + x, y0 + y, k);
    moved.simulated.bracket.images[j] = std::move(out);
    sizes += (sizes.empty() ? "" : ", ") + std::to_string(w) + "x" + std::to_string(h);
  }
  std::vector<double> ms;
  Bracket centred;
  BallBracketResult result;
  for (int run = 0; run < runs; ++run) {
    Bracket bracket = moved.simulated.bracket;
    const auto start = std::chrono::steady_clock::now();
    result = centreBallBracket(bracket);
    AssembleOptions options;
    options.deghost = true;  // as probe assemble runs it
    const AssembleResult assembled = assemble(bracket, options);
    ms.push_back(std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start)
                     .count());
    centred = std::move(bracket);
  }
  std::sort(ms.begin(), ms.end());
  const ResponseCurve curve = trueResponse(gammaCurve(2.2), 8, 3);
  const ChromeBallBracket aligned = simulate(0, 5), other = simulate(0, 6);
  const Image truth =
      mergeExposures(aligned.simulated.bracket, curve, estimateLevels(aligned.simulated.bracket));
  const double error =
      test::medianBallError(mergeExposures(centred, curve, estimateLevels(centred)), result.circle,
                            truth, aligned.circles[0]);
  const double floor = test::medianBallError(
      mergeExposures(other.simulated.bracket, curve, estimateLevels(other.simulated.bracket)),
      aligned.circles[0], truth, aligned.circles[0]);
  std::printf(
      "\nA hand-cropped 3-frame ball bracket (lobby.exr, ball radius 240 px, moved up to 3 px; "
      "frames %s):\n",
      sizes.c_str());
  std::printf(
      "| step | square | time ms (median of %d) | median rel. error in the ball | noise floor "
      "(another aligned photo) |\n",
      runs);
  std::printf("|---|---|---|---|---|\n");
  std::printf("| centreBallBracket + assemble (Debevec, deghost) | %dx%d | %.0f | %.4f | %.4f |\n",
              result.size, result.size, ms[ms.size() / 2], error, floor);
}

// Issue 26: every real photograph of ../shared/data/real-balls against its hand-measured circle
// (the bar: 1.5 % of the radius and 4 px of the centre), the ball found on the luminance of the
// codes (as `probe assemble --ball` looks) and as `probe convert --from mirrorball` reads the
// photo; and the empty scenes beside them, which must be refused.
void realPhotos(int runs) {
  std::printf(
      "\nReal photographs (../shared/data/real-balls, circles measured by hand to 1-2 px), median "
      "of %d runs:\n\n",
      runs);
  std::printf(
      "| photo | size | measured circle | probe found | r err %% | centre err px | rim support | "
      "ms | "
      "Hough found | r err %% | centre err px |\n|---|---|---|---|---|---|---|---|---|---|---|\n");
  int within = 0, houghWithin = 0, total = 0;
  for (const test::RealBall& b : test::realBalls()) {
    const CodeImage codes = readCodeImage(b.path());
    const Image lum = codeColour(codes);
    std::optional<BallFit> fit;
    std::string refused;
    const double ms = bench::medianMs(runs, [&] {
      try {
        fit = locateMirrorBall(lum, b.file, nullptr, BallPixels::DisplayCodes);
      } catch (const Error& e) {
        fit.reset();
        refused = e.problem();
      }
    });
    const std::optional<Circle> peer = bench::houghAlone(lum);
    const Circle& t = b.truth;
    std::optional<Circle> found;
    if (fit) found = fit->circle;
    auto ok = [&](const std::optional<Circle>& f) {
      return f && std::abs(f->radius - t.radius) <= test::kRealRadiusTol * t.radius &&
             std::hypot(f->cx - t.cx, f->cy - t.cy) <= test::kRealCentreTolPx;
    };
    within += ok(found);
    houghWithin += ok(peer);
    ++total;
    char support[32] = "-";
    if (fit)
      std::snprintf(support, sizeof support, "%.0f %% (%.2f)", 100 * fit->support, fit->energy);
    const std::string mine = bench::cells(found, t, ms);
    const std::string theirs = bench::cells(peer, t, 0);
    std::printf("| %s | %dx%d | %.1f, %.1f, r %.1f | %s | %s | %s |\n", b.file.c_str(), codes.width,
                codes.height, t.cx, t.cy, t.radius, mine.substr(0, mine.rfind('|')).c_str(),
                support,
                (mine.substr(mine.rfind('|') + 2) + " | " + theirs.substr(0, theirs.rfind('|') - 1))
                    .c_str());
    if (!fit) std::printf("|  | refused: %s |\n", refused.c_str());
    std::fflush(stdout);
  }
  std::printf(
      "\nwithin 1.5 %% of the radius and 4 px of the centre: probe %d of %d, HoughCircles alone %d "
      "of %d\n",
      within, total, houghWithin, total);
  for (const auto& path : test::realBallFreePhotos()) {
    try {
      const BallFit fit =
          locateMirrorBall(codeColour(readCodeImage(path)), path.filename().string(), nullptr,
                           BallPixels::DisplayCodes);
      std::printf("%s (no ball): found %s\n", path.filename().string().c_str(),
                  describe(fit).c_str());
    } catch (const Error& e) {
      std::printf("%s (no ball): refused (%s)\n", path.filename().string().c_str(),
                  e.problem().c_str());
    }
  }
}

}  // namespace
}  // namespace probe::bench

int main(int argc, char** argv) {
  using namespace probe;
  int runs = 3;
  bool realOnly = false;
  for (int i = 1; i < argc; ++i) {
    if (std::string(argv[i]) == "--real")
      realOnly = true;
    else if (std::string(argv[i]) == "--file" &&
             i + 1 < argc) {  // one photo's ball, as --ball finds it
      BallRadiusPrior prior;  // --file PHOTO RADIUS: knowing the bracket's radius
      if (i + 2 < argc) prior.radius = std::atof(argv[i + 2]);
      try {
        std::printf("%s\n",
                    describe(locateMirrorBall(codeColour(readCodeImage(argv[i + 1])), argv[i + 1],
                                              prior.radius > 0 ? &prior : nullptr,
                                              BallPixels::DisplayCodes))
                        .c_str());
      } catch (const Error& e) {
        std::printf("%s\n", e.what());
      }
      return 0;
    } else
      runs = std::max(1, std::atoi(argv[i]));
  }
  if (realOnly) {
    bench::realPhotos(runs);
    return 0;
  }
  std::printf(
      "Finding a chrome ball: 8-bit gamma-2.2 photos of the simulator's hard cases (4x4 rays per "
      "pixel), median of %d runs; none: no circle (probe refused, or Hough found none)\n\n",
      runs);
  std::printf(
      "| case | photo | true circle | probe found | r err %% | centre err px | probe ms | Hough "
      "found | "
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
    std::printf("| %s | %dx%d | %.2f, %.2f, r %.2f | %s | %s |\n", c.name.c_str(),
                photo.image.width, photo.image.height, t.cx, t.cy, t.radius,
                bench::cells(mine, t, msMine).c_str(), bench::cells(peer, t, msPeer).c_str());
    std::fflush(stdout);
    auto within = [&](const std::optional<Circle>& f) {
      return f && std::abs(f->radius - t.radius) < 0.005 * t.radius &&
             std::hypot(f->cx - t.cx, f->cy - t.cy) < 1.0;
    };
    probeWithin += within(mine);
    houghWithin += within(peer);
    ++total;
  }
  std::printf("\n");
  std::printf(
      "within 0.5 %% of the radius and 1 px of the centre: probe %d of %d, HoughCircles alone %d "
      "of %d\n",
      probeWithin, total, houghWithin, total);
  bench::handCroppedBracket(runs);
  bench::realPhotos(runs);
  return 0;
}
