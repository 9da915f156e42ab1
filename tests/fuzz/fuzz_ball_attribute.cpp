// The `probe:ball` attribute's parser (probe/ball/ball_attribute.h), fed the whole input as the
// attribute's text. An accepted circle is finite with a positive radius, and formatting it parses
// back to the same three doubles.
#include "fuzz_common.h"
#include "probe/ball/ball_attribute.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace probe;
  const std::string_view text(reinterpret_cast<const char*>(data), size);
  fuzz::expectOnlyProbeErrors("parseBallAttribute", [&] {
    const auto circle = parseBallAttribute(text);
    if (!circle) return;
    if (!std::isfinite(circle->cx) || !std::isfinite(circle->cy) ||
        !std::isfinite(circle->radius) || !(circle->radius > 0))
      std::abort();
    const auto back = parseBallAttribute(formatBallAttribute(*circle));
    if (!back || back->cx != circle->cx || back->cy != circle->cy || back->radius != circle->radius)
      std::abort();
  });
  return 0;
}
