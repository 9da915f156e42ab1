#include "probe/simulate/simulate.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <random>
#include <sstream>

#include "../core/parallel.h"
#include "probe/core/atomic_file.h"
#include "probe/core/error.h"
#include "probe/core/image_io.h"
#include "probe/core/stats.h"
#include "simulate_detail.h"

namespace probe {
namespace {

std::vector<double> readNumbers(const std::string& line) {
  std::vector<double> values;
  std::istringstream in(line);
  double v;
  while (in >> v) values.push_back(v);
  return values;
}

double interpolate(const std::vector<double>& xs, const std::vector<double>& ys, double x) {
  if (x <= xs.front()) return ys.front();
  if (x >= xs.back()) return ys.back();
  const auto it = std::upper_bound(xs.begin(), xs.end(), x);
  const std::size_t hi = static_cast<std::size_t>(it - xs.begin()), lo = hi - 1;
  const double span = xs[hi] - xs[lo];
  return span > 0 ? ys[lo] + (ys[hi] - ys[lo]) * (x - xs[lo]) / span : ys[lo];
}

// Deterministic standard normal deviates (Box-Muller on mt19937), the same on every platform.
class Normal {
 public:
  explicit Normal(std::uint32_t seed) : rng_(seed) {}
  double operator()() {
    if (hasSpare_) {
      hasSpare_ = false;
      return spare_;
    }
    constexpr double kTwoPi = 6.283185307179586;
    const double u1 = (static_cast<double>(rng_()) + 1.0) / 4294967297.0;
    const double u2 = static_cast<double>(rng_()) / 4294967296.0;
    const double r = std::sqrt(-2.0 * std::log(u1));
    spare_ = r * std::sin(kTwoPi * u2);
    hasSpare_ = true;
    return r * std::cos(kTwoPi * u2);
  }

 private:
  std::mt19937 rng_;
  double spare_ = 0;
  bool hasSpare_ = false;
};

}  // namespace

double CameraCurve::operator()(double x) const { return interpolate(irradiance, brightness, x); }

double CameraCurve::inverse(double b) const {
  // Brightness may be flat in places (quantised tables): take the middle of a flat run.
  if (b <= brightness.front()) return irradiance.front();
  if (b >= brightness.back()) return irradiance.back();
  const auto lo = std::lower_bound(brightness.begin(), brightness.end(), b);
  const auto hi = std::upper_bound(brightness.begin(), brightness.end(), b);
  if (lo != hi) {  // exact hits
    const std::size_t a = static_cast<std::size_t>(lo - brightness.begin());
    const std::size_t c = static_cast<std::size_t>(hi - brightness.begin()) - 1;
    return 0.5 * (irradiance[a] + irradiance[c]);
  }
  const std::size_t k = static_cast<std::size_t>(hi - brightness.begin());
  const double span = brightness[k] - brightness[k - 1];
  return irradiance[k - 1] + (irradiance[k] - irradiance[k - 1]) * (b - brightness[k - 1]) / span;
}

std::vector<CameraCurve> loadDorfCurves(const std::filesystem::path& folder) {
  const auto irradiancePath = folder / "dorf_irradiance.txt";
  const auto brightnessPath = folder / "dorf_brightness.txt";
  std::ifstream irr(irradiancePath), bri(brightnessPath);
  if (!irr) throw Error(irradiancePath, "cannot read the DoRF irradiance samples");
  if (!bri) throw Error(brightnessPath, "cannot read the DoRF curves");
  std::string line;
  std::getline(irr, line);
  const std::vector<double> x = readNumbers(line);
  if (x.size() < 2) throw Error(irradiancePath, "no irradiance samples");
  std::vector<CameraCurve> curves;
  int number = 0;
  while (std::getline(bri, line)) {
    std::vector<double> y = readNumbers(line);
    if (y.empty()) continue;
    if (y.size() != x.size())
      throw Error(brightnessPath, "curve " + std::to_string(number) + " has " +
                                      std::to_string(y.size()) + " samples, not " +
                                      std::to_string(x.size()));
    for (std::size_t i = 1; i < y.size(); ++i) y[i] = std::max(y[i], y[i - 1]);
    curves.push_back({"dorf:" + std::to_string(number), x, y});
    ++number;
  }
  if (curves.empty()) throw Error(brightnessPath, "no curves");
  return curves;
}

CameraCurve gammaCurve(double gamma) {
  CameraCurve curve;
  char name[32];
  std::snprintf(name, sizeof name, "gamma:%g", gamma);
  curve.name = name;
  for (int i = 0; i <= 4096; ++i) {
    const double x = i / 4096.0;
    curve.irradiance.push_back(x);
    curve.brightness.push_back(std::pow(x, 1.0 / gamma));
  }
  return curve;
}

CameraCurve cameraFromResponse(const ResponseCurve& response) {
  CameraCurve curve;
  curve.name = "response:" + response.method;
  const auto& g = response.logExposure.front();
  const double top = std::exp(g.back());
  const int codes = response.codes();
  curve.irradiance.push_back(0.0);
  curve.brightness.push_back(0.0);
  for (int z = 0; z < codes; ++z) {
    const double x = std::exp(g[z]) / top;
    if (x > curve.irradiance.back()) {
      curve.irradiance.push_back(x);
      curve.brightness.push_back(static_cast<double>(z) / (codes - 1));
    }
  }
  curve.irradiance.back() = 1.0;
  return curve;
}

namespace detail {

void checkSimulateOptions(const Image& radiance, const SimulateOptions& options) {
  if (radiance.empty()) throw Error("cannot simulate a bracket of an empty image");
  if (options.bits != 8 && options.bits != 16)
    throw Error("codes are 8 or 16 bit, not " + std::to_string(options.bits), ErrorTopic::BitDepth);
  if (options.stops.size() < 2) throw Error("a bracket needs at least 2 stops");
}

double simulationScale(const Image& radiance, const SimulateOptions& options) {
  // Scale so that the median luminance sits at the chosen irradiance at stop 0.
  const LuminanceStats stats = luminanceStats(radiance);
  const double median = stats.median > 0 ? stats.median : std::max(stats.mean, 1e-6);
  return options.medianIrradiance / median;
}

CodeImage photograph(const Image& radiance, const CameraCurve& camera,
                     const SimulateOptions& options, std::size_t j, double scale) {
  const int channels = std::min(radiance.channels, 3);
  const int maxCode = (1 << options.bits) - 1;
  // Noise in irradiance units: read noise of `noise` codes of a linear camera, and shot noise
  // whose variance grows with the signal to the same size at full well.
  const double sigma = options.noise / maxCode;
  const double factor = scale * std::exp2(options.stops[j]);
  CodeImage image(radiance.width, radiance.height, channels, options.bits);
  Normal normal(options.seed * 7919u + static_cast<std::uint32_t>(j) * 104729u + 1u);
  for (std::size_t p = 0; p < radiance.pixelCount(); ++p) {
    for (int c = 0; c < channels; ++c) {
      float e = radiance.pixels[p * radiance.channels + c];
      if (!std::isfinite(e) || e < 0) e = 0;  // negative ringing and NaN are no light
      const double x = e * factor;
      const double noisy = x + sigma * std::sqrt(1.0 + std::min(x, 1.0)) * normal();
      const double b = camera(std::clamp(noisy, 0.0, 1.0));
      image.codes[p * channels + c] = static_cast<uint16_t>(
          std::clamp(std::lround(b * maxCode), 0L, static_cast<long>(maxCode)));
    }
  }
  return image;
}

void addFrame(SimulatedBracket& sim, CodeImage image, const SimulateOptions& options,
              std::size_t j) {
  Bracket& bracket = sim.bracket;
  bracket.images.push_back(std::move(image));
  const double seconds = options.baseSeconds * std::exp2(options.stops[j]);
  sim.trueExposures.push_back(seconds);
  // The listed time: off by a uniform deviate of its own stream (the images do not change with
  // timeError).
  std::mt19937 timeRng(options.seed * 2654435761u + static_cast<std::uint32_t>(j));
  const double u = 2.0 * (static_cast<double>(timeRng()) / 4294967295.0) - 1.0;
  bracket.exposures.push_back(seconds * (1.0 + options.timeError * u));
  bracket.files.emplace_back(std::to_string(j) + (options.bits == 8 ? ".png" : ".tif"));
}

}  // namespace detail

SimulatedBracket simulateBracket(const Image& radiance, const CameraCurve& camera,
                                 const SimulateOptions& options, int threads) {
  detail::checkSimulateOptions(radiance, options);
  if (options.shake.active()) return detail::simulateShakenBracket(radiance, camera, options);
  SimulatedBracket result;
  result.scale = detail::simulationScale(radiance, options);
  // Frames in parallel: each has its own noise stream, so the result does not depend on the
  // thread count.
  std::vector<CodeImage> frames(options.stops.size());
  detail::parallelFor(static_cast<int>(frames.size()), threads, [&](int j) {
    frames[j] =
        detail::photograph(radiance, camera, options, static_cast<std::size_t>(j), result.scale);
  });
  for (std::size_t j = 0; j < frames.size(); ++j)
    detail::addFrame(result, std::move(frames[j]), options, j);
  result.bracket.exposureSource = "times";
  result.truth.assign(result.bracket.size(), Homography{});
  validateBracket(result.bracket);
  return result;
}

ResponseCurve trueResponse(const CameraCurve& camera, int bits, int channels) {
  const int codes = 1 << bits;
  std::vector<double> g(codes);
  const double floor = 1e-7;
  for (int z = 0; z < codes; ++z)
    g[z] = std::log(std::max(camera.inverse(static_cast<double>(z) / (codes - 1)), floor));
  detail::makeStrictlyIncreasing(g);
  ResponseCurve curve;
  curve.bits = bits;
  curve.method = "true:" + camera.name;
  curve.logExposure.assign(channels, g);
  return curve;
}

void writeBracket(const std::filesystem::path& folder, const Bracket& bracket) {
  std::error_code ec;
  std::filesystem::create_directories(folder, ec);
  if (ec) throw Error(folder, "cannot create folder: " + ec.message());
  std::ostringstream list;
  list << "# exposure list: image file, exposure time in seconds (simulated by probe)\n";
  std::vector<std::filesystem::path> written;  // taken back out if a later file fails
  try {
    for (std::size_t j = 0; j < bracket.size(); ++j) {
      const std::string name = bracket.files[j].filename().string();
      writeCodeImage(folder / name, bracket.images[j]);
      written.push_back(folder / name);
      char seconds[64];
      std::snprintf(seconds, sizeof seconds, "%.9g", bracket.exposures[j]);
      list << name << " " << seconds << "\n";
    }
    writeTextFile(folder / "exposures.txt", list.str());
  } catch (...) {
    for (const std::filesystem::path& p : written) std::filesystem::remove(p, ec);
    throw;
  }
}

void writeShakeTruth(const std::filesystem::path& folder, const SimulatedBracket& simulated) {
  const Bracket& bracket = simulated.bracket;
  const std::vector<std::size_t> order = bracket.byExposure();
  std::ostringstream text;
  text << "# true transforms of a shaken bracket (probe simulate --shake): reference "
       << bracket.files[order[order.size() / 2]].filename().string()
       << " (the middle exposure); per image: file, then the 3x3 matrix row by row that maps the "
          "reference's pixel (x, y, 1) to the image's (pixel centres at integers)\n";
  for (std::size_t j = 0; j < bracket.size(); ++j) {
    text << bracket.files[j].filename().string();
    for (double v : simulated.truth[j].m) {
      char number[32];
      std::snprintf(number, sizeof number, " %.12g", v);
      text << number;
    }
    text << "\n";
  }
  writeTextFile(folder / "shake.txt", text.str());
}

}  // namespace probe
