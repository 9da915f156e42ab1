// Exposure-list text (assemble/bracket.h): readExposureList on the input as a list file, and
// parseSeconds / parseTimes on its text. Every accepted time must be positive and finite.
#include "fuzz_common.h"
#include "probe/assemble/bracket.h"

namespace {
void checkSeconds(const char* what, double s) {
  if (!(s > 0) || !std::isfinite(s)) {
    std::fprintf(stderr, "%s accepted %g seconds\n", what, s);
    std::abort();
  }
}
}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace probe;
  const std::filesystem::path list = fuzz::writeScratch("list.txt", data, size);
  fuzz::expectOnlyProbeErrors("readExposureList", [&] {
    for (const ExposureListEntry& e : readExposureList(list))
      checkSeconds("readExposureList", e.seconds);
  });
  const std::string_view text(reinterpret_cast<const char*>(data), size);
  fuzz::expectOnlyProbeErrors("parseSeconds",
                              [&] { checkSeconds("parseSeconds", parseSeconds(text)); });
  fuzz::expectOnlyProbeErrors("parseTimes", [&] {
    for (double s : parseTimes(text)) checkSeconds("parseTimes", s);
  });
  return 0;
}
