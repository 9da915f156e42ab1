// --max-memory SIZE (parseByteSize, apps/probe/read_limits_option.h). Accepted sizes are at
// least one byte and below 2^64; a plain decimal number of bytes is taken exactly as written
// (below 2^53, where doubles hold every integer).
#include "fuzz_common.h"
#include "probe/read_limits_option.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace probe;
  const std::string text(reinterpret_cast<const char*>(data), size);
  fuzz::expectOnlyProbeErrors("parseByteSize", [&] {
    const std::uint64_t bytes = cli::parseByteSize("--max-memory", text);
    if (bytes < 1) std::abort();
    if (!text.empty() && text.size() <= 15 &&
        text.find_first_not_of("0123456789") == std::string::npos) {
      std::uint64_t v = 0;
      for (char c : text) v = v * 10 + static_cast<std::uint64_t>(c - '0');
      if (v != bytes) {
        std::fprintf(stderr, "parseByteSize(\"%s\") gave %llu\n", text.c_str(),
                     static_cast<unsigned long long>(bytes));
        std::abort();
      }
    }
  });
  return 0;
}
