#include "probe/assemble/ball_bracket.h"

#include <algorithm>
#include <optional>
#include <cmath>
#include <cstdio>

#include "probe/assemble/align.h"
#include "probe/core/error.h"
#include "probe/core/stats.h"
#include "probe/layout/detect.h"

namespace probe {

Image codeLuminance(const CodeImage& image) {
  Image out(image.width, image.height, 1);
  const int n = image.channels;
  // Rec. 709 weights on the first three channels (alpha, if any, was taken out as coverage).
  for (std::size_t p = 0; p < image.pixelCount(); ++p) {
    float y = 0;
    if (n >= 3) {
      y = luminance(image.code(p * n), image.code(p * n + 1), image.code(p * n + 2));
    } else {
      for (int c = 0; c < n; ++c) y += image.code(p * n + c);
      y /= static_cast<float>(std::max(n, 1));
    }
    out.pixels[p] = y;
  }
  return out;
}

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
        std::snprintf(text, sizeof text, "--ball %g,%g,%g: the centre lies outside the %d x %d frame or the radius is under 4 px",
                      c.cx, c.cy, c.radius, im.width, im.height);
        throw Error(name(j), text);
      }
      frame.circle = c;
      continue;
    }
    frame.found = true;
  }
  if (!options.circle) {
    // Every frame on its own; then the frames whose ball did not convince alone (a dark frame's
    // rim in the shadows) again, knowing the radius the others found: the same ball from the
    // same place has one radius (a hand-held camera's drift changes it by well under 1 %).
    std::vector<std::optional<Error>> failed(bracket.size());
    std::vector<double> found;
    auto take = [&](std::size_t j, const BallFit& fit) {
      BallBracketFrame& frame = result.frames[j];
      frame.circle = fit.circle;
      frame.support = fit.support;
      frame.visible = fit.visible;
      frame.rms = fit.rms;
    };
    for (std::size_t j = 0; j < bracket.size(); ++j) {
      try {
        const BallFit fit = locateMirrorBall(codeLuminance(bracket.images[j]), name(j));
        take(j, fit);
        found.push_back(fit.circle.radius);
      } catch (const Error& e) {
        if (e.topic() != ErrorTopic::MirrorBallCircle) throw;
        failed[j] = e;
      }
    }
    for (std::size_t j = 0; j < bracket.size(); ++j) {
      if (!failed[j]) continue;
      if (found.empty()) throw *failed[j];
      std::vector<double> sorted = found;
      std::sort(sorted.begin(), sorted.end());
      BallRadiusPrior prior;
      prior.radius = sorted[sorted.size() / 2];
      try {
        take(j, locateMirrorBall(codeLuminance(bracket.images[j]), name(j), &prior));
      } catch (const Error& e) {
        if (e.topic() != ErrorTopic::MirrorBallCircle) throw;
        throw *failed[j];
      }
      result.frames[j].withPrior = true;
    }
  }
  std::vector<double> radii;
  for (const BallBracketFrame& f : result.frames) radii.push_back(f.circle.radius);
  std::sort(radii.begin(), radii.end());
  const std::size_t n = radii.size();
  const double radius = options.size == BallSquareSize::Largest
                            ? radii.back()
                            : (n % 2 ? radii[n / 2] : 0.5 * (radii[n / 2 - 1] + radii[n / 2]));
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
