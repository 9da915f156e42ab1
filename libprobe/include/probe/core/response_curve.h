// A camera response curve: g(z) = ln(exposure) that produced code z, per channel, for every code
// 0 .. 2^bits - 1, and its files (CSV, SVG plot). The curves are recovered from brackets in
// probe/assemble/response.h; decoding 8/16-bit files through one (core/transfer.h) needs only
// this.
#pragma once

#include <algorithm>
#include <cstddef>
#include <filesystem>
#include <string>
#include <vector>

namespace probe {

struct ResponseCurve {
  int bits = 8;
  // logExposure[channel][code]: natural log of exposure, up to one additive constant per
  // channel (the gauge: g = 0 at the middle of the black..saturation range).
  std::vector<std::vector<double>> logExposure;
  std::string method;  // "debevec", "robertson", "linear", "file"

  int channels() const { return static_cast<int>(logExposure.size()); }
  int codes() const { return 1 << bits; }
  double g(int channel, int code) const { return logExposure[channel][code]; }
  // The inverse: the (fractional) code that ln exposure `value` produces, clamped to the range.
  double code(int channel, double value) const;
};

// `z,r,g,b` (or z,g0,g1,...) with one row per code, natural log of exposure.
void saveResponseCsv(const std::filesystem::path& path, const ResponseCurve& curve);
ResponseCurve loadResponseCsv(const std::filesystem::path& path);
// The curves as an SVG plot: code on x, ln exposure on y, labelled axes, one colour per channel.
void plotResponseSvg(const std::filesystem::path& path, const ResponseCurve& curve);

namespace detail {

// Nudges g so that it strictly increases, by at least 1e-6 per code: the smallest step that
// keeps the curve invertible without visibly changing it (every curve probe makes or reads).
inline void makeStrictlyIncreasing(std::vector<double>& g) {
  constexpr double kStep = 1e-6;
  for (std::size_t z = 1; z < g.size(); ++z) g[z] = std::max(g[z], g[z - 1] + kStep);
}

}  // namespace detail

}  // namespace probe
