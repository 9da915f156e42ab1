// Response-curve CSV (loadResponseCsv, assemble/response.h). A loaded curve must be usable
// (2^bits finite values per channel) and come from numbers only.
#include "fuzz_common.h"
#include "probe/assemble/response.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace probe;
  const std::filesystem::path file = fuzz::writeScratch("response.csv", data, size);
  fuzz::expectOnlyProbeErrors("loadResponseCsv", [&] {
    const ResponseCurve curve = loadResponseCsv(file);
    if (curve.bits < 1 || curve.bits > 16 || curve.channels() < 1) {
      std::fprintf(stderr, "loadResponseCsv: %d bits, %d channels\n", curve.bits, curve.channels());
      std::abort();
    }
    // Accepted text is numbers only: a field with trailing garbage ("1.5junk") must be refused.
    // (strtod's own leniencies are allowed: leading white space, hex floats such as 0x1.8p3.)
    const std::string_view text(reinterpret_cast<const char*>(data), size);
    const std::size_t body = text.find('\n');
    if (body != std::string_view::npos &&
        text.find_first_not_of("0123456789+-.eE, \t\r\n\v\fxXpPabcdfABCDF", body) !=
            std::string_view::npos) {
      std::fprintf(stderr, "loadResponseCsv accepted a field that is not a number\n");
      std::abort();
    }
    for (const auto& channel : curve.logExposure) {
      if (channel.size() != static_cast<std::size_t>(curve.codes())) {
        std::fprintf(stderr, "loadResponseCsv: %zu values for %d codes\n", channel.size(),
                     curve.codes());
        std::abort();
      }
      for (double g : channel)
        if (!std::isfinite(g)) {
          std::fprintf(stderr, "loadResponseCsv: non-finite value %g\n", g);
          std::abort();
        }
    }
  });
  return 0;
}
