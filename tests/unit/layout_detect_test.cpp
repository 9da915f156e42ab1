// Layout detection from aspect ratio and content, on images whose layout is known; and
// inspectFile, which reports it with a file's range.
#include <gtest/gtest.h>

#include <algorithm>
#include <string>

#include "probe/core/image_io.h"
#include "probe/layout/cubemap.h"
#include "probe/layout/detect.h"
#include "probe/layout/inspect.h"
#include "probe/layout/ktx2.h"
#include "probe/layout/probe_file.h"
#include "support/synthetic.h"
#include "support/temp_dir.h"

namespace probe {
namespace {

TEST(LayoutFromShape, EachAspectRatio) {
  EXPECT_EQ(guessLayoutFromShape(2048, 1024).layout, Layout::LatLong);
  EXPECT_EQ(guessLayoutFromShape(2047, 1024).layout, Layout::LatLong) << "1 % tolerance";
  EXPECT_EQ(guessLayoutFromShape(768, 1024).layout, Layout::VCross);
  EXPECT_EQ(guessLayoutFromShape(1024, 768).layout, Layout::HCross);
  EXPECT_EQ(guessLayoutFromShape(256, 1536).layout, Layout::Cube);
  EXPECT_EQ(guessLayoutFromShape(1536, 256).layout, Layout::HStrip);
  const LayoutGuess square = guessLayoutFromShape(900, 900);
  EXPECT_TRUE(square.ambiguous());
  EXPECT_EQ(square.candidates, (std::vector<Layout>{Layout::Angular, Layout::MirrorBall}));
  EXPECT_EQ(describe(square), "ambiguous (angular or mirrorball)");
  const LayoutGuess photo = guessLayoutFromShape(512, 768);
  EXPECT_TRUE(photo.unknown());
  EXPECT_EQ(describe(photo), "unknown");
  EXPECT_NE(photo.reason.find("2:3"), std::string::npos) << photo.reason;
}

TEST(LayoutNames, RoundTrip) {
  for (Layout l : allLayouts()) EXPECT_EQ(parseLayout(layoutName(l)), l);
  EXPECT_FALSE(parseLayout("sphere").has_value());
}

// --from / --to: every layout by its own name, faces, KTX2, and vstrip for the OpenEXR cube.
TEST(ProbeFormatNames, RoundTripThroughLayouts) {
  for (Layout l : allLayouts()) {
    const ProbeFormat f = formatOf(l);
    EXPECT_EQ(layoutOf(f), l);
    EXPECT_EQ(probeFormatName(f), layoutName(l));
    EXPECT_EQ(parseProbeFormat(layoutName(l)), f);
  }
  for (ProbeFormat f : {ProbeFormat::Faces, ProbeFormat::Ktx2}) {
    EXPECT_FALSE(layoutOf(f).has_value()) << probeFormatName(f);
    EXPECT_EQ(parseProbeFormat(probeFormatName(f)), f);
  }
  EXPECT_EQ(probeFormatName(ProbeFormat::Faces), "faces");
  EXPECT_EQ(probeFormatName(ProbeFormat::Ktx2), "ktx2");
  EXPECT_EQ(parseProbeFormat("vstrip"), ProbeFormat::Cube);
  EXPECT_FALSE(parseProbeFormat("sphere").has_value());
  EXPECT_FALSE(parseProbeFormat("auto").has_value());
}

// A cross: faces filled from a noisy positive function, empty cells black.
Image makeCross(Layout layout, int face) {
  const int cols = layout == Layout::VCross ? 3 : 4, rows = layout == Layout::VCross ? 4 : 3;
  Image image = test::randomImage(cols * face, rows * face, 3, 17, 0.05f, 3.0f);
  const auto mask = coverageMask(layout, image.width, image.height);
  for (std::size_t p = 0; p < image.pixelCount(); ++p)
    if (!mask[p])
      for (int c = 0; c < 3; ++c) image.pixels[p * 3 + c] = 0.0f;
  return image;
}

TEST(LayoutFromContent, CrossesWithBlackEmptyCells) {
  EXPECT_EQ(detectLayout(makeCross(Layout::VCross, 32)).layout, Layout::VCross);
  EXPECT_EQ(detectLayout(makeCross(Layout::HCross, 32)).layout, Layout::HCross);
  const auto mask = coverageMask(Layout::VCross, 96, 128);
  EXPECT_EQ(std::count(mask.begin(), mask.end(), 1), 6 * 32 * 32) << "six faces covered";
}

TEST(LayoutFromContent, CreditTextInAnEmptyCellStillCountsAsEmpty) {
  Image image = makeCross(Layout::VCross, 64);
  // A few percent of the bottom-right cell lit, as the gallery crosses' burned-in credit.
  for (int y = 3 * 64 + 20; y < 3 * 64 + 24; ++y)
    for (int x = 2 * 64 + 5; x < 2 * 64 + 60; ++x)
      for (int c = 0; c < 3; ++c) image.at(x, y, c) = 1.0f;
  EXPECT_EQ(detectLayout(image).layout, Layout::VCross);
}

TEST(LayoutFromContent, ThreeByFourPhotoIsNotACross) {
  const Image photo = test::randomImage(96, 128, 3, 5, 0.1f, 1.0f);
  const LayoutGuess guess = detectLayout(photo);
  EXPECT_TRUE(guess.unknown()) << describe(guess);
  EXPECT_NE(guess.reason.find("empty cells hold image content"), std::string::npos) << guess.reason;
}

TEST(LayoutFromContent, SquareWithContentOutsideTheDiscIsAPhotographedBall) {
  const Image photo = test::randomImage(128, 128, 3, 5, 0.1f, 1.0f);
  EXPECT_EQ(detectLayout(photo).layout, Layout::MirrorBall);
}

TEST(LayoutFromContent, ExrEnvmapAttributeDecides) {
  Image image(64, 384, 3);
  image.attributes.set("textureformat", std::string("CubeFace Environment"));
  EXPECT_EQ(detectLayout(image).layout, Layout::Cube);
  Image latlong(100, 100, 3);
  latlong.attributes.set("textureformat", std::string("LatLong Environment"));
  EXPECT_EQ(detectLayout(latlong).layout, Layout::LatLong);
}

// Angular map against mirror ball, on analytic environments the thresholds were not set on
// (those used seeds below 400). The rule: never call one the other; decide a fair share.
TEST(LayoutFromContent, AngularAndMirrorBallAreNeverConfused) {
  int angularDecided = 0, mirrorDecided = 0, cases = 0;
  for (int lobes : {20, 80}) {
    for (std::uint32_t seed = 1000; seed < 1012; ++seed) {
      const test::LobeEnvironment env(seed, lobes);
      const Image angular = test::renderDisc(env, 320, false);
      const Image ball = test::renderDisc(env, 320, true);
      const LayoutGuess a = detectLayout(angular), m = detectLayout(ball);
      const DiscEvidence ea = discEvidence(angular), em = discEvidence(ball);
      EXPECT_NE(a.layout, Layout::MirrorBall)
          << "seed " << seed << " lobes " << lobes << ": angular map called a mirror ball; ratio "
          << ea.rimRatio << " slope " << ea.rimSlope;
      EXPECT_NE(m.layout, Layout::Angular)
          << "seed " << seed << " lobes " << lobes << ": mirror ball called an angular map; ratio "
          << em.rimRatio << " slope " << em.rimSlope;
      EXPECT_TRUE(a.layout || a.ambiguous()) << a.reason;
      EXPECT_TRUE(m.layout || m.ambiguous()) << m.reason;
      angularDecided += a.layout == Layout::Angular;
      mirrorDecided += m.layout == Layout::MirrorBall;
      ++cases;
    }
  }
  std::printf("decided %d/%d angular maps and %d/%d mirror balls; the rest ambiguous\n",
              angularDecided, cases, mirrorDecided, cases);
  EXPECT_GE(angularDecided, cases / 4);
  EXPECT_GE(mirrorDecided, cases / 8);
}

TEST(LayoutFromContent, UniformDiscIsAmbiguousNotGuessed) {
  const Image flat = test::renderDisc(
      [](const test::Vec3&) {
        return std::array<float, 3>{1, 1, 1};
      },
      128, false);
  const LayoutGuess guess = detectLayout(flat);
  EXPECT_TRUE(guess.ambiguous()) << guess.reason;
}

TEST(InspectFile, ReportsEachKindOfFile) {
  const test::TempDir dir;
  const test::LobeEnvironment env(7);

  const Image latlong = test::renderLatLong(env, 128);
  writeImage(dir / "sky.exr", latlong);
  const ProbeFileInfo sky = inspectFile((dir / "sky.exr").string());
  EXPECT_TRUE(sky.hdr);
  EXPECT_EQ(sky.header.format, "openexr");
  EXPECT_EQ(sky.header.width, 128);
  EXPECT_EQ(sky.layout.layout, Layout::LatLong) << sky.layout.reason;
  EXPECT_EQ(sky.luminanceOver, "all pixels");
  EXPECT_EQ(sky.luminance.pixels, 128u * 64u);
  EXPECT_EQ(sky.invalid.nan + sky.invalid.inf + sky.invalid.negative, 0u);
  EXPECT_FALSE(sky.ktx2);

  // A cross's statistics leave out its empty cells.
  Cubemap faces(16, 3);
  for (Image& face : faces.faces) face.pixels.assign(face.pixels.size(), 0.5f);
  writeImage(dir / "cross.exr", packCubeLayout(faces, Layout::VCross));
  const ProbeFileInfo cross = inspectFile((dir / "cross.exr").string());
  EXPECT_EQ(cross.layout.layout, Layout::VCross) << cross.layout.reason;
  EXPECT_EQ(cross.luminanceOver, "the vcross's covered area");
  EXPECT_EQ(cross.luminance.pixels, 6u * 16u * 16u);

  Image ldr = latlong;
  for (float& v : ldr.pixels) v = std::min(v / 8, 1.0f);
  writeImage(dir / "sky.png", ldr);
  const ProbeFileInfo png = inspectFile((dir / "sky.png").string());
  EXPECT_FALSE(png.hdr);
  EXPECT_EQ(png.codeBits, 8);
  EXPECT_EQ(png.layout.layout, Layout::LatLong) << png.layout.reason;

  writeKtx2(dir / "sky.ktx2", Cubemap(16, 4));
  const ProbeFileInfo cube = inspectFile((dir / "sky.ktx2").string());
  ASSERT_TRUE(cube.ktx2);
  EXPECT_EQ(cube.header.format, "ktx2");
  EXPECT_EQ(cube.header.width, 16);
  EXPECT_EQ(cube.luminance.pixels, 6u * 16u * 16u) << "all six faces";
  EXPECT_EQ(cube.layout.reason, "1 mip level");
}

}  // namespace
}  // namespace probe
