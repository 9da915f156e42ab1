// Round trips through every written format, with the tolerance each encoding allows, and the
// metadata that must survive.
#include "probe/core/image_io.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <limits>

#include "probe/core/error.h"
#include "support/synthetic.h"
#include "support/temp_dir.h"

namespace probe {
namespace {

using test::TempDir;

// Float test data spanning what probes hold: 1e-4 .. 1e4, plus exact small integers.
Image hdrTestImage(int channels) {
  Image image = test::randomImage(37, 23, channels, 7);
  for (std::size_t i = 0; i < image.pixels.size(); ++i)
    image.pixels[i] = std::pow(10.0f, image.pixels[i] * 8.0f - 4.0f);
  image.pixels[0] = 1.0f;
  image.pixels[1] = 0.0f;
  return image;
}

TEST(RoundTrip, ExrFloatIsBitExact) {
  TempDir dir;
  Image image = hdrTestImage(4);
  image.pixels[2] = -3.5f;  // negatives survive float EXR
  WriteOptions options;
  options.exrPixelType = PixelType::Float;
  const WriteReport report = writeImage(dir / "f.exr", image, options);
  EXPECT_EQ(report.clampedSamples, 0u);
  ImageHeader header;
  const Image back = readImage(dir / "f.exr", header);
  EXPECT_EQ(header.pixelType, PixelType::Float);
  EXPECT_EQ(header.format, "openexr");
  ASSERT_EQ(back.pixels.size(), image.pixels.size());
  EXPECT_EQ(back.channelNames, image.channelNames);
  for (std::size_t i = 0; i < image.pixels.size(); ++i)
    ASSERT_EQ(back.pixels[i], image.pixels[i]) << "sample " << i;
}

TEST(RoundTrip, ExrHalfWithinHalfPrecision) {
  TempDir dir;
  Image image = hdrTestImage(3);
  image.pixels[3] = 1e5f;  // above half's range: clamped to 65504, and reported
  image.pixels[4] = -2e5f;
  const WriteReport report = writeImage(dir / "h.exr", image);  // half by default
  EXPECT_EQ(report.clampedSamples, 2u);
  ImageHeader header;
  const Image back = readImage(dir / "h.exr", header);
  EXPECT_EQ(header.pixelType, PixelType::Half);
  ASSERT_EQ(back.pixels.size(), image.pixels.size());
  EXPECT_EQ(back.pixels[3], 65504.0f);
  EXPECT_EQ(back.pixels[4], -65504.0f);
  // Half keeps 11 significant bits: round-to-nearest is within 2^-11 relative for normal
  // values (>= 2^-14) and within half a subnormal step (2^-25) below that.
  double worst = 0;
  for (std::size_t i = 5; i < image.pixels.size(); ++i) {
    const double a = image.pixels[i], b = back.pixels[i];
    const double tolerance = std::max(std::abs(a) * std::exp2(-11.0), std::exp2(-25.0));
    worst = std::max(worst, std::abs(a - b) / tolerance);
    ASSERT_LE(std::abs(a - b), tolerance) << "sample " << i << ": " << a << " -> " << b;
  }
  EXPECT_GT(worst, 0.1) << "the data should exercise half rounding";
}

TEST(RoundTrip, RadianceHdrWithinSharedExponentPrecision) {
  TempDir dir;
  Image image = hdrTestImage(3);
  writeImage(dir / "r.hdr", image);
  ImageHeader header;
  const Image back = readImage(dir / "r.hdr", header);
  EXPECT_EQ(header.format, "hdr");
  ASSERT_EQ(back.pixels.size(), image.pixels.size());
  // RGBE stores an 8-bit mantissa per channel under the largest channel's exponent: each
  // channel is within 1/128 of the pixel's largest channel (under 1 % of it).
  double worstRelative = 0;
  for (std::size_t p = 0; p < image.pixelCount(); ++p) {
    const float* a = image.pixels.data() + 3 * p;
    const float* b = back.pixels.data() + 3 * p;
    const double largest = std::max({a[0], a[1], a[2]});
    for (int c = 0; c < 3; ++c) {
      const double err = std::abs(a[c] - b[c]) / largest;
      worstRelative = std::max(worstRelative, err);
      ASSERT_LE(err, 1.0 / 128) << "pixel " << p << " channel " << c << ": " << a[c] << " -> "
                                << b[c];
    }
  }
  std::printf("RGBE worst error relative to the largest channel: %.5f\n", worstRelative);
}

TEST(RoundTrip, RadianceHdrClampsNegativesAndDropsAlpha) {
  TempDir dir;
  Image image(2, 1, 4);
  image.pixels = {-1.0f, 0.5f, 0.25f, 0.9f, 2.0f, 4.0f, 8.0f, 0.1f};
  const WriteReport report = writeImage(dir / "n.hdr", image);
  EXPECT_EQ(report.clampedSamples, 1u);
  const Image back = readImage(dir / "n.hdr");
  ASSERT_EQ(back.channels, 3);
  EXPECT_EQ(back.pixels[0], 0.0f);
  EXPECT_NEAR(back.pixels[5], 8.0f, 8.0f / 128);
}

CodeImage codeTestImage(int channels, int bits, std::uint32_t seed) {
  CodeImage image(41, 17, channels, bits);
  std::mt19937 rng(seed);
  std::uniform_int_distribution<int> dist(0, image.maxCode());
  for (auto& v : image.codes) v = static_cast<uint16_t>(dist(rng));
  image.codes[0] = 0;
  image.codes[1] = image.maxCode();
  return image;
}

void expectCodesExact(const std::filesystem::path& path, const CodeImage& image) {
  writeCodeImage(path, image);
  const ImageHeader header = readImageHeader(path);
  EXPECT_EQ(header.pixelType, image.bitsPerSample == 8 ? PixelType::UInt8 : PixelType::UInt16)
      << path;
  const CodeImage back = readCodeImage(path);
  EXPECT_EQ(back.bitsPerSample, image.bitsPerSample);
  ASSERT_EQ(back.codes.size(), image.codes.size()) << path;
  for (std::size_t i = 0; i < image.codes.size(); ++i)
    ASSERT_EQ(back.codes[i], image.codes[i]) << path << " sample " << i;
}

TEST(RoundTrip, SixteenBitPngAndTiffCodesAreExact) {
  TempDir dir;
  expectCodesExact(dir / "c16.png", codeTestImage(3, 16, 1));
  expectCodesExact(dir / "c16.tif", codeTestImage(3, 16, 2));
  expectCodesExact(dir / "g16.png", codeTestImage(1, 16, 3));
}

TEST(RoundTrip, EightBitPngAndTiffCodesAreExact) {
  TempDir dir;
  expectCodesExact(dir / "c8.png", codeTestImage(3, 8, 4));
  expectCodesExact(dir / "c8.tif", codeTestImage(3, 8, 5));
}

TEST(RoundTrip, AlphaIsNeverPremultiplied) {
  // Colour under zero alpha must come back untouched: a reader that premultiplies (OpenImageIO's
  // default for PNG) would zero it, and response recovery would see wrong codes.
  TempDir dir;
  CodeImage image = codeTestImage(4, 8, 6);
  for (std::size_t p = 0; p < image.pixelCount(); p += 3) image.codes[p * 4 + 3] = 0;
  image.codes[0] = 200;
  image.codes[3] = 0;
  expectCodesExact(dir / "rgba.png", image);
  expectCodesExact(dir / "rgba.tif", image);
  const CodeImage back = readCodeImage(dir / "rgba.png");
  EXPECT_EQ(back.codes[0], 200);
}

TEST(RoundTrip, FloatImageToEightBitPngRounds) {
  TempDir dir;
  Image image = test::randomImage(19, 7, 3, 9, -0.2f, 1.2f);
  const WriteReport report = writeImage(dir / "f.png", image);
  EXPECT_GT(report.clampedSamples, 0u) << "values outside 0..1 are clamped and counted";
  const Image back = readImage(dir / "f.png");
  for (std::size_t i = 0; i < image.pixels.size(); ++i) {
    const float expected = std::clamp(image.pixels[i], 0.0f, 1.0f);
    ASSERT_NEAR(back.pixels[i], expected, 0.5f / 255 + 1e-6f) << "sample " << i;
  }
}

TEST(RoundTrip, JpegIsCloseAtHighQuality) {
  TempDir dir;
  CodeImage image(64, 64, 3, 8);  // smooth content: JPEG's home ground
  for (int y = 0; y < 64; ++y)
    for (int x = 0; x < 64; ++x)
      for (int c = 0; c < 3; ++c)
        image.codes[(y * 64 + x) * 3 + c] = static_cast<uint16_t>(40 + 2 * x + y + 20 * c);
  WriteOptions options;
  options.jpegQuality = 95;
  writeCodeImage(dir / "s.jpg", image, options);
  const CodeImage back = readCodeImage(dir / "s.jpg");
  double sum = 0;
  for (std::size_t i = 0; i < image.codes.size(); ++i)
    sum += std::abs(static_cast<int>(back.codes[i]) - static_cast<int>(image.codes[i]));
  const double meanError = sum / static_cast<double>(image.codes.size());
  EXPECT_LT(meanError, 2.0) << "mean absolute code error " << meanError;
}

// An image made band by band as it is written (probe assemble's streamed merge) is the file
// writeImage gives for the whole image; the bands come top to bottom; a source that throws
// leaves no file behind, not even its temporary.
TEST(RowSource, BandsWrittenAsTheyAreMadeAreTheWholeImage) {
  TempDir dir;
  // Taller than one band of the writer (64 rows), so that there are several.
  Image image = test::randomImage(37, 150, 3, 11);
  for (float& v : image.pixels) v = std::pow(10.0f, v * 8.0f - 4.0f);
  image.pixels[5] = std::numeric_limits<float>::quiet_NaN();  // clamped as writeImage clamps it
  image.attributes.set("probe:test", "bands");
  WriteOptions options;
  options.exrPixelType = PixelType::Float;
  const WriteReport whole = writeImage(dir / "whole.exr", image, options);
  Image layout = image;
  layout.pixels.clear();
  std::vector<float> band;
  int next = 0;
  const std::size_t row = static_cast<std::size_t>(image.width) * image.channels;
  const WriteReport rows = writeImageRows(
      dir / "rows.exr", layout,
      [&](int y0, int y1) {
        EXPECT_EQ(y0, next) << "bands come top to bottom";
        EXPECT_GT(y1, y0);
        next = y1;
        band.assign(image.pixels.begin() + static_cast<std::ptrdiff_t>(y0 * row),
                    image.pixels.begin() + static_cast<std::ptrdiff_t>(y1 * row));
        return band.data();
      },
      options);
  EXPECT_EQ(next, image.height);
  EXPECT_EQ(rows.clampedSamples, whole.clampedSamples);
  EXPECT_EQ(rows.clampedSamples, 1u);
  const Image a = readImage(dir / "whole.exr"), b = readImage(dir / "rows.exr");
  EXPECT_EQ(a.pixels, b.pixels);
  EXPECT_EQ(b.attributes.string("probe:test").value_or(""), "bands");

  EXPECT_THROW(writeImageRows(
                   dir / "failed.exr", layout,
                   [&](int y0, int) -> const float* {
                     if (y0 > 0) throw Error("the source gave up");
                     band.assign(row * static_cast<std::size_t>(image.height), 1.0f);
                     return band.data();
                   },
                   options),
               Error);
  std::vector<std::string> entries = dir.entries();
  std::sort(entries.begin(), entries.end());
  EXPECT_EQ(entries, (std::vector<std::string>{"rows.exr", "whole.exr"}))
      << "no failed.exr, no temporary";
}

TEST(Metadata, ExrKeepsAttributesAndUsesTheChosenCompression) {
  TempDir dir;
  Image image = hdrTestImage(3);
  image.attributes.set("probe:layout", std::string("latlong"));
  image.attributes.set("probe:faceSize", 256);
  image.attributes.set("probe:exposureScale", 0.125f);
  image.attributes.set("Copyright", std::string("test"));  // EXR "owner"
  image.attributes.set("png:srgb", 1);  // another format's attribute: not carried into EXR
  for (const char* compression : {"none", "zip", "piz", "dwab:45"}) {
    WriteOptions options;
    options.exrCompression = compression;
    writeImage(dir / "a.exr", image, options);
    const ImageHeader header = readImageHeader(dir / "a.exr");
    EXPECT_EQ(header.attributes.string("probe:layout").value_or(""), "latlong") << compression;
    EXPECT_EQ(header.attributes.number("probe:faceSize").value_or(0), 256) << compression;
    EXPECT_FLOAT_EQ(static_cast<float>(header.attributes.number("probe:exposureScale").value_or(0)),
                    0.125f);
    EXPECT_EQ(header.attributes.string("Copyright").value_or(""), "test");
    EXPECT_EQ(header.attributes.find("png:srgb"), nullptr);
    const std::string base = std::string(compression).substr(0, std::string(compression).find(':'));
    EXPECT_EQ(header.attributes.string("compression").value_or("?"), base);
  }
}

// JPEG carries a full EXIF block through OpenImageIO (its TIFF writer keeps only part of it;
// reading camera TIFFs is covered by the sculpture-garden test in shared_data_test).
TEST(Metadata, ExposureFromExifSurvivesJpeg) {
  TempDir dir;
  CodeImage image = codeTestImage(3, 8, 11);
  image.attributes.set("ExposureTime", 1.0f / 250.0f);
  image.attributes.set("FNumber", 5.6f);
  image.attributes.set("Exif:ISOSpeedRatings", 200);
  for (const char* name : {"e.jpg"}) {
    writeCodeImage(dir / name, image);
    const ExposureInfo e = readImageHeader(dir / name).exposure;
    ASSERT_TRUE(e.exposureTime.has_value()) << name;
    EXPECT_NEAR(*e.exposureTime, 0.004, 1e-6) << name;
    ASSERT_TRUE(e.fNumber.has_value()) << name;
    EXPECT_NEAR(*e.fNumber, 5.6, 1e-5) << name;
    ASSERT_TRUE(e.iso.has_value()) << name;
    EXPECT_EQ(*e.iso, 200) << name;
  }
  CodeImage bare = codeTestImage(3, 8, 12);
  writeCodeImage(dir / "bare.png", bare);
  EXPECT_TRUE(readImageHeader(dir / "bare.png").exposure.empty()) << "missing is unknown";
}

TEST(WriteValidation, RefusesWhatAFormatCannotHold) {
  TempDir dir;
  const Image image = hdrTestImage(3);
  EXPECT_THROW(writeImage(dir / "x.bmp2", image), Error);
  WriteOptions bad;
  bad.exrCompression = "zstd";
  try {
    writeImage(dir / "x.exr", image, bad);
    FAIL() << "unknown compression accepted";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("piz"), std::string::npos)
        << "lists valid ones: " << e.what();
  }
  EXPECT_THROW(writeCodeImage(dir / "x.jpg", codeTestImage(3, 16, 1)), Error);
  EXPECT_THROW(writeCodeImage(dir / "x.exr", codeTestImage(3, 8, 1)), Error);
  EXPECT_THROW(readCodeImage((writeImage(dir / "f.exr", image), dir / "f.exr")), Error)
      << "float files hold no code values";
  EXPECT_TRUE(dir.entries().size() == 1) << "only f.exr was written";
}

}  // namespace
}  // namespace probe
