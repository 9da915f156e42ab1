// Layout detection (layout/detect.h) on arbitrary small images.
// Input: byte 0 the width (1..64), byte 1 the shape (free height from byte 2, or one of the
// aspect ratios detection knows), byte 3 the channel count (1..4); the rest are the float
// pixel values (little-endian, cycled to fill the image; zeros when none), NaN/Inf included.
#include "fuzz_common.h"
#include "probe/layout/detect.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace probe;
  fuzz::ByteReader in(data, size);
  int w = 1 + in.u8() % 64;
  const int shape = in.u8() % 8;
  int h = 1 + in.u8() % 64;
  switch (shape) {
    case 1:
      h = std::max(1, w / 2);
      w = 2 * h;
      break;  // 2:1
    case 2:
      w = 3 * (1 + w % 16);
      h = 4 * (w / 3);
      break;  // 3:4
    case 3:
      w = 4 * (1 + w % 16);
      h = 3 * (w / 4);
      break;  // 4:3
    case 4:
      w = 1 + w % 10;
      h = 6 * w;
      break;  // 1:6
    case 5:
      h = 1 + h % 10;
      w = 6 * h;
      break;  // 6:1
    case 6:
      h = w;
      break;  // 1:1
    default:
      break;
  }
  const int channels = 1 + in.u8() % 4;
  Image image(w, h, channels);
  const std::string_view px = in.rest();
  const std::size_t floats = px.size() / 4;
  for (std::size_t i = 0; floats && i < image.pixels.size(); ++i)
    std::memcpy(&image.pixels[i], px.data() + 4 * (i % floats), 4);

  fuzz::expectOnlyProbeErrors("detectLayout", [&] {
    const LayoutGuess g = detectLayout(image);
    (void)describe(g);
    if (g.layout && (g.candidates.size() != 1 || g.candidates[0] != *g.layout)) {
      std::fprintf(stderr, "detectLayout: decided %s with %zu candidates\n", describe(g).c_str(),
                   g.candidates.size());
      std::abort();
    }
  });
  fuzz::expectOnlyProbeErrors("discEvidence", [&] { (void)discEvidence(image); });
  fuzz::expectOnlyProbeErrors("guessLayoutFromShape", [&] {
    (void)describe(guessLayoutFromShape(w, h));
    (void)describe(guessLayoutFromShape(static_cast<std::int16_t>(w * 997 + h), -h));
  });
  for (const Layout l : allLayouts()) {
    fuzz::expectOnlyProbeErrors("coverageMask", [&] {
      const std::vector<std::uint8_t> mask = coverageMask(l, w, h);
      if (mask.size() != image.pixelCount()) {
        std::fprintf(stderr, "coverageMask(%s, %d, %d): %zu bytes\n",
                     std::string(layoutName(l)).c_str(), w, h, mask.size());
        std::abort();
      }
      for (const std::uint8_t m : mask)
        if (m > 1) std::abort();
    });
  }
  return 0;
}
