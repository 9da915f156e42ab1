// The --input-transfer text (parseTransferSpec, probe/core/transfer.h) and the oiio:ColorSpace
// names defaultTransfer reads. Byte 0 picks which: even, the text is a transfer spec; odd, it is
// a file's colour-space attribute. An accepted analytic curve must be built (through
// OpenColorIO), increasing, 0 at code 0 and 1 at the top, and give every code back from its
// decoded value; an accepted gamma lies in the documented range.
#include <cctype>

#include "fuzz_common.h"
#include "probe/core/transfer.h"

namespace {

void checkCurve(const probe::TransferSpec& spec) {
  using probe::TransferSpec;
  if (spec.kind == TransferSpec::Kind::Response) return;  // a file: fuzz_response_csv's job
  if (spec.kind == TransferSpec::Kind::Gamma &&
      !(spec.gamma >= probe::kMinTransferGamma && spec.gamma <= probe::kMaxTransferGamma))
    std::abort();
  const probe::TransferCurve curve(spec, 255, 3);
  if (curve.decode(0, 0) != 0.0f || curve.decode(0, 255) != 1.0f) std::abort();
  for (int c = 0; c <= 255; ++c) {
    const float v = curve.decode(1, c);
    if (!std::isfinite(v) || (c > 0 && !(v > curve.decode(1, c - 1)))) std::abort();
    if (curve.encode(2, v) != c) std::abort();
  }
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace probe;
  fuzz::ByteReader in(data, size);
  const bool attribute = in.u8() & 1;
  const std::string text(in.rest());
  fuzz::expectOnlyProbeErrors("parseTransferSpec", [&] {
    if (attribute) {
      ImageHeader header;
      header.pixelType = PixelType::UInt8;
      header.attributes.set("oiio:ColorSpace", text);
      std::string reason;
      const TransferSpec spec = defaultTransfer(header, &reason);
      if (reason.empty()) std::abort();
      checkCurve(spec);
    } else {
      const TransferSpec spec = parseTransferSpec(text);
      std::string lower = text;
      for (char& ch : lower) ch = static_cast<char>(std::tolower(static_cast<unsigned char>(ch)));
      if ((spec.kind == TransferSpec::Kind::Response) !=
          (lower.size() > 4 && lower.ends_with(".csv") && lower != "srgb" &&
           !lower.starts_with("gamma:")))
        std::abort();
      checkCurve(spec);
    }
  });
  return 0;
}
