#include "probe/assemble/bracket.h"

#include <algorithm>
#include <cmath>
#include <fstream>
#include <numeric>
#include <sstream>

#include "probe/core/error.h"
#include "probe/core/exposure.h"
#include "response_detail.h"

namespace probe {
namespace {

bool parseNumber(std::string_view text, double& value) {
  if (text.empty()) return false;
  std::string s(text);
  char* end = nullptr;
  value = std::strtod(s.c_str(), &end);
  return end == s.c_str() + s.size() && std::isfinite(value);
}

std::string trim(std::string_view s) {
  const auto first = s.find_first_not_of(" \t\r\n");
  if (first == std::string_view::npos) return {};
  const auto last = s.find_last_not_of(" \t\r\n");
  return std::string(s.substr(first, last - first + 1));
}

}  // namespace

double parseSeconds(std::string_view text) {
  const std::string t = trim(text);
  double value = 0;
  const auto slash = t.find('/');
  bool ok;
  if (slash == std::string::npos) {
    ok = parseNumber(t, value);
  } else {
    double num = 0, den = 0;
    ok = parseNumber(t.substr(0, slash), num) && parseNumber(t.substr(slash + 1), den) && den != 0;
    value = ok ? num / den : 0;
  }
  if (!ok) throw Error("'" + t + "' is not an exposure time (write seconds as 0.004 or 1/250)");
  if (!(value > 0) || !std::isfinite(value))
    throw Error("exposure time '" + t + "' is not positive");
  return value;
}

std::vector<double> parseTimes(std::string_view commaSeparated) {
  std::vector<double> times;
  std::string item;
  std::istringstream in{std::string(commaSeparated)};
  while (std::getline(in, item, ',')) times.push_back(parseSeconds(item));
  return times;
}

std::vector<ExposureListEntry> readExposureList(const std::filesystem::path& list) {
  std::error_code ec;
  if (!std::filesystem::is_regular_file(list, ec)) throw Error(list, "no such exposure list");
  std::ifstream in(list);
  if (!in) throw Error(list, "cannot read exposure list");
  std::vector<ExposureListEntry> entries;
  std::string line;
  int number = 0;
  while (std::getline(in, line)) {
    ++number;
    if (const auto hash = line.find('#'); hash != std::string::npos) line.erase(hash);
    line = trim(line);
    if (line.empty()) continue;
    // The file name may contain spaces: the time is the last field.
    const auto split = line.find_last_of(" \t");
    if (split == std::string::npos)
      throw Error(list, "line " + std::to_string(number) + ": expected 'file seconds'");
    ExposureListEntry entry;
    entry.file = list.parent_path() / trim(line.substr(0, split));
    try {
      entry.seconds = parseSeconds(line.substr(split + 1));
    } catch (const Error& e) {
      throw Error(list, "line " + std::to_string(number) + ": " + e.problem());
    }
    entries.push_back(std::move(entry));
  }
  if (entries.empty()) throw Error(list, "exposure list names no images");
  return entries;
}

std::vector<std::uint8_t> takeCoverage(CodeImage& image) {
  const int alpha = image.alphaChannel;
  if (alpha < 0 || alpha >= image.channels || image.channels < 2) return {};
  const int in = image.channels, out = in - 1;
  const std::size_t n = image.pixelCount();
  const uint16_t top = image.maxCode();
  std::vector<std::uint8_t> coverage(n);
  // In place: the colour channels move down over the alpha samples, any number of them. Sample
  // k of pixel p goes to p * out + k, never past sample c >= k of p * in still to be read.
  visitCodes(image, [&](auto* codes) {
    for (std::size_t p = 0; p < n; ++p) {
      const auto* src = codes + p * in;
      auto* dst = codes + p * out;
      const bool covered = src[alpha] >= top;
      coverage[p] = covered ? 1 : 0;
      for (int c = 0, k = 0; c < in; ++c)
        if (c != alpha) dst[k++] = covered ? src[c] : 0;
    }
  });
  auto shrink = [&](auto& v) {
    v.resize(n * out);
    v.shrink_to_fit();
  };
  if (image.packed()) {
    shrink(image.bytes);
  } else {
    shrink(image.codes);
  }
  if (static_cast<int>(image.channelNames.size()) == in)
    image.channelNames.erase(image.channelNames.begin() + alpha);
  image.channels = out;
  image.alphaChannel = -1;
  return coverage;
}

std::vector<std::size_t> Bracket::byExposure() const { return probe::byExposure(exposures); }

std::vector<std::size_t> byExposure(const std::vector<double>& exposures) {
  std::vector<std::size_t> order(exposures.size());
  std::iota(order.begin(), order.end(), 0);
  std::stable_sort(order.begin(), order.end(),
                   [&](std::size_t a, std::size_t b) { return exposures[a] < exposures[b]; });
  return order;
}

void validateBracket(const Bracket& bracket, FrameSizes sizes) {
  if (bracket.images.size() < 2)
    throw Error("a bracket needs at least 2 images, got " + std::to_string(bracket.images.size()));
  if (bracket.exposures.size() != bracket.images.size())
    throw Error("a bracket needs one exposure per image");
  auto name = [&](std::size_t i) {
    return i < bracket.files.size() ? bracket.files[i]
                                    : std::filesystem::path("image " + std::to_string(i));
  };
  const CodeImage& first = bracket.images.front();
  for (std::size_t i = 1; i < bracket.images.size(); ++i) {
    const CodeImage& im = bracket.images[i];
    if (sizes == FrameSizes::Same && (im.width != first.width || im.height != first.height))
      throw Error(name(i), "is " + std::to_string(im.width) + " x " + std::to_string(im.height) +
                               ", but " + name(0).filename().string() + " is " +
                               std::to_string(first.width) + " x " + std::to_string(first.height));
    if (im.channels != first.channels)
      throw Error(name(i), "has " + std::to_string(im.channels) + " channels, but " +
                               name(0).filename().string() + " has " +
                               std::to_string(first.channels));
    if (im.bitsPerSample != first.bitsPerSample)
      throw Error(name(i), "is " + std::to_string(im.bitsPerSample) + "-bit, but " +
                               name(0).filename().string() + " is " +
                               std::to_string(first.bitsPerSample) + "-bit");
  }
  for (std::size_t i = 0; i < bracket.exposures.size(); ++i) {
    const double e = bracket.exposures[i];
    if (!(e > 0) || !std::isfinite(e)) throw Error(name(i), "exposure is not positive");
    for (std::size_t j = 0; j < i; ++j) {
      if (std::abs(bracket.exposures[j] - e) <= 1e-9 * e)
        throw Error(name(i), "has the same exposure (" + formatSeconds(e) + ") as " +
                                 name(j).filename().string() +
                                 ": every image of a bracket needs its own exposure");
    }
  }
  if (!bracket.coverage.empty()) {
    if (bracket.coverage.size() != bracket.images.size())
      throw Error("a bracket's coverage needs one mask per image");
    for (std::size_t i = 0; i < bracket.coverage.size(); ++i)
      if (!bracket.coverage[i].empty() &&
          bracket.coverage[i].size() != bracket.images[i].pixelCount())
        throw Error(name(i), "coverage mask does not match the image's size");
  }
}

Bracket loadBracket(const std::vector<std::filesystem::path>& files,
                    const std::vector<double>& seconds, const ReadLimits& limits, int threads,
                    FrameSizes sizes) {
  if (files.size() < 2)
    throw Error("a bracket needs at least 2 images, got " + std::to_string(files.size()));
  if (!seconds.empty() && seconds.size() != files.size())
    throw Error(std::to_string(seconds.size()) + " exposure times for " +
                std::to_string(files.size()) + " images");
  Bracket bracket;
  bracket.files = files;
  // Decoding dominates loading: files are decoded in parallel (each into its own slot, so the
  // result does not depend on the thread count); the first failure is reported.
  bracket.images.resize(files.size());
  bracket.coverage.resize(files.size());
  detail::parallelFor(static_cast<int>(files.size()), threads, [&](int i) {
    bracket.images[i] = readCodeImage(files[i], limits, CodeStorage::Compact);
    bracket.coverage[i] = takeCoverage(bracket.images[i]);
  });
  if (std::all_of(bracket.coverage.begin(), bracket.coverage.end(),
                  [](const auto& c) { return c.empty(); }))
    bracket.coverage.clear();
  std::vector<ExposureInfo> exif;
  for (const CodeImage& image : bracket.images)
    exif.push_back(exposureFromAttributes(image.attributes));
  if (!seconds.empty()) {
    bracket.exposures = seconds;
    bracket.exposureSource = "times";
  } else {
    // EXIF: t * ISO / N^2, with ISO and N only where the whole bracket records them.
    bool allIso = true, allN = true;
    for (std::size_t i = 0; i < files.size(); ++i) {
      if (!exif[i].exposureTime)
        throw Error(files[i], "no exposure time in its metadata", ErrorTopic::ExposureTimes);
      allIso &= exif[i].iso.has_value();
      allN &= exif[i].fNumber.has_value();
    }
    for (const auto& e : exif) {
      double v = *e.exposureTime;
      if (allIso) v *= *e.iso / 100.0;
      if (allN) v /= (*e.fNumber * *e.fNumber) / 64.0;  // relative to f/8, ISO 100
      bracket.exposures.push_back(v);
    }
    bracket.exposureSource = "EXIF";
  }
  validateBracket(bracket, sizes);
  return bracket;
}

Bracket loadBracketFromList(const std::filesystem::path& list, const ReadLimits& limits,
                            int threads, FrameSizes sizes) {
  std::vector<std::filesystem::path> files;
  std::vector<double> seconds;
  for (const ExposureListEntry& e : readExposureList(list)) {
    files.push_back(e.file);
    seconds.push_back(e.seconds);
  }
  Bracket bracket = loadBracket(files, seconds, limits, threads, sizes);
  bracket.exposureSource = "list";
  return bracket;
}

}  // namespace probe
