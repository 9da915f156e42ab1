// Debevec & Malik (SIGGRAPH 97) response recovery, solved as a sparse linear least-squares
// problem with Ceres, with monotonicity enforced by an active set of constraints.
#include <ceres/ceres.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>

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

// r = s * (g[m-1] - 2 g[m] + g[m+1])
class Smoothness final : public ceres::SizedCostFunction<1, 1, 1, 1> {
 public:
  explicit Smoothness(double scale) : s_(scale) {}
  bool Evaluate(double const* const* p, double* r, double** J) const override {
    r[0] = s_ * (p[0][0] - 2 * p[1][0] + p[2][0]);
    if (J) {
      if (J[0]) J[0][0] = s_;
      if (J[1]) J[1][0] = -2 * s_;
      if (J[2]) J[2][0] = s_;
    }
    return true;
  }

 private:
  double s_;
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

struct ChannelResult {
  std::vector<double> g;  // per code
  double finalCost = 0;
  int iterations = 0;
  int passes = 0;
};

ChannelResult solveChannel(const Bracket& bracket, const std::vector<std::size_t>& samples,
                           int channel, int black, int saturation, int knots, int codesPerKnot,
                           double lambda) {
  const int channels = bracket.channels();
  const int exposures = static_cast<int>(bracket.size());
  const int codes = bracket.maxCode() + 1;
  std::vector<double> logTime(exposures);
  for (int j = 0; j < exposures; ++j) logTime[j] = std::log(bracket.exposures[j]);

  // Knot m sits at code m * codesPerKnot. Initial g: a linear camera.
  std::vector<double> g(knots);
  for (int m = 0; m < knots; ++m) {
    const double z = std::clamp(m * codesPerKnot, black + 1, saturation);
    g[m] = std::log((z - black) / static_cast<double>(saturation - black));
  }
  std::vector<double> logE(samples.size(), 0.0);

  ceres::Problem::Options problemOptions;
  ceres::Problem problem(problemOptions);
  for (int m = 0; m < knots; ++m) problem.AddParameterBlock(&g[m], 1);

  int dataResiduals = 0;
  for (std::size_t i = 0; i < samples.size(); ++i) {
    double sum = 0, weights = 0;
    for (int j = 0; j < exposures; ++j) {
      const int z = bracket.images[j].codes[samples[i] * channels + channel];
      const double w = detail::hat(z, black, saturation);
      if (w <= 0) continue;
      const int m = z / codesPerKnot;
      const double f = static_cast<double>(z - m * codesPerKnot) / codesPerKnot;
      if (f == 0.0 || m + 1 >= knots) {
        problem.AddResidualBlock(new DataOneKnot(w, logTime[j]), nullptr, &g[m], &logE[i]);
        sum += w * (g[m] - logTime[j]);
      } else {
        problem.AddResidualBlock(new DataTwoKnots(w, f, logTime[j]), nullptr, &g[m], &g[m + 1],
                                 &logE[i]);
        sum += w * ((1 - f) * g[m] + f * g[m + 1] - logTime[j]);
      }
      weights += w;
      ++dataResiduals;
    }
    if (weights > 0) logE[i] = sum / weights;
  }
  if (dataResiduals == 0) throw Error("no pixel is well exposed in any image of the bracket");

  // Smoothness, scale-free: weighted by dataResiduals / knots so that lambda balances the two
  // terms the same way whatever the number of samples, exposures and knots. Its weight follows
  // the hat but never reaches zero, so knots no data reaches are still determined (their second
  // difference vanishes: g continues linearly beyond the levels).
  const double smoothScale = std::sqrt(lambda * dataResiduals / static_cast<double>(knots));
  for (int m = 1; m + 1 < knots; ++m) {
    const int z = std::min(m * codesPerKnot, codes - 1);
    const double w = std::max(detail::hat(z, black, saturation), 0.05);
    problem.AddResidualBlock(new Smoothness(smoothScale * w), nullptr, &g[m - 1], &g[m], &g[m + 1]);
  }

  // Gauge: g = 0 at the knot nearest the middle of the levels.
  const int gaugeKnot = std::clamp(((black + saturation) / 2 + codesPerKnot / 2) / codesPerKnot, 0, knots - 1);
  g[gaugeKnot] = 0.0;
  problem.SetParameterBlockConstant(&g[gaugeKnot]);

  // Eliminate the per-pixel unknowns first (Schur complement): the reduced system is the
  // small dense knots x knots one.
  ceres::Solver::Options options;
  options.linear_solver_type = ceres::DENSE_SCHUR;
  auto ordering = std::make_shared<ceres::ParameterBlockOrdering>();
  for (double& e : logE)
    if (problem.HasParameterBlock(&e)) ordering->AddElementToGroup(&e, 0);
  for (double& v : g) ordering->AddElementToGroup(&v, 1);
  options.linear_solver_ordering = ordering;
  options.minimizer_type = ceres::TRUST_REGION;
  options.trust_region_strategy_type = ceres::LEVENBERG_MARQUARDT;
  options.initial_trust_region_radius = 1e12;  // linear problem: take the Gauss-Newton step
  options.max_num_iterations = 20;
  options.function_tolerance = 1e-12;
  options.gradient_tolerance = 1e-14;
  options.parameter_tolerance = 1e-12;
  options.num_threads = 1;  // channels run in parallel instead; results do not depend on it
  options.logging_type = ceres::SILENT;
  options.minimizer_progress_to_stdout = false;

  ChannelResult result;
  // Monotonicity: solve, then turn every knot pair that decreases into an active constraint
  // (a steep penalty pinning a small positive step) and solve again, until none decreases.
  const double minStep = 1e-4;
  const double constraintScale = 1e3 * std::sqrt(static_cast<double>(dataResiduals));
  std::vector<std::uint8_t> active(knots, 0);
  for (int pass = 0; pass < 32; ++pass) {
    ceres::Solver::Summary summary;
    ceres::Solve(options, &problem, &summary);
    if (!summary.IsSolutionUsable())
      throw Error("response recovery failed for channel " + std::to_string(channel) + ": " +
                  summary.message);
    if (std::getenv("PROBE_DEBUG_CERES")) std::fprintf(stderr, "%s\n", summary.BriefReport().c_str());
    result.finalCost = summary.final_cost;
    result.iterations += static_cast<int>(summary.iterations.size());
    result.passes = pass + 1;
    bool added = false;
    for (int m = 0; m + 1 < knots; ++m) {
      if (!active[m] && g[m + 1] - g[m] < minStep) {
        active[m] = 1;
        added = true;
        problem.AddResidualBlock(new Increase(constraintScale, minStep), nullptr, &g[m], &g[m + 1]);
      }
    }
    if (!added) break;
  }

  // g per code from the knots.
  result.g.resize(codes);
  for (int z = 0; z < codes; ++z) {
    const int m = std::min(z / codesPerKnot, knots - 1);
    const double f = static_cast<double>(z - m * codesPerKnot) / codesPerKnot;
    result.g[z] = (m + 1 < knots) ? (1 - f) * g[m] + f * g[m + 1] : g[m];
  }
  detail::makeStrictlyIncreasing(result.g);
  detail::setGauge(result.g, black, saturation);
  return result;
}

}  // namespace

ResponseCurve recoverResponseDebevec(const Bracket& bracket, const SensorLevels& levels,
                                     const DebevecOptions& options, ResponseReport* report) {
  validateBracket(bracket);
  const auto start = std::chrono::steady_clock::now();
  const int codes = bracket.maxCode() + 1;
  // Degrees of freedom: one knot per code for 8-bit data (Debevec's model); for deeper data,
  // as many knots as the observed codes support (a quarter of the distinct codes, at least 64,
  // at most maxKnots), with g linear between knots.
  int knots = codes;
  int codesPerKnot = 1;
  if (codes > 256) {
    std::vector<std::uint8_t> seen(codes, 0);
    for (const CodeImage& im : bracket.images)
      for (uint16_t z : im.codes) seen[z] = 1;
    const int distinct = static_cast<int>(std::count(seen.begin(), seen.end(), 1));
    const int target = std::clamp(distinct / 4, 64, std::max(64, options.maxKnots));
    codesPerKnot = (codes + target - 1) / target;
    knots = (codes - 1 + codesPerKnot - 1) / codesPerKnot + 1;
  } else if (options.maxKnots < codes) {
    codesPerKnot = (codes + options.maxKnots - 1) / options.maxKnots;
    knots = (codes - 1 + codesPerKnot - 1) / codesPerKnot + 1;
  }
  const std::vector<std::size_t> samples = selectSamples(bracket, levels, knots);
  if (samples.empty()) throw Error("no pixel is well exposed in two or more images of the bracket");
  if (std::getenv("PROBE_DEBUG_CERES"))
    std::fprintf(stderr, "sampling %.1f ms\n", std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start).count());

  const int channels = bracket.channels();
  std::vector<ChannelResult> results(channels);
  detail::parallelFor(channels, options.threads, [&](int c) {
    results[c] = solveChannel(bracket, samples, c, levels.black[c], levels.saturation[c], knots,
                              codesPerKnot, options.lambda);
  });

  ResponseCurve curve;
  curve.bits = bracket.bits();
  curve.method = "debevec";
  for (auto& r : results) curve.logExposure.push_back(std::move(r.g));
  if (report) {
    report->samples = static_cast<int>(samples.size());
    report->knots = knots;
    report->codesPerKnot = codesPerKnot;
    report->lambda = options.lambda;
    report->finalCost.clear();
    report->iterations.clear();
    report->monotonePasses.clear();
    for (const auto& r : results) {
      report->finalCost.push_back(r.finalCost);
      report->iterations.push_back(r.iterations);
      report->monotonePasses.push_back(r.passes);
    }
    report->seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  }
  return curve;
}

}  // namespace probe
