// KTX2 cube map reader (layout/ktx2.h): header, pixels, and the identifier check.
#include "fuzz_common.h"
#include "probe/layout/ktx2.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace probe;
  const std::filesystem::path file = fuzz::writeScratch("input.ktx2", data, size);
  (void)isKtx2File(file);
  fuzz::expectOnlyProbeErrors("readKtx2Header", [&] { (void)readKtx2Header(file, fuzz::readLimits()); });
  fuzz::expectOnlyProbeErrors("readKtx2", [&] {
    Ktx2Header header;
    const Cubemap cube = readKtx2(file, fuzz::readLimits(), &header);
    if (cube.size != header.faceSize || cube.channels != 4) {
      std::fprintf(stderr, "readKtx2: cube %d x %d, header face size %d\n", cube.size, cube.channels,
                   header.faceSize);
      std::abort();
    }
    for (const Image& face : cube.faces) {
      fuzz::checkImageShape("readKtx2", face);
      if (face.width != cube.size || face.height != cube.size) std::abort();
    }
  });
  return 0;
}
