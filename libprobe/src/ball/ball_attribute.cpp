#include "probe/ball/ball_attribute.h"

#include <charconv>
#include <cmath>
#include <cstdio>

namespace probe {

std::string formatBallAttribute(const Circle& circle) {
  char text[96];
  std::snprintf(text, sizeof text, "%.17g,%.17g,%.17g", circle.cx, circle.cy, circle.radius);
  return text;
}

std::optional<Circle> parseBallAttribute(std::string_view text) {
  double v[3];
  std::size_t at = 0;
  auto skipSpaces = [&] {
    while (at < text.size() && (text[at] == ' ' || text[at] == '\t')) ++at;
  };
  for (int i = 0; i < 3; ++i) {
    skipSpaces();
    if (i > 0) {
      if (at >= text.size() || text[at] != ',') return std::nullopt;
      ++at;
      skipSpaces();
    }
    const char* begin = text.data() + at;
    const char* end = text.data() + text.size();
    const auto [ptr, ec] = std::from_chars(begin, end, v[i]);
    if (ec != std::errc() || !std::isfinite(v[i])) return std::nullopt;
    at += static_cast<std::size_t>(ptr - begin);
  }
  skipSpaces();
  if (at != text.size() || !(v[2] > 0)) return std::nullopt;
  return Circle{v[0], v[1], v[2]};
}

}  // namespace probe
