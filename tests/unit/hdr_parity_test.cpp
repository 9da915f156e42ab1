// The usual Radiance .hdr files are decoded by stb_image (libprobe/src/core/hdr_input.h) so that
// reading a lat-long .hdr never opens the OpenImageIO module. Nothing downstream may tell the
// difference: every .hdr here, shared data and files made to cover the header's variety and both
// pixel encodings (run-length and flat), is described by both readers and the descriptions and
// float pixels compared bit for bit; the files the direct reader leaves to OpenImageIO are named
// and checked to be left; data cut short fails in both.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <cstring>
#include <string>
#include <vector>

#include "core/hdr_input.h"
#include "core/oiio_module.h"
#include "probe/core/error.h"
#include "probe/core/image_io.h"
#include "support/paths.h"
#include "support/spec_parity.h"
#include "support/temp_dir.h"

namespace probe {
namespace {
namespace fs = std::filesystem;

// Both readers on one file: the same description and the same float pixels, read in two bands
// (the second starting mid-image) as image_io reads them; or both fail.
void expectParity(const fs::path& file) {
  SCOPED_TRACE(file.string());
  std::string error;
  std::unique_ptr<detail::oiio::Input> theirs = detail::oiio::module().open(file.string(), error);
  ASSERT_TRUE(theirs) << error;
  const detail::oiio::Spec& b = theirs->spec();
  std::unique_ptr<detail::oiio::Input> mine = detail::openHdr(file);
  ASSERT_TRUE(mine) << "read through stb_image";
  test::expectSameSpec(mine->spec(), b, "stb_image");
  const std::size_t row = static_cast<std::size_t>(b.width) * 3;
  std::vector<float> mineRows(row * b.height), theirRows(row * b.height);
  const int half = b.height / 2;
  const bool iRead = mine->readRows(0, half, PixelType::Float, mineRows.data()) &&
                     mine->readRows(half, b.height, PixelType::Float, mineRows.data() + row * half);
  const bool theyRead = theirs->readRows(0, b.height, PixelType::Float, theirRows.data());
  ASSERT_EQ(iRead, theyRead) << "stb_image: " << (iRead ? "read" : mine->error())
                             << "; OpenImageIO: " << (theyRead ? "read" : theirs->error());
  if (!theyRead) return;
  std::size_t differ = 0;
  for (std::size_t i = 0; i < mineRows.size(); ++i)
    differ += std::memcmp(&mineRows[i], &theirRows[i], sizeof(float)) != 0;
  EXPECT_EQ(differ, 0u) << "floats of " << mineRows.size();
}

// RGBE pixels of a fixed pattern: mantissas and exponents over their range, zero exponents
// (black) included.
std::vector<std::uint8_t> pattern(int width, int height) {
  std::vector<std::uint8_t> p(static_cast<std::size_t>(width) * height * 4);
  for (std::size_t i = 0; i < p.size() / 4; ++i) {
    p[4 * i + 0] = static_cast<std::uint8_t>(i * 37 + 128);
    p[4 * i + 1] = static_cast<std::uint8_t>(i * 11 + 128);
    p[4 * i + 2] = static_cast<std::uint8_t>(i * 5 + 130);
    p[4 * i + 3] = i % 17 == 0 ? 0 : static_cast<std::uint8_t>(100 + (i * 7) % 60);
  }
  // Runs, for the run-length encoder.
  for (std::size_t i = 0; i < p.size() / 8; ++i) p[i] = 200;
  return p;
}

// A scanline in the new run-length encoding: each channel on its own, in runs and literals.
std::string rleScanline(const std::uint8_t* pixels, int width) {
  std::string out = {2, 2, static_cast<char>(width >> 8), static_cast<char>(width & 0xff)};
  for (int c = 0; c < 4; ++c) {
    int x = 0;
    while (x < width) {
      int run = 1;
      while (x + run < width && run < 127 && pixels[4 * (x + run) + c] == pixels[4 * x + c]) ++run;
      if (run >= 3) {
        out += static_cast<char>(128 + run);
        out += static_cast<char>(pixels[4 * x + c]);
        x += run;
        continue;
      }
      int literal = 0;
      while (x + literal < width && literal < 128) {
        int r = 1;
        while (x + literal + r < width && r < 3 &&
               pixels[4 * (x + literal + r) + c] == pixels[4 * (x + literal) + c])
          ++r;
        if (r >= 3) break;
        ++literal;
      }
      out += static_cast<char>(literal);
      for (int i = 0; i < literal; ++i) out += static_cast<char>(pixels[4 * (x + i) + c]);
      x += literal;
    }
  }
  return out;
}

std::string hdrBytes(const std::string& header, int width, int height, bool rle) {
  const std::vector<std::uint8_t> p = pattern(width, height);
  std::string out = header;
  for (int y = 0; y < height; ++y) {
    const std::uint8_t* line = p.data() + static_cast<std::size_t>(y) * width * 4;
    if (rle)
      out += rleScanline(line, width);
    else
      out.append(reinterpret_cast<const char*>(line), static_cast<std::size_t>(width) * 4);
  }
  return out;
}

std::string plainHeader(int width, int height, const std::string& variables = "") {
  return "#?RADIANCE\nFORMAT=32-bit_rle_rgbe\n" + variables + "\n-Y " + std::to_string(height) +
         " +X " + std::to_string(width) + "\n";
}

TEST(HdrHeaderParity, EveryHdrTheDirectReaderTakesInTheSharedDataAndSamples) {
  int checked = 0;
  for (const fs::path& root : {test::sharedData(), fs::path(PROBE_SOURCE_DIR) / "samples"})
    for (const auto& entry : fs::recursive_directory_iterator(root)) {
      if (!entry.is_regular_file() || entry.path().extension() != ".hdr") continue;
      if (!detail::openHdr(entry.path())) continue;
      expectParity(entry.path());
      ++checked;
    }
  // memorial.hdr, the three crosses and the angular map at least.
  EXPECT_GE(checked, 5);
}

TEST(HdrHeaderParity, HeadersAndEncodingsMadeByHand) {
  test::TempDir dir;
  struct Case {
    const char* name;
    std::string bytes;
  };
  const std::vector<Case> cases = {
      {"rle", hdrBytes(plainHeader(64, 9), 64, 9, true)},
      {"flat_wide", hdrBytes(plainHeader(40, 3), 40, 3, false)},  // not run-length: read flat
      {"flat_narrow", hdrBytes(plainHeader(5, 4), 5, 4, false)},  // under 8 wide: always flat
      {"one_pixel", hdrBytes(plainHeader(1, 1), 1, 1, false)},
      {"exposure", hdrBytes(plainHeader(33, 5, "EXPOSURE=  0.25\n"), 33, 5, true)},
      {"comments_rgbe_magic",
       hdrBytes("#?RGBE\n# a comment\n#another\nFORMAT=32-bit_rle_rgbe\n\n-Y 6 +X 20\n", 20, 6,
                true)},
  };
  for (const Case& c : cases) {
    const fs::path file = dir / (std::string(c.name) + ".hdr");
    test::writeBytes(file, c.bytes);
    expectParity(file);
  }
}

TEST(HdrHeaderParity, FilesLeftToOpenImageIO) {
  test::TempDir dir;
  const std::vector<std::pair<const char*, std::string>> cases = {
      {"gamma", plainHeader(8, 2, "GAMMA=2.2\n")},
      {"primaries", plainHeader(8, 2, "PRIMARIES=0.64 0.33 0.3 0.6 0.15 0.06 0.3127 0.329\n")},
      {"two_exposures", plainHeader(8, 2, "EXPOSURE=2\nEXPOSURE=0.5\n")},
      {"xyze", "#?RADIANCE\nFORMAT=32-bit_rle_xyze\n\n-Y 2 +X 8\n"},
      {"flipped", "#?RADIANCE\nFORMAT=32-bit_rle_rgbe\n\n+Y 2 +X 8\n"},
      {"transposed", "#?RADIANCE\nFORMAT=32-bit_rle_rgbe\n\n+X 8 -Y 2\n"},
      {"not_radiance", "P6\n8 2\n255\n"},
      {"no_format", "#?RADIANCE\n\n-Y 2 +X 8\n"},  // OpenImageIO refuses it
      {"header_cut", "#?RADIANCE\nFORMAT=32-bit_rle_rgbe\n"},
      // Over stb_image's 2^31-byte allocation: OpenImageIO's limits decide.
      {"huge", "#?RADIANCE\nFORMAT=32-bit_rle_rgbe\n\n-Y 16384 +X 16384\n"},
  };
  for (const auto& [name, bytes] : cases) {
    const fs::path file = dir / (std::string(name) + ".hdr");
    test::writeBytes(file, bytes + std::string(64, '\0'));
    EXPECT_FALSE(detail::openHdr(file)) << name << " should be OpenImageIO's to read";
  }
}

TEST(HdrHeaderParity, CutPixelDataFailsInBothReaders) {
  // Past the end of its data stb_image reads zeros: a cut flat file would decode black, a cut
  // run-length one would never return (counts of 0 for ever). Both must fail, as in OpenImageIO.
  test::TempDir dir;
  for (const bool rle : {true, false}) {
    const std::string whole = hdrBytes(plainHeader(300, 40), 300, 40, rle);
    const fs::path file = dir / (rle ? "cut_rle.hdr" : "cut_flat.hdr");
    test::writeBytes(file, whole.substr(0, whole.size() * 2 / 3));
    expectParity(file);
    try {
      (void)readImage(file);
      ADD_FAILURE() << file << ": a cut .hdr was read";
    } catch (const Error& e) {
      EXPECT_NE(std::string(e.what()).find(file.filename().string()), std::string::npos)
          << e.what();
    }
  }
}

TEST(HdrHeaderParity, ARunLengthCountOfZeroFailsInBothReaders) {
  // OpenImageIO refuses a count of 0; stb_image would skip it and decode the rest. Each
  // channel's first count here is 0, then the rest of a valid file.
  test::TempDir dir;
  std::string bytes = plainHeader(64, 2);
  for (int y = 0; y < 2; ++y) {
    bytes += std::string{2, 2, 0, 64};
    bytes += std::string(1, '\0');
    bytes += std::string(64 * 4, '\x81');
  }
  const fs::path file = dir / "zero_count.hdr";
  test::writeBytes(file, bytes);
  expectParity(file);
  EXPECT_THROW((void)readImage(file), Error);
}

// The point of the stb_image reader: reading a plain .hdr never opens the OpenImageIO module; one
// with a GAMMA line does. In a fresh process each (a death test re-runs this program).
TEST(HdrHeaderParity, APlainHdrReadNeverOpensTheOpenImageIOModuleAndAGammaOneDoes) {
  GTEST_FLAG_SET(death_test_style, "threadsafe");
  const fs::path probe = test::sharedData() / "probes/angular/rnl_probe.hdr";
  EXPECT_EXIT(
      {
        const ImageHeader header = readImageHeader(probe);
        const Image image = readImage(probe);
        std::exit(header.width == 900 && image.height == 900 && image.channels == 3 &&
                          !detail::oiio::moduleLoaded()
                      ? 0
                      : 1);
      },
      ::testing::ExitedWithCode(0), "");
  test::TempDir dir;
  const fs::path file = dir / "gamma.hdr";
  test::writeBytes(file, hdrBytes(plainHeader(16, 2, "GAMMA=1\n"), 16, 2, true));
  EXPECT_EXIT(
      {
        const Image image = readImage(file);
        std::exit(image.width == 16 && detail::oiio::moduleLoaded() ? 0 : 1);
      },
      ::testing::ExitedWithCode(0), "");
}

}  // namespace
}  // namespace probe
