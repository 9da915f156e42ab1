// The resampler (layout/convert.h: convertLayout, convertToCubemap) on arbitrary small sources.
// Input bytes, in order:
//   0  source: 0..6 an image in that Layout (latlong angular mirrorball vcross hcross cube
//      hstrip), 7 six faces (a Cubemap, as KTX2 and face files give)
//   1  size (the layout's face size, or the width: every image at most 64 x 64)
//   2  second dimension (mirror ball height)
//   3  channels 1..4
//   4  target layout (0..6)
//   5  target face size 1..32 (the target image is layoutSizeForFace of it)
//   6  flags: 1 cube map output instead of an image, 2 no filtering, 4 OpenEXR lat-long source,
//      8 a rotation (bytes 7..9: yaw, pitch, roll, 3 degrees a step), 16 an explicit disc
//      (then three little-endian doubles cx, cy, radius, skipped unless finite: the CLI
//      accepts only finite numbers), 32 supersample wherever the target is coarser
//   then float pixel values (little-endian, cycled to fill the source; zeros when none).
// The output must be finite and non-negative everywhere (InvalidPixels::Clamp) and sized as asked.
#include <optional>

#include "fuzz_common.h"
#include "probe/layout/convert.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace probe;
  fuzz::ByteReader in(data, size);
  const int sourceKind = in.u8() % 8;
  const int a = in.u8();
  const int b = in.u8();
  const int channels = 1 + in.u8() % 4;
  const Layout targetLayout = allLayouts()[in.u8() % allLayouts().size()];
  const int targetFace = 1 + in.u8() % 32;
  const int flags = in.u8();
  ConvertOptions options;
  options.filter = !(flags & 2);
  if (flags & 32) options.supersampleAbove = 1.0;
  if (flags & 8) {
    const double yaw = 3.0 * static_cast<std::int8_t>(in.u8());
    const double pitch = 3.0 * static_cast<std::int8_t>(in.u8());
    const double roll = 3.0 * static_cast<std::int8_t>(in.u8());
    options.rotation = Rotation::fromYawPitchRoll(yaw, pitch, roll);
  }
  Circle disc;
  bool explicitDisc = false;
  if (flags & 16) {
    disc.cx = in.f64();
    disc.cy = in.f64();
    disc.radius = in.f64();
    if (!std::isfinite(disc.cx) || !std::isfinite(disc.cy) || !std::isfinite(disc.radius)) return 0;
    explicitDisc = true;
  }
  const std::string_view px = in.rest();
  const std::size_t floats = px.size() / 4;
  auto fill = [&](Image& img, std::size_t& k) {
    for (std::size_t i = 0; floats && i < img.pixels.size(); ++i, ++k)
      std::memcpy(&img.pixels[i], px.data() + 4 * (k % floats), 4);
  };

  Image image;
  Cubemap cube;
  std::optional<Environment> env;
  std::size_t k = 0;
  if (sourceKind == 7) {
    cube = Cubemap(1 + a % 16, channels);
    for (Image& f : cube.faces) fill(f, k);
    env.emplace(cube);
  } else {
    const Layout l = allLayouts()[static_cast<std::size_t>(sourceKind)];
    int w = 1, h = 1;
    switch (l) {
      case Layout::LatLong:
        h = 1 + a % 32;
        w = 2 * h;
        break;
      case Layout::Angular:
        w = h = 1 + a % 64;
        break;
      case Layout::MirrorBall:
        w = 1 + a % 64;
        h = 1 + b % 64;
        break;
      case Layout::VCross:
        w = 3 * (1 + a % 16);
        h = 4 * (w / 3);
        break;
      case Layout::HCross:
        w = 4 * (1 + a % 16);
        h = 3 * (w / 4);
        break;
      case Layout::Cube:
        w = 2 + a % 9;
        h = 6 * w;
        break;
      case Layout::HStrip:
        h = 1 + a % 10;
        w = 6 * h;
        break;
    }
    image = Image(w, h, channels);
    fill(image, k);
    LayoutGeometry geometry;
    try {
      geometry = LayoutGeometry::of(l, w, h);
    } catch (const Error&) {
      return 0;  // (any other exception escapes: libFuzzer reports it)
    }
    if (l == Layout::LatLong && (flags & 4)) geometry.openexrLatLong = true;
    if (explicitDisc && (l == Layout::Angular || l == Layout::MirrorBall)) geometry.disc = disc;
    env.emplace(image, geometry);
  }

  fuzz::expectOnlyProbeErrors("convert", [&] {
    if (flags & 1) {
      ConvertReport report;
      const Cubemap out = convertToCubemap(*env, targetFace, options, &report, 1);
      if (out.size != targetFace) std::abort();
      for (const Image& f : out.faces) {
        if (f.width != targetFace || f.height != targetFace) std::abort();
        fuzz::checkValidPixels("convertToCubemap", f);
      }
    } else {
      const auto [tw, th] = layoutSizeForFace(targetLayout, targetFace);
      const LayoutGeometry target = LayoutGeometry::of(targetLayout, tw, th);
      ConvertReport report;
      const Image out = convertLayout(*env, target, options, &report, 1);
      if (out.width != tw || out.height != th || out.channels != 4) {
        std::fprintf(stderr, "convertLayout: %d x %d x %d for a %d x %d target\n", out.width,
                     out.height, out.channels, tw, th);
        std::abort();
      }
      fuzz::checkValidPixels("convertLayout", out);
    }
  });
  return 0;
}
