// Reads an image through the installed libprobe, writes a copy, prints its size.
#include <cstdio>

#include "probe/core/error.h"
#include "probe/core/image_io.h"
#include "probe/version.h"

int main(int argc, char** argv) {
  if (argc != 3) return 2;
  try {
    const probe::Image image = probe::readImage(argv[1]);
    probe::writeImage(argv[2], image);
    std::printf("probe %s read %d x %d\n", PROBE_VERSION_STRING, image.width, image.height);
  } catch (const probe::Error& e) {
    std::fprintf(stderr, "%s\n", e.what());
    return 1;
  }
  return 0;
}
