// Every kind of bad input file gives one probe::Error that names the file and the problem in
// one line, without crashing, hanging or allocating what a hostile header claims.
#include <gtest/gtest.h>
#include <sys/resource.h>
#include <zlib.h>

#include <cstring>

#include "probe/core/error.h"
#include "probe/core/image_io.h"
#include "support/synthetic.h"
#include "support/temp_dir.h"

namespace probe {
namespace {

using test::TempDir;

// Runs a read and checks the Error it must throw: one line, starting with the path, naming
// the problem with `expected` somewhere in it (case-sensitive).
template <typename Read>
void expectReadError(const std::filesystem::path& path, const std::string& expected, Read&& read) {
  try {
    read(path);
    FAIL() << path << ": no error";
  } catch (const Error& e) {
    const std::string message = e.what();
    std::printf("  %s\n", message.c_str());
    EXPECT_EQ(message.find('\n'), std::string::npos) << message;
    EXPECT_EQ(message.rfind(path.string() + ": ", 0), 0u) << "names the file first: " << message;
    EXPECT_NE(message.find(expected), std::string::npos)
        << "expected '" << expected << "' in: " << message;
  }
}

void expectAllReadersFail(const std::filesystem::path& path, const std::string& expected) {
  expectReadError(path, expected, [](const auto& p) { readImageHeader(p); });
  expectReadError(path, expected, [](const auto& p) { readImage(p); });
  expectReadError(path, expected, [](const auto& p) { readCodeImage(p); });
}

void truncateToHalf(const std::filesystem::path& path) {
  const std::string bytes = test::readBytes(path);
  test::writeBytes(path, bytes.substr(0, bytes.size() / 2));
}

// A noisy image, so compressed files stay large and truncation cuts into pixel data.
Image noisy() { return test::randomImage(256, 128, 3, 3, 0.0f, 4.0f); }

std::string bigEndian32(std::uint32_t v) {
  return {static_cast<char>(v >> 24), static_cast<char>(v >> 16), static_cast<char>(v >> 8),
          static_cast<char>(v)};
}

std::string pngChunk(const std::string& type, const std::string& data) {
  std::string typed = type + data;
  const auto crc = static_cast<std::uint32_t>(
      crc32(0, reinterpret_cast<const Bytef*>(typed.data()), static_cast<uInt>(typed.size())));
  return bigEndian32(static_cast<std::uint32_t>(data.size())) + typed + bigEndian32(crc);
}

TEST(BadInput, MissingFile) {
  TempDir dir;
  expectAllReadersFail(dir / "nothing.exr", "no such file");
}

TEST(BadInput, Directory) {
  TempDir dir;
  std::filesystem::create_directory(dir / "folder.exr");
  expectAllReadersFail(dir / "folder.exr", "is a directory");
}

TEST(BadInput, EmptyFile) {
  TempDir dir;
  test::writeBytes(dir / "empty.png", "");
  expectAllReadersFail(dir / "empty.png", "empty file");
}

TEST(BadInput, TextFileNamedExr) {
  TempDir dir;
  std::string text;
  for (int i = 0; i < 50; ++i) text += "this is a text file, not an OpenEXR image\n";
  test::writeBytes(dir / "notes.exr", text);
  expectAllReadersFail(dir / "notes.exr", "cannot read image");
}

TEST(BadInput, TruncatedHdr) {
  TempDir dir;
  writeImage(dir / "cut.hdr", noisy());
  truncateToHalf(dir / "cut.hdr");
  expectReadError(dir / "cut.hdr", "truncated", [](const auto& p) { readImage(p); });
}

TEST(BadInput, TruncatedExr) {
  TempDir dir;
  writeImage(dir / "cut.exr", noisy());
  truncateToHalf(dir / "cut.exr");
  expectReadError(dir / "cut.exr", "truncated", [](const auto& p) { readImage(p); });
}

TEST(BadInput, TruncatedPng) {
  TempDir dir;
  writeImage(dir / "cut.png", test::randomImage(256, 128, 3, 4));
  truncateToHalf(dir / "cut.png");
  expectReadError(dir / "cut.png", "truncated", [](const auto& p) { readImage(p); });
  expectReadError(dir / "cut.png", "truncated", [](const auto& p) { readCodeImage(p); });
}

// Headers claiming 10^6 x 10^6 pixels (4 TB as float RGB) are refused before any allocation.
class HugeHeader : public ::testing::Test {
 protected:
  void TearDown() override {
    rusage usage{};
    getrusage(RUSAGE_SELF, &usage);
    const double peakMiB = usage.ru_maxrss / 1024.0;
    EXPECT_LT(peakMiB, 2048.0) << "peak resident memory " << peakMiB << " MiB";
  }
};

TEST_F(HugeHeader, RadianceHdr) {
  TempDir dir;
  test::writeBytes(
      dir / "huge.hdr",
      "#?RADIANCE\nFORMAT=32-bit_rle_rgbe\n\n-Y 1000000 +X 1000000\n" + std::string(256, '\x80'));
  expectAllReadersFail(dir / "huge.hdr", "more than the limit");
}

TEST_F(HugeHeader, Png) {
  TempDir dir;
  std::string ihdr = bigEndian32(1000000) + bigEndian32(1000000);
  ihdr += std::string("\x08\x02\x00\x00\x00", 5);  // 8-bit RGB, deflate, no filter, no interlace
  const std::string png = std::string("\x89PNG\r\n\x1a\n", 8) + pngChunk("IHDR", ihdr) +
                          pngChunk("IDAT", std::string("\x78\x9c\x03\x00\x00\x00\x00\x01", 8)) +
                          pngChunk("IEND", "");
  test::writeBytes(dir / "huge.png", png);
  expectAllReadersFail(dir / "huge.png", "more than the limit");
}

TEST_F(HugeHeader, OpenExrDataWindow) {
  TempDir dir;
  WriteOptions options;
  options.exrCompression = "none";
  writeImage(dir / "small.exr", test::randomImage(8, 8, 3, 5), options);
  std::string bytes = test::readBytes(dir / "small.exr");
  // Patch the dataWindow attribute (box2i: xMin, yMin, xMax, yMax, little-endian int32).
  const std::string key("dataWindow\0box2i\0", 17);
  const auto at = bytes.find(key);
  ASSERT_NE(at, std::string::npos);
  const std::size_t box = at + key.size() + 4;  // skip the attribute's size field
  const std::int32_t huge = 999999;
  std::memcpy(&bytes[box + 8], &huge, 4);
  std::memcpy(&bytes[box + 12], &huge, 4);
  test::writeBytes(dir / "huge.exr", bytes);
  expectAllReadersFail(dir / "huge.exr", "huge.exr");
}

// Claims that Debian 12's libraries would allocate or read unchecked (OpenEXR 3.1.5's header
// attributes, libpng 1.6.39's text chunks, OpenImageIO 2.4.7's IPTC decoder) are refused by
// probe's bounds checks on the container before the library opens the file
// (libprobe/src/core/file_prechecks.h); the inputs fuzzing found are in hostile_files_test.

std::string littleEndian32(std::uint32_t v) {
  return {static_cast<char>(v), static_cast<char>(v >> 8), static_cast<char>(v >> 16),
          static_cast<char>(v >> 24)};
}

// A valid uncompressed 8 x 8 OpenEXR file's bytes (written to dir/small.exr).
std::string smallExr(const std::filesystem::path& dir) {
  WriteOptions options;
  options.exrCompression = "none";
  writeImage(dir / "small.exr", test::randomImage(8, 8, 3, 5), options);
  return test::readBytes(dir / "small.exr");
}

// The same with `attribute` (name\0 type\0 size value) put first in its header.
std::string exrWithAttribute(const std::filesystem::path& dir, const std::string& attribute) {
  const std::string bytes = smallExr(dir);
  return bytes.substr(0, 8) + attribute + bytes.substr(8);
}

TEST(UpstreamLimits, OpenExrAttributesLargerThanTheFileAreRefused) {
  TempDir dir;
  // A string (OpenEXR allocates and zero-fills it at its size) and an opaque type.
  test::writeBytes(dir / "string.exr",
                   exrWithAttribute(dir.path(), std::string("comments\0string\0", 16) +
                                                    littleEndian32(0x70000000) + "hi"));
  expectAllReadersFail(
      dir / "string.exr",
      "OpenEXR header attribute 'comments' (string) claims 1879048192 bytes, but only");
  test::writeBytes(dir / "opaque.exr",
                   exrWithAttribute(dir.path(), std::string("blob\0myType\0", 12) +
                                                    littleEndian32(1u << 30) + "xyz"));
  expectAllReadersFail(dir / "opaque.exr", "attribute 'blob' (myType) claims 1073741824 bytes");
  test::writeBytes(dir / "negative.exr",
                   exrWithAttribute(dir.path(), std::string("blob\0myType\0", 12) +
                                                    littleEndian32(0xFFFFFFF0u)));
  expectAllReadersFail(dir / "negative.exr", "claims -16 bytes");
  // A header cut short is refused by the walk too; one that fits still reads.
  const std::string fits = exrWithAttribute(
      dir.path(), std::string("probeNote\0string\0", 17) + littleEndian32(5) + "hello");
  test::writeBytes(dir / "cut.exr", fits.substr(0, 21));
  expectAllReadersFail(dir / "cut.exr", "OpenEXR header is cut short");
  test::writeBytes(dir / "fits.exr", fits);
  const ImageHeader header = readImageHeader(dir / "fits.exr");
  EXPECT_EQ(header.width, 8);
  EXPECT_EQ(header.attributes.string("probeNote").value_or(""), "hello");
}

// The chunk offset table OpenEXR sizes from the data window (and zero-fills) must fit in the
// file; so must the line buffer it sets up from the window's width fit in the memory budget.
TEST(UpstreamLimits, OpenExrWindowsTheFileOrBudgetCannotHoldAreRefused) {
  TempDir dir;
  const std::string bytes = smallExr(dir.path());
  const std::string key("dataWindow\0box2i\0", 17);
  const auto at = bytes.find(key);
  ASSERT_NE(at, std::string::npos);
  const std::size_t box = at + key.size() + 4;
  auto window = [&](std::int32_t xMax, std::int32_t yMax) {
    std::string b = bytes;
    std::memcpy(&b[box + 8], &xMax, 4);
    std::memcpy(&b[box + 12], &yMax, 4);
    return b;
  };
  test::writeBytes(dir / "tall.exr", window(7, 1 << 28));
  expectAllReadersFail(dir / "tall.exr",
                       "needs a table of 268435457 chunk offsets (8 bytes each), but only");
  test::writeBytes(dir / "wide.exr", window(0x7FFFFFF0, 0));
  ReadLimits limits;
  limits.maxBytes = std::uint64_t{1} << 30;
  expectReadError(dir / "wide.exr",
                  "OpenEXR's decoding buffer for a 2147483633-pixel-wide band of scan "
                  "lines would take 12.00 GiB, more than the memory budget of 1.00 GiB",
                  [&](const auto& p) { readImageHeader(p, limits); });
}

// OpenEXR reads a channel list up to its empty name and fixed-size types by their size, whatever
// the header declares: a declared size that differs would make the walk and OpenEXR part ways
// (fuzz_image_exr: a chlist declared one byte short hid the data window from the walk, and
// OpenEXR set up a 2 GB line buffer for a 16630272-pixel-wide window).
TEST(UpstreamLimits, OpenExrAttributeSizesMustMatchTheirValues) {
  TempDir dir;
  const std::string bytes = smallExr(dir.path());
  auto declared = [&](const std::string& key, int delta) {
    std::string b = bytes;
    const auto at = b.find(key);
    EXPECT_NE(at, std::string::npos) << key;
    std::uint32_t size;
    std::memcpy(&size, &b[at + key.size()], 4);
    size += static_cast<std::uint32_t>(delta);
    std::memcpy(&b[at + key.size()], &size, 4);
    return b;
  };
  test::writeBytes(dir / "chlist.exr", declared(std::string("channels\0chlist\0", 16), -1));
  expectAllReadersFail(dir / "chlist.exr",
                       "OpenEXR header attribute 'channels' (chlist) declares 54 bytes, but its "
                       "value takes 55");
  test::writeBytes(dir / "box.exr", declared(std::string("dataWindow\0box2i\0", 17), 4));
  expectAllReadersFail(dir / "box.exr",
                       "attribute 'dataWindow' (box2i) declares 20 bytes, but its value takes 16");
}

TEST(UpstreamLimits, PngChunksLargerThanTheFileAreRefused) {
  TempDir dir;
  const std::string signature("\x89PNG\r\n\x1a\n", 8);
  const std::string ihdr =
      pngChunk("IHDR", bigEndian32(1) + bigEndian32(1) + std::string("\x08\x00\x00\x00\x00", 5));
  const std::string idat =
      pngChunk("IDAT", std::string("\x78\x9c\x63\x60\x00\x00\x00\x02\x00\x01", 10));
  const std::string iend = pngChunk("IEND", "");
  test::writeBytes(dir / "ok.png", signature + ihdr + idat + iend);
  EXPECT_EQ(readImage(dir / "ok.png").width, 1);
  // libpng allocates a text chunk at its claimed length before reading it.
  const std::string text = bigEndian32(1600000000) + "tEXtComment" + std::string(1, '\0') + "x";
  test::writeBytes(dir / "text.png", signature + ihdr + text + idat + iend);
  expectAllReadersFail(dir / "text.png",
                       "PNG chunk 'tEXt' claims 1600000000 bytes, but only 43 remain in the file");
  test::writeBytes(dir / "after.png", signature + ihdr + idat + text + iend);
  expectAllReadersFail(dir / "after.png", "PNG chunk 'tEXt' claims 1600000000 bytes");
  test::writeBytes(dir / "limit.png",
                   signature + ihdr + bigEndian32(0x80000000u) + "zTXt" + idat + iend);
  expectAllReadersFail(
      dir / "limit.png",
      "PNG chunk 'zTXt' claims 2147483648 bytes, more than PNG's limit of 2^31 - 1");
}

// A JPEG with an IPTC caption as OpenImageIO writes it: APP13 "Photoshop 3.0\0", "8BIM", type
// 1028, 4 bytes, a 16-bit block size, then records (0x1C 0x02, tag, 16-bit size, data).
TEST(UpstreamLimits, JpegIptcBlocksLongerThanTheirSegmentAreRefused) {
  TempDir dir;
  CodeImage image;
  image.width = image.height = 8;
  image.channels = 3;
  image.bitsPerSample = 8;
  image.codes.assign(8 * 8 * 3, 100);
  image.attributes.set("IPTC:Caption", std::string("a caption"));
  writeCodeImage(dir / "iptc.jpg", image);
  EXPECT_EQ(readImageHeader(dir / "iptc.jpg").attributes.string("IPTC:Caption").value_or(""),
            "a caption");

  const std::string bytes = test::readBytes(dir / "iptc.jpg");
  const std::size_t app13 = bytes.find("\xFF\xED");
  ASSERT_NE(app13, std::string::npos);
  const std::size_t payload = app13 + 4,
                    segment = (static_cast<std::uint8_t>(bytes[app13 + 2]) << 8 |
                               static_cast<std::uint8_t>(bytes[app13 + 3])) -
                              2;
  ASSERT_EQ(bytes.compare(payload, 18,
                          std::string("Photoshop 3.0\0"
                                      "8BIM",
                                      18)),
            0);
  auto patched = [&](std::size_t at, unsigned value) {
    std::string b = bytes;
    b[at] = static_cast<char>(value >> 8);
    b[at + 1] = static_cast<char>(value);
    return b;
  };
  // The block's size past its segment (the fuzzer's input: OpenImageIO 2.4.7 reads past it).
  test::writeBytes(dir / "block.jpg",
                   patched(payload + 24, static_cast<unsigned>(segment - 26 + 80)));
  expectAllReadersFail(dir / "block.jpg",
                       "JPEG APP13 IPTC block claims " + std::to_string(segment - 26 + 80) +
                           " bytes, but its segment holds only " + std::to_string(segment - 26));
  // A record's size past its block.
  const std::size_t record = bytes.find("\x1c\x02", payload + 26);
  ASSERT_LT(record, payload + segment);
  test::writeBytes(dir / "record.jpg", patched(record + 3, 0xFFFF));
  expectAllReadersFail(dir / "record.jpg", "JPEG APP13 IPTC record");
  // A Photoshop segment shorter than the header OpenImageIO reads.
  std::string shortSegment = bytes.substr(0, app13) +
                             std::string(
                                 "\xFF\xED\x00\x12Photoshop 3.0\0"
                                 "8B",
                                 20) +
                             bytes.substr(app13);
  test::writeBytes(dir / "short.jpg", shortSegment);
  expectAllReadersFail(dir / "short.jpg", "JPEG APP13 Photoshop segment of 16 bytes is shorter");
  // An Exif segment shorter than its own header (OpenImageIO reads it at length - 6).
  test::writeBytes(dir / "exif.jpg", bytes.substr(0, app13) +
                                         std::string("\xFF\xE1\x00\x07"
                                                     "Exif\0",
                                                     9) +
                                         bytes.substr(app13));
  expectAllReadersFail(dir / "exif.jpg", "JPEG APP1 Exif segment of 5 bytes");
  // APP1 and APP13 segments with no NUL at all: OpenImageIO 2.4.7 tells them apart with strcmp,
  // reading past the segment (found by fuzz_image_jpg under ASan's strict string checks).
  test::writeBytes(
      dir / "app13.jpg",
      bytes.substr(0, app13) + std::string("\xFF\xED\x00\x0APhotoshop", 13) + bytes.substr(app13));
  expectAllReadersFail(dir / "app13.jpg",
                       "JPEG APP13 segment of 8 bytes has no NUL-terminated identifier");
  test::writeBytes(
      dir / "app1.jpg",
      bytes.substr(0, app13) + std::string("\xFF\xE1\x00\x0Ahttp://n", 13) + bytes.substr(app13));
  expectAllReadersFail(dir / "app1.jpg",
                       "JPEG APP1 segment of 8 bytes has no NUL-terminated identifier");
}

TEST(BadInput, LimitIsConfigurable) {
  TempDir dir;
  writeImage(dir / "ok.exr", test::randomImage(64, 32, 3, 6));
  ReadLimits tight;
  tight.maxPixels = 64 * 32 - 1;
  expectReadError(dir / "ok.exr", "more than the limit of 2047",
                  [&](const auto& p) { readImage(p, tight); });
  tight.maxPixels = 64 * 32;
  EXPECT_EQ(readImage(dir / "ok.exr", tight).width, 64);
}

}  // namespace
}  // namespace probe
