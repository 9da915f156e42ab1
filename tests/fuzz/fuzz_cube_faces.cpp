// Six face files from a pattern (readCubeFaces, layout/cube_faces.h).
// Input: one byte picks the faces' extension (.exr .hdr .png .tif), then each face as a
// little-endian 16-bit length and that many bytes; faces past the end of the input repeat the
// last one read (so one small image makes a valid cube).
#include <array>

#include "fuzz_common.h"
#include "probe/layout/cube_faces.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace probe;
  static const std::array<const char*, 4> kExt = {".exr", ".hdr", ".png", ".tif"};
  fuzz::ByteReader in(data, size);
  const std::string ext = kExt[in.u8() % kExt.size()];
  std::string_view last;
  for (const CubeFace face : kCubeFaces) {
    if (in.remaining() >= 2) {
      const std::size_t n = in.u16();
      last = in.bytes(n);
    }
    const std::string name = "sky_" + std::string(cubeFaceName(face)) + ext;
    fuzz::writeScratch(name, reinterpret_cast<const std::uint8_t*>(last.data()), last.size());
  }
  const std::string pattern = (fuzz::scratchDir() / ("sky_{face}" + ext)).string();
  fuzz::expectOnlyProbeErrors("readCubeFaces", [&] {
    const Cubemap cube = readCubeFaces(pattern, fuzz::readLimits());
    for (const Image& f : cube.faces) {
      fuzz::checkImageShape("readCubeFaces", f);
      if (f.width != cube.size || f.height != cube.size || f.channels != cube.channels)
        std::abort();
    }
  });
  return 0;
}
