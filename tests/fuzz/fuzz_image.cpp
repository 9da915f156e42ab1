// Image readers (core/image_io.h) on one file format: the input becomes a file with the
// extension PROBE_FUZZ_EXT (".exr", ".hdr", ".png", ".jpg", ".tif"), one binary per format.
#include "fuzz_common.h"
#include "probe/core/image_io.h"

#ifndef PROBE_FUZZ_EXT
#error "PROBE_FUZZ_EXT must name the file extension"
#endif

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace probe;
  const std::filesystem::path file = fuzz::writeScratch("input" PROBE_FUZZ_EXT, data, size);
  fuzz::expectOnlyProbeErrors("readImageHeader",
                              [&] { (void)readImageHeader(file, fuzz::readLimits()); });
  fuzz::expectOnlyProbeErrors("readImage", [&] {
    ImageHeader header;
    const Image image = readImage(file, header, fuzz::readLimits());
    fuzz::checkImageShape("readImage", image);
    if (image.width != header.width || image.height != header.height ||
        image.channels != header.channels) {
      std::fprintf(stderr, "readImage: image %d x %d x %d, header %d x %d x %d\n", image.width,
                   image.height, image.channels, header.width, header.height, header.channels);
      std::abort();
    }
  });
  fuzz::expectOnlyProbeErrors("readCodeImage", [&] {
    const CodeImage image = readCodeImage(file, fuzz::readLimits());
    if (image.codes.size() != image.pixelCount() * static_cast<std::size_t>(image.channels))
      std::abort();
    for (const std::uint16_t c : image.codes)
      if (c > image.maxCode()) {
        std::fprintf(stderr, "readCodeImage: code %u above %u\n", c, image.maxCode());
        std::abort();
      }
  });
  return 0;
}
