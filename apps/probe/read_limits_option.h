// The options every reading command shares: how large a file's claims may be before it is refused
// (--max-pixels, --max-memory), filling a probe::ReadLimits.
#pragma once

#include <CLI/CLI.hpp>
#include <cctype>
#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <string>

#include "probe/core/error.h"
#include "probe/core/image_io.h"

namespace probe::cli {

// "12G", "512M", "1.5GiB", "800000000": bytes, with an optional K/M/G/T (powers of 1024).
inline std::uint64_t parseByteSize(const std::string& option, const std::string& text) {
  char* end = nullptr;
  const double value = std::strtod(text.c_str(), &end);
  std::string unit(end ? end : "");
  for (char& c : unit) c = static_cast<char>(std::toupper(static_cast<unsigned char>(c)));
  if (unit.size() > 1 && (unit.substr(1) == "B" || unit.substr(1) == "IB")) unit.resize(1);
  double scale = 1;
  if (unit == "K")
    scale = 1024.0;
  else if (unit == "M")
    scale = 1024.0 * 1024;
  else if (unit == "G")
    scale = 1024.0 * 1024 * 1024;
  else if (unit == "T")
    scale = 1024.0 * 1024 * 1024 * 1024;
  else if (!unit.empty() && unit != "B")
    end = nullptr;
  const double bytes = value * scale;
  if (text.empty() || end == text.c_str() || end == nullptr || !std::isfinite(bytes) || bytes < 1 ||
      bytes > 1.8e19)
    throw Error(option + " " + text + ": a size in bytes, e.g. 8G, 512M or 2000000000");
  return static_cast<std::uint64_t>(bytes);
}

struct ReadLimitOptions {
  std::uint64_t maxPixels = ReadLimits{}.maxPixels;
  std::string maxMemory;  // empty: the library's default (half the machine's memory)

  void add(CLI::App& cmd) {
    cmd.add_option("--max-pixels", maxPixels,
                   "Refuse files whose header claims more pixels than this")
        ->capture_default_str();
    cmd.add_option(
        "--max-memory", maxMemory,
        "Refuse files whose decoded pixels need more memory than this (e.g. 4G; default: "
        "half the machine's memory)");
  }
  ReadLimits limits() const {
    ReadLimits l;
    l.maxPixels = maxPixels;
    if (!maxMemory.empty()) l.maxBytes = parseByteSize("--max-memory", maxMemory);
    return l;
  }
};

}  // namespace probe::cli
