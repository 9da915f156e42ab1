// KTX2 readers (layout/ktx2.h): header, cube map pixels, RG tables, and the identifier check.
#include "fuzz_common.h"
#include "probe/layout/ktx2.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace probe;
  const std::filesystem::path file = fuzz::writeScratch("input.ktx2", data, size);
  (void)isKtx2File(file);
  fuzz::expectOnlyProbeErrors("readKtx2Header",
                              [&] { (void)readKtx2Header(file, fuzz::readLimits()); });
  fuzz::expectOnlyProbeErrors("readKtx2", [&] {
    Ktx2Header header;
    const Cubemap cube = readKtx2(file, fuzz::readLimits(), &header);
    if (cube.size != header.faceSize || cube.channels != 4) {
      std::fprintf(stderr, "readKtx2: cube %d x %d, header face size %d\n", cube.size,
                   cube.channels, header.faceSize);
      std::abort();
    }
    for (const Image& face : cube.faces) {
      fuzz::checkImageShape("readKtx2", face);
      if (face.width != cube.size || face.height != cube.size) std::abort();
    }
  });
  fuzz::expectOnlyProbeErrors("readKtx2Table", [&] {
    Ktx2Header header;
    const Image table = readKtx2Table(file, fuzz::readLimits(), &header);
    fuzz::checkImageShape("readKtx2Table", table);
    if (!header.table || table.width != header.faceSize || table.height != header.height ||
        table.channels != 2)
      std::abort();
  });
  return 0;
}
