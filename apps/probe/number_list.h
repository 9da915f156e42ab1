// Comma-separated numbers on the command line ("-2,0,2", "90,0,0", "450,450,440").
#pragma once

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <string>
#include <vector>

#include "probe/core/error.h"

namespace probe::cli {

// A number as an option's error line shows it ("%g").
inline std::string numberText(double v) {
  char text[32];
  std::snprintf(text, sizeof text, "%g", v);
  return text;
}

// Throws probe::Error naming the option when an item is not a finite number, or when `count`
// is not 0 and the list has another length.
inline std::vector<double> parseNumberList(const std::string& option, const std::string& text,
                                           const char* example, std::size_t count = 0) {
  std::vector<double> values;
  std::size_t start = 0;
  while (start <= text.size()) {
    const std::size_t comma = text.find(',', start);
    const std::string item =
        text.substr(start, comma == std::string::npos ? std::string::npos : comma - start);
    char* end = nullptr;
    const double v = std::strtod(item.c_str(), &end);
    if (item.empty() || *end != '\0' || !std::isfinite(v))
      throw Error(option + ": '" + item + "' is not a number (e.g. " + example + ")");
    values.push_back(v);
    if (comma == std::string::npos) break;
    start = comma + 1;
  }
  if (count && values.size() != count)
    throw Error(option + " " + text + ": expected " + std::to_string(count) + " numbers (e.g. " +
                example + ")");
  return values;
}

}  // namespace probe::cli
