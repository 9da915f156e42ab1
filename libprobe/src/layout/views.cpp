#include "probe/layout/views.h"

#include <algorithm>
#include <cmath>
#include <map>
#include <numbers>
#include <string>
#include <tuple>

#include "../core/parallel.h"
#include "probe/core/error.h"
#include "probe/core/stats.h"

namespace probe {
namespace {

constexpr double kDegrees = std::numbers::pi / 180;

LayoutGeometry latLongOf(int width) {
  return LayoutGeometry::of(Layout::LatLong, width, width / 2);
}

// A view's orientation: it was made as `--rotate yaw,pitch,roll` makes it (directions.h).
struct Pose {
  double yaw = 0, pitch = 0, roll = 0;
  // World direction d is seen in the view at direction toView().apply(d).
  Rotation toView() const { return Rotation::fromYawPitchRoll(yaw, pitch, roll); }
};

Image unwrap(const Environment& view, const Pose& pose, int width, const ConvertOptions& base,
             ConvertReport* report, int threads) {
  ConvertOptions options = base;
  options.rotation = pose.toView().transposed();
  return convertLayout(view, latLongOf(width), options, report, threads);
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
  if (down > 0 && along >= 0 && along <= down)
    return std::asin(std::min(1.0, std::abs(d.x)));  // beside the arc
  const double toEnd =
      std::acos(std::clamp(-d.y * std::sin(down) - d.z * std::cos(down), -1.0, 1.0));
  return std::min(phi, toEnd);
}

// One view's weight at view direction d (the header's rule), without and with the photographer's
// mask.
struct WeightRule {
  double rim, mask, feather, down, sharpness;
  WeightRule(const LayoutGeometry& ball, const BallViewOptions& o)
      : rim(o.convert.mirrorBallMaxAngleDegrees * kDegrees),
        mask(o.maskDegrees * kDegrees),
        feather(std::max(1e-6, o.featherDegrees * kDegrees)),
        down(o.maskDownDegrees * kDegrees),
        sharpness(o.sharpness) {
    if (ball.ballDistance > 0)
      rim = std::min(rim, std::numbers::pi - std::asin(1 / (2 * ball.ballDistance)));
  }
  std::pair<double, double> operator()(const Vec3& d) const {
    const double phi = std::acos(std::clamp(-d.z, -1.0, 1.0));  // from forward (-Z)
    if (phi > rim) return {0.0, 0.0};
    const double c = 0.5 * (1 - d.z);  // cos^2(phi / 2) = (1 + cos phi) / 2
    const double c2 = c * c, c4 = c2 * c2;
    const double v = sharpness == 8 ? c4 * c4 : std::pow(c, sharpness);
    const double t = std::clamp((photographerDistance(d, phi, down) - mask) / feather, 0.0, 1.0);
    return {v, v * (t * t * (3 - 2 * t))};
  }
};

// View weights per lat-long pixel, without and with the photographer's mask.
struct ViewWeights {
  std::vector<float> unmasked, masked;
};
ViewWeights weights(const LayoutGeometry& ball, const Pose& pose, int width,
                    const BallViewOptions& o, int threads) {
  const LayoutGeometry g = latLongOf(width);
  const WeightRule rule(ball, o);
  const Rotation toView = pose.toView();
  ViewWeights w;
  w.unmasked.resize(static_cast<std::size_t>(g.width) * g.height);
  w.masked.resize(w.unmasked.size());
  detail::parallelFor(g.height, threads, [&](int y) {
    for (int x = 0; x < g.width; ++x) {
      const auto [v, m] = rule(toView.apply(*pixelToDirection(g, x + 0.5, y + 0.5)));
      const std::size_t p = static_cast<std::size_t>(y) * g.width + x;
      w.unmasked[p] = static_cast<float>(v);
      w.masked[p] = static_cast<float>(m);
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
double shiftedCorrelation(const std::vector<float>& a, const std::vector<float>& wa,
                          const std::vector<float>& b, const std::vector<float>& wb, int width,
                          int s) {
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
      sw += w, sa += w * va, sb += w * vb, saa += w * va * va, sbb += w * vb * vb,
          sab += w * va * vb;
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
double bestShift(const std::vector<float>& a, const std::vector<float>& wa,
                 const std::vector<float>& b, const std::vector<float>& wb, int width, int lo,
                 int hi, double& score, int threads) {
  std::vector<double> scores(static_cast<std::size_t>(hi - lo + 1));
  detail::parallelFor(static_cast<int>(scores.size()), threads,
                      [&](int i) { scores[i] = shiftedCorrelation(a, wa, b, wb, width, lo + i); });
  const int best =
      static_cast<int>(std::max_element(scores.begin(), scores.end()) - scores.begin());
  score = scores[best];
  double offset = 0;
  if (best > 0 && best + 1 < static_cast<int>(scores.size())) {
    const double l = scores[best - 1], c = scores[best], r = scores[best + 1];
    const double denominator = l - 2 * c + r;
    if (denominator < 0) offset = std::clamp(0.5 * (l - r) / denominator, -0.5, 0.5);
  }
  return lo + best + offset;
}

// Weighted correlation sums, added up in a fixed order whatever the thread count.
struct Moments {
  double w = 0, a = 0, b = 0, aa = 0, bb = 0, ab = 0;
  void add(double weight, double va, double vb) {
    w += weight, a += weight * va, b += weight * vb, aa += weight * va * va, bb += weight * vb * vb,
        ab += weight * va * vb;
  }
  void add(const Moments& m) { w += m.w, a += m.a, b += m.b, aa += m.aa, bb += m.bb, ab += m.ab; }
  double correlation() const {
    if (w <= 0) return -1;
    const double ma = a / w, mb = b / w, va = aa / w - ma * ma, vb = bb / w - mb * mb;
    if (!(va > 0 && vb > 0)) return -1;
    return (ab / w - ma * mb) / std::sqrt(va * vb);
  }
};

// The whole orientation of a view against the reference view, refined from `start` (its yaw
// found by the column search): yaw, pitch and roll by a pattern search (steps from firstStep
// degrees halved down to lastStep) for the best weighted correlation of log luminance, pitch and
// roll within tiltSearchDegrees. A candidate pose is scored without unwrapping the view again: the
// view unwrapped at `start` is resampled (bilinearly, in log luminance) at the directions the
// candidate sees, and its weights are computed at them.
Pose refinePose(const std::vector<float>& refLog, const std::vector<float>& refWeight,
                const Image& startUnwrapped, const Pose& start, const LayoutGeometry& ball,
                int width, const BallViewOptions& o, bool turnYaw, double firstStep,
                double lastStep, double& score, int threads) {
  const LayoutGeometry g = latLongOf(width);
  const int height = g.height;
  const std::vector<float> startLog = logLuminance(startUnwrapped);
  const WeightRule rule(ball, o);
  const Rotation fromStart = start.toView().transposed();  // view frame -> the start's world frame
  std::vector<Vec3> directions(static_cast<std::size_t>(width) * height);
  std::vector<double> solid(height);
  for (int y = 0; y < height; ++y) {
    solid[y] = std::cos((0.5 - (y + 0.5) / height) * std::numbers::pi);
    for (int x = 0; x < width; ++x)
      directions[static_cast<std::size_t>(y) * width + x] = *pixelToDirection(g, x + 0.5, y + 0.5);
  }
  auto sample = [&](const Vec3& d) {  // the start's unwrapped log luminance at world direction d
    const auto p = directionToPixel(g, d);
    const double fx = p[0] - 0.5, fy = std::clamp(p[1] - 0.5, 0.0, height - 1.0);
    const int x0 = static_cast<int>(std::floor(fx)),
              y0 = std::min(static_cast<int>(fy), height - 2);
    const double tx = fx - x0, ty = fy - y0;
    const int xa = (x0 % width + width) % width, xb = (xa + 1) % width;
    const float* r0 = startLog.data() + static_cast<std::size_t>(y0) * width;
    const float* r1 = r0 + width;
    return (1 - ty) * ((1 - tx) * r0[xa] + tx * r0[xb]) + ty * ((1 - tx) * r1[xa] + tx * r1[xb]);
  };
  // Texels the reference weighs under 1e-3 of its most (over 99 degrees from its centre) add
  // next to nothing to the correlation and are left out of the search.
  const float least = 1e-3f * *std::max_element(refWeight.begin(), refWeight.end());
  std::vector<Moments> rows(height);
  auto evaluate = [&](const Pose& pose) {
    const Rotation toView = pose.toView();
    detail::parallelFor(height, threads, [&](int y) {
      Moments m;
      for (int x = 0; x < width; ++x) {
        const std::size_t p = static_cast<std::size_t>(y) * width + x;
        if (refWeight[p] <= least) continue;
        const Vec3 v = toView.apply(directions[p]);
        const double w = std::min<double>(refWeight[p], rule(v).second) * solid[y];
        if (w <= 0) continue;
        m.add(w, refLog[p], sample(fromStart.apply(v)));
      }
      rows[y] = m;
    });
    Moments all;
    for (const Moments& m : rows) all.add(m);
    return all.correlation();
  };
  Pose best = start;
  score = evaluate(best);
  for (double step = firstStep; step >= lastStep; step /= 2) {
    for (bool improved = true; improved;) {
      improved = false;
      for (int axis = 0; axis < 3; ++axis)
        for (double sign : {-1.0, 1.0}) {
          Pose p = best;
          double& angle = axis == 0 ? p.yaw : axis == 1 ? p.pitch : p.roll;
          angle += sign * step;
          if (axis > 0 && std::abs(angle) > o.tiltSearchDegrees) continue;
          if (axis == 0 && !turnYaw) continue;
          const double c = evaluate(p);
          if (c > score) score = c, best = p, improved = true;
        }
    }
  }
  return best;
}

}  // namespace

Image mergeBallViews(const std::vector<Environment>& views, const std::vector<double>& yawDegrees,
                     int width, const BallViewOptions& options, BallViewReport* report,
                     int threads) {
  const std::size_t n = views.size();
  if (n < 2) throw Error("merging views needs 2 or more views, not " + std::to_string(n));
  if (!yawDegrees.empty() && yawDegrees.size() != n)
    throw Error("merging views: " + std::to_string(yawDegrees.size()) + " yaws for " +
                std::to_string(n) + " views");
  if (width < 16)
    throw Error("merging views: a lat-long of width " + std::to_string(width) + " is too small");
  for (const Environment& v : views) geometryOf(v);
  width += width % 2;
  std::vector<double> yaw = yawDegrees.empty() ? std::vector<double>(n, 0.0) : yawDegrees;

  BallViewReport local;
  BallViewReport& r = report ? *report : local;
  r = BallViewReport{};
  r.correlation.assign(n, 1.0);
  r.convert.resize(n);

  std::vector<Pose> pose(n);
  for (std::size_t v = 0; v < n; ++v) pose[v].yaw = yaw[v];
  const bool searchYaw = options.refineYaw || yawDegrees.empty();
  if (searchYaw || options.refineTilt) {
    // The reference view's log luminance and masked weights at a width, made once per width (a
    // map: what it returns stays valid as more widths are added).
    std::map<int, std::pair<std::vector<float>, std::vector<float>>> references;
    auto reference = [&](int w) -> const std::pair<std::vector<float>, std::vector<float>>& {
      auto it = references.find(w);
      if (it == references.end())
        it = references
                 .emplace(
                     w,
                     std::pair{logLuminance(
                                   unwrap(views[0], pose[0], w, options.convert, nullptr, threads)),
                               weights(geometryOf(views[0]), pose[0], w, options, threads).masked})
                 .first;
      return it->second;
    };
    // The yaw: at most 1024 columns for the search (0.35 degrees each), and 256 for a search all
    // the way round (then refined at the finer width within two coarse columns).
    const int fine = std::min(width, 1024);
    auto search = [&](int w, std::size_t v, double centre, double range) {
      const auto& [la, wa] = reference(w);
      const Pose at{centre, 0, 0};
      const Image b = unwrap(views[v], at, w, options.convert, nullptr, threads);
      const std::vector<float> wb = weights(geometryOf(views[v]), at, w, options, threads).masked;
      const int reach = std::min(w / 2, static_cast<int>(std::ceil(range / 360.0 * w)));
      double score = -1;
      const double s = bestShift(la, wa, logLuminance(b), wb, w, -reach, reach, score, threads);
      r.correlation[v] = score;
      return centre + s * 360.0 / w;
    };
    for (std::size_t v = 1; v < n; ++v) {
      if (searchYaw) {
        double centre = yaw[v];
        if (yawDegrees.empty()) centre = search(std::min(width, 256), v, 0.0, 180.0);
        const double range =
            yawDegrees.empty() ? 2 * 360.0 / std::min(width, 256) : options.searchDegrees;
        pose[v].yaw = search(fine, v, centre, range);
      }
      if (options.refineTilt) {
        // The whole turn: in steps of 2 to 1/4 degree at 256 columns (1.4 degrees each), then of
        // 1/8 to 1/64 at 512.
        for (const auto& [w, first, last] : {std::tuple{std::min(width, 256), 2.0, 0.25},
                                             std::tuple{std::min(width, 512), 0.125, 1.0 / 64}}) {
          const auto& [la, wa] = reference(w);
          const Image b = unwrap(views[v], pose[v], w, options.convert, nullptr, threads);
          pose[v] = refinePose(la, wa, b, pose[v], geometryOf(views[v]), w, options, searchYaw,
                               first, last, r.correlation[v], threads);
        }
      }
      pose[v].yaw = std::remainder(pose[v].yaw, 360.0);
    }
  }
  for (const Pose& p : pose) {
    r.yawDegrees.push_back(p.yaw);
    r.pitchDegrees.push_back(p.pitch);
    r.rollDegrees.push_back(p.roll);
  }

  // The merge at full width.
  const LayoutGeometry g = latLongOf(width);
  Image out(g.width, g.height, 4);
  std::vector<double> masked(static_cast<std::size_t>(g.width) * g.height, 0.0),
      unmasked(masked.size(), 0.0);
  std::vector<ViewWeights> viewWeights(n);
  std::vector<Image> unwrapped(n);
  for (std::size_t v = 0; v < n; ++v) {
    unwrapped[v] = unwrap(views[v], pose[v], width, options.convert, &r.convert[v], threads);
    viewWeights[v] = weights(geometryOf(views[v]), pose[v], width, options, threads);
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
