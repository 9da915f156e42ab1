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
// n = 200 for equal frames) is no longer small beside the margin to kConsistent: not judged.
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

ExposureCheck measureExposureOrder(const Bracket& bracket, const SensorLevels& levels) {
  ExposureCheck check;
  const std::vector<std::size_t> order = bracket.byExposure();
  const int channels = bracket.channels();
  const std::size_t n = bracket.images.empty() ? 0 : bracket.images.front().pixelCount();
  const std::size_t stride = std::max<std::size_t>(1, (n + kMaxPixelsPerPair - 1) / kMaxPixelsPerPair);
  for (std::size_t k = 0; k + 1 < order.size(); ++k) {
    ExposurePair pair;
    pair.shorter = order[k];
    pair.longer = order[k + 1];
    std::size_t rising = 0, falling = 0;
    visitCodes(bracket.images[pair.shorter], [&](const auto* a) {
    visitCodes(bracket.images[pair.longer], [&](const auto* b) {
    for (std::size_t p = 0; p < n; p += stride) {
      const auto* za = a + p * channels;
      const auto* zb = b + p * channels;
      if (!detail::wellExposed(za, levels, channels) || !detail::wellExposed(zb, levels, channels))
        continue;
      for (int c = 0; c < channels; ++c) {
        // Only where the pair's mean code is away from the levels: in a response's toe and
        // shoulder (film's above all) codes hardly move with exposure, and the votes there are
        // noise. The mean is symmetric in the two frames, so the selection favours neither.
        if (detail::hat(0.5 * (za[c] + zb[c]), levels.black[c], levels.saturation[c]) < kCentral)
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
    check.pairs.push_back(pair);
  }
  return check;
}

ExposureCheck checkExposureOrder(const Bracket& bracket, const SensorLevels& levels) {
  ExposureCheck check = measureExposureOrder(bracket, levels);
  for (const ExposurePair& p : check.pairs) {
    if (!p.judged || p.risingFraction >= kConsistent) continue;
    const std::string relation = p.risingFraction <= kInverted ? " is brighter than " : " is as bright as ";
    throw Error("exposure times contradict the images: " + nameOf(bracket, p.shorter) + relation +
                    nameOf(bracket, p.longer),
                ErrorTopic::ExposureOrder);
  }
  return check;
}

std::vector<double> refineExposuresWithCurve(const Bracket& bracket, const ResponseCurve& curve,
                                             const SensorLevels& levels) {
  const std::size_t n = bracket.size();
  const int channels = bracket.channels();
  const std::size_t pixels = static_cast<std::size_t>(bracket.width()) * bracket.height();
  const std::size_t reference = bracket.byExposure()[n / 2];
  // Pixels on an even grid, at most about 2^18 of them: the ratios are a handful of numbers.
  const std::size_t step = std::max<std::size_t>(1, pixels >> 18);
  struct Sample {
    std::uint32_t pixel;
    std::uint16_t frame;
    float weight, g;  // hat weight, and g(z): the ln exposure of the code
  };
  std::vector<Sample> samples;  // `pixel` numbers the (pixel, channel) groups
  std::uint32_t groups = 0;
  for (std::size_t p = 0; p < pixels; p += step) {
    for (int c = 0; c < channels; ++c) {
      std::size_t first = samples.size();
      for (std::size_t j = 0; j < n; ++j) {
        if (!bracket.covered(j, p)) continue;
        const int z = bracket.images[j].code(p * channels + c);
        double w = detail::hat(z, levels.black[c], levels.saturation[c]);
        if (!(w > 0)) continue;
        // A code's noise moves g(z) by g'(z) times as much: weight by the inverse variance, so
        // the steep toe (a quantised code there spans a wide range of ln E) does not bias the
        // ratios.
        const std::vector<double>& g = curve.logExposure[c];
        const int lo = std::max(z - 1, 0), hi = std::min(z + 1, static_cast<int>(g.size()) - 1);
        const double slope = (g[hi] - g[lo]) / std::max(1, hi - lo);
        w /= slope * slope + 1e-12;
        samples.push_back({groups, static_cast<std::uint16_t>(j),
                           static_cast<float>(w), static_cast<float>(curve.logExposure[c][z])});
      }
      if (samples.size() - first < 2) {
        samples.resize(first);  // one frame alone says nothing about ratios
        continue;
      }
      ++groups;
    }
  }
  std::vector<double> logT(n);
  for (std::size_t j = 0; j < n; ++j) logT[j] = std::log(bracket.exposures[j]);
  std::vector<double> logE(groups, 0.0);
  // Alternating means: each pass is the exact minimiser in one set given the other, so the cost
  // falls monotonically; the ratios settle to 1e-6 in a few dozen passes on real brackets.
  for (int pass = 0; pass < 100; ++pass) {
    std::vector<double> sum(logE.size(), 0.0), weight(logE.size(), 0.0);
    for (const Sample& s : samples) {
      sum[s.pixel] += s.weight * (s.g - logT[s.frame]);
      weight[s.pixel] += s.weight;
    }
    for (std::size_t i = 0; i < logE.size(); ++i) logE[i] = sum[i] / weight[i];
    std::vector<double> tSum(n, 0.0), tWeight(n, 0.0);
    for (const Sample& s : samples) {
      tSum[s.frame] += s.weight * (s.g - logE[s.pixel]);
      tWeight[s.frame] += s.weight;
    }
    double change = 0;
    for (std::size_t j = 0; j < n; ++j) {
      if (!(tWeight[j] > 0)) continue;  // a frame with no well-exposed sample keeps its time
      const double next = tSum[j] / tWeight[j];
      change = std::max(change, std::abs(next - logT[j]));
      logT[j] = next;
    }
    // The gauge: the reference keeps its nominal time (a constant on every ln t is one on ln E).
    const double shift = std::log(bracket.exposures[reference]) - logT[reference];
    for (double& t : logT) t += shift;
    if (change < 1e-7) break;
  }
  std::vector<double> refined(n);
  for (std::size_t j = 0; j < n; ++j) refined[j] = std::exp(logT[j]);
  return refined;
}

}  // namespace probe
