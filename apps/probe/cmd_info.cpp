// `probe info FILE...`: what each file is, how much range it holds, whether it is clean, and
// which probe layout it most likely is.
#include <cstdio>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <vector>

#include "commands.h"
#include "hints.h"
#include "probe/core/error.h"
#include "probe/core/image_io.h"
#include "probe/core/stats.h"
#include "probe/layout/detect.h"
#include "probe/layout/inspect.h"
#include "quiet_stderr.h"
#include "read_limits_option.h"

namespace probe::cli {
namespace {

struct InfoOptions {
  std::vector<std::string> files;
  bool json = false;
  ReadLimitOptions read;
};

std::string join(const std::vector<std::string>& items, const char* separator) {
  std::string out;
  for (const auto& item : items) out += (out.empty() ? "" : separator) + item;
  return out;
}

void printText(const std::string& file, const ProbeFileInfo& info) {
  const ImageHeader& h = info.header;
  std::printf("%s\n", file.c_str());
  if (info.ktx2 && !info.ktx2->table)
    std::printf("  faces      six %d x %d faces (OpenGL order +X -X +Y -Y +Z -Z)\n", h.width,
                h.height);
  std::printf("  format     %s, %d x %d, %d channel%s (%s), %s\n", h.format.c_str(), h.width,
              h.height, h.channels, h.channels == 1 ? "" : "s", join(h.channelNames, ",").c_str(),
              std::string(pixelTypeName(h.pixelType)).c_str());
  if (h.bitsPerSample > 0 && !h.isHdr() &&
      h.bitsPerSample != (h.pixelType == PixelType::UInt8 ? 8 : 16))
    std::printf("  bits       %d significant bits per sample\n", h.bitsPerSample);
  std::printf("  exposure   %s\n", describe(h.exposure).c_str());
  if (info.hdr) {
    const LuminanceStats& s = info.luminance;
    std::printf("  luminance  min %.4g  max %.4g  mean %.4g  median %.4g  (%s)\n", s.min, s.max,
                s.mean, s.median, info.luminanceOver.c_str());
    std::printf("  range      %.1f stops (0.1%% %.4g .. 99.9%% %.4g of positive luminance)\n",
                s.dynamicRangeStops, s.low, s.high);
    std::printf("  invalid    %llu NaN, %llu Inf, %llu negative pixels\n",
                static_cast<unsigned long long>(info.invalid.nan),
                static_cast<unsigned long long>(info.invalid.inf),
                static_cast<unsigned long long>(info.invalid.negative));
  } else {
    std::string ranges;
    for (std::size_t c = 0; c < info.codes.min.size(); ++c) {
      const std::string name = c < h.channelNames.size() ? h.channelNames[c] : std::to_string(c);
      ranges += (ranges.empty() ? "" : ", ") + name + " " + std::to_string(info.codes.min[c]) +
                ".." + std::to_string(info.codes.max[c]);
    }
    std::printf("  codes      %s of %d; %d distinct\n", ranges.c_str(), (1 << info.codeBits) - 1,
                info.codes.distinctCodes);
    std::printf("  clipped    %.2f%% of pixels at the top code, %.2f%% at 0%s\n",
                100.0 * info.codes.fractionAtMax, 100.0 * info.codes.fractionAtZero,
                h.alphaChannel >= 0 ? " (colour channels of the covered pixels)" : "");
    if (h.alphaChannel >= 0)
      std::printf("  alpha      coverage, not colour: %.2f%% of pixels uncovered (alpha 0)\n",
                  100.0 * info.codes.fractionUncovered);
  }
  std::printf("  layout     %s (%s)\n",
              info.ktx2 ? (info.ktx2->table ? "ktx2 table" : "ktx2 cube map")
                        : describe(info.layout).c_str(),
              info.layout.reason.c_str());
}

nlohmann::ordered_json optionalNumber(const std::optional<double>& v) {
  return v ? nlohmann::ordered_json(*v) : nlohmann::ordered_json(nullptr);
}

void printJson(const std::string& file, const ProbeFileInfo& info) {
  const ImageHeader& h = info.header;
  nlohmann::ordered_json j;
  j["file"] = file;
  j["format"] = h.format;
  j["width"] = h.width;
  j["height"] = h.height;
  j["channels"] = h.channels;
  j["channel_names"] = h.channelNames;
  j["pixel_type"] = std::string(pixelTypeName(h.pixelType));
  j["bits_per_sample"] = h.bitsPerSample;
  j["exposure"] = {{"time_s", optionalNumber(h.exposure.exposureTime)},
                   {"f_number", optionalNumber(h.exposure.fNumber)},
                   {"iso", optionalNumber(h.exposure.iso)}};
  if (info.hdr) {
    const LuminanceStats& s = info.luminance;
    j["luminance"] = {{"over", info.luminanceOver},
                      {"pixels", s.pixels},
                      {"min", s.min},
                      {"max", s.max},
                      {"mean", s.mean},
                      {"median", s.median},
                      {"p0_1", s.low},
                      {"p99_9", s.high},
                      {"dynamic_range_stops", s.dynamicRangeStops}};
    j["invalid_pixels"] = {
        {"nan", info.invalid.nan}, {"inf", info.invalid.inf}, {"negative", info.invalid.negative}};
  } else {
    j["codes"] = {{"bits", info.codeBits},
                  {"min", info.codes.min},
                  {"max", info.codes.max},
                  {"distinct", info.codes.distinctCodes},
                  {"fraction_at_max", info.codes.fractionAtMax},
                  {"fraction_at_zero", info.codes.fractionAtZero},
                  {"fraction_uncovered", info.codes.fractionUncovered}};
  }
  std::string layout = info.ktx2            ? std::string(info.ktx2->table ? "ktx2 table" : "ktx2")
                       : info.layout.layout ? std::string(layoutName(*info.layout.layout))
                       : info.layout.ambiguous() ? "ambiguous"
                                                 : "unknown";
  std::vector<std::string> candidates;
  for (Layout l : info.layout.candidates) candidates.emplace_back(layoutName(l));
  j["layout"] = layout;
  j["layout_candidates"] = candidates;
  j["layout_reason"] = info.layout.reason;
  std::printf("%s\n", j.dump().c_str());
}

int runInfo(const InfoOptions& options) {
  const ReadLimits limits = options.read.limits();
  int failures = 0;
  bool first = true;
  for (const std::string& file : options.files) {
    try {
      const ProbeFileInfo info = [&] {
        QuietStderr quiet;
        return inspectFile(file, limits);
      }();
      if (options.json) {
        printJson(file, info);
      } else {
        if (!first) std::printf("\n");
        printText(file, info);
      }
      first = false;
    } catch (const Error& e) {
      std::fflush(stdout);
      std::fprintf(stderr, "probe info: %s\n", withHint(e).c_str());
      ++failures;
    }
  }
  std::fflush(stdout);
  return failures == 0 ? 0 : 1;
}

}  // namespace

Command addInfoCommand(CLI::App& app) {
  auto options = std::make_shared<InfoOptions>();
  CLI::App* sub = app.add_subcommand(
      "info",
      "Describe image files: format, size, pixel type, exposure metadata, luminance range in "
      "stops, NaN/Inf/negative pixels, and the probe layout each most likely is");
  sub->add_option("files", options->files, "Image files (any format OpenImageIO reads)")
      ->required();
  sub->add_flag("--json", options->json, "One JSON object per file, one per line, for scripts");
  options->read.add(*sub);
  return [options] { return runInfo(*options); };
}

}  // namespace probe::cli
