// Layout conversion against analytic truth: every layout to every other, face orientation,
// exact repacking, rotation, invalid pixels, thread independence.
#include "probe/layout/convert.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <map>
#include <string>
#include <tuple>
#include <utility>
#include <variant>
#include <vector>

#include "probe/ball/find_ball.h"
#include "probe/core/error.h"
#include "probe/core/image_io.h"
#include "probe/core/overloaded.h"
#include "probe/layout/cubemap.h"
#include "probe/layout/directions.h"
#include "support/analytic_env.h"
#include "support/paths.h"

namespace probe {
namespace {

using test::AnalyticProbe;

// Source sizes that hold the probe's detail (the sun is 4 degrees wide at ~1.4 degrees/texel).
LayoutGeometry sourceGeometry(Layout l) {
  switch (l) {
    case Layout::LatLong:
      return LayoutGeometry::of(l, 256, 128);
    case Layout::Angular:
      return LayoutGeometry::of(l, 208, 208);
    case Layout::MirrorBall:
      return LayoutGeometry::of(l, 192, 192);
    default: {
      const auto s = layoutSizeForFace(l, 64);
      return LayoutGeometry::of(l, s[0], s[1]);
    }
  }
}

double angleBetween(const Vec3& a, const Vec3& b) {
  const double c =
      (a.x * b.x + a.y * b.y + a.z * b.z) /
      std::sqrt((a.x * a.x + a.y * a.y + a.z * a.z) * (b.x * b.x + b.y * b.y + b.z * b.z));
  return std::acos(std::clamp(c, -1.0, 1.0));
}

struct PairErrors {
  double smoothRms = 0, smoothMax = 0;  // relative, away from the sun
  double energy = 0;          // relative error of the solid-angle integral (worst channel)
  double centroidTexels = 0;  // sun centroid offset in target texels
};

std::array<double, 3> energyOf(const Image& image, const LayoutGeometry& g) {
  std::array<double, 3> e{0, 0, 0};
  for (int y = 0; y < g.height; ++y)
    for (int x = 0; x < g.width; ++x) {
      const double omega = solidAnglePerPixel(g, x + 0.5, y + 0.5);
      for (int k = 0; k < 3; ++k) e[k] += image.pixel(x, y)[k] * omega;
    }
  return e;
}

// Directions within this angle of straight back are excluded from the smooth-error measure
// for mirror balls: as a source they are clamped (reported), as a target a rim pixel spans tens
// of degrees, so its value is a quadrature of a strongly varying map, in the reference too.
constexpr double kBallRim = 151.0 * 3.14159265358979 / 180 - 0.05;

PairErrors measure(const AnalyticProbe& probe, const Image& out, const LayoutGeometry& g,
                   bool ballInvolved, const std::array<double, 3>& sourceEnergy) {
  PairErrors e;
  double sum2 = 0;
  long count = 0;
  std::array<double, 3> energy{0, 0, 0};
  Vec3 centroid{0, 0, 0};
  double sunTexelSolidAngle = 0;
  for (int y = 0; y < g.height; ++y)
    for (int x = 0; x < g.width; ++x) {
      const auto d = pixelToDirection(g, x + 0.5, y + 0.5);
      if (!d) continue;
      const double omega = solidAnglePerPixel(g, x + 0.5, y + 0.5);
      const float* p = out.pixel(x, y);
      for (int k = 0; k < 3; ++k) energy[k] += p[k] * omega;
      const auto s = probe.smooth(*d);
      const double angle = probe.sunAngle(*d);
      if (angle < 3 * probe.sunRadius) {
        const double excess = (p[1] - s[1]) * omega;
        centroid = {centroid.x + excess * d->x, centroid.y + excess * d->y,
                    centroid.z + excess * d->z};
        if (angle < probe.sunRadius) sunTexelSolidAngle = omega;
      }
      const double texel = std::sqrt(omega);
      if (angle < probe.sunRadius + 3 * texel + 0.02) continue;
      if (ballInvolved && std::acos(std::clamp(-d->z, -1.0, 1.0)) > kBallRim) continue;
      for (int k = 0; k < 3; ++k) {
        const double rel = std::abs(p[k] - s[k]) / s[k];
        sum2 += rel * rel;
        e.smoothMax = std::max(e.smoothMax, rel);
        ++count;
      }
    }
  e.smoothRms = std::sqrt(sum2 / std::max(1L, count));
  for (int k = 0; k < 3; ++k)
    e.energy = std::max(e.energy, std::abs(energy[k] / sourceEnergy[k] - 1));
  e.centroidTexels =
      angleBetween(centroid, probe.sun) / std::sqrt(std::max(sunTexelSolidAngle, 1e-12));
  return e;
}

TEST(Convert, EveryLayoutToEveryLayoutAgreesWithTheAnalyticProbe) {
  const AnalyticProbe probe;
  for (Layout from : allLayouts()) {
    const LayoutGeometry sg = sourceGeometry(from);
    const Image source = test::renderLayout(probe, sg);
    const auto sourceEnergy = energyOf(source, sg);
    // The reference itself integrates to the analytic total (its quadrature is good to 0.3 %).
    const auto truth = probe.integral();
    for (int k = 0; k < 3; ++k)
      ASSERT_NEAR(sourceEnergy[k] / truth[k], 1.0, 3e-3)
          << layoutName(from) << " reference, channel " << k;
    Environment env{source, sg};
    for (Layout to : allLayouts()) {
      const auto size = layoutSizeForFace(to, defaultFaceSize(env));
      const LayoutGeometry tg = LayoutGeometry::of(to, size[0], size[1]);
      const Image out = convertLayout(env, tg);
      const bool ball = from == Layout::MirrorBall || to == Layout::MirrorBall;
      const PairErrors e = measure(probe, out, tg, ball, sourceEnergy);
      std::printf(
          "%-10s -> %-10s  %4d x %-4d  smooth rms %.4f max %.4f  energy %.5f  centroid %.2f "
          "texels\n",
          std::string(layoutName(from)).c_str(), std::string(layoutName(to)).c_str(), tg.width,
          tg.height, e.smoothRms, e.smoothMax, e.energy, e.centroidTexels);
      const std::string pair = std::string(layoutName(from)) + " -> " + std::string(layoutName(to));
      // Bilinear error of this smooth sky at these sizes is ~1e-4 RMS; the worst texels (angular
      // rim, where one texel spans many degrees) reach 1.7 %.
      EXPECT_LT(e.smoothRms, 3e-3) << pair;
      EXPECT_LT(e.smoothMax, 3e-2) << pair;
      EXPECT_LT(e.energy, 5e-3) << pair;         // the solid-angle integral, within 0.5 %
      EXPECT_LT(e.centroidTexels, 0.5) << pair;  // the sun lands within half a texel
    }
  }
}

// The in-memory cube map (what faces files and KTX2 hold) as a source and a target, and a
// lat-long in OpenEXR's envmap convention (read through ImfEnvmap's helpers) as a source.
TEST(Convert, CubemapsAndOpenExrLatLongsAgreeWithTheAnalyticProbe) {
  const AnalyticProbe probe;
  const Cubemap cube = test::renderCubemap(probe, 64);
  const Environment fromCube(cube);
  LayoutGeometry exr = LayoutGeometry::of(Layout::LatLong, 256, 128);
  exr.openexrLatLong = true;
  const Image exrImage = test::renderLayout(probe, exr);
  const Environment fromExr{exrImage, exr};
  for (const auto& [name, env] :
       {std::pair<const char*, Environment>{"cubemap", fromCube}, {"openexr latlong", fromExr}}) {
    const std::array<double, 3> sourceEnergy = std::visit(
        Overloaded{[](const LayoutImage& layoutImage) {
                     return energyOf(layoutImage.image, layoutImage.geometry);
                   },
                   [](const Cubemap& faces) {
                     const Image strip = packCubeLayout(faces, Layout::HStrip);
                     return energyOf(strip,
                                     LayoutGeometry::of(Layout::HStrip, strip.width, strip.height));
                   }},
        env.source);
    for (Layout to : allLayouts()) {
      const auto size = layoutSizeForFace(to, 64);
      const LayoutGeometry tg = LayoutGeometry::of(to, size[0], size[1]);
      const Image out = convertLayout(env, tg);
      const PairErrors e = measure(probe, out, tg, to == Layout::MirrorBall, sourceEnergy);
      const std::string pair = std::string(name) + " -> " + std::string(layoutName(to));
      EXPECT_LT(e.smoothRms, 3e-3) << pair;
      EXPECT_LT(e.smoothMax, 3e-2) << pair;
      EXPECT_LT(e.energy, 5e-3) << pair;
      EXPECT_LT(e.centroidTexels, 0.5) << pair;
    }
  }
  // Every layout into a cube map.
  for (Layout from : allLayouts()) {
    const LayoutGeometry sg = sourceGeometry(from);
    const Image source = test::renderLayout(probe, sg);
    const Cubemap out = convertToCubemap({source, sg}, 64);
    const Image strip = packCubeLayout(out, Layout::HStrip);
    const PairErrors e =
        measure(probe, strip, LayoutGeometry::of(Layout::HStrip, strip.width, strip.height),
                from == Layout::MirrorBall, energyOf(source, sg));
    EXPECT_LT(e.smoothRms, 3e-3) << layoutName(from) << " -> cubemap";
    EXPECT_LT(e.energy, 5e-3) << layoutName(from) << " -> cubemap";
    EXPECT_LT(e.centroidTexels, 0.5) << layoutName(from) << " -> cubemap";
  }
}

void expectDirection(const LayoutGeometry& g, double x, double y, Vec3 want, const char* what) {
  const auto d = pixelToDirection(g, x, y);
  ASSERT_TRUE(d) << what;
  EXPECT_LT(angleBetween(*d, want), 1e-6)
      << what << ": got (" << d->x << ", " << d->y << ", " << d->z << ")";
  const auto p = directionToPixel(g, want);
  EXPECT_NEAR(p[0], x, 1e-4) << what;
  EXPECT_NEAR(p[1], y, 1e-4) << what;
}

TEST(Convention, LatLongCentreLooksForwardAndTurnsRight) {
  const auto g = LayoutGeometry::of(Layout::LatLong, 400, 200);
  expectDirection(g, 200, 100, {0, 0, -1}, "centre");
  expectDirection(g, 300, 100, {1, 0, 0}, "three quarters across");
  expectDirection(g, 100, 100, {-1, 0, 0}, "one quarter across");
  EXPECT_LT(angleBetween(*pixelToDirection(g, 0, 100), {0, 0, 1}),
            1e-9);                                      // left edge: straight back
  EXPECT_GT(pixelToDirection(g, 200, 0.5)->y, 0.9999);  // top row: zenith
  // Pixel centres: pixel 0's centre is half a pixel from the edge (the cmft offset).
  const auto first = pixelToDirection(g, 0.5, 100);
  EXPECT_NEAR(std::atan2(first->x, -first->z), -3.14159265358979 + 3.14159265358979 / 400, 1e-9);
}

TEST(Convention, DiscsLookForwardAtTheCentreAndBackAtTheRim) {
  const auto a = LayoutGeometry::of(Layout::Angular, 200, 200);
  expectDirection(a, 100, 100, {0, 0, -1}, "angular centre");
  expectDirection(a, 150, 100, {1, 0, 0}, "angular half radius right");
  expectDirection(a, 100, 50, {0, 1, 0}, "angular half radius up");
  EXPECT_GT(pixelToDirection(a, 199.999, 100)->z, 0.9999);  // the rim looks straight back
  const auto b = LayoutGeometry::of(Layout::MirrorBall, 200, 200);
  const double r45 = 100 * std::sin(3.14159265358979 / 4);  // 90 degrees from forward
  expectDirection(b, 100 + r45, 100, {1, 0, 0}, "ball right");
  expectDirection(b, 100, 100 - r45, {0, 1, 0}, "ball up");
  EXPECT_FALSE(pixelToDirection(b, 1, 1));  // outside the disc
}

TEST(Convention, CrossesUnfoldRoundTheForwardFace) {
  const auto v = LayoutGeometry::of(Layout::VCross, 300, 400);
  expectDirection(v, 150, 150, {0, 0, -1}, "vcross centre: forward");
  expectDirection(v, 150, 50, {0, 1, 0}, "vcross top: up");
  expectDirection(v, 50, 150, {-1, 0, 0}, "vcross left");
  expectDirection(v, 250, 150, {1, 0, 0}, "vcross right");
  expectDirection(v, 150, 250, {0, -1, 0}, "vcross below: down");
  expectDirection(v, 150, 350, {0, 0, 1}, "vcross bottom: back");
  // The up face's lower edge meets the forward face; the back face hangs upside down.
  EXPECT_LT(pixelToDirection(v, 150, 99)->z, 0);
  EXPECT_LT(pixelToDirection(v, 150, 301)->y, 0);  // back face's top edge meets the down face
  EXPECT_LT(pixelToDirection(v, 101, 350)->x, 0);  // its left edge is on the -X side
  EXPECT_FALSE(pixelToDirection(v, 50, 50));
  const auto h = LayoutGeometry::of(Layout::HCross, 400, 300);
  expectDirection(h, 350, 150, {0, 0, 1}, "hcross right end: back");
  EXPECT_GT(pixelToDirection(h, 301, 150)->x, 0);  // back face's left edge meets +X
}

// OpenEXR's cube as ImfEnvmap.h draws it, which is how exrenvmap reads and writes it (through
// CubeMap::pixelPosition; docs/layouts.md states the rule checked here): faces +X -X +Y -Y +Z -Z
// top to bottom, first and last texel centres on the face edges, and each face's corner texels
// looking at the cube corners the header's picture labels (vertex v at x = v & 1 ? + : -,
// y = v & 2 ? + : -, z = v & 4 ? + : -). Not the face's positionInFace axes as they stand: five
// faces are turned or flipped from those (-Y alone is not).
TEST(Convention, OpenExrCubeFollowsImfEnvmapsPicture) {
  const int n = 64;
  const auto g = LayoutGeometry::of(Layout::Cube, n, 6 * n);
  struct Face {
    const char* name;
    Vec3 normal, topLeft, topRight, bottomLeft;
  };
  const std::array<Face, 6> faces = {{
      {"+X", {1, 0, 0}, {1, 1, -1}, {1, 1, 1}, {1, -1, -1}},     // 3 7 / 1 5: z to the right, y up
      {"-X", {-1, 0, 0}, {-1, 1, 1}, {-1, 1, -1}, {-1, -1, 1}},  // 6 2 / 4 0: -z to the right, y up
      {"+Y", {0, 1, 0}, {-1, 1, 1}, {1, 1, 1}, {-1, 1, -1}},  // 6 7 / 2 3: x to the right, -z down
      {"-Y", {0, -1, 0}, {-1, -1, -1}, {1, -1, -1}, {-1, -1, 1}},  // 0 1 / 4 5: x to the right, z
                                                                   // down
      {"+Z", {0, 0, 1}, {1, 1, 1}, {-1, 1, 1}, {1, -1, 1}},  // 7 6 / 5 4: -x to the right, y up
      {"-Z", {0, 0, -1}, {-1, 1, -1}, {1, 1, -1}, {-1, -1, -1}},  // 2 3 / 0 1: x to the right, y up
  }};
  for (int f = 0; f < 6; ++f) {
    const Face& face = faces[f];
    const double top = f * n + 0.5, bottom = (f + 1) * n - 0.5;
    expectDirection(g, 0.5 * n, f * n + 0.5 * n, face.normal, face.name);
    for (const auto& [x, y, want, where] :
         {std::tuple{0.5, top, face.topLeft, "top left"},
          std::tuple{n - 0.5, top, face.topRight, "top right"},
          std::tuple{0.5, bottom, face.bottomLeft, "bottom left"}}) {
      const auto d = pixelToDirection(g, x, y);
      ASSERT_TRUE(d);
      EXPECT_LT(angleBetween(*d, want), 1e-6)
          << face.name << " " << where << ": got (" << d->x << ", " << d->y << ", " << d->z << ")";
    }
    // pixelToDirection and directionToPixel (CubeMap::pixelPosition) are each other's inverse
    // everywhere on the face, not only at its centre.
    for (const auto& [x, y] :
         {std::pair{0.2 * n, f * n + 0.35 * n}, std::pair{0.8 * n, f * n + 0.1 * n},
          std::pair{0.6 * n, f * n + 0.9 * n}}) {
      const auto p = directionToPixel(g, *pixelToDirection(g, x, y));
      EXPECT_NEAR(p[0], x, 1e-3) << face.name;
      EXPECT_NEAR(p[1], y, 1e-3) << face.name;
    }
  }
}

// The OpenGL cube map table (sc, tc, ma per face), written out here independently.
TEST(Convention, CubemapFacesFollowTheOpenGLTable) {
  struct Row {
    CubeFace face;
    Vec3 d;
    double s, t;
  };
  // Direction (x, y, z) with |major| = 1: s = (sc + 1) / 2, t = (tc + 1) / 2.
  const double x = 0.3, y = -0.2;
  const std::vector<Row> rows = {
      {CubeFace::PosX, {1, y, x}, (-x + 1) / 2, (-y + 1) / 2},   // sc = -z, tc = -y
      {CubeFace::NegX, {-1, y, x}, (x + 1) / 2, (-y + 1) / 2},   // sc = +z, tc = -y
      {CubeFace::PosY, {x, 1, y}, (x + 1) / 2, (y + 1) / 2},     // sc = +x, tc = +z
      {CubeFace::NegY, {x, -1, y}, (x + 1) / 2, (-y + 1) / 2},   // sc = +x, tc = -z
      {CubeFace::PosZ, {x, y, 1}, (x + 1) / 2, (-y + 1) / 2},    // sc = +x, tc = -y
      {CubeFace::NegZ, {x, y, -1}, (-x + 1) / 2, (-y + 1) / 2},  // sc = -x, tc = -y
  };
  for (const Row& r : rows) {
    CubeFace f;
    double s, t;
    cubeFaceCoordinates(r.d, f, s, t);
    EXPECT_EQ(f, r.face);
    EXPECT_NEAR(s, r.s, 1e-12) << cubeFaceName(r.face);
    EXPECT_NEAR(t, r.t, 1e-12) << cubeFaceName(r.face);
    EXPECT_LT(angleBetween(cubeDirection(f, s, t), r.d), 1e-9);
  }
}

// Each face of a cube map a different constant: every layout must put each constant where its
// face's directions are (catches swapped or flipped faces). Texels near a face boundary blend
// two faces and are skipped.
TEST(Convert, ConstantFacesLandWhereTheirDirectionsAre) {
  Cubemap cube(32, 4);
  for (int f = 0; f < 6; ++f)
    for (std::size_t i = 0; i < cube.faces[f].pixelCount(); ++i) {
      float* p = cube.faces[f].pixels.data() + 4 * i;
      p[0] = static_cast<float>(f + 1);
      p[1] = static_cast<float>(10 * (f + 1));
      p[2] = 1;
      p[3] = 1;
    }
  const Environment env(cube);
  for (Layout to : allLayouts()) {
    const auto size = layoutSizeForFace(to, 32);
    const LayoutGeometry g = LayoutGeometry::of(to, size[0], size[1]);
    const Image out = convertLayout(env, g);
    int checked = 0, wrong = 0;
    for (int y = 0; y < g.height; ++y)
      for (int x = 0; x < g.width; ++x) {
        const auto d = pixelToDirection(g, x + 0.5, y + 0.5);
        if (!d) continue;
        const double m[3] = {std::abs(d->x), std::abs(d->y), std::abs(d->z)};
        const double big = std::max({m[0], m[1], m[2]});
        const double second = m[0] + m[1] + m[2] - big - std::min({m[0], m[1], m[2]});
        if (second > 0.8 * big) continue;
        if (to == Layout::MirrorBall && d->z > 0.75) continue;  // rim: one texel spans many faces
        CubeFace f;
        double s, t;
        cubeFaceCoordinates(*d, f, s, t);
        ++checked;
        if (std::abs(out.pixel(x, y)[0] - (static_cast<int>(f) + 1)) > 1e-3) ++wrong;
      }
    EXPECT_GT(checked, 100) << layoutName(to);
    EXPECT_EQ(wrong, 0) << layoutName(to) << ": " << wrong << " of " << checked
                        << " texels hold another face";
  }
}

TEST(Convert, CrossesAndStripsRepackExactly) {
  const AnalyticProbe probe;
  const auto g = LayoutGeometry::of(Layout::VCross, 3 * 24, 4 * 24);
  const Image cross = test::renderLayout(probe, g, 2);
  const Cubemap cube = unpackCubeLayout(cross, Layout::VCross);
  const Image back = packCubeLayout(cube, Layout::VCross);
  ASSERT_EQ(back.pixels.size(), cross.pixels.size());
  EXPECT_EQ(back.pixels, cross.pixels);
  Environment env{cross, g};
  for (Layout to : {Layout::HCross, Layout::HStrip, Layout::VCross}) {
    const auto s = layoutSizeForFace(to, 24);
    const Image other = convertLayout(env, LayoutGeometry::of(to, s[0], s[1]));
    Environment again{other, LayoutGeometry::of(to, s[0], s[1])};
    const Image round = convertLayout(again, g);
    for (std::size_t i = 0; i < cross.pixels.size(); ++i)
      ASSERT_EQ(round.pixels[i], cross.pixels[i]) << layoutName(to) << " sample " << i;
  }
}

TEST(Convert, RotationMovesTheSun) {
  AnalyticProbe probe;
  probe.sun = {0, 0, -1};
  const auto g = LayoutGeometry::of(Layout::LatLong, 256, 128);
  const Image source = test::renderLayout(probe, g);
  Environment env{source, g};
  ConvertOptions options;
  options.rotation = Rotation::fromYawPitchRoll(90, 0, 0);  // forward content moves to -X
  const Image out = convertLayout(env, g, options);
  const auto p = directionToPixel(g, {-1, 0, 0});
  EXPECT_GT(out.pixel(static_cast<int>(p[0]), static_cast<int>(p[1]))[1], 100);
  const auto q = directionToPixel(g, {0, 0, -1});
  EXPECT_LT(out.pixel(static_cast<int>(q[0]), static_cast<int>(q[1]))[1], 3);
  const Rotation pitch = Rotation::fromYawPitchRoll(0, 90, 0);
  const Vec3 up = pitch.apply({0, 0, -1});
  EXPECT_NEAR(up.y, 1, 1e-12);
  const Rotation roll = Rotation::fromYawPitchRoll(0, 0, 90);
  const Vec3 right = roll.apply({0, 1, 0});  // clockwise looking forward: up goes right
  EXPECT_NEAR(right.x, 1, 1e-12);
}

TEST(Convert, InvalidPixelsAreCountedAndNeverReachTheOutput) {
  const AnalyticProbe probe;
  const auto g = LayoutGeometry::of(Layout::LatLong, 64, 32);
  Image source = test::renderLayout(probe, g, 1);
  source.at(3, 3, 0) = -5;
  source.at(4, 3, 1) = std::numeric_limits<float>::quiet_NaN();
  source.at(5, 3, 2) = std::numeric_limits<float>::infinity();
  source.at(6, 3, 2) = -std::numeric_limits<float>::infinity();
  Environment env{source, g};
  ConvertReport report;
  const Image out = convertLayout(env, g, {}, &report);
  EXPECT_EQ(report.negativeSamples, 1u);
  EXPECT_EQ(report.nanSamples, 1u);
  EXPECT_EQ(report.infSamples, 2u);
  for (float v : out.pixels) ASSERT_TRUE(std::isfinite(v) && v >= 0) << v;
  EXPECT_EQ(source.at(3, 3, 0), -5) << "the caller's image is not modified";
  ConvertOptions keep;
  keep.invalid = InvalidPixels::Keep;
  const Image kept = convertLayout(env, g, keep);
  EXPECT_LT(kept.at(3, 3, 0), 0);
}

TEST(Convert, ResultDoesNotDependOnTheThreadCount) {
  const AnalyticProbe probe;
  const auto g = LayoutGeometry::of(Layout::LatLong, 256, 128);
  const Image source = test::renderLayout(probe, g, 1);
  Environment env{source, g};
  const Cubemap a = convertToCubemap(env, 40, {}, nullptr, 1),
                b = convertToCubemap(env, 40, {}, nullptr, 5);
  for (int f = 0; f < 6; ++f) EXPECT_EQ(a.faces[f].pixels, b.faces[f].pixels);
}

// A sun of one source texel (0.7 degrees in a 512-wide lat-long), 1e5 over the sky, into faces
// 2.5, 5 and 10 source texels wide, in several orientations. Filtered samples one source texel
// apart keep its energy to within the ripple of sampling a bilinear tent at that spacing (a few
// per cent for one texel, measured 0.3 .. 4.6 %); a sun three texels wide keeps it to 1 %. One
// bilinear tap per texel, without filtering, loses or doubles such a sun (measured below).
struct SunCase {
  Image source;
  LayoutGeometry geometry;
  std::array<double, 3> energy;
};

SunCase sunCase(double radiusDegrees) {
  AnalyticProbe probe;
  probe.sunRadius = radiusDegrees * 3.14159265358979 / 180;
  probe.sunValue = 1e5;
  SunCase c{Image(), LayoutGeometry::of(Layout::LatLong, 512, 256), {}};
  c.source = test::renderLayout(probe, c.geometry, 6);
  c.energy = energyOf(c.source, c.geometry);
  return c;
}

double sunEnergyRatio(const SunCase& c, int face, double yaw, const ConvertOptions& base) {
  Environment env{c.source, c.geometry};
  const auto s = layoutSizeForFace(Layout::HStrip, face);
  const LayoutGeometry tg = LayoutGeometry::of(Layout::HStrip, s[0], s[1]);
  ConvertOptions o = base;
  o.rotation = Rotation::fromYawPitchRoll(yaw, 0.7 * yaw, 0);
  return energyOf(convertLayout(env, tg, o), tg)[1] / c.energy[1];
}

// A sun of one source texel (0.7 degrees in a 512-wide lat-long), 1e5 over the sky, into faces
// 2.5, 5 and 10 source texels wide, in several orientations. Filtered samples one source texel
// apart keep its energy to within the ripple of sampling a bilinear tent at that spacing (a few
// per cent for a single texel: measured up to 3.5 %); a sun three texels wide keeps it to about
// 1 %. One bilinear tap per texel, without filtering, loses or multiplies such a sun.
TEST(Convert, SmallSunKeepsItsEnergyWhenDownsampled) {
  const SunCase small = sunCase(0.35), wide = sunCase(1.05);
  double worstFiltered = 0, worstWide = 0, worstUnfiltered = 0;
  ConvertOptions unfiltered;
  unfiltered.filter = false;
  for (int face : {64, 32, 16})
    for (double yaw : {0.0, 0.3, 0.7, 1.1}) {
      worstFiltered = std::max(worstFiltered, std::abs(sunEnergyRatio(small, face, yaw, {}) - 1));
      worstWide = std::max(worstWide, std::abs(sunEnergyRatio(wide, face, yaw, {}) - 1));
      worstUnfiltered =
          std::max(worstUnfiltered, std::abs(sunEnergyRatio(small, face, yaw, unfiltered) - 1));
    }
  std::printf("sun energy error: one texel %.4f, three texels %.4f, one texel unfiltered %.4f\n",
              worstFiltered, worstWide, worstUnfiltered);
  EXPECT_LT(worstFiltered, 0.06);
  EXPECT_LT(worstWide, 0.015);
  EXPECT_GT(worstUnfiltered, 0.2)
      << "the unfiltered control should show the aliasing the filter prevents";
}

// The real probes through a cube map and back. To the cube at the default face size, the
// solid-angle integral is kept within 0.5 % (the bound). The round trip goes through
// faces twice the default (finer than the source, so what it measures is the mapping and the
// filtering back, not the detail a coarser cube must drop): energy within 1 % (bilinear
// magnification ripples for single-texel lamps: measured up to 0.7 %), and the per-texel
// relative error's median and 90th percentile (robust to the suns, whose texels dominate an RMS)
// within 1.5x of what was measured, printed below.
TEST(Convert, RealProbesRoundTripThroughACubeMap) {
  const std::filesystem::path dir = test::sharedData() / "probes";
  std::vector<std::pair<std::filesystem::path, Layout>> files;
  for (const char* n : {"city", "forest", "lobby", "night", "studio", "sunset"})
    files.push_back({dir / "latlong" / (std::string(n) + ".exr"), Layout::LatLong});
  for (const char* n : {"grace_cross", "rnl_cross", "stpeters_cross"})
    files.push_back({dir / "cross" / (std::string(n) + ".hdr"), Layout::VCross});
  for (const auto& [path, layout] : files) {
    Image source = readImage(path);
    const LayoutGeometry g = LayoutGeometry::of(layout, source.width, source.height);
    prepareSource(source, g, InvalidPixels::Clamp, nullptr);
    Environment env{source, g};
    env.prepared = true;
    const Cubemap cube = convertToCubemap(env, defaultFaceSize(env));
    const Cubemap fine = convertToCubemap(env, 2 * defaultFaceSize(env));
    const Environment cubeEnv(fine);
    const LayoutGeometry back =
        layout == Layout::VCross ? LayoutGeometry::of(Layout::LatLong, 4 * cube.size, 2 * cube.size)
                                 : g;
    const Image there = packCubeLayout(cube, Layout::HStrip);
    const auto hs = LayoutGeometry::of(Layout::HStrip, there.width, there.height);
    const auto e0 = energyOf(source, g), e1 = energyOf(there, hs);
    for (int k = 0; k < 3; ++k)
      EXPECT_NEAR(e1[k] / e0[k], 1.0, 5e-3) << path.filename() << " to cube, channel " << k;
    if (layout == Layout::VCross)
      continue;  // a cross's round trip is the exact copy tested elsewhere
    const Image round = convertLayout(cubeEnv, back);
    const auto e2 = energyOf(round, back);
    for (int k = 0; k < 3; ++k)
      EXPECT_NEAR(e2[k] / e0[k], 1.0, 1e-2) << path.filename() << " round trip, channel " << k;
    std::vector<double> rel;
    for (std::size_t i = 0; i < source.pixelCount(); ++i) {
      const double a = source.pixels[i * source.channels + 1], b = round.pixels[i * 4 + 1];
      if (a > 1e-4) rel.push_back(std::abs(b - a) / a);
    }
    std::sort(rel.begin(), rel.end());
    const double median = rel[rel.size() / 2], p90 = rel[rel.size() * 9 / 10];
    std::printf("%-12s round trip through %d faces: median %.4f, 90th %.4f, energy %+.4f\n",
                path.filename().c_str(), fine.size, median, p90, e2[1] / e0[1] - 1);
    // Measured (median, 90th): city 0.0072 0.075, forest 0.081 0.44 (foliage at the texel
    // scale, which bilinear up and filtering down blur), lobby 0.0047 0.046, night 0.024 0.13,
    // studio 0.0096 0.12, sunset 0.0081 0.086.
    const std::map<std::string, std::pair<double, double>> measured = {
        {"city.exr", {0.0072, 0.075}},  {"forest.exr", {0.081, 0.44}},
        {"lobby.exr", {0.0047, 0.046}}, {"night.exr", {0.024, 0.13}},
        {"studio.exr", {0.0096, 0.12}}, {"sunset.exr", {0.0081, 0.086}}};
    const auto [m, q] = measured.at(path.filename().string());
    EXPECT_LT(median, 1.5 * m) << path.filename();
    EXPECT_LT(p90, 1.5 * q) << path.filename();
  }
}

TEST(Convert, FindsAMirrorBallInAnUncroppedPhoto) {
  // A rendered ball pasted into a larger frame over a dim gradient, off centre.
  const AnalyticProbe probe;
  const auto bg = LayoutGeometry::of(Layout::MirrorBall, 180, 180);
  const Image ball = test::renderLayout(probe, bg, 2);
  Image photo(400, 300, 3);
  for (int y = 0; y < photo.height; ++y)
    for (int x = 0; x < photo.width; ++x)
      for (int k = 0; k < 3; ++k) photo.at(x, y, k) = 0.05f + 0.1f * x / photo.width;
  const int ox = 150, oy = 70;
  for (int y = 0; y < 180; ++y)
    for (int x = 0; x < 180; ++x)
      if (ball.at(x, y, 3) > 0)
        for (int k = 0; k < 3; ++k) photo.at(ox + x, oy + y, k) = ball.at(x, y, k);
  const Circle c = findMirrorBall(photo, "photo");
  std::printf("ball found at %.1f, %.1f radius %.1f (true 240, 160, 90)\n", c.cx, c.cy, c.radius);
  EXPECT_NEAR(c.cx, ox + 90, 3);
  EXPECT_NEAR(c.cy, oy + 90, 3);
  EXPECT_NEAR(c.radius, 90, 3);
  const Image flat(64, 64, 3);
  EXPECT_THROW(findMirrorBall(flat, "flat"), Error);
}

TEST(Convert, DefaultSizesFollowTheSourceResolution) {
  Image latlong(2048, 1024, 3), cross(768, 1024, 3), angular(900, 900, 3);
  EXPECT_EQ(defaultFaceSize({latlong, LayoutGeometry::of(Layout::LatLong, 2048, 1024)}), 512);
  EXPECT_EQ(defaultFaceSize({cross, LayoutGeometry::of(Layout::VCross, 768, 1024)}), 256);
  EXPECT_EQ(defaultFaceSize({angular, LayoutGeometry::of(Layout::Angular, 900, 900)}),
            288);  // 900/pi
}

TEST(Convert, ShapesThatDoNotFitTheLayoutAreRefused) {
  EXPECT_THROW(LayoutGeometry::of(Layout::LatLong, 300, 200), Error);
  EXPECT_THROW(LayoutGeometry::of(Layout::VCross, 300, 300), Error);
  EXPECT_THROW(LayoutGeometry::of(Layout::HStrip, 600, 90), Error);
  EXPECT_THROW(LayoutGeometry::of(Layout::Angular, 300, 200), Error);
  try {
    LayoutGeometry::of(Layout::VCross, 300, 300);
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("does not fit vcross"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace probe
