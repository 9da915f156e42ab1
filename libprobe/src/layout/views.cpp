#include "probe/layout/views.h"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <string>

#include "probe/core/error.h"
#include "probe/core/stats.h"
#include "../core/parallel.h"

namespace probe {
namespace {

constexpr double kDegrees = std::numbers::pi / 180;

LayoutGeometry latLongOf(int width) { return LayoutGeometry::of(Layout::LatLong, width, width / 2); }

// The rotation that unwraps a view of yaw `yaw` into the world frame.
Rotation unwrapping(double yaw) { return Rotation::fromYawPitchRoll(-yaw, 0, 0); }

Image unwrap(const Environment& view, double yaw, int width, const ConvertOptions& base, ConvertReport* report) {
  ConvertOptions options = base;
  options.rotation = unwrapping(yaw);
  return convertLayout(view, latLongOf(width), options, report);
}

const LayoutGeometry& geometryOf(const Environment& view) {
  const auto* image = std::get_if<LayoutImage>(&view.source);
  if (!image || image->geometry.layout != Layout::MirrorBall)
    throw Error("merging views: every view must be a mirror ball");
  return image->geometry;
}

// The angle from view direction d (view frame: forward -Z, up +Y; phi its angle from forward)
// to where the photographer stands: the camera at the centre and the body and tripod below it,
// the arc from forward `down` radians straight down.
double photographerDistance(const Vec3& d, double phi, double down) {
  const double along = std::atan2(-d.y, -d.z);  // d's angle down the arc's great circle
  if (down > 0 && along >= 0 && along <= down) return std::asin(std::min(1.0, std::abs(d.x)));  // beside the arc
  const double toEnd = std::acos(std::clamp(-d.y * std::sin(down) - d.z * std::cos(down), -1.0, 1.0));
  return std::min(phi, toEnd);
}

// View weights per lat-long pixel (the header's rule), without and with the photographer's cone.
struct ViewWeights {
  std::vector<float> unmasked, masked;
};
ViewWeights weights(const LayoutGeometry& ball, double yaw, int width, const BallViewOptions& o) {
  const LayoutGeometry g = latLongOf(width);
  double rim = o.convert.mirrorBallMaxAngleDegrees * kDegrees;
  if (ball.ballDistance > 0) rim = std::min(rim, std::numbers::pi - std::asin(1 / (2 * ball.ballDistance)));
  const Rotation toView = unwrapping(yaw).transposed();
  const double mask = o.maskDegrees * kDegrees, feather = std::max(1e-6, o.featherDegrees * kDegrees);
  ViewWeights w;
  w.unmasked.resize(static_cast<std::size_t>(g.width) * g.height);
  w.masked.resize(w.unmasked.size());
  detail::parallelFor(g.height, o.convert.threads, [&](int y) {
    for (int x = 0; x < g.width; ++x) {
      const Vec3 d = toView.apply(*pixelToDirection(g, x + 0.5, y + 0.5));
      const double phi = std::acos(std::clamp(-d.z, -1.0, 1.0));  // from forward (-Z)
      const double v = phi > rim ? 0.0 : std::pow(0.5 * (1 + std::cos(phi)), o.sharpness);
      const double t = std::clamp((photographerDistance(d, phi, o.maskDownDegrees * kDegrees) - mask) / feather, 0.0, 1.0);
      const std::size_t p = static_cast<std::size_t>(y) * g.width + x;
      w.unmasked[p] = static_cast<float>(v);
      w.masked[p] = static_cast<float>(v * (t * t * (3 - 2 * t)));
    }
  });
  return w;
}

std::vector<float> logLuminance(const Image& latlong) {
  std::vector<float> out(latlong.pixelCount());
  for (std::size_t p = 0; p < out.size(); ++p) {
    const float* c = latlong.pixels.data() + p * latlong.channels;
    out[p] = std::log(std::max(luminance(c[0], c[1], c[2]), 1e-6f));
  }
  return out;
}

// The weighted correlation of a with b shifted by s columns (b's column c - s against a's c),
// weights min(wa, wb) times the row's solid angle.
double shiftedCorrelation(const std::vector<float>& a, const std::vector<float>& wa, const std::vector<float>& b,
                          const std::vector<float>& wb, int width, int s) {
  const int height = width / 2;
  double sw = 0, sa = 0, sb = 0, saa = 0, sbb = 0, sab = 0;
  for (int y = 0; y < height; ++y) {
    const double solid = std::cos((0.5 - (y + 0.5) / height) * std::numbers::pi);
    const std::size_t row = static_cast<std::size_t>(y) * width;
    for (int x = 0; x < width; ++x) {
      const int xb = ((x - s) % width + width) % width;
      const double w = solid * std::min(wa[row + x], wb[row + xb]);
      if (w <= 0) continue;
      const double va = a[row + x], vb = b[row + xb];
      sw += w, sa += w * va, sb += w * vb, saa += w * va * va, sbb += w * vb * vb, sab += w * va * vb;
    }
  }
  if (sw <= 0) return -1;
  const double ma = sa / sw, mb = sb / sw;
  const double va = saa / sw - ma * ma, vb = sbb / sw - mb * mb;
  if (!(va > 0 && vb > 0)) return -1;
  return (sab / sw - ma * mb) / std::sqrt(va * vb);
}

// The best shift in [lo, hi] columns (inclusive, integers), refined by a parabola; score: its
// correlation.
double bestShift(const std::vector<float>& a, const std::vector<float>& wa, const std::vector<float>& b,
                 const std::vector<float>& wb, int width, int lo, int hi, double& score, int threads) {
  std::vector<double> scores(static_cast<std::size_t>(hi - lo + 1));
  detail::parallelFor(static_cast<int>(scores.size()), threads,
                      [&](int i) { scores[i] = shiftedCorrelation(a, wa, b, wb, width, lo + i); });
  const int best = static_cast<int>(std::max_element(scores.begin(), scores.end()) - scores.begin());
  score = scores[best];
  double offset = 0;
  if (best > 0 && best + 1 < static_cast<int>(scores.size())) {
    const double l = scores[best - 1], c = scores[best], r = scores[best + 1];
    const double denominator = l - 2 * c + r;
    if (denominator < 0) offset = std::clamp(0.5 * (l - r) / denominator, -0.5, 0.5);
  }
  return lo + best + offset;
}

}  // namespace

Image mergeBallViews(const std::vector<Environment>& views, const std::vector<double>& yawDegrees, int width,
                     const BallViewOptions& options, BallViewReport* report) {
  const std::size_t n = views.size();
  if (n < 2) throw Error("merging views needs 2 or more views, not " + std::to_string(n));
  if (!yawDegrees.empty() && yawDegrees.size() != n)
    throw Error("merging views: " + std::to_string(yawDegrees.size()) + " yaws for " + std::to_string(n) + " views");
  if (width < 16) throw Error("merging views: a lat-long of width " + std::to_string(width) + " is too small");
  for (const Environment& v : views) geometryOf(v);
  width += width % 2;
  std::vector<double> yaw = yawDegrees.empty() ? std::vector<double>(n, 0.0) : yawDegrees;

  BallViewReport local;
  BallViewReport& r = report ? *report : local;
  r = BallViewReport{};
  r.correlation.assign(n, 1.0);
  r.convert.resize(n);

  if (options.refineYaw || yawDegrees.empty()) {
    // At most 1024 columns for the search (0.35 degrees each), and 256 for a search all the way
    // round (then refined at the finer width within two coarse columns).
    const int fine = std::min(width, 1024);
    auto search = [&](int w, std::size_t v, double centre, double range) {
      const Image a = unwrap(views[0], yaw[0], w, options.convert, nullptr);
      const Image b = unwrap(views[v], centre, w, options.convert, nullptr);
      const std::vector<float> wa = weights(geometryOf(views[0]), yaw[0], w, options).masked;
      const std::vector<float> wb = weights(geometryOf(views[v]), centre, w, options).masked;
      const int reach = std::min(w / 2, static_cast<int>(std::ceil(range / 360.0 * w)));
      double score = -1;
      const double s = bestShift(logLuminance(a), wa, logLuminance(b), wb, w, -reach, reach, score, options.convert.threads);
      r.correlation[v] = score;
      return centre + s * 360.0 / w;
    };
    for (std::size_t v = 1; v < n; ++v) {
      double centre = yaw[v];
      if (yawDegrees.empty()) centre = search(std::min(width, 256), v, 0.0, 180.0);
      const double range = yawDegrees.empty() ? 2 * 360.0 / std::min(width, 256) : options.searchDegrees;
      yaw[v] = search(fine, v, centre, range);
      yaw[v] = std::remainder(yaw[v], 360.0);
    }
  }
  r.yawDegrees = yaw;

  // The merge at full width.
  const LayoutGeometry g = latLongOf(width);
  Image out(g.width, g.height, 4);
  std::vector<double> masked(static_cast<std::size_t>(g.width) * g.height, 0.0), unmasked(masked.size(), 0.0);
  std::vector<ViewWeights> viewWeights(n);
  std::vector<Image> unwrapped(n);
  for (std::size_t v = 0; v < n; ++v) {
    unwrapped[v] = unwrap(views[v], yaw[v], width, options.convert, &r.convert[v]);
    viewWeights[v] = weights(geometryOf(views[v]), yaw[v], width, options);
  }
  for (std::size_t v = 0; v < n; ++v) {
    for (std::size_t p = 0; p < masked.size(); ++p) {
      masked[p] += viewWeights[v].masked[p];
      unmasked[p] += viewWeights[v].unmasked[p];
    }
  }
  std::vector<double> share(n, 0.0);
  double total = 0, fallback = 0;
  for (int y = 0; y < g.height; ++y) {
    const double solid = std::cos((0.5 - (y + 0.5) / g.height) * std::numbers::pi);
    for (int x = 0; x < g.width; ++x) {
      const std::size_t p = static_cast<std::size_t>(y) * g.width + x;
      const bool useMasked = masked[p] > 0;
      const double sum = useMasked ? masked[p] : unmasked[p];
      float* o = out.pixel(x, y);
      o[3] = 1.0f;
      total += solid;
      if (!useMasked) fallback += solid;
      if (!(sum > 0)) continue;  // nothing sees it (cannot happen with a ball's ring): left 0
      double rgb[3] = {0, 0, 0};
      for (std::size_t v = 0; v < n; ++v) {
        const double w = (useMasked ? viewWeights[v].masked[p] : viewWeights[v].unmasked[p]) / sum;
        if (w <= 0) continue;
        share[v] += w * solid;
        const float* c = unwrapped[v].pixel(x, y);
        for (int k = 0; k < 3; ++k) rgb[k] += w * c[k];
      }
      for (int k = 0; k < 3; ++k) o[k] = static_cast<float>(rgb[k]);
    }
  }
  r.weightShare.resize(n);
  for (std::size_t v = 0; v < n; ++v) r.weightShare[v] = share[v] / total;
  r.unmaskedOnly = fallback / total;
  return out;
}

}  // namespace probe
