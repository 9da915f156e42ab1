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
  test::writeBytes(dir / "huge.hdr",
                   "#?RADIANCE\nFORMAT=32-bit_rle_rgbe\n\n-Y 1000000 +X 1000000\n" +
                       std::string(256, '\x80'));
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
