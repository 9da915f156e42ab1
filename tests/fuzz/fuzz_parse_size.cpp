// --size WIDTHxHEIGHT (parseSize, apps/probe/view_options.h). Accepted sizes must be 1..16384
// each and say exactly what the text says: re-printing them gives the text back when the text
// is plain decimal digits.
#include "fuzz_common.h"
#include "probe/view_options.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace probe;
  const std::string text(reinterpret_cast<const char*>(data), size);
  fuzz::expectOnlyProbeErrors("parseSize", [&] {
    const auto [w, h] = cli::parseSize(text);
    if (w < 1 || h < 1 || w > 16384 || h > 16384) std::abort();
    if (text.find_first_not_of("0123456789x") == std::string::npos &&
        text.find('x') == text.rfind('x')) {
      // Plain digits: the numbers must be the ones written (no wrap-around, no truncation).
      const std::size_t x = text.find('x');
      const std::string ws = text.substr(0, x), hs = text.substr(x + 1);
      auto value = [](const std::string& s) {
        unsigned long long v = 0;
        for (char c : s) {
          v = v * 10 + static_cast<unsigned>(c - '0');
          if (v > 1000000) return v;
        }
        return v;
      };
      if (value(ws) != static_cast<unsigned long long>(w) ||
          value(hs) != static_cast<unsigned long long>(h)) {
        std::fprintf(stderr, "parseSize(\"%s\") gave %d x %d\n", text.c_str(), w, h);
        std::abort();
      }
    }
  });
  return 0;
}
