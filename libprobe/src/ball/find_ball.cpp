// Finding a mirror ball in a photograph (find_ball.h states the method). Three scales: seeds and
// their radii on a copy at most kCoarseSide pixels long (Canny edges, Hough); each seed scored
// there against the rim's edges and the best few searched round; then those refined on a copy
// where their radius is at most kWorkRadius pixels, where the rim is the set of local maxima of
// the radial derivative of log colour along the rim's normals, located to a fraction of a pixel
// by a parabola through each.
#include "probe/ball/find_ball.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <memory>
#include <opencv2/imgproc.hpp>
#include <vector>

#include "../core/bilinear.h"
#include "find_ball_detail.h"
#include "probe/core/error.h"
#include "probe/core/stats.h"

namespace probe {

using namespace detail::ball;

namespace {

// An edge across a rim normal: the point and its strength.
struct RimEdge {
  double x, y;
  float strength;  // |d log colour / d r|, per pixel
};

// Every edge candidate along the normals of a circle: on each normal inside the frame, the local
// maxima of the radial derivative of log colour within `reach` of the circle, above `floor` (log
// units per pixel) and across the normal (the gradient within acos(kRadialCos) of radial).
struct RimScan {
  Circle circle;
  double floor = 0;  // the strength an edge needed
  int normals = 0;
  int visible = 0;                         // normals inside the frame
  std::vector<std::vector<RimEdge>> rays;  // per normal (empty: none, or not visible)
};

RimScan scanRim(const LogSampler& sampler, const Circle& c, double reach, double floor,
                int maxNormals = 2048, bool locateInCodes = false) {
  RimScan scan;
  scan.circle = c;
  scan.floor = floor;
  const int w = sampler.width(), h = sampler.height(), k = sampler.channels();
  scan.normals = std::clamp(static_cast<int>(2 * kPi * c.radius / 1.5), 90, maxNormals);
  scan.rays.resize(static_cast<std::size_t>(scan.normals));
  constexpr double kStep = 0.25;
  constexpr int kSpan = 2;  // the derivative over 2 kSpan samples: one pixel
  const int half = static_cast<int>(std::ceil(reach / kStep)) + kSpan + 1;
  const int n = 2 * half + 1;
  std::vector<float> profile(static_cast<std::size_t>(n) * k);
  std::vector<double> derivative(static_cast<std::size_t>(n), 0.0);
  // The profile and its derivative in display codes (locateInCodes only).
  std::vector<double> located(locateInCodes ? static_cast<std::size_t>(n) : 0, 0.0);
  std::vector<float> codes(locateInCodes ? static_cast<std::size_t>(n) * k : 0);
  const double toCode = 1.0 / sampler.gamma();
  // A gradient within acos(kRadialCos) of the normal: radial^2 >= ratio * tangential^2.
  const double radialRatio = kRadialCos * kRadialCos / (1 - kRadialCos * kRadialCos);
  for (int i = 0; i < scan.normals; ++i) {
    const double a = 2 * kPi * (i + 0.5) / scan.normals, ca = std::cos(a), sa = std::sin(a);
    // Looked along where the rim and half a pixel beyond it lie in the frame (a ball cropped a
    // pixel from the edge still shows its rim), and the inner end of the profile too.
    const double ox = c.cx + (c.radius + 0.5) * ca, oy = c.cy + (c.radius + 0.5) * sa;
    const double ix = c.cx + (c.radius - reach - 1) * ca, iy = c.cy + (c.radius - reach - 1) * sa;
    if (ox < 0 || oy < 0 || ox > w || oy > h || ix < 0 || iy < 0 || ix > w || iy > h) continue;
    ++scan.visible;
    for (int j = 0; j < n; ++j) {
      const double r = c.radius + (j - half) * kStep;
      sampler.at(c.cx + r * ca, c.cy + r * sa, profile.data() + static_cast<std::size_t>(j) * k);
    }
    for (int j = kSpan; j + kSpan < n; ++j)
      derivative[static_cast<std::size_t>(j)] =
          sampler.distance(profile.data() + static_cast<std::size_t>(j + kSpan) * k,
                           profile.data() + static_cast<std::size_t>(j - kSpan) * k);
    if (locateInCodes) {
      for (std::size_t q = 0; q < codes.size(); ++q)
        codes[q] = static_cast<float>(std::exp(toCode * profile[q]));
      for (int j = kSpan; j + kSpan < n; ++j)
        located[static_cast<std::size_t>(j)] =
            sampler.distance(codes.data() + static_cast<std::size_t>(j + kSpan) * k,
                             codes.data() + static_cast<std::size_t>(j - kSpan) * k);
    }
    std::vector<RimEdge>& edges = scan.rays[static_cast<std::size_t>(i)];
    for (int j = kSpan + 1; j + kSpan + 1 < n; ++j) {
      if (std::abs((j - half) * kStep) > reach) continue;
      const double g1 = derivative[static_cast<std::size_t>(j)];
      const double g0 = derivative[static_cast<std::size_t>(j - 1)],
                   g2 = derivative[static_cast<std::size_t>(j + 1)];
      if (!(g1 >= floor && g1 > g0 && g1 >= g2)) continue;
      // Located at the log derivative's peak (parabola through it), or at the peak of the
      // derivative in display codes within a pixel of it (locateInCodes).
      int at = j;
      const std::vector<double>& d = locateInCodes ? located : derivative;
      if (locateInCodes)
        for (int q = std::max(kSpan + 1, j - 4); q <= std::min(n - kSpan - 2, j + 4); ++q)
          if (d[static_cast<std::size_t>(q)] > d[static_cast<std::size_t>(at)]) at = q;
      const double l0 = d[static_cast<std::size_t>(at - 1)], l1 = d[static_cast<std::size_t>(at)],
                   l2 = d[static_cast<std::size_t>(at + 1)];
      const double denom = l0 - 2 * l1 + l2;
      const double offset = denom < 0 ? std::clamp(0.5 * (l0 - l2) / denom, -0.5, 0.5) : 0.0;
      const double r = c.radius + (at - half + offset) * kStep;
      const double x = c.cx + r * ca, y = c.cy + r * sa;
      float t0[3], t1[3];
      sampler.at(x - 0.5 * sa, y + 0.5 * ca, t0);
      sampler.at(x + 0.5 * sa, y - 0.5 * ca, t1);
      const double tangential = sampler.distance(t0, t1);
      if (g1 * g1 < radialRatio * tangential * tangential) continue;
      edges.push_back({x, y, static_cast<float>(g1)});
    }
  }
  return scan;
}

// The weight of an edge's vote: its strength over the noise floor, at most kMaxEdgeWeight (a
// lamp's edge crossing the rim is one edge, not many).
double edgeWeight(const RimEdge& e, double floor) {
  return std::min(e.strength / floor, kMaxEdgeWeight);
}

// A normal's vote for circle c: its edge with the largest weight times a kernel of its distance
// from the circle (1 - (d / tol)^2 within tol).
struct Vote {
  const RimEdge* edge = nullptr;
  double weight = 0;
};
Vote voteOf(const std::vector<RimEdge>& edges, const Circle& c, double tol, double floor) {
  Vote vote;
  for (const RimEdge& e : edges) {
    const double d = (std::hypot(e.x - c.cx, e.y - c.cy) - c.radius) / tol;
    if (std::abs(d) >= 1) continue;
    const double weight = edgeWeight(e, floor) * (1 - d * d);
    if (weight > vote.weight) vote = {&e, weight};
  }
  return vote;
}

// How strongly the scan's edges support circle c: the normals' votes summed. Smooth in the
// circle, so that a refinement climbs it to the middle of the rim's edges.
double scoreOf(const RimScan& scan, const Circle& c, double tol) {
  double score = 0;
  for (const std::vector<RimEdge>& edges : scan.rays)
    score += voteOf(edges, c, tol, scan.floor).weight;
  return score;
}

// Centres and radii within tol of each other (pixels).
bool sameCircle(const Circle& a, const Circle& b, double tol) {
  return std::hypot(a.cx - b.cx, a.cy - b.cy) < tol && std::abs(a.radius - b.radius) < tol;
}

// The circles within `move` of the scan's (centre and radius) that its edges support best
// (scoreOf), searched exhaustively, so that every start in the box ends at the same circles:
// centres on a 17 x 17 grid over the box, for each the radius the edges' weights vote for (each
// edge's distance from that centre into a histogram of radii, two bins by linear interpolation:
// a triangular kernel); the grid's local maxima within `rivals` of its best (up to `peaks` of
// them, the best first: rival readings of a rim, such as a bright band's inner and outer edges),
// each searched on a grid shrunk round it until its step is a quarter pixel, then reweighted
// least squares on each normal's voting edge while the score grows. Ties go to the larger circle:
// the rim is the ball's outermost edge.
class Consensus {
 public:
  // Radii within [rLow, rHigh] only (default: within `move` of the scan's).
  Consensus(const RimScan& scan, double move, double tol, double rLow = -1, double rHigh = -1)
      : scan_(scan),
        move_(move),
        tol_(tol),
        rLow_(rLow >= 0 ? rLow : scan.circle.radius - move),
        rHigh_(rHigh >= 0 ? rHigh : scan.circle.radius + move) {
    // Each normal's strongest edges (a textured background adds many weak ones).
    constexpr std::size_t kEdgesPerNormal = 4;
    std::vector<const RimEdge*> ray;
    for (const std::vector<RimEdge>& normal : scan.rays) {
      ray.clear();
      for (const RimEdge& e : normal) ray.push_back(&e);
      if (ray.size() > kEdgesPerNormal) {
        std::partial_sort(
            ray.begin(), ray.begin() + kEdgesPerNormal, ray.end(),
            [](const RimEdge* a, const RimEdge* b) { return a->strength > b->strength; });
        ray.resize(kEdgesPerNormal);
      }
      edges_.insert(edges_.end(), ray.begin(), ray.end());
    }
    for (const RimEdge* e : edges_) weights_.push_back(edgeWeight(*e, scan.floor));
  }

  std::vector<Circle> circles(int peaks, double rivals) {
    const Circle& c0 = scan_.circle;
    if (edges_.size() < 12) return {c0};
    const Grid grid = search(c0.cx, c0.cy, move_);
    // The grid's local maxima, best first.
    std::vector<int> order;
    const int side = 2 * kCells + 1;
    for (int i = 0; i < side * side; ++i) {
      const double s = grid.score[static_cast<std::size_t>(i)];
      if (s < 0 || s < rivals * grid.best) continue;
      const int ix = i % side, iy = i / side;
      bool peak = true;
      for (int dy = -1; dy <= 1 && peak; ++dy)
        for (int dx = -1; dx <= 1 && peak; ++dx) {
          const int jx = ix + dx, jy = iy + dy;
          if ((dx || dy) && jx >= 0 && jy >= 0 && jx < side && jy < side)
            peak = grid.score[static_cast<std::size_t>(jy * side + jx)] <= s;
        }
      if (peak) order.push_back(i);
    }
    std::sort(order.begin(), order.end(), [&](int a, int b) {
      return grid.score[static_cast<std::size_t>(a)] > grid.score[static_cast<std::size_t>(b)];
    });
    if (static_cast<int>(order.size()) > peaks) order.resize(static_cast<std::size_t>(peaks));
    std::vector<Circle> found;
    for (int i : order) {
      Circle c = grid.circle[static_cast<std::size_t>(i)];
      double step = grid.step;
      while (step > 0.25) {
        const Grid finer = search(c.cx, c.cy, 2 * step);
        c = finer.circle[static_cast<std::size_t>(finer.bestCell)];
        step = finer.step;
      }
      c = polish(c);
      if (std::none_of(found.begin(), found.end(),
                       [&](const Circle& o) { return sameCircle(o, c, 0.5); }))
        found.push_back(c);
    }
    if (found.empty()) found.push_back(c0);
    return found;
  }

 private:
  static constexpr int kCells = 8;  // cells each side of a grid's centre
  struct Grid {
    double step = 0;
    std::vector<double> score;   // per cell; -1 outside the box
    std::vector<Circle> circle;  // per cell, with the radius its edges vote for
    double best = -1;
    int bestCell = 0;
  };

  Grid search(double cx, double cy, double half) {
    const Circle& c0 = scan_.circle;
    Grid grid;
    grid.step = half / kCells;
    const int side = 2 * kCells + 1;
    grid.score.assign(static_cast<std::size_t>(side * side), -1.0);
    grid.circle.assign(static_cast<std::size_t>(side * side), c0);
    // Radius bins as wide as the centres' step (a finer radius than the centre could use is
    // noise) and at least the tolerance. A normal's edges are local maxima of one profile, a
    // pixel or more apart, so they rarely vote twice into one bin.
    const double bin = std::max(tol_, grid.step);
    const double rLo = c0.radius - move_ - 2 * bin;
    const int bins = static_cast<int>(std::ceil((2 * move_ + 4 * bin) / bin)) + 2;
    for (int iy = -kCells; iy <= kCells; ++iy)
      for (int ix = -kCells; ix <= kCells; ++ix) {
        const double x = cx + ix * grid.step, y = cy + iy * grid.step;
        if (std::hypot(x - c0.cx, y - c0.cy) > move_ + 1e-9) continue;
        histogram_.assign(static_cast<std::size_t>(bins), 0.0);
        for (std::size_t k = 0; k < edges_.size(); ++k) {
          const double u = (std::hypot(edges_[k]->x - x, edges_[k]->y - y) - rLo) / bin;
          const int b0 = static_cast<int>(std::floor(u));
          if (b0 < 0 || b0 + 1 >= bins) continue;
          const double f = u - b0;
          histogram_[static_cast<std::size_t>(b0)] += weights_[k] * (1 - f);
          histogram_[static_cast<std::size_t>(b0 + 1)] += weights_[k] * f;
        }
        const std::size_t cell = static_cast<std::size_t>((iy + kCells) * side + ix + kCells);
        for (int b = bins - 1; b >= 0; --b) {
          const double r = rLo + b * bin;
          if (r < rLow_ || r > rHigh_) continue;
          if (histogram_[static_cast<std::size_t>(b)] > grid.score[cell]) {
            grid.score[cell] = histogram_[static_cast<std::size_t>(b)];
            grid.circle[cell] = {x, y, r};
          }
        }
        if (grid.score[cell] > grid.best) {
          grid.best = grid.score[cell];
          grid.bestCell = static_cast<int>(cell);
        }
      }
    return grid;
  }

  Circle polish(Circle best) const {
    const Circle& c0 = scan_.circle;
    double bestScore = scoreOf(scan_, best, tol_);
    auto near = [&](const Circle& c) {
      return c.radius > 0 && std::hypot(c.cx - c0.cx, c.cy - c0.cy) <= move_ && c.radius >= rLow_ &&
             c.radius <= rHigh_;
    };
    for (int round = 0; round < 8; ++round) {
      std::vector<cv::Point2d> points;
      std::vector<double> pointWeights;
      for (const std::vector<RimEdge>& normal : scan_.rays) {
        const Vote vote = voteOf(normal, best, tol_, scan_.floor);
        if (!vote.edge) continue;
        points.emplace_back(vote.edge->x, vote.edge->y);
        pointWeights.push_back(vote.weight);
      }
      if (points.size() < 12) break;
      const Circle fitted = fitCircle(points, &pointWeights, best);
      if (!near(fitted)) break;
      const double score = scoreOf(scan_, fitted, tol_);
      if (score <= bestScore) break;
      best = fitted;
      bestScore = score;
    }
    return best;
  }

  const RimScan& scan_;
  double move_, tol_, rLow_, rHigh_;
  std::vector<const RimEdge*> edges_;
  std::vector<double> weights_;
  std::vector<double> histogram_;
};

Circle consensusCircle(const RimScan& scan, double move, double tol) {
  return Consensus(scan, move, tol).circles(1, 1.0).front();
}

// A circle's measures on a scan round it: support (normals with an edge within `tol`), energy
// (each supported normal's strongest edge within `tol` over the noise floor, uncapped, averaged
// over the visible normals) and the RMS distance of the supporting edges.
BallFit measureRim(const RimScan& scan, const Circle& c, double tol) {
  BallFit fit;
  fit.circle = c;
  int supported = 0;
  double energy = 0, sum2 = 0;
  for (const std::vector<RimEdge>& edges : scan.rays) {
    double nearest = tol, strongest = 0;
    bool any = false;
    for (const RimEdge& e : edges) {
      const double d = std::abs(std::hypot(e.x - c.cx, e.y - c.cy) - c.radius);
      if (d > tol) continue;
      any = true;
      nearest = std::min(nearest, d);
      strongest = std::max(strongest, e.strength / scan.floor);
    }
    if (!any) continue;
    ++supported;
    energy += strongest;
    sum2 += nearest * nearest;
  }
  fit.visible = scan.normals ? static_cast<double>(scan.visible) / scan.normals : 0;
  fit.support = scan.visible ? static_cast<double>(supported) / scan.visible : 0;
  fit.energy = scan.visible ? energy / scan.visible : 0;
  fit.rms = supported ? std::sqrt(sum2 / supported) : 0;
  return fit;
}

// A candidate refined on the work copy: the consensus circles within `reach` of it (its rival
// readings, within 70 % of the best's score), each again within two pixels, measured on a scan
// round the result.
std::vector<BallFit> refineRim(const LogSampler& sampler, const Circle& start, double reach,
                               double floor) {
  const RimScan wide = scanRim(sampler, start, reach, floor);
  if (wide.visible < 12) return {};
  std::vector<Circle> rivals = Consensus(wide, reach, 1.0).circles(3, 0.7);
  // Outward from the best: the circle the edges lying more than a pixel outside it support best
  // (a steel ball's rim is often a faint step beyond a strong one, where the grazing reflection
  // of a wall meets the wall itself), twice.
  // Looked for on a scan reaching 5 % of the radius out, up to 6 px (a rim's grazing reflection of
  // a dark wall can be that wide: 4 px on the simulator's 118 px ball in the studio).
  Circle inner = rivals.front();
  const double outReach = std::max(reach, std::min(0.05 * start.radius, 6.0));
  const RimScan far = outReach > reach ? scanRim(sampler, start, outReach, floor) : wide;
  for (int step = 0; step < 2; ++step) {
    RimScan outside = far;
    std::size_t left = 0;
    for (std::vector<RimEdge>& edges : outside.rays) {
      edges.erase(std::remove_if(edges.begin(), edges.end(),
                                 [&](const RimEdge& e) {
                                   return std::hypot(e.x - inner.cx, e.y - inner.cy) <=
                                          inner.radius + 1.0;
                                 }),
                  edges.end());
      left += !edges.empty();
    }
    if (left < 12) break;
    const Circle outer = Consensus(outside, outReach, 1.0).circles(1, 1.0).front();
    if (outer.radius <= inner.radius + 0.5) break;
    rivals.push_back(outer);
    inner = outer;
  }
  std::vector<BallFit> fits;
  for (const Circle& rival : rivals) {
    const RimScan near = scanRim(sampler, rival, 2.0, floor);
    if (near.visible < 12) continue;
    const Circle c = consensusCircle(near, 2.0, 0.75);
    fits.push_back(measureRim(scanRim(sampler, c, 1.5, floor), c, 1.0));
  }
  return fits;
}

// Knowing the ball's radius (a bracket's other frames): the circle of that radius (within
// `tolerance`, relative) round `centre` that the edges support best, its centre searched within
// `reach`.
BallFit refineAtRadius(const LogSampler& sampler, const Circle& start, double reach,
                       double tolerance, double floor) {
  const RimScan wide = scanRim(sampler, start, reach + tolerance * start.radius, floor);
  if (wide.visible < 12) return {};
  const double lo = start.radius * (1 - tolerance), hi = start.radius * (1 + tolerance);
  const Circle c = Consensus(wide, reach, 1.0, lo, hi).circles(1, 1.0).front();
  const RimScan near = scanRim(sampler, c, 2.0, floor);
  const Circle settled = Consensus(near, 2.0, 0.75, lo, hi).circles(1, 1.0).front();
  return measureRim(scanRim(sampler, settled, 1.5, floor), settled, 1.0);
}

}  // namespace

BallFit locateMirrorBall(const Image& image, const std::string& what, const BallRadiusPrior* prior,
                         BallPixels pixels) {
  const int w = image.width, h = image.height;
  if (w < 16 || h < 16) throw Error(what, "too small to find a mirror ball in");
  const double gamma = pixels == BallPixels::DisplayCodes ? 1.0 : kDisplayGamma;
  const double scale = std::min(1.0, static_cast<double>(kCoarseSide) / std::max(w, h));
  const cv::Mat lum = coarseLuminance(image, scale);
  const float floorValue = logFloor(lum, gamma);
  const Coarse coarse = coarseEdges(lum, scale, floorValue);
  const int cw = coarse.log8.cols, ch = coarse.log8.rows;
  const double shortSide = std::min(cw, ch);
  // A ball's radius is at least a twentieth of the frame's short side (the living room's ball is
  // a fourteenth of its); a tight crop cut by up to 15 % of its radius on each side has a radius
  // up to 0.5 / 0.85 of it, and a long frame's ball is at most 0.6 of its long side.
  const double rMin = std::max(6.0, shortSide / 20), rMax = 0.6 * std::max(cw, ch);

  // Seeds: Hough's circles in octaves of radius, each octave with its own best 20 (a small ball
  // in a wide room must not lose its place to the big arcs of furniture and reflections; centres
  // a few pixels apart, so a reflection near the ball's centre does not hide it), the frame's
  // inscribed circle, and the circles touching three of its sides (a tight crop cut at the
  // fourth).
  std::vector<Circle> seeds = {{0.5 * cw, 0.5 * ch, 0.5 * shortSide}};
  constexpr std::size_t kFrameSeeds = 5;
  {
    const double across = 0.5 * cw, down = 0.5 * ch;  // circles touching both sides of one axis
    seeds.insert(seeds.end(), {{across, across, across},
                               {across, ch - across, across},
                               {down, down, down},
                               {cw - down, down, down}});
  }
  const double houghMax = std::min(rMax, 0.5 * std::max(cw, ch));
  for (double lo = rMin; lo < houghMax; lo *= 2) {
    std::vector<cv::Vec3f> band;
    const double hi = std::min(houghMax, 2 * lo + 2);
    cv::HoughCircles(coarse.log8, band, cv::HOUGH_GRADIENT, 2, 4, 100, 30, static_cast<int>(lo),
                     static_cast<int>(hi));
    if (band.size() > 20) band.resize(20);
    for (const cv::Vec3f& v : band) seeds.push_back({v[0], v[1], v[2]});
  }
  std::vector<Circle> candidates;
  auto add = [&](const Circle& c) {
    if (!(c.radius >= rMin * 0.9 && c.radius <= rMax)) return;
    if (std::none_of(candidates.begin(), candidates.end(),
                     [&](const Circle& o) { return sameCircle(o, c, 1.0); }))
      candidates.push_back(c);
  };
  for (const Circle& s : seeds) {
    std::vector<double> radii = supportedRadii(coarse, s.cx, s.cy, rMin, rMax, 0.3);
    if (radii.size() > 3) radii.resize(3);
    radii.push_back(s.radius);
    if (prior)
      radii.push_back(prior->radius * coarse.scale);  // the bracket's radius round every seed
    // The seed itself and its coarse refinement (which edges inside the rim can pull off).
    for (double r : radii) {
      add({s.cx, s.cy, r});
      add(refineCoarse(coarse, {s.cx, s.cy, r}));
    }
  }

  // Each candidate scored on the coarse copy (the mean vote of its visible normals, within 1.5
  // coarse pixels); the best searched round (8 % of the radius), re-scored and merged.
  const LogSampler coarseSampler(coarse.lum, floorValue, gamma);
  const double coarseFloor = gradientFloor(coarseSampler, 0.02 * gamma);
  struct Scored {
    Circle circle;
    double score;
  };
  auto coarseScore = [&](const Circle& c, double reach, Circle* refined) {
    const RimScan scan = scanRim(coarseSampler, c, reach, coarseFloor, 720);
    if (scan.visible < scan.normals * kMinVisible) return -1.0;
    Circle best = c;
    if (refined) *refined = best = consensusCircle(scan, reach, 1.5);
    return scoreOf(scan, best, 1.5) / scan.visible;
  };
  std::vector<Scored> scored;
  // Knowing the ball's radius (the bracket's other frames), only circles of about that radius are
  // the ball: the photographer's head in a dark frame's reflection convinces on its own.
  const auto nearPrior = [&](const Circle& c) {
    return !prior ||
           std::abs(c.radius / coarse.scale - prior->radius) <= kPriorSearch * prior->radius;
  };
  for (const Circle& c : candidates)
    if (nearPrior(c)) scored.push_back({c, coarseScore(c, 2.0, nullptr)});
  auto byScore = [](const Scored& a, const Scored& b) { return a.score > b.score; };
  std::sort(scored.begin(), scored.end(), byScore);
  if (scored.size() > kCoarseSearched) scored.resize(kCoarseSearched);
  // The frame's own circles are searched round whatever their score: a crop's ball lies near one
  // of them, but rarely within the two pixels its score looks.
  for (std::size_t i = 0; i < kFrameSeeds; ++i)
    if (nearPrior(seeds[i])) scored.push_back({seeds[i], coarseScore(seeds[i], 2.0, nullptr)});
  std::vector<Scored> searched;
  for (const Scored& s : scored) {
    if (s.score < 0) continue;
    Circle refined;
    const double score = coarseScore(s.circle, std::max(3.0, 0.08 * s.circle.radius), &refined);
    if (std::none_of(searched.begin(), searched.end(),
                     [&](const Scored& o) { return sameCircle(o.circle, refined, 1.0); }))
      searched.push_back({refined, score});
  }
  std::sort(searched.begin(), searched.end(), byScore);
  if (searched.size() > kRefined) searched.resize(kRefined);

  // The work copies: a candidate is refined at the level (a power of two smaller) where its
  // radius is at most kWorkRadius pixels, each level's copy made once, with its sampler and noise
  // floor.
  struct Level {
    Image reduced;
    std::unique_ptr<LogSampler> sampler;
    double floor = 0;
  };
  std::vector<Level> levels;
  auto levelFor = [&](double radius) {
    int level = 0;
    while (radius / (1 << level) > kWorkRadius && (std::min(w, h) >> (level + 1)) >= 16) ++level;
    if (levels.size() <= static_cast<std::size_t>(level))
      levels.resize(static_cast<std::size_t>(level) + 1);
    Level& l = levels[static_cast<std::size_t>(level)];
    if (!l.sampler) {
      if (level > 0) l.reduced = reduceImage(image, level);
      l.sampler = std::make_unique<LogSampler>(level > 0 ? l.reduced : image, floorValue, gamma);
      l.floor = gradientFloor(*l.sampler, 0.02 * gamma);
    }
    return level;
  };

  BallFit best, closest;
  std::vector<BallFit> accepted;
  int considered = 0;
  for (const Scored& s : searched) {
    const int level = levelFor(s.circle.radius / coarse.scale);
    const Level& l = levels[static_cast<std::size_t>(level)];
    const double workScale = 1.0 / (1 << level);  // work pixels per full pixel
    const double k = workScale / coarse.scale;    // work pixels per coarse pixel
    // Within two coarse pixels, or 1.5 % of the radius: rival rims (a bright band at the rim,
    // its inner and outer edge) lie within that of each other.
    const double reach = std::max({2.0, 2.0 * k, 0.015 * s.circle.radius * k});
    std::vector<BallFit> fits = refineRim(
        *l.sampler, {s.circle.cx * k, s.circle.cy * k, s.circle.radius * k}, reach, l.floor);
    if (prior) {
      // And the circle of the bracket's radius round the candidate's centre.
      const double r = prior->radius * workScale;
      fits.push_back(refineAtRadius(*l.sampler, {s.circle.cx * k, s.circle.cy * k, r},
                                    std::max(reach, 0.05 * r), prior->tolerance, l.floor));
    }
    for (BallFit fit : fits) {
      ++considered;
      if (fit.circle.radius <= 0) continue;
      fit.circle = {fit.circle.cx / workScale, fit.circle.cy / workScale,
                    fit.circle.radius / workScale};
      fit.rms /= workScale;
      if (fit.support * std::min(1.0, fit.visible / 0.8) >
          closest.support * std::min(1.0, closest.visible / 0.8))
        closest = fit;
      const bool priorRadius =
          prior && std::abs(fit.circle.radius - prior->radius) <= prior->tolerance * prior->radius;
      // Knowing the radius, only a circle of that radius is the ball; it convinces at
      // prior->minSupport.
      if ((prior ? priorRadius && fit.support >= prior->minSupport : fit.support >= kMinSupport) &&
          fit.visible >= kMinVisible)
        accepted.push_back(fit);
    }
  }
  // The ball is the outermost convincing circle. One that lies wholly inside another may be a
  // circle in the ball's reflection (a lamp, the lens, the inner edge of a bright band at the rim)
  // and drops out. Circles of about one size and place are rival readings of one rim (a near copy,
  // a larger circle through the background meeting the ball's rim on one side, the edge of a
  // grazing reflection): of those the one whose rim edges are the strongest stands. Of what stands,
  // the largest is the ball.
  auto inside = [](const BallFit& a, const BallFit& b) {
    return std::hypot(a.circle.cx - b.circle.cx, a.circle.cy - b.circle.cy) + a.circle.radius <=
           b.circle.radius;
  };
  auto rivals = [](const BallFit& a, const BallFit& b) {
    const double big = std::max(a.circle.radius, b.circle.radius),
                 small = std::min(a.circle.radius, b.circle.radius);
    return std::hypot(a.circle.cx - b.circle.cx, a.circle.cy - b.circle.cy) < 0.5 * big &&
           small >= 0.7 * big;
  };
  std::vector<const BallFit*> standing;
  for (const BallFit& fit : accepted)
    if (std::none_of(accepted.begin(), accepted.end(),
                     [&](const BallFit& o) { return &o != &fit && inside(fit, o); }))
      standing.push_back(&fit);
  for (const BallFit* fit : standing) {
    auto better = [&](const BallFit* o) {
      const double a = o->energy, b = fit->energy;
      return a > b || (a == b && o < fit);
    };
    const bool strongest = std::none_of(standing.begin(), standing.end(), [&](const BallFit* o) {
      return o != fit && rivals(*fit, *o) && better(o);
    });
    if (strongest && fit->circle.radius > best.circle.radius) best = *fit;
  }
  if (best.circle.radius > 0 && levelFor(best.circle.radius) == 0) {
    // Where the chosen rim lies, to a fraction of a pixel: its edges located in display codes,
    // where a step's middle is (the log derivative's peak leans towards the step's dark side: by
    // half a pixel on the simulator's balls, 0.6 px on the living room's), the circle settled
    // within a pixel on them. (On a reduced copy a pixel is more than that lean already; there the
    // settled circle moved the room's ball 2 px off its measured centre.)
    const int level = 0;
    const Level& l = levels[static_cast<std::size_t>(level)];
    const double workScale = 1.0 / (1 << level);
    const Circle c{best.circle.cx * workScale, best.circle.cy * workScale,
                   best.circle.radius * workScale};
    const Circle settled =
        consensusCircle(scanRim(*l.sampler, c, 1.5, l.floor, 2048, true), 1.0, 0.75);
    BallFit fit = measureRim(scanRim(*l.sampler, settled, 1.5, l.floor, 2048, true), settled, 1.0);
    fit.circle = {settled.cx / workScale, settled.cy / workScale, settled.radius / workScale};
    fit.rms /= workScale;
    if (fit.support >= kMinSupport * 0.8) best = fit;
  }
  if (best.circle.radius <= 0) {
    char text[320];
    const double largest = searched.empty() ? 0.0
                                            : std::max_element(
                                                  searched.begin(), searched.end(),
                                                  [](const Scored& a, const Scored& b) {
                                                    return a.circle.radius < b.circle.radius;
                                                  })->circle.radius /
                                                  coarse.scale;
    if (closest.circle.radius > 0)
      std::snprintf(text, sizeof text,
                    "no convincing mirror ball: of %zu circles tried (%d refined, the largest of "
                    "radius %.0f px), the "
                    "best (%.1f, %.1f, radius %.1f) has edge support on %.0f %% of its visible "
                    "rim, below %.0f %%",
                    candidates.size(), considered, largest, closest.circle.cx, closest.circle.cy,
                    closest.circle.radius, 100 * closest.support, 100 * kMinSupport);
    else
      std::snprintf(text, sizeof text,
                    "no mirror ball found (of %zu circles tried, none has an edge along its rim)",
                    candidates.size());
    throw Error(what, text, ErrorTopic::MirrorBallCircle);
  }
  best.candidates = considered;
  return best;
}

Circle findMirrorBall(const Image& image, const std::string& what, BallPixels pixels) {
  return locateMirrorBall(image, what, nullptr, pixels).circle;
}

std::string describe(const BallFit& fit) {
  char text[200];
  std::snprintf(
      text, sizeof text,
      "ball at %.1f, %.1f, radius %.1f (edge support on %.0f %% of the visible rim, %.0f %% of "
      "the rim in the frame, fit RMS %.2f px)",
      fit.circle.cx, fit.circle.cy, fit.circle.radius, 100 * fit.support, 100 * fit.visible,
      fit.rms);
  return text;
}

}  // namespace probe
