// The bracket loader (assemble/bracket.h): exposure list plus image files, and EXIF times.
// Input: byte 0 picks the images' extension (.png .jpg .tif), byte 1 the image count (2..4);
// then each image as a little-endian 16-bit length and that many bytes (images past the end of
// the input repeat the last one); the rest is the exposure list, whose names are relative to
// its folder (img0.png, img1.png, ...). Lists naming a path outside the scratch folder are
// skipped (a '/' not followed by a digit: "/dev/zero" would block, "1/250" is a time).
#include <array>

#include "fuzz_common.h"
#include "probe/assemble/bracket.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace probe;
  static const std::array<const char*, 3> kExt = {".png", ".jpg", ".tif"};
  fuzz::ByteReader in(data, size);
  const std::string ext = kExt[in.u8() % kExt.size()];
  const int count = 2 + in.u8() % 3;
  std::vector<std::filesystem::path> files;
  std::string_view last;
  for (int i = 0; i < count; ++i) {
    if (in.remaining() >= 2) {
      const std::size_t n = in.u16();
      last = in.bytes(n);
    }
    files.push_back(fuzz::writeScratch("img" + std::to_string(i) + ext,
                                       reinterpret_cast<const std::uint8_t*>(last.data()), last.size()));
  }
  const std::string_view list = in.rest();
  for (std::size_t i = 0; i < list.size(); ++i)
    if (list[i] == '/' && (i + 1 == list.size() || list[i + 1] < '0' || list[i + 1] > '9')) return 0;
  if (list.find("..") != std::string_view::npos) return 0;
  const std::filesystem::path listFile =
      fuzz::writeScratch("list.txt", reinterpret_cast<const std::uint8_t*>(list.data()), list.size());
  fuzz::expectOnlyProbeErrors("loadBracketFromList", [&] {
    const Bracket b = loadBracketFromList(listFile, fuzz::readLimits());
    if (b.images.size() < 2 || b.exposures.size() != b.images.size()) std::abort();
    for (double e : b.exposures)
      if (!(e > 0) || !std::isfinite(e)) {
        std::fprintf(stderr, "loadBracketFromList: exposure %g\n", e);
        std::abort();
      }
  });
  fuzz::expectOnlyProbeErrors("loadBracket(EXIF)", [&] { (void)loadBracket(files, {}, fuzz::readLimits()); });
  return 0;
}
