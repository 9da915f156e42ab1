// The usual PNGs are read through libpng itself (libprobe/src/core/png_input.h) so that a PNG
// bracket never opens the OpenImageIO module. Nothing downstream may tell the difference: every
// PNG here, shared data and files made to cover PNG's header variety, is described by both
// readers and the descriptions and pixels (as stored and as float) compared field by field; the
// files the direct reader leaves to OpenImageIO are named and checked to be left.
#include <gtest/gtest.h>
#include <zlib.h>

#include <cstdint>
#include <cstdlib>
#include <string>
#include <variant>
#include <vector>

#include "core/file_prechecks.h"
#include "core/oiio_module.h"
#include "core/png_input.h"
#include "probe/core/error.h"
#include "probe/core/image_io.h"
#include "support/paths.h"
#include "support/spec_parity.h"
#include "support/temp_dir.h"

namespace probe {
namespace {
namespace fs = std::filesystem;

std::size_t bytesOf(PixelType t) {
  return t == PixelType::UInt16 ? 2 : t == PixelType::Float ? 4 : 1;
}

// Both readers on one file: the same description, and the same pixels as stored and as float.
void expectParity(const fs::path& file) {
  SCOPED_TRACE(file.string());
  std::string error;
  std::unique_ptr<detail::oiio::Input> theirs = detail::oiio::module().open(file.string(), error);
  ASSERT_TRUE(theirs) << error;
  const detail::oiio::Spec& b = theirs->spec();
  for (const PixelType type : {b.pixelType, PixelType::Float}) {
    std::unique_ptr<detail::oiio::Input> mine = detail::openPng(file);
    ASSERT_TRUE(mine) << "read through libpng";
    const detail::oiio::Spec& a = mine->spec();
    test::expectSameSpec(a, b, "libpng");

    // Pixels in two bands (the second starting mid-image), as image_io reads them; both decode
    // the same bytes, or both fail (a truncated file). Not for hostile headers that claim more
    // than a real read's limits allow (refused before decoding there).
    if (static_cast<double>(b.width) * b.height * b.channels > 1 << 26) continue;
    const std::size_t row = static_cast<std::size_t>(b.width) * b.channels * bytesOf(type);
    std::vector<unsigned char> mineRows(row * b.height), theirRows(row * b.height);
    const int half = b.height / 2;
    const bool iRead = mine->readRows(0, half, type, mineRows.data()) &&
                       mine->readRows(half, b.height, type, mineRows.data() + row * half);
    std::unique_ptr<detail::oiio::Input> again = detail::oiio::module().open(file.string(), error);
    ASSERT_TRUE(again) << error;
    const bool theyRead = again->readRows(0, b.height, type, theirRows.data());
    ASSERT_EQ(iRead, theyRead) << "libpng: " << (iRead ? "read" : mine->error())
                               << "; OpenImageIO: " << (theyRead ? "read" : again->error());
    if (!theyRead) continue;
    std::size_t differ = 0;
    for (std::size_t i = 0; i < mineRows.size(); ++i) differ += mineRows[i] != theirRows[i];
    EXPECT_EQ(differ, 0u) << "bytes of " << mineRows.size() << " as " << pixelTypeName(type);
  }
}

// --- PNG files made byte by byte: a signature, chunks, and pixel rows of a fixed pattern.
std::string be32(std::uint32_t v) {
  return {static_cast<char>(v >> 24), static_cast<char>(v >> 16), static_cast<char>(v >> 8),
          static_cast<char>(v)};
}
std::string be16(unsigned v) { return {static_cast<char>(v >> 8), static_cast<char>(v)}; }

std::string chunk(const std::string& type, const std::string& data) {
  const std::string body = type + data;
  const auto crc = static_cast<std::uint32_t>(
      crc32(0, reinterpret_cast<const Bytef*>(body.data()), static_cast<uInt>(body.size())));
  return be32(static_cast<std::uint32_t>(data.size())) + body + be32(crc);
}

struct PngSpec {
  int width = 7, height = 5, depth = 8, colour = 2, interlace = 0;
  std::vector<std::pair<std::string, std::string>> before;  // chunks between IHDR and IDAT
  std::vector<std::pair<std::string, std::string>> after;   // between IDAT and IEND
};

std::string pngBytes(const PngSpec& s) {
  const int channels = s.colour == 0 || s.colour == 3 ? 1
                       : s.colour == 4                ? 2
                       : s.colour == 2                ? 3
                                                      : 4;
  const std::size_t rowBytes = (static_cast<std::size_t>(s.width) * channels * s.depth + 7) / 8;
  std::string raw;
  // Interlaced files get the same number of filter bytes as rows in all their passes only by
  // chance; 1 x 1 passes are not needed here: those files are only checked to be left alone.
  for (int y = 0; y < s.height; ++y) {
    raw += static_cast<char>(y % 5);  // every filter type
    for (std::size_t i = 0; i < rowBytes; ++i)
      raw += static_cast<char>((i * 37 + static_cast<std::size_t>(y) * 101 + 3) % 256);
  }
  uLongf size = compressBound(static_cast<uLong>(raw.size()));
  std::string z(size, '\0');
  compress(reinterpret_cast<Bytef*>(z.data()), &size, reinterpret_cast<const Bytef*>(raw.data()),
           static_cast<uLong>(raw.size()));
  z.resize(size);
  std::string out = "\x89PNG\r\n\x1a\n";
  out += chunk("IHDR", be32(s.width) + be32(s.height) +
                           std::string{static_cast<char>(s.depth), static_cast<char>(s.colour), 0,
                                       0, static_cast<char>(s.interlace)});
  for (const auto& [type, data] : s.before) out += chunk(type, data);
  out += chunk("IDAT", z);
  for (const auto& [type, data] : s.after) out += chunk(type, data);
  return out + chunk("IEND", "");
}

fs::path writePng(const fs::path& dir, const std::string& name, const PngSpec& s) {
  const fs::path file = dir / (name + ".png");
  test::writeBytes(file, pngBytes(s));
  return file;
}

std::string text(const std::string& key, const std::string& value) {
  return key + std::string(1, '\0') + value;
}
std::string ztext(const std::string& key, const std::string& value) {
  uLongf size = compressBound(static_cast<uLong>(value.size()));
  std::string z(size, '\0');
  compress(reinterpret_cast<Bytef*>(z.data()), &size, reinterpret_cast<const Bytef*>(value.data()),
           static_cast<uLong>(value.size()));
  z.resize(size);
  return key + std::string(2, '\0') + z;
}
std::string itext(const std::string& key, const std::string& value) {
  return key + std::string(1, '\0') + std::string(2, '\0') + "en" + std::string(1, '\0') + key +
         std::string(1, '\0') + value;
}

TEST(PngHeaderParity, EveryPngTheDirectReaderTakesInTheSharedDataAndSamples) {
  int files = 0, direct = 0;
  for (const fs::path& root : {test::sharedData(), fs::path(PROBE_SOURCE_DIR) / "samples"})
    for (const auto& entry : fs::recursive_directory_iterator(root))
      if (entry.is_regular_file() && entry.path().extension() == ".png") {
        try {
          detail::precheckImageFile(entry.path(), ReadLimits{});
        } catch (const Error&) {
          continue;
        }
        ++files;
        if (!detail::openPng(entry.path())) continue;
        expectParity(entry.path());
        ++direct;
      }
  EXPECT_GE(files, 16) << "Memorial's frames at least";
  EXPECT_GE(direct, 16) << "of " << files << " PNGs read through libpng";
}

TEST(PngHeaderParity, DepthsChannelsAndChunks) {
  test::TempDir dir;
  std::vector<fs::path> files;
  for (const int depth : {8, 16})
    for (const int colour : {0, 2, 4, 6}) {
      PngSpec s;
      s.depth = depth, s.colour = colour;
      files.push_back(
          writePng(dir.path(), "d" + std::to_string(depth) + "c" + std::to_string(colour), s));
    }
  auto with = [&](const std::string& name, std::vector<std::pair<std::string, std::string>> before,
                  int depth = 8) {
    PngSpec s;
    s.depth = depth;
    s.before = std::move(before);
    files.push_back(writePng(dir.path(), name, s));
  };
  with("time", {{"tIME", be16(2020) + std::string{1, 2, 3, 4, 5}}});
  with("gamma22", {{"gAMA", be32(45455)}});
  with("gamma18", {{"gAMA", be32(55556)}});
  with("gamma1", {{"gAMA", be32(100000)}});
  with("gamma_odd", {{"gAMA", be32(9000)}});  // 11.1: "Gamma11"
  with("gamma0", {{"gAMA", be32(0)}});        // libpng drops it: sRGB assumed
  with("srgb", {{"sRGB", std::string(1, '\0')}});
  with("srgb_gamma", {{"gAMA", be32(45455)}, {"sRGB", std::string(1, '\1')}});
  with("chrm", {{"cHRM", be32(31270) + be32(32900) + be32(64000) + be32(33000) + be32(30000) +
                             be32(60000) + be32(15000) + be32(6000)}});
  with("phys_metre", {{"pHYs", be32(2835) + be32(2835) + std::string(1, '\1')}});
  with("phys_aspect", {{"pHYs", be32(2) + be32(1) + std::string(1, '\0')}});
  with("offsets",
       {{"oFFs", be32(5) + be32(static_cast<std::uint32_t>(-7)) + std::string(1, '\0')}});
  with("offsets_um", {{"oFFs", be32(5) + be32(7) + std::string(1, '\1')}});
  with("background", {{"bKGD", be16(1) + be16(2) + be16(3)}});
  with("sbit", {{"sBIT", std::string{5, 6, 5}}});
  with("texts",
       {{"tEXt", text("Description", "a probe")},
        {"tEXt", text("Author", "me")},
        {"zTXt", ztext("Title", "zipped")},
        {"iTXt", itext("Software", "intl")},
        {"tEXt", text("Comment", "")},
        {"tEXt", text("software", "again, in another case")},
        {"tEXt", text("oiio:ColorSpace", "linear")}},
       16);
  with("unknown_chunk", {{"prVt", "private"}});
  files.push_back(writePng(dir.path(), "text_after_pixels",
                           PngSpec{7, 5, 8, 2, 0, {}, {{"tEXt", text("Late", "x")}}}));
  for (const fs::path& f : files) expectParity(f);
}

TEST(PngHeaderParity, ProbesOwnPngs) {
  test::TempDir dir;
  for (const int channels : {1, 3, 4}) {
    Image image(9, 6, channels);
    for (std::size_t i = 0; i < image.pixels.size(); ++i)
      image.pixels[i] = 0.01f * static_cast<float>(i % 100);
    WriteOptions options;
    const fs::path file = dir / ("own" + std::to_string(channels) + ".png");
    writeImage(file, image, options);
    // OpenImageIO's writer adds an eXIf chunk: those are OpenImageIO's to read.
    if (!detail::openPng(file)) continue;
    expectParity(file);
  }
}

TEST(PngHeaderParity, FilesLeftToOpenImageIO) {
  test::TempDir dir;
  auto leftAlone = [&](const std::string& name, const PngSpec& s) {
    const fs::path file = writePng(dir.path(), name, s);
    EXPECT_FALSE(detail::openPng(file)) << name << " should be OpenImageIO's to read";
    std::string error;
    EXPECT_TRUE(detail::oiio::module().open(file.string(), error)) << name << ": " << error;
  };
  std::string palette;
  for (int i = 0; i < 256; ++i) palette += std::string(3, static_cast<char>(i));
  leftAlone("palette", PngSpec{7, 5, 8, 3, 0, {{"PLTE", palette}}, {}});
  leftAlone("grey1", PngSpec{7, 5, 1, 0, 0, {}, {}});
  leftAlone("grey4", PngSpec{7, 5, 4, 0, 0, {}, {}});
  leftAlone("transparent", PngSpec{7, 5, 8, 2, 0, {{"tRNS", be16(1) + be16(2) + be16(3)}}, {}});
  leftAlone("suggested_palette", PngSpec{7, 5, 8, 2, 0, {{"PLTE", palette.substr(0, 30)}}, {}});
  leftAlone("exif",
            PngSpec{7, 5, 8, 2, 0, {{"eXIf", std::string("MM\0\x2a\0\0\0\x08\0\0", 10)}}, {}});
  leftAlone("xmp",
            PngSpec{7, 5, 8, 2, 0, {{"iTXt", itext("XML:com.adobe.xmp", "<x:xmpmeta/>")}}, {}});
  leftAlone("raw_exif",
            PngSpec{7, 5, 8, 2, 0, {{"zTXt", ztext("Raw profile type exif", "\nexif\n 0\n")}}, {}});
  // An interlaced file of one pixel: its single pass is one filter byte and one pixel.
  PngSpec interlaced{1, 1, 8, 2, 1, {}, {}};
  leftAlone("interlaced", interlaced);
  // Not PNGs at all, or cut inside the header: OpenImageIO gives the message.
  test::writeBytes(dir / "not.png", "not a png at all");
  EXPECT_FALSE(detail::openPng(dir / "not.png"));
  const std::string whole = pngBytes(PngSpec{});
  test::writeBytes(dir / "header_cut.png", whole.substr(0, 20));
  EXPECT_FALSE(detail::openPng(dir / "header_cut.png"));
}

TEST(PngHeaderParity, CutPixelDataFailsInBothReaders) {
  test::TempDir dir;
  PngSpec s;
  s.width = 300, s.height = 200;
  std::string whole = pngBytes(s);
  // Keep the header and part of IDAT (a cut file: no IEND).
  test::writeBytes(dir / "cut.png", whole.substr(0, whole.size() / 2));
  expectParity(dir / "cut.png");
  // The message image_io gives names the file and says what is wrong.
  try {
    (void)readImage(dir / "cut.png");
    ADD_FAILURE() << "a cut PNG was read";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("cut.png"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("truncated"), std::string::npos) << e.what();
  }
}

// The point of the libpng reader: reading a bracket's usual PNG (header, float pixels and codes)
// never opens the OpenImageIO module; a palette PNG does. In a fresh process each (a death test
// re-runs this program): the module stays open once any earlier test opened it.
TEST(PngHeaderParity, AUsualPngReadNeverOpensTheOpenImageIOModuleAndAPalettePngDoes) {
  GTEST_FLAG_SET(death_test_style, "threadsafe");
  const fs::path frame = test::sharedData() / "memorial/memorial0066.png";
  EXPECT_EXIT(
      {
        const ImageHeader header = readImageHeader(frame);
        const Image image = readImage(frame);
        const CodeImage codes = readCodeImage(frame);
        std::exit(header.width == 512 && image.height == 768 && codes.channels == 3 &&
                          !detail::oiio::moduleLoaded()
                      ? 0
                      : 1);
      },
      ::testing::ExitedWithCode(0), "");
  test::TempDir dir;
  std::string palette;
  for (int i = 0; i < 256; ++i) palette += std::string(3, static_cast<char>(i));
  const fs::path file =
      writePng(dir.path(), "palette", PngSpec{7, 5, 8, 3, 0, {{"PLTE", palette}}, {}});
  EXPECT_EXIT(
      {
        const Image image = readImage(file);
        std::exit(image.width == 7 && image.channels == 3 && detail::oiio::moduleLoaded() ? 0 : 1);
      },
      ::testing::ExitedWithCode(0), "");
}

}  // namespace
}  // namespace probe
