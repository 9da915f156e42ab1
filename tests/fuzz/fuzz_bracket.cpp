// The bracket loader (assemble/bracket.h): exposure list plus image files, and EXIF times.
//
// The frames are valid images this harness writes itself from the input (sizes, bit depths,
// channel counts and EXIF fields that may disagree between frames; codes from the input): the
// decoders have targets of their own (fuzz_image_*), and hostile file bytes here would only
// find again the known blow-ups inside libpng and OpenImageIO (upstream/README.md) instead of
// exercising the loader's own checks.
//
// Input: byte 0 the frame count (2..4), byte 1 the container (even: .png, odd: .tif); then per
// frame 4 bytes (width 1..16, height 1..16, channels 1..4, flags: bit 0 16-bit, bit 1 no
// ExposureTime, bit 2 an FNumber, bit 3 an ISO) and three little-endian floats (exposure time,
// f-number, ISO); then 2 bytes giving the length of the codes that fill every frame (repeated),
// the codes, and the rest is the exposure list (names img0.png, img1.png, ...). Lists naming a
// path outside the scratch folder are skipped (a '/' not followed by a digit: "/dev/zero" would
// block, "1/250" is a time).
#include <array>

#include "fuzz_common.h"
#include "probe/assemble/bracket.h"

namespace {

struct Frame {
  int width, height, channels, bits;
  bool time, fNumber, iso;
  float seconds, n, isoValue;
};

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace probe;
  fuzz::ByteReader in(data, size);
  const int count = 2 + in.u8() % 3;
  const std::string ext = in.u8() % 2 ? ".tif" : ".png";
  std::vector<Frame> frames;
  for (int i = 0; i < count; ++i) {
    Frame f{};
    f.width = 1 + in.u8() % 16;
    f.height = 1 + in.u8() % 16;
    f.channels = 1 + in.u8() % 4;
    const std::uint8_t flags = in.u8();
    f.bits = flags & 1 ? 16 : 8;
    f.time = !(flags & 2);
    f.fNumber = flags & 4;
    f.iso = flags & 8;
    f.seconds = in.f32();
    f.n = in.f32();
    f.isoValue = in.f32();
    frames.push_back(f);
  }
  const std::string_view codes = in.bytes(in.u16());
  std::vector<std::filesystem::path> files;
  for (int i = 0; i < count; ++i) {
    const Frame& f = frames[static_cast<std::size_t>(i)];
    CodeImage image(f.width, f.height, f.channels, f.bits);
    const int top = f.bits == 8 ? 255 : 65535;
    for (std::size_t k = 0; k < image.codes.size(); ++k)
      image.codes[k] =
          codes.empty()
              ? 0
              : static_cast<std::uint16_t>(
                    (static_cast<std::uint8_t>(codes[k % codes.size()]) * 257) % (top + 1));
    if (f.time) image.attributes.set("ExposureTime", f.seconds);
    if (f.fNumber) image.attributes.set("FNumber", f.n);
    if (f.iso) image.attributes.set("Exif:PhotographicSensitivity", f.isoValue);
    const std::filesystem::path path = fuzz::scratchDir() / ("img" + std::to_string(i) + ext);
    try {
      writeCodeImage(path, image);
    } catch (const Error& e) {
      std::fprintf(stderr, "cannot write a valid frame %s: %s\n", path.c_str(), e.what());
      std::abort();
    }
    files.push_back(path);
  }
  const std::string_view list = in.rest();
  for (std::size_t i = 0; i < list.size(); ++i)
    if (list[i] == '/' && (i + 1 == list.size() || list[i + 1] < '0' || list[i + 1] > '9'))
      return 0;
  if (list.find("..") != std::string_view::npos) return 0;
  const std::filesystem::path listFile = fuzz::writeScratch(
      "list.txt", reinterpret_cast<const std::uint8_t*>(list.data()), list.size());
  auto checkBracket = [](const char* what, const Bracket& b) {
    if (b.images.size() < 2 || b.exposures.size() != b.images.size()) std::abort();
    for (double e : b.exposures)
      if (!(e > 0) || !std::isfinite(e)) {
        std::fprintf(stderr, "%s: exposure %g\n", what, e);
        std::abort();
      }
  };
  fuzz::expectOnlyProbeErrors("loadBracketFromList", [&] {
    checkBracket("loadBracketFromList", loadBracketFromList(listFile, fuzz::readLimits()));
  });
  fuzz::expectOnlyProbeErrors("loadBracket(EXIF)", [&] {
    checkBracket("loadBracket(EXIF)", loadBracket(files, {}, fuzz::readLimits()));
  });
  return 0;
}
