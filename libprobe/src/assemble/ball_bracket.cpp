#include "probe/assemble/ball_bracket.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <optional>

#include "probe/assemble/align.h"
#include "probe/ball/find_ball.h"
#include "probe/core/error.h"
#include "probe/core/stats.h"

namespace probe {

Image codeColour(const CodeImage& image) {
  const int n = image.channels, k = n >= 3 ? 3 : 1;
  Image out(image.width, image.height, k);
  for (std::size_t p = 0; p < image.pixelCount(); ++p)
    for (int c = 0; c < k; ++c) out.pixels[p * k + c] = image.code(p * n + c);
  return out;
}

namespace {

// One ball seen from one place has one radius (a hand-held camera's drift changes it by well under
// 1 %): a frame whose circle is this far off the others' median found something else (a lamp's
// disc in a mostly clipped frame).
constexpr double kRadiusMismatch = 0.03;
// Frames of one size whose circles agree this well (centre within the larger of 1.5 px and 0.5 %
// of the radius, radius within 1 %) saw one ball that did not move: a tripod bracket.
constexpr double kTripodCentrePx = 1.5, kTripodCentre = 0.005, kTripodRadius = 0.01;

double median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  const std::size_t n = v.size();
  return n % 2 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
}

// Every frame's ball: each on its own; then the frames whose ball did not convince alone (a dark
// frame's rim in the shadows) or whose radius is off the others' again, knowing the radius the
// others found; then a frame still without its ball, when the frames are of one size and at least
// half of them agree on one circle (a tripod's), takes that circle, the median of the agreeing
// frames' (a mostly clipped frame shows no rim at all). A frame that found its ball keeps it: a
// tripod nudged between exposures moves the ball (the living room's shortest frame by 1.8 px).
template <class Name>
void findBalls(const Bracket& bracket, BallBracketResult& result, const Name& name) {
  const std::size_t n = bracket.size();
  std::vector<std::optional<Error>> failed(n);
  std::vector<char> found(n, 0);  // the frame's circle stands (its own, or the bracket's below)
  auto take = [&](std::size_t j, const BallFit& fit) {
    BallBracketFrame& frame = result.frames[j];
    frame.circle = fit.circle;
    frame.support = fit.support;
    frame.visible = fit.visible;
    frame.rms = fit.rms;
    found[j] = 1;
  };
  for (std::size_t j = 0; j < n; ++j) {
    try {
      take(j, locateMirrorBall(codeColour(bracket.images[j]), name(j), nullptr,
                               BallPixels::DisplayCodes));
    } catch (const Error& e) {
      if (e.topic() != ErrorTopic::MirrorBallCircle) throw;
      failed[j] = e;
    }
  }
  // The bracket's radius: the one most found frames agree on (within kRadiusMismatch; ties to the
  // larger, since what a frame finds instead of the ball lies in its reflection), the median of
  // those.
  double radius = 0;
  std::size_t agreeing = 0;
  for (std::size_t j = 0; j < n; ++j) {
    if (!found[j]) continue;
    const double rj = result.frames[j].circle.radius;
    std::vector<double> near;
    for (std::size_t k = 0; k < n; ++k)
      if (found[k] && std::abs(result.frames[k].circle.radius - rj) <= kRadiusMismatch * rj)
        near.push_back(result.frames[k].circle.radius);
    const double m = median(near);
    if (near.size() > agreeing || (near.size() == agreeing && m > radius))
      agreeing = near.size(), radius = m;
  }
  // No frame found a ball: there is no radius to search at again, nor a circle to share.
  if (agreeing == 0) throw *failed.front();
  for (std::size_t j = 0; j < n; ++j) {
    const bool mismatched =
        found[j] && std::abs(result.frames[j].circle.radius - radius) > kRadiusMismatch * radius;
    if (found[j] && !mismatched) continue;
    BallRadiusPrior prior;
    prior.radius = radius;
    found[j] = 0;
    try {
      const BallFit fit = locateMirrorBall(codeColour(bracket.images[j]), name(j), &prior,
                                           BallPixels::DisplayCodes);
      if (std::abs(fit.circle.radius - radius) <= kRadiusMismatch * radius) {
        take(j, fit);
        result.frames[j].withPrior = true;
      }
    } catch (const Error& e) {
      if (e.topic() != ErrorTopic::MirrorBallCircle) throw;
    }
    if (!found[j]) {
      if (!failed[j]) {
        char text[200];
        std::snprintf(text, sizeof text,
                      "no convincing mirror ball: the circle found (radius %.1f px) is not the "
                      "ball the other "
                      "frames show (radius %.1f px)",
                      result.frames[j].circle.radius, radius);
        failed[j] = Error(name(j), text, ErrorTopic::MirrorBallCircle);
      }
    }
  }
  // A tripod bracket: the largest group of found frames that agree with one of them.
  bool sameSize = true;
  for (std::size_t j = 1; j < n; ++j)
    sameSize &= bracket.images[j].width == bracket.images[0].width &&
                bracket.images[j].height == bracket.images[0].height;
  auto agree = [&](const Circle& a, const Circle& b) {
    const double r = 0.5 * (a.radius + b.radius);
    return std::hypot(a.cx - b.cx, a.cy - b.cy) <= std::max(kTripodCentrePx, kTripodCentre * r) &&
           std::abs(a.radius - b.radius) <= kTripodRadius * r;
  };
  std::vector<std::size_t> group;
  if (sameSize)
    for (std::size_t j = 0; j < n; ++j) {
      if (!found[j]) continue;
      std::vector<std::size_t> members;
      for (std::size_t k = 0; k < n; ++k)
        if (found[k] && agree(result.frames[j].circle, result.frames[k].circle))
          members.push_back(k);
      if (members.size() > group.size()) group = members;
    }
  if (group.size() >= 2 && 2 * group.size() >= n) {
    std::vector<double> cx, cy, r;
    for (std::size_t k : group) {
      cx.push_back(result.frames[k].circle.cx);
      cy.push_back(result.frames[k].circle.cy);
      r.push_back(result.frames[k].circle.radius);
    }
    const Circle shared{median(cx), median(cy), median(r)};
    for (std::size_t j = 0; j < n; ++j) {
      if (found[j]) continue;
      BallBracketFrame& frame = result.frames[j];
      frame.bracketCircle = true;
      frame.circle = shared;
      found[j] = 1;
    }
  }
  for (std::size_t j = 0; j < n; ++j)
    if (!found[j]) throw *failed[j];
}

}  // namespace

BallBracketResult centreBallBracket(Bracket& bracket, const BallBracketOptions& options) {
  validateBracket(bracket, FrameSizes::Any);
  auto name = [&](std::size_t j) {
    return j < bracket.files.size() ? bracket.files[j].string() : "image " + std::to_string(j);
  };
  BallBracketResult result;
  result.frames.resize(bracket.size());
  for (std::size_t j = 0; j < bracket.size(); ++j) {
    const CodeImage& im = bracket.images[j];
    BallBracketFrame& frame = result.frames[j];
    frame.width = im.width;
    frame.height = im.height;
    if (options.circle) {
      const Circle& c = *options.circle;
      if (!(c.radius >= 4) || !(c.cx >= 0 && c.cx <= im.width && c.cy >= 0 && c.cy <= im.height)) {
        char text[160];
        std::snprintf(text, sizeof text,
                      "--ball %g,%g,%g: the centre lies outside the %d x %d frame or the radius is "
                      "under 4 px",
                      c.cx, c.cy, c.radius, im.width, im.height);
        throw Error(name(j), text);
      }
      frame.circle = c;
      continue;
    }
    frame.found = true;
  }
  if (!options.circle) findBalls(bracket, result, name);
  std::vector<double> radii;
  for (const BallBracketFrame& f : result.frames) radii.push_back(f.circle.radius);
  const double radius = options.size == BallSquareSize::Largest
                            ? *std::max_element(radii.begin(), radii.end())
                            : median(radii);
  const int size = std::max(8, static_cast<int>(std::lround(2 * radius)));
  result.size = size;
  result.circle = {0.5 * size, 0.5 * size, 0.5 * size};
  bracket.coverage.resize(bracket.size());
  for (std::size_t j = 0; j < bracket.size(); ++j) {
    // Square pixel (u, v) (centre u + 1/2 in continuous coordinates) lies d = u + 1/2 - S/2 from
    // the square's centre, so at cx + d k in the frame, k = r / (S/2); warpFrame's pixel centres
    // sit at integers, half a pixel from the continuous coordinates'.
    const Circle& c = result.frames[j].circle;
    const double k = c.radius / (0.5 * size);
    const double off = 0.5 - 0.5 * size;
    const Homography toFrame{{k, 0, c.cx - 0.5 + off * k, 0, k, c.cy - 0.5 + off * k, 0, 0, 1}};
    warpFrame(bracket.images[j], bracket.coverage[j], toFrame, size, size);
  }
  validateBracket(bracket);
  return result;
}

}  // namespace probe
