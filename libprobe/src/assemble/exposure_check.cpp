// The exposure-order check (see exposure_check.h).
#include "probe/assemble/exposure_check.h"

#include <algorithm>
#include <cmath>

#include "probe/core/error.h"
#include "probe/core/exposure.h"
#include "response_detail.h"

namespace probe {
namespace {

// A pixel whose true code differs by d between two frames, with noise sigma in each, rises
// with probability Phi(d / (sqrt 2 sigma)). kConsistent = 0.8 = Phi(0.84) is reached once the
// typical well-exposed pixel moves by 1.2 sigma: every real bracket step does far more (a third
// of a stop moves mid-grey of an 8-bit gamma-2.2 camera by ~18 codes against a noise of 1-2
// codes; consistent brackets measure 0.93 and more, Memorial 0.99, see the tests), while frames
// of one brightness given different times (ratios 1.00-1.01: under one code) stay near 0.5 and
// an inverted pair near 0. kInverted mirrors it: the shorter frame is the brighter one.
constexpr double kConsistent = 0.8;
constexpr double kInverted = 1.0 - kConsistent;
// Fewer differing samples than this and the fraction's own scatter (0.5 / sqrt(n) = 0.035 at
// n = 200 for equal frames) is not small beside the margin to kConsistent: not judged.
constexpr std::size_t kMinSamples = 200;
// Debevec's hat of the pair's mean code at least this: the mean code in the middle three
// quarters of the black..saturation range.
constexpr double kCentral = 0.25;
constexpr std::size_t kMaxPixelsPerPair = std::size_t{1} << 20;

std::string nameOf(const Bracket& bracket, std::size_t i) {
  const std::string name = i < bracket.files.size() ? bracket.files[i].filename().string()
                                                    : "image " + std::to_string(i);
  return name + " (" + formatSeconds(bracket.exposures[i]) + " s)";
}

}  // namespace

double ExposureCheck::minRisingFraction() const {
  double m = 1.0;
  for (const ExposurePair& p : pairs)
    if (p.judged) m = std::min(m, p.risingFraction);
  return m;
}

ExposureCheck measureExposureOrder(const Bracket& bracket, const SensorLevels& levels,
                                   int threads) {
  ExposureCheck check;
  const std::vector<std::size_t> order = bracket.byExposure();
  const int channels = bracket.channels();
  const std::size_t n = bracket.images.empty() ? 0 : bracket.images.front().pixelCount();
  // At most about kMaxPixelsPerPair pixels per pair: whole rows, every s-th (SampledRows).
  const int width = bracket.images.empty() ? 0 : bracket.width();
  const detail::SampledRows rows(bracket.images.empty() ? 0 : bracket.height(),
                                 static_cast<int>((n + kMaxPixelsPerPair - 1) / kMaxPixelsPerPair));
  const int pairs = order.empty() ? 0 : static_cast<int>(order.size()) - 1;
  check.pairs.resize(std::max(0, pairs));
  detail::parallelFor(pairs, threads, [&](int k) {
    ExposurePair& pair = check.pairs[k];
    pair.shorter = order[k];
    pair.longer = order[k + 1];
    std::size_t rising = 0, falling = 0;
    visitCodes(bracket.images[pair.shorter], [&](const auto* a) {
      visitCodes(bracket.images[pair.longer], [&](const auto* b) {
        for (int i = 0; i < rows.count; ++i)
          for (std::size_t p = static_cast<std::size_t>(rows.row(i)) * width;
               p < static_cast<std::size_t>(rows.row(i) + 1) * width; ++p) {
            const auto* za = a + p * channels;
            const auto* zb = b + p * channels;
            if (!detail::wellExposed(za, levels, channels) ||
                !detail::wellExposed(zb, levels, channels))
              continue;
            for (int c = 0; c < channels; ++c) {
              // Only where the pair's mean code is away from the levels: in a response's toe and
              // shoulder (film's above all) codes hardly move with exposure, and the votes there
              // are noise. The mean is symmetric in the two frames, so the selection favours
              // neither.
              if (detail::hat(0.5 * (za[c] + zb[c]), levels.black[c], levels.saturation[c]) <
                  kCentral)
                continue;
              rising += zb[c] > za[c];
              falling += zb[c] < za[c];
            }
          }
      });
    });
    pair.samples = rising + falling;
    pair.judged = pair.samples >= kMinSamples;
    pair.risingFraction = pair.samples ? static_cast<double>(rising) / pair.samples : 0.5;
  });
  return check;
}

ExposureCheck checkExposureOrder(const Bracket& bracket, const SensorLevels& levels, int threads) {
  ExposureCheck check = measureExposureOrder(bracket, levels, threads);
  for (const ExposurePair& p : check.pairs) {
    if (!p.judged || p.risingFraction >= kConsistent) continue;
    const std::string relation =
        p.risingFraction <= kInverted ? " is brighter than " : " is as bright as ";
    throw Error("exposure times contradict the images: " + nameOf(bracket, p.shorter) + relation +
                    nameOf(bracket, p.longer),
                ErrorTopic::ExposureOrder);
  }
  return check;
}

// refineExposuresWithCurve's noise model, relative to the saturation level: read noise of 1/512
// (about two codes of a linear 8-bit camera; sensors measure 1/1000 to 1/4000) and shot noise of
// a full well of 16384 electrons (phones 5-10k, larger sensors 20-60k). Only the weights' shape
// depends on them: a bright pixel counts for far more than a dark one.
constexpr double kReadNoise = 1.0 / 512;
constexpr double kShotNoise = 1.0 / 16384;
// The signals it uses, relative to saturation (as the model predicts them): from 6 stops under
// (code 38 of a gamma-2.2 8-bit camera; eight times the read noise) to 0.8, where noise seldom
// reaches the clipping point.
constexpr double kMinSignal = 1.0 / 64;
constexpr double kMaxSignal = 0.8;
constexpr int kReweighPasses = 8;

std::vector<double> refineExposuresWithCurve(const Bracket& bracket, const ResponseCurve& curve,
                                             const SensorLevels& levels) {
  validateBracket(bracket);
  return detail::refineExposuresWithCurve(bracket, detail::SolveCoverage(bracket, {}),
                                          bracket.exposures, curve, levels);
}

namespace detail {

std::vector<double> refineExposuresWithCurve(const Bracket& bracket, const SolveCoverage& coverage,
                                             const std::vector<double>& exposures,
                                             const ResponseCurve& curve,
                                             const SensorLevels& levels) {
  const std::size_t n = bracket.size();
  const int channels = bracket.channels();
  if (curve.channels() != channels || curve.codes() != bracket.maxCode() + 1)
    throw Error("refining the exposure times: the curve has " + std::to_string(curve.channels()) +
                " channels of " + std::to_string(curve.codes()) + " codes; the images have " +
                std::to_string(channels) + " of " + std::to_string(bracket.maxCode() + 1));
  const std::size_t pixels = static_cast<std::size_t>(bracket.width()) * bracket.height();
  const std::size_t reference = byExposure(exposures)[n / 2];
  // Pixels on an even grid, at most about 2^16 of them: the ratios are a handful of numbers.
  const std::size_t step = std::max<std::size_t>(1, pixels >> 16);
  struct Sample {
    std::uint32_t group;  // numbers the (pixel, channel) pairs
    std::uint16_t frame;
    std::uint8_t channel;
    float hat, x;        // hat weight of the code, and its linear exposure relative to saturation
    float quantisation;  // the code's width as a variance of x
  };
  std::vector<Sample> samples;
  std::uint32_t groups = 0;
  for (std::size_t p = 0; p < pixels; p += step) {
    for (int c = 0; c < channels; ++c) {
      const std::size_t first = samples.size();
      const std::vector<double>& g = curve.logExposure[c];
      for (std::size_t j = 0; j < n; ++j) {
        if (!coverage.covered(j, p)) continue;
        const int z = bracket.images[j].code(p * channels + c);
        // A clipped code says only "at least saturation": not a value. Left out, where the
        // prediction lies well under saturation (below) noise alone seldom clips, but alignment
        // does: warpBracket marks the footprint around a clipped code clipped too, and those
        // codes read as values inflated the long frames' times 2-4x on an aligned real bracket.
        if (z >= levels.saturation[c]) continue;
        // Every other observation is kept, at black too: which count is decided on the
        // prediction (below), and dropping them on what was observed would bias the rest.
        const double w = detail::hat(z, levels.black[c], levels.saturation[c]);
        // In the linear signal, where a sensor's noise is zero-mean: the same fit on ln x is
        // biased for dark pixels (ln is concave; a frame 4 stops under came out 7-9 % off).
        const double x = std::exp(g[z] - g[levels.saturation[c]]);
        const int lo = std::max(z - 1, 0), hi = std::min(z + 1, static_cast<int>(g.size()) - 1);
        const double width = x * (g[hi] - g[lo]) / std::max(1, hi - lo);
        samples.push_back({groups, static_cast<std::uint16_t>(j), static_cast<std::uint8_t>(c),
                           static_cast<float>(w), static_cast<float>(x),
                           static_cast<float>(width * width / 12)});
      }
      if (samples.size() - first < 2) {
        samples.resize(first);  // one frame alone says nothing about ratios
        continue;
      }
      ++groups;
    }
  }
  // x_ij = t_j E_i: alternating least squares (each pass the exact minimiser in one set given
  // the other, so the cost falls monotonically), times relative to the nominal ones.
  std::vector<double> t(n);
  for (std::size_t j = 0; j < n; ++j) t[j] = exposures[j] / exposures[reference];
  std::vector<double> e(groups, 0.0);
  // Each sample's weight: the inverse variance of x under read and shot noise plus the code's
  // width, taken at the signal the model predicts (t_j E_i), not at the observed one, and zero
  // where the prediction lies within kMinSignal of black or kMaxSignal of saturation. A rule on
  // the observed value would select on the noise (samples that happened to come out bright) and
  // bias the ratios by as much as it removes. The first pass predicts with the observation.
  std::vector<float> weight(samples.size());
  // The hat, too, is taken at the predicted code: a prediction near black or saturation is
  // where the sensor's clipping censors the noise (a film toe's codes hit black often).
  auto weigh = [&](bool predicted) {
    for (std::size_t k = 0; k < samples.size(); ++k) {
      const Sample& s = samples[k];
      const double x = predicted ? t[s.frame] * e[s.group] : s.x;
      double hat = s.hat;
      if (predicted && x > 0) {
        const int c = s.channel;
        const double z = curve.code(c, std::log(x) + curve.logExposure[c][levels.saturation[c]]);
        hat = detail::hat(z, levels.black[c], levels.saturation[c]);
      }
      const double variance = kReadNoise * kReadNoise + kShotNoise * x + s.quantisation;
      weight[k] = x < kMinSignal || x > kMaxSignal || !(hat > 0)
                      ? 0.0f
                      : static_cast<float>(hat / variance);
    }
  };
  weigh(false);
  for (int pass = 0; pass < 100; ++pass) {
    std::vector<double> num(groups, 0.0), den(groups, 0.0);
    for (std::size_t k = 0; k < samples.size(); ++k) {
      const Sample& s = samples[k];
      num[s.group] += weight[k] * s.x * t[s.frame];
      den[s.group] += weight[k] * t[s.frame] * t[s.frame];
    }
    for (std::size_t i = 0; i < groups; ++i) e[i] = den[i] > 0 ? num[i] / den[i] : 0.0;
    // Predicted weights for the first passes, then fixed: samples near the range's ends would
    // otherwise move in and out as the prediction moves and the fit would cycle at ~1e-4.
    if (pass > 0 && pass <= kReweighPasses) weigh(true);
    std::vector<double> tNum(n, 0.0), tDen(n, 0.0);
    for (std::size_t k = 0; k < samples.size(); ++k) {
      const Sample& s = samples[k];
      tNum[s.frame] += weight[k] * s.x * e[s.group];
      tDen[s.frame] += weight[k] * e[s.group] * e[s.group];
    }
    double change = 0;
    for (std::size_t j = 0; j < n; ++j) {
      if (!(tDen[j] > 0)) continue;  // a frame with no well-exposed sample keeps its time
      const double next = tNum[j] / tDen[j];
      change = std::max(change, std::abs(std::log(next / t[j])));
      t[j] = next;
    }
    // The gauge: the reference keeps its time (a factor on every t is its inverse on every E).
    const double scale = 1.0 / t[reference];
    for (double& v : t) v *= scale;
    if (change < 1e-7) break;
  }
  std::vector<double> refined(n);
  for (std::size_t j = 0; j < n; ++j) refined[j] = exposures[reference] * t[j];
  return refined;
}

}  // namespace detail

}  // namespace probe
