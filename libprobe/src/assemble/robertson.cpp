// Robertson, Borman & Stevenson (2003) response recovery: alternate between irradiances and
// the response by weighted least squares, on the same deliberate samples as Debevec's solver.
// Unlike OpenCV's implementation, codes never observed get finite values (interpolated in
// ln exposure) and the curve is made monotone by isotonic regression.
#include <algorithm>
#include <chrono>
#include <cmath>

#include "probe/assemble/response.h"
#include "probe/core/error.h"
#include "response_detail.h"

namespace probe {
namespace {

// Weighted isotonic (non-decreasing) regression by pool-adjacent-violators.
void isotonic(std::vector<double>& values, const std::vector<double>& weights) {
  struct Block {
    double sum, weight;
    std::size_t count;
  };
  std::vector<Block> blocks;
  for (std::size_t i = 0; i < values.size(); ++i) {
    const double w = std::max(weights[i], 1e-12);
    blocks.push_back({values[i] * w, w, 1});
    while (blocks.size() > 1) {
      const Block& b = blocks.back();
      const Block& a = blocks[blocks.size() - 2];
      if (a.sum / a.weight <= b.sum / b.weight) break;
      Block merged{a.sum + b.sum, a.weight + b.weight, a.count + b.count};
      blocks.pop_back();
      blocks.back() = merged;
    }
  }
  std::size_t i = 0;
  for (const Block& b : blocks)
    for (std::size_t k = 0; k < b.count; ++k) values[i++] = b.sum / b.weight;
}

std::vector<double> solveChannel(const Bracket& bracket, const detail::SolveCoverage& coverage,
                                 const std::vector<std::size_t>& samples, int channel, int black,
                                 int saturation, const RobertsonOptions& options, int& iterations) {
  const int channels = bracket.channels();
  const int exposures = static_cast<int>(bracket.size());
  const int codes = bracket.maxCode() + 1;
  const double mid = 0.5 * (black + saturation), half = 0.5 * (saturation - black);
  std::vector<double> weight(codes, 0.0);
  for (int z = black + 1; z < saturation; ++z)
    weight[z] = std::exp(-4.0 * (z - mid) * (z - mid) / (half * half));

  std::vector<double> response(codes);
  for (int z = 0; z < codes; ++z) response[z] = std::max(z - black, 1) / (2.0 * half);
  std::vector<double> x(samples.size());
  std::vector<double> sum(codes), count(codes);
  iterations = 0;
  for (int it = 0; it < options.maxIterations; ++it) {
    ++iterations;
    for (std::size_t i = 0; i < samples.size(); ++i) {
      double num = 0, den = 0;
      for (int j = 0; j < exposures; ++j) {
        if (!coverage.covered(j, samples[i])) continue;  // alpha or motion: not this frame's light
        const int z = bracket.images[j].code(samples[i] * channels + channel);
        const double t = bracket.exposures[j];
        num += weight[z] * t * response[z];
        den += weight[z] * t * t;
      }
      x[i] = den > 0 ? num / den : 0;
    }
    std::fill(sum.begin(), sum.end(), 0.0);
    std::fill(count.begin(), count.end(), 0.0);
    for (std::size_t i = 0; i < samples.size(); ++i) {
      if (x[i] <= 0) continue;
      for (int j = 0; j < exposures; ++j) {
        if (!coverage.covered(j, samples[i])) continue;
        const int z = bracket.images[j].code(samples[i] * channels + channel);
        if (z <= black || z >= saturation) continue;
        sum[z] += bracket.exposures[j] * x[i];
        count[z] += 1;
      }
    }
    // ln of the new response where observed; filled in between and beyond in ln exposure.
    std::vector<double> logR(codes, 0.0);
    std::vector<int> observed;
    for (int z = black + 1; z < saturation; ++z)
      if (count[z] > 0 && sum[z] > 0) {
        logR[z] = std::log(sum[z] / count[z]);
        observed.push_back(z);
      }
    if (observed.size() < 2)
      throw Error("no pixel is well exposed in two or more images of the bracket");
    std::vector<double> obsValues, obsWeights;
    for (int z : observed) {
      obsValues.push_back(logR[z]);
      obsWeights.push_back(count[z]);
    }
    isotonic(obsValues, obsWeights);
    for (std::size_t k = 0; k < observed.size(); ++k) logR[observed[k]] = obsValues[k];
    for (std::size_t k = 0; k + 1 < observed.size(); ++k) {
      const int a = observed[k], b = observed[k + 1];
      for (int z = a + 1; z < b; ++z)
        logR[z] = logR[a] + (logR[b] - logR[a]) * (z - a) / static_cast<double>(b - a);
    }
    // Beyond the observed codes: continue with the mean slope of the nearest eighth.
    const std::size_t span = std::max<std::size_t>(1, observed.size() / 8);
    const int a0 = observed.front(), a1 = observed[span];
    const int b1 = observed.back(), b0 = observed[observed.size() - 1 - span];
    const double lowSlope = std::max((logR[a1] - logR[a0]) / std::max(1, a1 - a0), 1e-6);
    const double highSlope = std::max((logR[b1] - logR[b0]) / std::max(1, b1 - b0), 1e-6);
    for (int z = 0; z < a0; ++z) logR[z] = logR[a0] - lowSlope * (a0 - z);
    for (int z = b1 + 1; z < codes; ++z) logR[z] = logR[b1] + highSlope * (z - b1);
    detail::makeStrictlyIncreasing(logR);
    detail::setGauge(logR, black, saturation);

    double change = 0;
    for (int z = black + 1; z < saturation; ++z)
      change = std::max(change, std::abs(std::exp(logR[z]) - response[z]) / response[z]);
    for (int z = 0; z < codes; ++z) response[z] = std::exp(logR[z]);
    if (change < options.tolerance) break;
  }
  std::vector<double> g(codes);
  for (int z = 0; z < codes; ++z) g[z] = std::log(response[z]);
  detail::makeStrictlyIncreasing(g);
  return g;
}

}  // namespace

ResponseCurve recoverResponseRobertson(const Bracket& bracket, const SensorLevels& levels,
                                       const RobertsonOptions& options, ResponseReport* report,
                                       int threads, const FrameMasks& excluded) {
  validateBracket(bracket);
  const auto start = std::chrono::steady_clock::now();
  const int codes = bracket.maxCode() + 1;
  const int knots = std::min(codes, 1024);
  const std::vector<std::size_t> samples =
      selectSamples(bracket, levels, knots, 6, threads, excluded);
  if (samples.empty()) throw Error("no pixel is well exposed in two or more images of the bracket");
  const int channels = bracket.channels();
  ResponseCurve curve;
  curve.bits = bracket.bits();
  curve.method = "robertson";
  curve.logExposure.resize(channels);
  std::vector<int> iterations(channels, 0);
  const detail::SolveCoverage coverage(bracket, excluded);
  detail::parallelFor(channels, threads, [&](int c) {
    curve.logExposure[c] = solveChannel(bracket, coverage, samples, c, levels.black[c],
                                        levels.saturation[c], options, iterations[c]);
  });
  if (report) {
    report->samples = static_cast<int>(samples.size());
    report->knots = codes;
    report->codesPerKnot = 1;
    report->iterations = iterations;
    report->finalCost.assign(channels, 0.0);
    report->monotonePasses.assign(channels, 1);
    report->seconds =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  }
  return curve;
}

}  // namespace probe
