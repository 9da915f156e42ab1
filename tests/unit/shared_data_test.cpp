// The real files in ../shared/data: sizes, layouts, and invalid-pixel counts checked against
// an independent reader (OpenEXR's own RGBA interface, not OpenImageIO).
#include <ImfArray.h>
#include <ImfRgbaFile.h>
#include <gtest/gtest.h>

#include <cmath>

#include "probe/core/image_io.h"
#include "probe/core/stats.h"
#include "probe/layout/detect.h"
#include "support/paths.h"

namespace probe {
namespace {

namespace fs = std::filesystem;

std::vector<fs::path> filesIn(const fs::path& folder, const std::string& extension) {
  std::vector<fs::path> files;
  for (const auto& e : fs::directory_iterator(folder))
    if (e.path().extension() == extension) files.push_back(e.path());
  std::sort(files.begin(), files.end());
  return files;
}

TEST(SharedData, IsPresent) {
  ASSERT_TRUE(fs::is_directory(test::sharedData()))
      << test::sharedData() << " is missing: the tests need ../shared/data beside the checkout";
}

TEST(SharedData, LatLongNanAndNegativeCountsMatchOpenExr) {
  const auto files = filesIn(test::sharedData() / "probes/latlong", ".exr");
  ASSERT_EQ(files.size(), 6u);
  std::uint64_t totalNegative = 0;
  for (const fs::path& file : files) {
    // Independent count: OpenEXR's RgbaInputFile, half values, per pixel.
    Imf::RgbaInputFile in(file.string().c_str());
    const Imath::Box2i dw = in.dataWindow();
    const int width = dw.max.x - dw.min.x + 1, height = dw.max.y - dw.min.y + 1;
    Imf::Array2D<Imf::Rgba> pixels(height, width);
    in.setFrameBuffer(&pixels[0][0] - dw.min.x - dw.min.y * width, 1, width);
    in.readPixels(dw.min.y, dw.max.y);
    std::uint64_t nan = 0, inf = 0, negative = 0;
    for (int y = 0; y < height; ++y) {
      for (int x = 0; x < width; ++x) {
        const Imf::Rgba& p = pixels[y][x];
        const float v[3] = {p.r, p.g, p.b};
        bool isNan = false, isInf = false, isNeg = false;
        for (float c : v) {
          isNan |= std::isnan(c);
          isInf |= std::isinf(c);
          isNeg |= std::isfinite(c) && c < 0;
        }
        nan += isNan;
        inf += isInf;
        negative += isNeg;
      }
    }
    ImageHeader header;
    const Image image = readImage(file, header);
    EXPECT_EQ(image.width, width) << file;
    EXPECT_EQ(image.height, height) << file;
    const InvalidPixelCounts counts = countInvalidPixels(image);
    EXPECT_EQ(counts.nan, nan) << file;
    EXPECT_EQ(counts.inf, inf) << file;
    EXPECT_EQ(counts.negative, negative) << file;
    std::printf("%-12s %d x %d: %llu NaN, %llu Inf, %llu negative\n",
                file.filename().string().c_str(), width, height,
                static_cast<unsigned long long>(nan), static_cast<unsigned long long>(inf),
                static_cast<unsigned long long>(negative));
    totalNegative += negative;
    EXPECT_EQ(detectLayout(image).layout, Layout::LatLong) << file;
  }
  EXPECT_GT(totalNegative, 0u) << "the data README says these hold negative ringing";
}

TEST(SharedData, GalleryCrossesAreVerticalCrosses) {
  const auto files = filesIn(test::sharedData() / "probes/cross", ".hdr");
  ASSERT_EQ(files.size(), 3u);
  for (const fs::path& file : files) {
    const Image image = readImage(file);
    EXPECT_EQ(image.width, 768) << file;
    EXPECT_EQ(image.height, 1024) << file;
    const LayoutGuess guess = detectLayout(image);
    EXPECT_EQ(guess.layout, Layout::VCross) << file << ": " << guess.reason;
  }
}

TEST(SharedData, AngularProbeIsAngularOrAmbiguousNeverMirrorBall) {
  const Image image = readImage(test::sharedData() / "probes/angular/rnl_probe.hdr");
  EXPECT_EQ(image.width, 900);
  EXPECT_EQ(image.height, 900);
  const LayoutGuess guess = detectLayout(image);
  EXPECT_TRUE(guess.layout == Layout::Angular || guess.ambiguous())
      << describe(guess) << ": " << guess.reason;
}

TEST(SharedData, MemorialBracketIsEightBitPhotosNotAProbe) {
  const auto files = filesIn(test::sharedData() / "memorial", ".png");
  ASSERT_EQ(files.size(), 16u);
  for (const fs::path& file : files) {
    const ImageHeader header = readImageHeader(file);
    EXPECT_EQ(header.width, 512) << file;
    EXPECT_EQ(header.height, 768) << file;
    EXPECT_EQ(header.pixelType, PixelType::UInt8) << file;
    EXPECT_TRUE(guessLayoutFromShape(header.width, header.height).unknown()) << file;
  }
  const CodeImage first = readCodeImage(files.front());
  const CodeStats stats = codeStats(first);
  EXPECT_GT(stats.fractionAtMax, 0.3) << "memorial0061 (32 s) is mostly clipped";
}

TEST(SharedData, SculptureGardenExposureFromExif) {
  const ImageHeader header =
      readImageHeader(test::sharedData() / "brackets/sculpture_garden/1.tif");
  EXPECT_EQ(header.width, 1024);
  EXPECT_EQ(header.height, 754);
  ASSERT_TRUE(header.exposure.fNumber.has_value());
  EXPECT_DOUBLE_EQ(*header.exposure.fNumber, 8.0);
  ASSERT_TRUE(header.exposure.exposureTime.has_value());
  ASSERT_TRUE(header.exposure.iso.has_value());
  EXPECT_DOUBLE_EQ(*header.exposure.iso, 100.0);
}

}  // namespace
}  // namespace probe
