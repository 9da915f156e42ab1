// The CLI's comma-separated number lists (apps/probe/number_list.h). Byte 0 picks the expected
// count (0: any); the rest is the text. Accepted values must be finite and the count kept.
#include "fuzz_common.h"
#include "probe/number_list.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace probe;
  fuzz::ByteReader in(data, size);
  const std::size_t count = in.u8() % 5;
  const std::string text(in.rest());
  fuzz::expectOnlyProbeErrors("parseNumberList", [&] {
    const std::vector<double> v = cli::parseNumberList("--list", text, "1,2,3", count);
    if (v.empty() || (count && v.size() != count)) std::abort();
    for (double x : v)
      if (!std::isfinite(x)) std::abort();
  });
  return 0;
}
