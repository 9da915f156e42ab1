// Error, Attributes, ExposureInfo and the image containers.
#include <gtest/gtest.h>

#include <algorithm>
#include <string>
#include <vector>

#include "probe/core/attributes.h"
#include "probe/core/error.h"
#include "probe/core/exposure.h"
#include "probe/core/image.h"

namespace probe {
namespace {

TEST(Error, NamesTheFileAndIsOneLine) {
  const Error e("dir/a.exr", "cannot read image:\n  bad magic\n\nnot an OpenEXR file\n");
  EXPECT_STREQ(e.what(), "dir/a.exr: cannot read image:; bad magic; not an OpenEXR file");
  EXPECT_EQ(e.file(), "dir/a.exr");
  EXPECT_EQ(std::string(e.what()).find('\n'), std::string::npos);
  EXPECT_STREQ(Error("no file involved").what(), "no file involved");
}

TEST(Attributes, CaseInsensitiveSetFindEraseAndTypedAccess) {
  Attributes a;
  a.set("ExposureTime", 0.004f);
  a.set("Exif:ISOSpeedRatings", 200);
  a.set("owner", std::string("someone"));
  a.set("exposuretime", 0.5f);  // replaces, does not add
  EXPECT_EQ(a.size(), 3u);
  EXPECT_DOUBLE_EQ(*a.number("EXPOSURETIME"), 0.5);
  EXPECT_DOUBLE_EQ(*a.number("exif:isospeedratings"), 200.0);
  EXPECT_EQ(*a.string("Owner"), "someone");
  EXPECT_FALSE(a.number("Owner").has_value()) << "a string is not a number";
  EXPECT_FALSE(a.string("ExposureTime").has_value());
  EXPECT_TRUE(a.erase("OWNER"));
  EXPECT_FALSE(a.erase("Owner"));
  EXPECT_EQ(a.find("Owner"), nullptr);
}

TEST(Exposure, ReadsExifNamesAndTreatsZeroAsUnknown) {
  Attributes a;
  a.set("ExposureTime", 1.0f / 250.0f);
  a.set("FNumber", 8.0f);
  a.set("Exif:PhotographicSensitivity", 400);
  const ExposureInfo e = exposureFromAttributes(a);
  ASSERT_TRUE(e.exposureTime && e.fNumber && e.iso);
  EXPECT_NEAR(*e.exposureTime, 0.004, 1e-9);
  EXPECT_DOUBLE_EQ(*e.fNumber, 8.0);
  EXPECT_DOUBLE_EQ(*e.iso, 400.0);
  EXPECT_EQ(describe(e), "1/250 s, f/8, ISO 400");

  Attributes zeros;
  zeros.set("ExposureTime", 0.0f);
  zeros.set("FNumber", -1.0f);
  zeros.set("Exif:ISOSpeedRatings", 0);
  const ExposureInfo unknown = exposureFromAttributes(zeros);
  EXPECT_FALSE(unknown.exposureTime) << "0 s means 'not recorded', never zero exposure";
  EXPECT_FALSE(unknown.fNumber);
  EXPECT_FALSE(unknown.iso);
  EXPECT_TRUE(unknown.empty());
  EXPECT_EQ(describe(unknown), "unknown");
}

TEST(Exposure, FallsBackToTheOlderIsoTag) {
  Attributes a;
  a.set("Exif:ISOSpeedRatings", 100);
  EXPECT_DOUBLE_EQ(*exposureFromAttributes(a).iso, 100.0);
}

TEST(Exposure, FormatsSecondsAsPhotographersWriteThem) {
  EXPECT_EQ(formatSeconds(1.0 / 250.0), "1/250");
  EXPECT_EQ(formatSeconds(1.0 / 3.0), "1/3");
  EXPECT_EQ(formatSeconds(0.3), "0.3");
  EXPECT_EQ(formatSeconds(2.0), "2");
  EXPECT_EQ(formatSeconds(32.0), "32");
}

TEST(ImageContainers, SizesLayoutAndDefaultNames) {
  Image image(4, 3, 3);
  EXPECT_EQ(image.pixels.size(), 36u);
  EXPECT_EQ(image.channelNames, (std::vector<std::string>{"R", "G", "B"}));
  image.at(3, 2, 1) = 5.0f;
  EXPECT_EQ(image.pixels[(2 * 4 + 3) * 3 + 1], 5.0f) << "interleaved, row-major, top row first";

  CodeImage codes(2, 2, 4, 16);
  EXPECT_EQ(codes.maxCode(), 65535);
  EXPECT_EQ(codes.codes.size(), 16u);
  EXPECT_EQ(CodeImage(1, 1, 1, 8).maxCode(), 255);
  EXPECT_EQ(defaultChannelNames(1), std::vector<std::string>{"Y"});
  EXPECT_EQ(defaultChannelNames(6).back(), "C5");
}

// An Image's buffer does not clear on resize (PixelBuffer: a decoder or a resampler is about to
// write it), but an Image made with the constructor is zero-filled whatever memory it reuses, and
// filling stays explicit: resize(n, v) and assign write v.
TEST(ImageContainers, TheConstructorZeroFillsAndResizeDoesNot) {
  for (int round = 0; round < 8; ++round) {
    {
      Image used(512, 512, 3);  // 3 MB: below the huge-page advice, reused by the allocator
      std::fill(used.pixels.begin(), used.pixels.end(), 7.0f);
    }
    const Image fresh(512, 512, 3);
    ASSERT_EQ(fresh.pixels.size(), 512u * 512u * 3u);
    EXPECT_EQ(std::count(fresh.pixels.begin(), fresh.pixels.end(), 0.0f),
              static_cast<long>(fresh.pixels.size()))
        << "round " << round;
  }
  const Image blank = Image::uninitialised(4, 3, 2);
  EXPECT_EQ(blank.pixels.size(), 24u);
  EXPECT_EQ(blank.width, 4);
  EXPECT_EQ(blank.height, 3);
  EXPECT_EQ(blank.channelNames, (std::vector<std::string>{"Y", "A"}));
  PixelBuffer filled;
  filled.resize(10, 2.5f);
  EXPECT_EQ(std::count(filled.begin(), filled.end(), 2.5f), 10);
  filled.assign(4, -1.0f);
  EXPECT_EQ(std::count(filled.begin(), filled.end(), -1.0f), 4);
}

}  // namespace
}  // namespace probe
