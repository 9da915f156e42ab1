// Regression tests for what fuzzing found (issue 10): each case once read past a buffer, made
// +Inf from finite input, turned NaN into an index, or parsed garbage as a number.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <fstream>
#include <limits>
#include <string>

#include "probe/assemble/response.h"
#include "probe/core/error.h"
#include "probe/layout/convert.h"
#include "probe/layout/cubemap.h"
#include "probe/layout/directions.h"
#include "read_limits_option.h"
#include "support/temp_dir.h"
#include "view_options.h"

namespace probe {
namespace {

// Largest |value| and whether every sample is finite and >= 0, over the colour channels.
struct Range {
  float lo = std::numeric_limits<float>::max(), hi = -std::numeric_limits<float>::max();
  bool clean = true;
};
Image filled(int w, int h, float v) {
  Image image(w, h, 3);
  std::fill(image.pixels.begin(), image.pixels.end(), v);
  return image;
}

Range rangeOf(const Image& image) {
  Range r;
  for (std::size_t i = 0; i < image.pixelCount(); ++i)
    for (int k = 0; k < std::min(image.channels, 3); ++k) {
      const float v = image.pixels[i * image.channels + k];
      if (!std::isfinite(v) || v < 0) r.clean = false;
      r.lo = std::min(r.lo, v);
      r.hi = std::max(r.hi, v);
    }
  return r;
}

// Six one-channel (Y) faces: the padded cube once read three channels over a stride of one.
// Grey in, grey out: every output channel equals the face value (uniform 0.25 + 0.1 per face
// would blur at edges, so the faces are one value).
TEST(Hardening, OneAndTwoChannelCubeFacesAreReadAsGrey) {
  for (int channels : {1, 2}) {
    Cubemap cube(8, channels);
    for (Image& face : cube.faces)
      for (std::size_t i = 0; i < face.pixelCount(); ++i)
        for (int k = 0; k < channels; ++k) face.pixels[i * channels + k] = k == 0 ? 0.75f : 1.0f;
    const Environment env(cube);
    const Image out = convertLayout(env, LayoutGeometry::of(Layout::LatLong, 32, 16));
    const Range r = rangeOf(out);
    EXPECT_TRUE(r.clean);
    EXPECT_NEAR(r.lo, 0.75f, 1e-6f) << channels << " channels";
    EXPECT_NEAR(r.hi, 0.75f, 1e-6f) << channels << " channels";
  }
}

// A uniform 3e38 lat-long resampled to a 2-texel-wide target (solid-angle weights far above 1):
// the weighted mean of equal values is that value, not +Inf (or 0 after a half-float clamp).
TEST(Hardening, ResamplingNearFloatsLargestStaysFinite) {
  Image image(64, 32, 3);
  std::fill(image.pixels.begin(), image.pixels.end(), 3e38f);
  const Environment env(image, LayoutGeometry::of(Layout::LatLong, 64, 32));
  for (int size : {2, 4}) {
    ConvertReport report;
    const Image out =
        convertLayout(env, LayoutGeometry::of(Layout::LatLong, size, size / 2), {}, &report);
    const Range r = rangeOf(out);
    EXPECT_TRUE(r.clean) << "size " << size << ": " << r.lo << " .. " << r.hi;
    EXPECT_NEAR(r.lo / 3e38f, 1.0f, 1e-5f) << "size " << size;
    EXPECT_NEAR(r.hi / 3e38f, 1.0f, 1e-5f) << "size " << size;
    EXPECT_GT(report.supersampledTexels, 0u) << "the filtered path is the one under test";
  }
}

// A caller's raw cube map with NaN, +-Inf and negative texels: cleaned on every path (resampled
// to another size as well as copied at its own size), counted in the report.
TEST(Hardening, ARawCubeIsCleanedOnEveryPath) {
  Cubemap cube(8, 3);
  for (Image& face : cube.faces) std::fill(face.pixels.begin(), face.pixels.end(), 0.5f);
  cube.faces[0].pixels[0] = std::numeric_limits<float>::quiet_NaN();
  cube.faces[1].pixels[3] = std::numeric_limits<float>::infinity();
  cube.faces[2].pixels[6] = -std::numeric_limits<float>::infinity();
  cube.faces[3].pixels[9] = -2.0f;
  const Environment env(cube);
  for (int size : {8, 4, 16}) {
    ConvertReport report;
    const Cubemap out = convertToCubemap(env, size, {}, &report);
    for (const Image& face : out.faces) EXPECT_TRUE(rangeOf(face).clean) << "face size " << size;
    EXPECT_EQ(report.nanSamples, 1u) << "face size " << size;
    EXPECT_EQ(report.infSamples, 2u) << "face size " << size;
    EXPECT_EQ(report.negativeSamples, 1u) << "face size " << size;
    ConvertReport toLatLong;
    const Image ll =
        convertLayout(env, LayoutGeometry::of(Layout::LatLong, 4 * size, 2 * size), {}, &toLatLong);
    EXPECT_TRUE(rangeOf(ll).clean) << "lat-long " << 4 * size;
    EXPECT_EQ(toLatLong.nanSamples, 1u);
  }
}

// Discs whose radius or centre overflow float (or are NaN) once gave NaN sample positions and
// then static_cast<int>(NaN): now a probe::Error, as a source and as a target.
TEST(Hardening, DiscsThatOverflowFloatAreRefused) {
  Image image = filled(16, 16, 0.5f);
  const double nan = std::numeric_limits<double>::quiet_NaN();
  for (const Circle disc : {Circle{8, 8, 1e39}, Circle{8, 8, nan}, Circle{nan, 8, 8},
                            Circle{1e300, 8, 8}, Circle{8, 8, 0.5}}) {
    LayoutGeometry ball = LayoutGeometry::of(Layout::MirrorBall, 16, 16);
    ball.disc = disc;
    const Environment env(image, ball);
    EXPECT_THROW(convertToCubemap(env, 8), Error)
        << disc.cx << ", " << disc.cy << ", " << disc.radius;
    const Image latlong = filled(32, 16, 0.5f);
    const Environment good(latlong, LayoutGeometry::of(Layout::LatLong, 32, 16));
    LayoutGeometry target = LayoutGeometry::of(Layout::Angular, 16, 16);
    target.disc = disc;
    EXPECT_THROW(convertLayout(good, target), Error)
        << disc.cx << ", " << disc.cy << ", " << disc.radius;
  }
}

TEST(Hardening, ARotationThatIsNotOneIsRefused) {
  Image image = filled(16, 8, 0.5f);
  const Environment env(image, LayoutGeometry::of(Layout::LatLong, 16, 8));
  ConvertOptions options;
  options.rotation.m[0] = std::numeric_limits<double>::quiet_NaN();
  EXPECT_THROW(convertToCubemap(env, 4, options), Error);
  options.rotation.m = {2, 0, 0, 0, 1, 0, 0, 0, 1};
  EXPECT_THROW(convertToCubemap(env, 4, options), Error);
  options.rotation = Rotation::fromYawPitchRoll(30, 10, 5);
  EXPECT_NO_THROW(convertToCubemap(env, 4, options));
}

// Images whose buffer disagrees with their size are refused, not read past.
TEST(Hardening, InconsistentBuffersAreRefused) {
  Image image = filled(16, 8, 0.5f);
  image.pixels.resize(10);
  const Environment env(image, LayoutGeometry::of(Layout::LatLong, 16, 8));
  EXPECT_THROW(convertToCubemap(env, 4), Error);
  Cubemap cube(8, 3);
  cube.faces[4].pixels.resize(3);
  const Environment fromCube(cube);
  EXPECT_THROW(convertToCubemap(fromCube, 8), Error);  // the copy path
  EXPECT_THROW(convertToCubemap(fromCube, 4), Error);  // the resampling path
}

TEST(Hardening, SizesAreTwoWholeNumbersInRange) {
  EXPECT_EQ(cli::parseSize("1280x720"), (std::array<int, 2>{1280, 720}));
  EXPECT_EQ(cli::parseSize("16384x1"), (std::array<int, 2>{16384, 1}));
  for (const char* bad :
       {"4294967297x720", "1280x4294967297", "1280x720x", "1280x720 ", " 1280x720", "+5x5", "-5x5",
        "5x-5", "0x5", "16385x5", "x720", "1280x", "12a0x720", "1280", ""}) {
    EXPECT_THROW(cli::parseSize(bad), Error) << "'" << bad << "'";
  }
}

// --max-memory: bytes with an optional K/M/G/T (powers of 1024, "B" or "iB" after it allowed).
TEST(Hardening, ByteSizesAreNumbersWithABinaryUnit) {
  EXPECT_EQ(cli::parseByteSize("--max-memory", "2000000000"), 2000000000u);
  EXPECT_EQ(cli::parseByteSize("--max-memory", "4G"), 4ull << 30);
  EXPECT_EQ(cli::parseByteSize("--max-memory", "512mb"), 512ull << 20);
  EXPECT_EQ(cli::parseByteSize("--max-memory", "1.5GiB"), 3ull << 29);
  EXPECT_EQ(cli::parseByteSize("--max-memory", "2T"), 2ull << 40);
  for (const char* bad :
       {"", "lots", "4X", "4GB!", "0", "0.5", "-1M", "inf", "nan", "1e30T", "G"}) {
    EXPECT_THROW(cli::parseByteSize("--max-memory", bad), Error) << "'" << bad << "'";
  }
}

// A response CSV with one thing wrong per file: each is refused with the line it is on.
TEST(Hardening, ResponseCsvFieldsMustBeWholeNumbers) {
  test::TempDir dir;
  auto write = [&](const std::string& name, int badRow, const std::string& badLine) {
    std::ofstream out(dir / name);
    out << "z,r,g,b\n";
    for (int z = 0; z < 256; ++z) {
      if (z == badRow) {
        out << badLine << "\n";
        continue;
      }
      const double v = std::log((z + 1) / 128.0);
      out << z << "," << v << "," << v << "," << v << "\n";
    }
    return dir / name;
  };
  EXPECT_NO_THROW(loadResponseCsv(write("good.csv", -1, "")));
  EXPECT_NO_THROW(loadResponseCsv(write("crlf.csv", 5, "5,-3.2,-3.2,-3.2\r")));
  const std::pair<const char*, const char*> cases[] = {
      {"abc.csv", "abc,0,0,0"},           // code not a number (read as 0 before)
      {"trailing.csv", "7,0.01xyz,0,0"},  // value with trailing garbage (read as 0.01 before)
      {"emptyfield.csv", "7,,0,0"},      {"extra.csv", "7,0,0,0,0"},
      {"huge.csv", "7,1e11,1e11,1e11"},  // beyond +-700 the 1e-6 steps vanish: it loaded flat
      {"codeplus.csv", "7x,0,0,0"},
  };
  for (const auto& [name, line] : cases) {
    try {
      loadResponseCsv(write(name, 7, line));
      ADD_FAILURE() << name << " (" << line << ") was accepted";
    } catch (const Error& e) {
      EXPECT_NE(std::string(e.what()).find("line 9"), std::string::npos)
          << name << ": " << e.what();
    }
  }
}

// Loaded curves keep the strictly-increasing promise at the largest accepted magnitude.
TEST(Hardening, LoadedCurvesAreStrictlyIncreasing) {
  test::TempDir dir;
  {
    std::ofstream out(dir / "flat.csv");
    out << "z,y\n";
    for (int z = 0; z < 256; ++z) out << z << "," << (z < 128 ? 699.0 : 700.0) << "\n";
  }
  const ResponseCurve curve = loadResponseCsv(dir / "flat.csv");
  for (int z = 1; z < 256; ++z) ASSERT_GT(curve.g(0, z), curve.g(0, z - 1)) << "code " << z;
}

}  // namespace
}  // namespace probe
