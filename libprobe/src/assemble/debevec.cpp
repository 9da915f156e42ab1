// Debevec & Malik (SIGGRAPH 97) response recovery, solved as a sparse linear least-squares
// problem with Ceres, with monotonicity enforced by an active set of constraints.
#include <ceres/ceres.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>

#include "probe/assemble/exposure_check.h"
#include "probe/assemble/response.h"
#include "probe/core/error.h"
#include "response_detail.h"

namespace probe {
namespace {

// r = a * g[m] + b * g[m+1] - lnE + c   (g sampled between two knots)
class DataTwoKnots final : public ceres::SizedCostFunction<1, 1, 1, 1> {
 public:
  DataTwoKnots(double weight, double fraction, double logTime)
      : a_(weight * (1 - fraction)), b_(weight * fraction), w_(weight), c_(-weight * logTime) {}
  bool Evaluate(double const* const* p, double* r, double** J) const override {
    r[0] = a_ * p[0][0] + b_ * p[1][0] - w_ * p[2][0] + c_;
    if (J) {
      if (J[0]) J[0][0] = a_;
      if (J[1]) J[1][0] = b_;
      if (J[2]) J[2][0] = -w_;
    }
    return true;
  }

 private:
  double a_, b_, w_, c_;
};

// r = w * (g[m] - lnE - ln t)   (code on a knot)
class DataOneKnot final : public ceres::SizedCostFunction<1, 1, 1> {
 public:
  DataOneKnot(double weight, double logTime) : w_(weight), c_(-weight * logTime) {}
  bool Evaluate(double const* const* p, double* r, double** J) const override {
    r[0] = w_ * (p[0][0] - p[1][0]) + c_;
    if (J) {
      if (J[0]) J[0][0] = w_;
      if (J[1]) J[1][0] = -w_;
    }
    return true;
  }

 private:
  double w_, c_;
};

// The data residual with the frame's log-exposure offset d_j as a further unknown, all frames'
// offsets in one block (d, on the subspace of OffsetSubspace):
// r = a g[m] + b g[m+1] - w (lnE + d_j) + c; for one knot, b = 0 and g[m+1] absent.
class DataWithOffset final : public ceres::CostFunction {
 public:
  DataWithOffset(double weight, double fraction, double logTime, int frame, int frames,
                 bool twoKnots)
      : a_(weight * (1 - fraction)),
        b_(weight * fraction),
        w_(weight),
        c_(-weight * logTime),
        frame_(frame),
        frames_(frames),
        twoKnots_(twoKnots) {
    set_num_residuals(1);
    auto* sizes = mutable_parameter_block_sizes();
    sizes->assign(twoKnots ? 3 : 2, 1);
    sizes->push_back(frames);
  }
  bool Evaluate(double const* const* p, double* r, double** J) const override {
    const int e = twoKnots_ ? 2 : 1;  // the lnE block; d follows it
    r[0] = a_ * p[0][0] + (twoKnots_ ? b_ * p[1][0] : 0.0) - w_ * (p[e][0] + p[e + 1][frame_]) + c_;
    if (J) {
      if (J[0]) J[0][0] = a_;
      if (twoKnots_ && J[1]) J[1][0] = b_;
      if (J[e]) J[e][0] = -w_;
      if (J[e + 1]) {
        std::fill(J[e + 1], J[e + 1] + frames_, 0.0);
        J[e + 1][frame_] = -w_;
      }
    }
    return true;
  }

 private:
  double a_, b_, w_, c_;
  int frame_, frames_;
  bool twoKnots_;
};

// The log-exposure offsets d (one per frame) the data can determine. Two directions are not:
// a constant added to every frame's ln t is the same as one subtracted from every ln E (so the
// reference frame's offset is 0), and scaling every ln t ratio by one power, with g and ln E, fits
// as well as before (Grossberg & Nayar's exponential ambiguity), so d is kept orthogonal to the
// nominal ln t ratios n: the nominal list sets that power. The offsets move on the (frames - 2)-
// dimensional subspace {d : d_ref = 0, d . n = 0}, through an orthonormal basis B: d = x + B delta.
class OffsetSubspace final : public ceres::Manifold {
 public:
  OffsetSubspace(const std::vector<double>& nominal, std::size_t reference)
      : frames_(static_cast<int>(nominal.size())) {
    double nn = 0;
    for (double v : nominal) nn += v * v;
    std::vector<std::vector<double>>
        fixed;  // directions removed: e_ref and n (orthogonal: n_ref = 0)
    std::vector<double> eRef(frames_, 0.0);
    eRef[reference] = 1;
    fixed.push_back(eRef);
    if (nn > 0) {
      std::vector<double> unit = nominal;
      for (double& v : unit) v /= std::sqrt(nn);
      fixed.push_back(unit);
    }
    // Gram-Schmidt on the unit vectors, against the fixed directions and the basis so far.
    for (int j = 0;
         j < frames_ && static_cast<int>(basis_.size()) + static_cast<int>(fixed.size()) < frames_;
         ++j) {
      std::vector<double> v(frames_, 0.0);
      v[j] = 1;
      auto removeAlong = [&](const std::vector<double>& u) {
        double dot = 0;
        for (int k = 0; k < frames_; ++k) dot += v[k] * u[k];
        for (int k = 0; k < frames_; ++k) v[k] -= dot * u[k];
      };
      for (const auto& u : fixed) removeAlong(u);
      for (const auto& u : basis_) removeAlong(u);
      double norm = 0;
      for (double x : v) norm += x * x;
      if (norm < 1e-6) continue;
      for (double& x : v) x /= std::sqrt(norm);
      basis_.push_back(v);
    }
  }
  int dimension() const { return static_cast<int>(basis_.size()); }
  int AmbientSize() const override { return frames_; }
  int TangentSize() const override { return dimension(); }
  bool Plus(const double* x, const double* delta, double* out) const override {
    for (int k = 0; k < frames_; ++k) {
      out[k] = x[k];
      for (int b = 0; b < dimension(); ++b) out[k] += basis_[b][k] * delta[b];
    }
    return true;
  }
  bool PlusJacobian(const double*, double* jacobian) const override {  // frames x dimension
    for (int k = 0; k < frames_; ++k)
      for (int b = 0; b < dimension(); ++b) jacobian[k * dimension() + b] = basis_[b][k];
    return true;
  }
  bool Minus(const double* y, const double* x, double* out) const override {
    for (int b = 0; b < dimension(); ++b) {
      out[b] = 0;
      for (int k = 0; k < frames_; ++k) out[b] += basis_[b][k] * (y[k] - x[k]);
    }
    return true;
  }
  bool MinusJacobian(const double*, double* jacobian) const override {  // dimension x frames
    for (int b = 0; b < dimension(); ++b)
      for (int k = 0; k < frames_; ++k) jacobian[b * frames_ + k] = basis_[b][k];
    return true;
  }

 private:
  int frames_;
  std::vector<std::vector<double>> basis_;
};

// r = a g[m-1] + b g[m] + c g[m+1]: a second difference on a non-uniform grid.
class Smoothness final : public ceres::SizedCostFunction<1, 1, 1, 1> {
 public:
  Smoothness(double a, double b, double c) : a_(a), b_(b), c_(c) {}
  bool Evaluate(double const* const* p, double* r, double** J) const override {
    r[0] = a_ * p[0][0] + b_ * p[1][0] + c_ * p[2][0];
    if (J) {
      if (J[0]) J[0][0] = a_;
      if (J[1]) J[1][0] = b_;
      if (J[2]) J[2][0] = c_;
    }
    return true;
  }

 private:
  double a_, b_, c_;
};

// r = s * (g[m+1] - g[m] - step): an active monotonicity constraint, heavily weighted.
class Increase final : public ceres::SizedCostFunction<1, 1, 1> {
 public:
  Increase(double scale, double step) : s_(scale), step_(step) {}
  bool Evaluate(double const* const* p, double* r, double** J) const override {
    r[0] = s_ * (p[1][0] - p[0][0] - step_);
    if (J) {
      if (J[0]) J[0][0] = -s_;
      if (J[1]) J[1][0] = s_;
    }
    return true;
  }

 private:
  double s_, step_;
};

constexpr double kSmoothFloor = 0.05;

struct ChannelResult {
  std::vector<double> g;  // per code
  double finalCost = 0;
  int iterations = 0;
  int passes = 0;
  double residualCodes = 0;  // hat-weighted RMS of observed - predicted patch-mean codes
  double noiseCodes = 0;     // the noise of a patch mean, estimated from the patches
};

// The code (fractional) at which the per-code curve gc reaches ln exposure v.
double inverseCode(const std::vector<double>& gc, double v) {
  const auto it = std::upper_bound(gc.begin(), gc.end(), v);
  if (it == gc.begin()) return 0;
  if (it == gc.end()) return static_cast<double>(gc.size() - 1);
  const std::size_t z = static_cast<std::size_t>(it - gc.begin()) - 1;
  return z + (v - gc[z]) / (gc[z + 1] - gc[z]);
}

// The code each sample shows in each exposure, for one channel: the mean over its patch. Samples
// come from flat patches (small range), so the mean measures the same exposure as the centre
// with a fifth of the noise (5x5); noise in the codes is what biases g (the
// curve is evaluated at the noisy code). NaN where the centre is clipped.
// `spread` (when given) receives each patch's standard deviation, the same layout: the noise of
// one pixel where the patch is flat (an upper bound where it holds texture).
std::vector<double> sampleCodes(const Bracket& bracket, const detail::SolveCoverage& coverage,
                                const std::vector<std::size_t>& samples, int channel, int black,
                                int saturation, std::vector<double>* spread = nullptr) {
  const int channels = bracket.channels(), width = bracket.width();
  const std::size_t exposures = bracket.size();
  std::vector<double> codes(samples.size() * exposures);
  if (spread) spread->assign(codes.size(), std::numeric_limits<double>::quiet_NaN());
  constexpr double kPatch = (2 * kSampleRadius + 1) * (2 * kSampleRadius + 1);
  for (std::size_t i = 0; i < samples.size(); ++i) {
    const std::size_t p = samples[i];
    for (std::size_t j = 0; j < exposures; ++j) {
      const CodeImage& image = bracket.images[j];
      auto data = [&](std::size_t k) -> int { return image.code(k); };
      const int centre = data(p * channels + channel);
      double value = std::numeric_limits<double>::quiet_NaN();
      bool covered = true;
      if (coverage.masked(j))
        for (int dy = -kSampleRadius; dy <= kSampleRadius && covered; ++dy)
          for (int dx = -kSampleRadius; dx <= kSampleRadius; ++dx)
            covered &= coverage.covered(j, p + static_cast<std::ptrdiff_t>(dy) * width + dx);
      if (covered && centre > black && centre < saturation) {
        double sum = 0, squares = 0;
        for (int dy = -kSampleRadius; dy <= kSampleRadius; ++dy)
          for (int dx = -kSampleRadius; dx <= kSampleRadius; ++dx) {
            const double z =
                data((p + static_cast<std::ptrdiff_t>(dy) * width + dx) * channels + channel);
            sum += z;
            squares += z * z;
          }
        value = sum / kPatch;
        if (spread)
          (*spread)[i * exposures + j] =
              std::sqrt(std::max(0.0, (squares - sum * value) / (kPatch - 1)));
      }
      codes[i * exposures + j] = value;
    }
  }
  return codes;
}

// Knot positions (codes) for one channel: every code when there are as many knots as codes;
// otherwise evenly spaced in u = ln(1 + z - black), but never closer than one code. Dense where
// responses bend most (the toe), sparse where they are nearly straight.
std::vector<double> knotPositions(int codes, int knots, int black) {
  std::vector<double> pos;
  if (knots >= codes) {
    for (int z = 0; z < codes; ++z) pos.push_back(z);
    return pos;
  }
  pos.push_back(0.0);
  if (black > 0) pos.push_back(black);
  const double uMax = std::log1p(static_cast<double>(codes - 1 - black));
  const int remaining = knots - static_cast<int>(pos.size());
  for (int m = 1; m <= remaining; ++m) {
    const double z = std::max(black + std::expm1(uMax * m / remaining), pos.back() + 1.0);
    if (z > codes - 1.5) break;  // the last knot is the top code itself
    pos.push_back(z);
  }
  pos.push_back(codes - 1.0);
  return pos;
}

// The knot interval holding code z, and the fraction across it.
std::pair<int, double> locate(const std::vector<double>& pos, double z) {
  const int knots = static_cast<int>(pos.size());
  const auto it = std::upper_bound(pos.begin(), pos.end(), z);
  const int m = std::clamp(static_cast<int>(it - pos.begin()) - 1, 0, knots - 2);
  return {m, std::clamp((z - pos[m]) / (pos[m + 1] - pos[m]), 0.0, 1.0)};
}

// One channel's least-squares problem: the knots, the samples' patch-mean codes and the frames'
// ln exposures, and the unknowns Ceres fits in place (g at the knots, ln E per sample). Ceres keeps
// pointers into g and logE: neither is resized once the problem refers to them.
struct ChannelProblem {
  std::vector<double> pos;       // knot m sits at code pos[m]
  std::vector<double> observed;  // [sample * exposures + frame]: sampleCodes
  std::vector<double> spread;    // the patches' standard deviations, the same layout
  std::vector<double> logTime;   // per frame
  std::vector<double> g;         // per knot
  std::vector<double> logE;      // per sample
  int exposures = 0, black = 0, saturation = 0;
  int knots() const { return static_cast<int>(pos.size()); }
};

ChannelProblem setUpChannel(const Bracket& bracket, const detail::SolveCoverage& coverage,
                            const std::vector<double>& exposureTimes,
                            const std::vector<std::size_t>& samples, int channel, int black,
                            int saturation, int requestedKnots) {
  ChannelProblem cp;
  cp.black = black;
  cp.saturation = saturation;
  cp.pos = knotPositions(bracket.maxCode() + 1, requestedKnots, black);
  cp.observed = sampleCodes(bracket, coverage, samples, channel, black, saturation, &cp.spread);
  cp.exposures = static_cast<int>(bracket.size());
  cp.logTime.resize(cp.exposures);
  for (int j = 0; j < cp.exposures; ++j) cp.logTime[j] = std::log(exposureTimes[j]);
  // Initial g: a linear camera.
  cp.g.resize(cp.knots());
  for (int m = 0; m < cp.knots(); ++m) {
    const double z = std::clamp(cp.pos[m], black + 1.0, static_cast<double>(saturation));
    cp.g[m] = std::log((z - black) / static_cast<double>(saturation - black));
  }
  cp.logE.assign(samples.size(), 0.0);
  return cp;
}

// The data terms, one per sample and frame that measures it (hat weight above 0), each sample's
// ln E started at the weighted mean of its frames' g - ln t. With `offsets`, every term also
// takes its frame's log-exposure offset. Returns the number of terms.
int addDataTerms(ceres::Problem& problem, ChannelProblem& cp, std::vector<double>* offsets) {
  const int exposures = cp.exposures;
  std::vector<double>& g = cp.g;
  int dataResiduals = 0;
  for (std::size_t i = 0; i < cp.logE.size(); ++i) {
    double sum = 0, weights = 0;
    for (int j = 0; j < exposures; ++j) {
      const double z = cp.observed[i * exposures + j];
      const double w = detail::hat(z, cp.black, cp.saturation);
      if (!(w > 0)) continue;
      const auto [m, f] = locate(cp.pos, z);
      const double logTime = cp.logTime[j];
      if (offsets && f == 0.0) {
        problem.AddResidualBlock(new DataWithOffset(w, f, logTime, j, exposures, false), nullptr,
                                 &g[m], &cp.logE[i], offsets->data());
        sum += w * (g[m] - logTime);
      } else if (offsets) {
        problem.AddResidualBlock(new DataWithOffset(w, f, logTime, j, exposures, true), nullptr,
                                 &g[m], &g[m + 1], &cp.logE[i], offsets->data());
        sum += w * ((1 - f) * g[m] + f * g[m + 1] - logTime);
      } else if (f == 0.0) {
        problem.AddResidualBlock(new DataOneKnot(w, logTime), nullptr, &g[m], &cp.logE[i]);
        sum += w * (g[m] - logTime);
      } else {
        problem.AddResidualBlock(new DataTwoKnots(w, f, logTime), nullptr, &g[m], &g[m + 1],
                                 &cp.logE[i]);
        sum += w * ((1 - f) * g[m] + f * g[m + 1] - logTime);
      }
      weights += w;
      ++dataResiduals;
    }
    if (weights > 0) cp.logE[i] = sum / weights;
  }
  return dataResiduals;
}

// Smoothness, scale-free: weighted by dataResiduals / knots so that lambda balances the two
// terms the same way whatever the number of samples, exposures and knots. Its weight follows
// the hat but never reaches zero, so knots no data reaches are still determined (their second
// difference vanishes: g continues linearly beyond the levels).
void addSmoothness(ceres::Problem& problem, ChannelProblem& cp, double lambda, int dataResiduals) {
  const int knots = cp.knots();
  const double smoothScale = std::sqrt(lambda * dataResiduals / static_cast<double>(knots));
  // The second difference is taken in u = ln(1 + z - black), not in z: responses behave like
  // powers of the signal near black (g ~ gamma ln(z - black)), which are straight lines in u,
  // so the prior does not flatten the toe, where code-space smoothness biased g by up to
  // 0.8 ln units on simulated DoRF cameras (docs/benchmarks.md); below black, u continues
  // linearly.
  constexpr double offset = 1.0;
  std::vector<double> u(knots);
  for (int m = 0; m < knots; ++m) {
    const double above = cp.pos[m] - cp.black;
    u[m] = above >= 0 ? std::log(above + offset) : std::log(offset) + above / offset;
  }
  const double meanStep = (u[knots - 1] - u[0]) / (knots - 1);
  for (int m = 1; m + 1 < knots; ++m) {
    const int z = static_cast<int>(std::lround(cp.pos[m]));
    const double w = smoothScale * std::max(detail::hat(z, cp.black, cp.saturation), kSmoothFloor);
    const double h1 = u[m] - u[m - 1], h2 = u[m + 1] - u[m];
    const double a = meanStep / h1, c = meanStep / h2;
    problem.AddResidualBlock(new Smoothness(w * a, -w * (a + c), w * c), nullptr, &cp.g[m - 1],
                             &cp.g[m], &cp.g[m + 1]);
  }
}

// The solver: the per-pixel unknowns eliminated first (Schur complement), so the reduced system
// is the small dense knots x knots one.
ceres::Solver::Options solverOptions(const ceres::Problem& problem, ChannelProblem& cp,
                                     std::vector<double>* offsets) {
  ceres::Solver::Options options;
  options.linear_solver_type = ceres::DENSE_SCHUR;
  auto ordering = std::make_shared<ceres::ParameterBlockOrdering>();
  for (double& e : cp.logE)
    if (problem.HasParameterBlock(&e)) ordering->AddElementToGroup(&e, 0);
  for (double& v : cp.g) ordering->AddElementToGroup(&v, 1);
  if (offsets) ordering->AddElementToGroup(offsets->data(), 1);
  options.linear_solver_ordering = ordering;
  options.minimizer_type = ceres::TRUST_REGION;
  options.trust_region_strategy_type = ceres::LEVENBERG_MARQUARDT;
  // The problem is linear: with a trust region this wide, the first step is the Gauss-Newton
  // step, which is the least-squares solution. One iteration is then enough; should the step
  // ever be rejected, the solve is repeated with more iterations.
  options.initial_trust_region_radius = 1e16;
  options.max_num_iterations = 1;
  options.function_tolerance = 1e-12;
  options.gradient_tolerance = 1e-14;
  options.parameter_tolerance = 1e-12;
  options.num_threads = 1;  // channels run in parallel instead; results do not depend on it
  options.logging_type = ceres::SILENT;
  options.minimizer_progress_to_stdout = false;
  return options;
}

// Monotonicity: solve, then turn every knot pair that decreases into an active constraint
// (a steep penalty pinning a small positive step) and solve again, until none decreases.
// Records the cost, iterations and passes in `result`.
void solveMonotone(const ceres::Solver::Options& options, ceres::Problem& problem,
                   ChannelProblem& cp, int channel, int dataResiduals, ChannelResult& result) {
  const double minStep = 1e-4;
  const double constraintScale = 1e3 * std::sqrt(static_cast<double>(dataResiduals));
  std::vector<double>& g = cp.g;
  std::vector<std::uint8_t> active(cp.knots(), 0);
  for (int pass = 0; pass < 32; ++pass) {
    ceres::Solver::Summary summary;
    ceres::Solve(options, &problem, &summary);
    if (summary.num_successful_steps == 0) {
      ceres::Solver::Options patient = options;
      patient.max_num_iterations = 50;
      ceres::Solve(patient, &problem, &summary);
    }
    if (!summary.IsSolutionUsable())
      throw Error("response recovery failed for channel " + std::to_string(channel) + ": " +
                  summary.message);
    result.finalCost = summary.final_cost;
    result.iterations += static_cast<int>(summary.iterations.size());
    result.passes = pass + 1;
    bool added = false;
    for (int m = 0; m + 1 < cp.knots(); ++m) {
      if (!active[m] && g[m + 1] - g[m] < minStep) {
        active[m] = 1;
        added = true;
        problem.AddResidualBlock(new Increase(constraintScale, minStep), nullptr, &g[m], &g[m + 1]);
      }
    }
    if (!added) break;
  }
}

// The fit in the units a photographer can judge: how far, in code levels, each observed
// patch mean lies from the code the curve g (per code) predicts for its exposure (lnE + ln t),
// weighted by the hat as in the solve. Beside it the noise of a patch mean: the median patch
// spread over the patch's sqrt(25) pixels (texture only raises it, so a warning against it is
// cautious).
void measureFit(const ChannelProblem& cp, const std::vector<double>& g,
                const std::vector<double>* offsets, ChannelResult& result) {
  const int exposures = cp.exposures;
  double squares = 0, weights = 0;
  std::vector<double> spreads;
  for (std::size_t i = 0; i < cp.logE.size(); ++i)
    for (int j = 0; j < exposures; ++j) {
      const double z = cp.observed[i * exposures + j];
      const double w = detail::hat(z, cp.black, cp.saturation);
      if (!(w > 0)) continue;
      const double r =
          z - inverseCode(g, cp.logE[i] + cp.logTime[j] + (offsets ? (*offsets)[j] : 0.0));
      squares += w * r * r;
      weights += w;
      spreads.push_back(cp.spread[i * exposures + j]);
    }
  result.residualCodes = weights > 0 ? std::sqrt(squares / weights) : 0;
  if (!spreads.empty()) {
    std::nth_element(spreads.begin(), spreads.begin() + spreads.size() / 2, spreads.end());
    // Never below quantisation (1/sqrt 12 of a code per pixel): flat 8-bit patches of a
    // quiet camera show no spread at all.
    result.noiseCodes =
        std::max(spreads[spreads.size() / 2], 1 / std::sqrt(12.0)) / (2 * kSampleRadius + 1);
  }
}

// One channel's curve from the samples, at the frames' relative exposures `exposureTimes`. With
// `offsets`, each frame's log-exposure offset is fitted with it (on the subspace the data
// determine, OffsetSubspace, from 0: the nominal times; `reference` keeps its time).
ChannelResult solveChannel(const Bracket& bracket, const detail::SolveCoverage& coverage,
                           const std::vector<double>& exposureTimes,
                           const std::vector<std::size_t>& samples, int channel, int black,
                           int saturation, int requestedKnots, double lambda,
                           std::vector<double>* offsets = nullptr, std::size_t reference = 0) {
  ChannelProblem cp = setUpChannel(bracket, coverage, exposureTimes, samples, channel, black,
                                   saturation, requestedKnots);
  const int knots = cp.knots(), exposures = cp.exposures;
  ceres::Problem::Options problemOptions;
  ceres::Problem problem(problemOptions);
  for (int m = 0; m < knots; ++m) problem.AddParameterBlock(&cp.g[m], 1);
  if (offsets) {
    std::vector<double> nominal(exposures);
    for (int j = 0; j < exposures; ++j) nominal[j] = cp.logTime[j] - cp.logTime[reference];
    offsets->assign(exposures, 0.0);
    problem.AddParameterBlock(offsets->data(), exposures, new OffsetSubspace(nominal, reference));
  }
  const int dataResiduals = addDataTerms(problem, cp, offsets);
  if (dataResiduals == 0) throw Error("no pixel is well exposed in any image of the bracket");
  addSmoothness(problem, cp, lambda, dataResiduals);
  // Gauge: g = 0 at the knot nearest the middle of the levels.
  const int gaugeKnot = locate(cp.pos, 0.5 * (black + saturation)).first;
  cp.g[gaugeKnot] = 0.0;
  problem.SetParameterBlockConstant(&cp.g[gaugeKnot]);

  ChannelResult result;
  solveMonotone(solverOptions(problem, cp, offsets), problem, cp, channel, dataResiduals, result);
  // g per code from the knots.
  const int codes = bracket.maxCode() + 1;
  result.g.resize(codes);
  for (int z = 0; z < codes; ++z) {
    const auto [m, f] = locate(cp.pos, z);
    result.g[z] = (1 - f) * cp.g[m] + f * cp.g[m + 1];
  }
  detail::makeStrictlyIncreasing(result.g);
  measureFit(cp, result.g, offsets, result);
  detail::setGauge(result.g, black, saturation);
  return result;
}

}  // namespace

double ResponseReport::residualOverNoise() const {
  double worst = 0;
  for (std::size_t c = 0; c < residualCodes.size() && c < noiseCodes.size(); ++c)
    if (noiseCodes[c] > 0) worst = std::max(worst, residualCodes[c] / noiseCodes[c]);
  return worst;
}

bool ResponseReport::implausibleFit() const { return residualOverNoise() > kImplausibleResidual; }

ResponseCurve recoverResponseDebevec(const Bracket& bracket, const SensorLevels& levels,
                                     const DebevecOptions& options, ResponseReport* report,
                                     int threads, const FrameMasks& excluded) {
  validateBracket(bracket);
  const auto start = std::chrono::steady_clock::now();
  const int codes = bracket.maxCode() + 1;
  // Degrees of freedom: one knot per code for 8-bit data (Debevec's model); for deeper data,
  // as many knots as the observed codes support (a quarter of the distinct codes, at least 64,
  // at most maxKnots), spaced evenly in ln(1 + z - black), with g linear between knots.
  int knots = std::min(codes, std::max(2, options.maxKnots));
  if (codes > 256) {
    std::vector<std::uint8_t> seen(codes, 0);
    for (const CodeImage& im : bracket.images)  // 16-bit data: never packed
      for (uint16_t z : im.codes) seen[z] = 1;
    const int distinct = static_cast<int>(std::count(seen.begin(), seen.end(), 1));
    knots = std::clamp(distinct / 4, 64, std::max(64, options.maxKnots));
  }
  const detail::SolveCoverage coverage(bracket, excluded);
  const std::vector<std::vector<std::size_t>> samples =
      detail::selectSamplesPerChannel(bracket, coverage.masks(), levels, knots, 6, threads);
  std::size_t sampleCount = 0;
  for (const auto& s : samples) sampleCount = std::max(sampleCount, s.size());
  if (sampleCount == 0)
    throw Error("no pixel is well exposed in two or more images of the bracket");

  const int channels = bracket.channels();
  std::vector<ChannelResult> results(channels);
  if (options.refineExposures) {
    const std::vector<std::size_t> order = bracket.byExposure();
    const std::size_t reference = order[order.size() / 2];
    // 1. The joint solve: g with the offsets (on the subspace the data determine).
    std::vector<std::vector<double>> offsets(channels);
    ResponseCurve joint;
    joint.bits = bracket.bits();
    joint.logExposure.resize(channels);
    detail::parallelFor(channels, threads, [&](int c) {
      joint.logExposure[c] =
          solveChannel(bracket, coverage, bracket.exposures, samples[c], c, levels.black[c],
                       levels.saturation[c], knots, options.lambda, &offsets[c], reference)
              .g;
    });
    // 2. The ratios again through that curve, in the linear signal (refineExposuresWithCurve):
    // the ln-domain fit above leans on dark, noisy samples, whose ln is biased.
    std::vector<double> jointTimes = bracket.exposures;
    for (std::size_t j = 0; j < bracket.size(); ++j) {
      double mean = 0;
      for (int c = 0; c < channels; ++c) mean += (offsets[c][j] - offsets[c][reference]) / channels;
      jointTimes[j] = bracket.exposures[j] * std::exp(mean);
    }
    const std::vector<double> linear =
        detail::refineExposuresWithCurve(bracket, coverage, jointTimes, joint, levels);
    // 3. The data fix the log exposure ratios only up to one common power (the exponential
    // ambiguity: g, ln E and ln t scaled together fit as well), and the solve's smoothness term
    // shrinks that power below 1. The shape comes from the data, the power from the nominal
    // list: the power whose ratios best fit the nominal ones (least squares in ln ratio).
    const std::size_t n = bracket.size();
    std::vector<double> fitted(n), nominal(n);
    for (std::size_t j = 0; j < n; ++j) {
      nominal[j] = std::log(bracket.exposures[j] / bracket.exposures[reference]);
      fitted[j] = std::log(linear[j] / linear[reference]);
    }
    double fn = 0, ff = 0;
    for (std::size_t j = 0; j < n; ++j) {
      fn += fitted[j] * nominal[j];
      ff += fitted[j] * fitted[j];
    }
    const double power = ff > 0 ? fn / ff : 1.0;
    std::vector<double> refined(n);
    for (std::size_t j = 0; j < n; ++j)
      refined[j] = bracket.exposures[reference] * std::exp(power * fitted[j]);
    if (report) {
      report->refinedExposures = refined;
      report->refinePower = power;
    }
    detail::parallelFor(channels, threads, [&](int c) {
      results[c] = solveChannel(bracket, coverage, refined, samples[c], c, levels.black[c],
                                levels.saturation[c], knots, options.lambda);
    });
  } else
    detail::parallelFor(channels, threads, [&](int c) {
      results[c] = solveChannel(bracket, coverage, bracket.exposures, samples[c], c,
                                levels.black[c], levels.saturation[c], knots, options.lambda);
    });

  ResponseCurve curve;
  curve.bits = bracket.bits();
  curve.method = "debevec";
  for (auto& r : results) curve.logExposure.push_back(std::move(r.g));
  if (report) {
    report->samples = static_cast<int>(sampleCount);
    const std::vector<double> pos = knotPositions(codes, knots, levels.black[0]);
    report->knots = static_cast<int>(pos.size());
    double widest = 1;
    for (std::size_t m = 1; m < pos.size(); ++m) widest = std::max(widest, pos[m] - pos[m - 1]);
    report->codesPerKnot = static_cast<int>(std::ceil(widest));
    report->lambda = options.lambda;
    report->finalCost.clear();
    report->iterations.clear();
    report->monotonePasses.clear();
    report->residualCodes.clear();
    report->noiseCodes.clear();
    for (const auto& r : results) {
      report->residualCodes.push_back(r.residualCodes);
      report->noiseCodes.push_back(r.noiseCodes);
      report->finalCost.push_back(r.finalCost);
      report->iterations.push_back(r.iterations);
      report->monotonePasses.push_back(r.passes);
    }
    report->seconds =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  }
  return curve;
}

}  // namespace probe
