#include "probe/core/response_curve.h"

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <sstream>

#include "probe/core/atomic_file.h"
#include "probe/core/error.h"

namespace probe {

double ResponseCurve::code(int channel, double value) const {
  const std::vector<double>& g = logExposure[channel];
  if (value <= g.front()) return 0.0;
  if (value >= g.back()) return static_cast<double>(g.size() - 1);
  const auto it = std::upper_bound(g.begin(), g.end(), value);
  const auto hi = static_cast<std::size_t>(it - g.begin());
  const std::size_t lo = hi - 1;
  const double span = g[hi] - g[lo];
  return static_cast<double>(lo) + (span > 0 ? (value - g[lo]) / span : 0.0);
}

void saveResponseCsv(const std::filesystem::path& path, const ResponseCurve& curve) {
  std::ostringstream out;
  {
    static const char* kNames[] = {"r", "g", "b", "a"};
    out << "z";
    for (int c = 0; c < curve.channels(); ++c)
      out << "," << (curve.channels() <= 4 ? kNames[c] : ("c" + std::to_string(c)).c_str());
    out << "\n";
    char buffer[64];
    for (int z = 0; z < curve.codes(); ++z) {
      out << z;
      for (int c = 0; c < curve.channels(); ++c) {
        std::snprintf(buffer, sizeof buffer, ",%.9g", curve.g(c, z));
        out << buffer;
      }
      out << "\n";
    }
  }
  writeTextFile(path, out.str());
}

ResponseCurve loadResponseCsv(const std::filesystem::path& path) {
  std::ifstream in(path);
  if (!in) throw Error(path, "cannot read response curve");
  std::string line;
  if (!std::getline(in, line) || line.rfind("z,", 0) != 0)
    throw Error(path, "not a response curve (first line should be 'z,r,g,b')");
  const int channels = static_cast<int>(std::count(line.begin(), line.end(), ','));
  ResponseCurve curve;
  curve.method = "file";
  curve.logExposure.assign(channels, {});
  // Natural logs of exposure: beyond +-700, exp() leaves double's range and 1e-6 steps (the
  // strictly-increasing promise) are below the spacing of doubles.
  constexpr double kMaxLog = 700;
  int row = 0;
  while (std::getline(in, line)) {
    if (!line.empty() && line.back() == '\r') line.pop_back();
    if (line.empty()) continue;
    if (row >= 65536)
      throw Error(path, "more than 65536 codes; a response has 256 (8-bit) or 65536 (16-bit)");
    const std::string where = "line " + std::to_string(row + 2) + ": ";
    std::istringstream fields(line);
    std::string field;
    std::getline(fields, field, ',');
    char* end = nullptr;
    errno = 0;
    const long z = std::strtol(field.c_str(), &end, 10);
    if (field.empty() || end != field.c_str() + field.size() || errno == ERANGE)
      throw Error(path, where + "code '" + field + "' is not an integer");
    if (z != row) throw Error(path, where + "codes must run 0, 1, 2, ...");
    for (int c = 0; c < channels; ++c) {
      if (!std::getline(fields, field, ',')) throw Error(path, where + "missing value");
      const double v = std::strtod(field.c_str(), &end);
      if (field.empty() || end != field.c_str() + field.size())
        throw Error(path, where + "'" + field + "' is not a number");
      if (!std::isfinite(v)) throw Error(path, where + "not a finite number");
      if (std::fabs(v) > kMaxLog)
        throw Error(path, where + "log exposure " + field + " is out of range (|value| > 700)");
      curve.logExposure[c].push_back(v);
    }
    if (std::getline(fields, field, ','))
      throw Error(
          path, where + "more values than the header's " + std::to_string(channels) + " channels");
    ++row;
  }
  if (row == 256) {
    curve.bits = 8;
  } else if (row == 65536) {
    curve.bits = 16;
  } else {
    throw Error(path, "has " + std::to_string(row) +
                          " codes; a response has 256 (8-bit) or 65536 (16-bit)");
  }
  for (int c = 0; c < channels; ++c) {
    const auto& g = curve.logExposure[c];
    for (std::size_t z = 1; z < g.size(); ++z)
      if (g[z] < g[z - 1])
        throw Error(path, "channel " + std::to_string(c) + " decreases at code " +
                              std::to_string(z) + ": a response must be monotone");
    detail::makeStrictlyIncreasing(curve.logExposure[c]);
  }
  return curve;
}

void plotResponseSvg(const std::filesystem::path& path, const ResponseCurve& curve) {
  constexpr double kW = 640, kH = 440, kLeft = 70, kRight = 20, kTop = 30, kBottom = 55;
  double lo = 1e300, hi = -1e300;
  for (const auto& g : curve.logExposure)
    for (double v : g) {
      lo = std::min(lo, v);
      hi = std::max(hi, v);
    }
  lo = std::floor(lo);
  hi = std::ceil(hi);
  if (hi - lo < 1) hi = lo + 1;
  const double maxCode = curve.codes() - 1;
  auto px = [&](double z) { return kLeft + (kW - kLeft - kRight) * z / maxCode; };
  auto py = [&](double v) { return kH - kBottom - (kH - kTop - kBottom) * (v - lo) / (hi - lo); };

  std::ostringstream svg;
  svg << "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"" << kW << "\" height=\"" << kH
      << "\" font-family=\"sans-serif\" font-size=\"12\">\n"
      << "<rect width=\"100%\" height=\"100%\" fill=\"white\"/>\n"
      << "<text x=\"" << kW / 2
      << "\" y=\"18\" text-anchor=\"middle\" font-size=\"14\">Camera response (" << curve.method
      << ")</text>\n";
  // Axes, ticks and labels.
  svg << "<line x1=\"" << kLeft << "\" y1=\"" << kH - kBottom << "\" x2=\"" << kW - kRight
      << "\" y2=\"" << kH - kBottom << "\" stroke=\"black\"/>\n"
      << "<line x1=\"" << kLeft << "\" y1=\"" << kTop << "\" x2=\"" << kLeft << "\" y2=\""
      << kH - kBottom << "\" stroke=\"black\"/>\n";
  for (int i = 0; i <= 8; ++i) {
    const double z = maxCode * i / 8;
    svg << "<line x1=\"" << px(z) << "\" y1=\"" << kH - kBottom << "\" x2=\"" << px(z) << "\" y2=\""
        << kH - kBottom + 5 << "\" stroke=\"black\"/><text x=\"" << px(z) << "\" y=\""
        << kH - kBottom + 18 << "\" text-anchor=\"middle\">" << static_cast<long>(std::lround(z))
        << "</text>\n";
  }
  const int step = std::max(1, static_cast<int>(std::ceil((hi - lo) / 10)));
  for (double v = lo; v <= hi + 1e-9; v += step) {
    svg << "<line x1=\"" << kLeft - 5 << "\" y1=\"" << py(v) << "\" x2=\"" << kLeft << "\" y2=\""
        << py(v) << "\" stroke=\"black\"/><text x=\"" << kLeft - 8 << "\" y=\"" << py(v) + 4
        << "\" text-anchor=\"end\">" << v << "</text>\n";
  }
  svg << "<text x=\"" << (kLeft + kW - kRight) / 2 << "\" y=\"" << kH - 12
      << "\" text-anchor=\"middle\">pixel code z</text>\n"
      << "<text transform=\"translate(18," << (kTop + kH - kBottom) / 2
      << ") rotate(-90)\" text-anchor=\"middle\">ln exposure g(z)</text>\n";
  static const char* kColours[] = {"#d62728", "#2ca02c", "#1f77b4", "#7f7f7f"};
  static const char* kNames[] = {"red", "green", "blue", "alpha"};
  for (int c = 0; c < curve.channels(); ++c) {
    svg << "<polyline fill=\"none\" stroke-width=\"1.5\" stroke=\"" << kColours[std::min(c, 3)]
        << "\" points=\"";
    const int stride = std::max(1, curve.codes() / 1024);
    for (int z = 0; z < curve.codes(); z += stride) svg << px(z) << "," << py(curve.g(c, z)) << " ";
    svg << "\"/>\n<text x=\"" << kLeft + 10 << "\" y=\"" << kTop + 16 * (c + 1) << "\" fill=\""
        << kColours[std::min(c, 3)] << "\">" << (c < 4 ? kNames[c] : "channel") << "</text>\n";
  }
  svg << "</svg>\n";

  writeTextFile(path, svg.str());
}

}  // namespace probe
