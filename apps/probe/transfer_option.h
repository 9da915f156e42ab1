// --input-transfer, shared by the commands that read an 8- or 16-bit image into a linear float
// result (convert, render, preview): how the file's codes are decoded (probe/core/transfer.h).
#pragma once

#include <CLI/CLI.hpp>
#include <optional>
#include <string>

#include "probe/core/error.h"
#include "probe/core/transfer.h"

namespace probe::cli {

inline constexpr const char* kInputTransferHelp =
    "How 8/16-bit input codes become linear light: srgb, linear, gamma:G (linear = code^G), or a "
    "response FILE.csv from probe assemble --save-response (exp(g), each channel's top code 1). "
    "Default: sRGB, unless the file says linear or a gamma. Float inputs are never decoded";

struct InputTransferOption {
  std::string text;  // empty: the default

  void add(CLI::App& cmd) { cmd.add_option("--input-transfer", text, kInputTransferHelp); }

  std::optional<TransferSpec> spec() const {
    if (text.empty()) return std::nullopt;
    try {
      return parseTransferSpec(text);
    } catch (const Error& e) {
      throw Error("--input-transfer " + e.problem());
    }
  }
};

}  // namespace probe::cli
