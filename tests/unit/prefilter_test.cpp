// GGX prefiltering (lighting/prefilter.h) against the brute-force sum over every source texel, on
// analytic probes (a uniform sky, a sky with a 4 degree sun 10^5 over it, a single hot texel) and
// a shared lat-long, at every level; a uniform sky stays uniform; the result does not depend on
// the thread count.
#include "probe/lighting/prefilter.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <functional>
#include <glm/geometric.hpp>
#include <numbers>
#include <string>

#include "probe/core/error.h"
#include "probe/core/image_io.h"
#include "probe/layout/convert.h"
#include "support/ibl_reference.h"
#include "support/paths.h"

namespace probe {
namespace {

Cubemap sky(int size, const std::function<void(const Vec3&, float*)>& radiance) {
  Cubemap cube(size, 3);
  for (int f = 0; f < 6; ++f)
    for (int y = 0; y < size; ++y)
      for (int x = 0; x < size; ++x)
        radiance(glm::normalize(
                     cubeDirection(static_cast<CubeFace>(f), (x + 0.5) / size, (y + 0.5) / size)),
                 cube.faces[f].pixel(x, y));
  return cube;
}

// Every level against the brute-force sum.
std::vector<test::LevelError> againstReference(const Cubemap& source,
                                               const std::vector<Cubemap>& chain) {
  std::vector<test::LevelError> out;
  for (std::size_t l = 1; l < chain.size(); ++l)
    out.push_back(test::levelAgainstReference(
        source, chain[l], prefilterRoughness(static_cast<int>(l), static_cast<int>(chain.size()))));
  return out;
}

void expectNearReference(const std::string& name, const Cubemap& source) {
  const std::vector<Cubemap> chain = prefilterGgx(source);
  ASSERT_EQ(chain.size(), static_cast<std::size_t>(std::log2(source.size)) + 1);
  const std::vector<test::LevelError> errors = againstReference(source, chain);
  for (std::size_t l = 0; l < errors.size(); ++l) {
    std::printf("%s level %zu (roughness %.3f, %d texels): relative RMS %.5f, worst texel %.5f\n",
                name.c_str(), l + 1,
                prefilterRoughness(static_cast<int>(l + 1), static_cast<int>(chain.size())),
                chain[l + 1].size, errors[l].rms, errors[l].worst);
    // Issue 13's bar is 1 % relative RMS and no texel off by more than 5 %. Measured here at the
    // default tolerance: at most 0.28 % and 1.9 %. Without the groups' second-order spread term:
    // up to 0.93 % and 3.6 %; without opening hot groups on the horizon: worst texels 3.8 %;
    // without the luminance-weighted directions (a sun taken at its group's centre): up to 8.8 %
    // and 45 %. The bounds, 0.4 % and 2.5 %, fail each of those.
    EXPECT_LT(errors[l].rms, 0.004) << name << " level " << l + 1;
    EXPECT_LT(errors[l].worst, 0.025) << name << " level " << l + 1;
  }
}

TEST(Prefilter, AUniformSkyStaysUniformAtEveryRoughness) {
  const Cubemap uniform =
      sky(32, [](const Vec3&, float* c) { c[0] = 1.0f, c[1] = 0.5f, c[2] = 0.25f; });
  const std::vector<Cubemap> chain = prefilterGgx(uniform);
  double worst = 0;
  for (const Cubemap& level : chain)
    for (const Image& face : level.faces)
      for (std::size_t p = 0; p < face.pixelCount(); ++p) {
        worst = std::max(worst, std::abs(face.pixels[p * 4] - 1.0));
        worst = std::max(worst, std::abs(face.pixels[p * 4 + 1] - 0.5) * 2);
        worst = std::max(worst, std::abs(face.pixels[p * 4 + 2] - 0.25) * 4);
        EXPECT_EQ(face.pixels[p * 4 + 3], 1.0f);
      }
  std::printf("uniform sky: worst relative deviation %.3g\n", worst);
  EXPECT_LT(worst, 1e-5) << "float rounding only: the weights' sum is made like the radiance's";
}

TEST(Prefilter, ASunTenToTheFiveOverTheSkyIsNeitherLostNorSpread) {
  // A 4 degree sun (angular diameter) 10^5 over a sky that brightens towards the zenith.
  const Vec3 sun = glm::normalize(Vec3(0.3, 0.6, -0.5));
  const Cubemap source = sky(32, [&](const Vec3& d, float* c) {
    const float base = static_cast<float>(0.5 + 0.5 * d.y);
    const bool inSun = glm::dot(d, sun) > std::cos(2.0 * std::numbers::pi / 180);
    c[0] = c[1] = c[2] = inSun ? 1e5f : base;
  });
  expectNearReference("sun", source);
}

TEST(Prefilter, ASingleHotTexel) {
  Cubemap source = sky(32, [](const Vec3&, float* c) { c[0] = c[1] = c[2] = 0.1f; });
  float* hot = source.faces[4].pixel(11, 20);
  hot[0] = hot[1] = hot[2] = 1e4f;
  expectNearReference("hot texel", source);
}

// A lamp 50 x over a dim sky: hot (over 10 x the sphere's mean), but on a texel's horizon all it
// can add is a small share of what the texel sees in its lobe.
Cubemap lampOverSky(int size) {
  const Vec3 lamp = glm::normalize(Vec3(-0.4, 0.5, 0.7));
  return sky(size, [&](const Vec3& d, float* c) {
    const bool inLamp = glm::dot(d, lamp) > std::cos(15.0 * std::numbers::pi / 180);
    c[0] = c[1] = c[2] = inLamp ? 50.0f : static_cast<float>(0.5 + 0.5 * d.y);
  });
}

TEST(Prefilter, ALampOnTheHorizonOfDimTexels) { expectNearReference("lamp", lampOverSky(32)); }

TEST(Prefilter, AHotGroupOnTheHorizonIsOpenedOnlyAsFarAsItCanMatter) {
  // A texel's horizon crossing a hot group need not walk the group down to its texels, however
  // little it could add there: at roughness 0.14 (alpha 0.02) the kernel at 45 degrees is 1e-3 of
  // its peak. The group is opened only while what it can add is over 1e-3 of what the texel sums
  // in its lobe (Walk::sum). The groups summed per texel, without the lamp and with it.
  const int size = 128;
  const Cubemap plain = sky(size, [](const Vec3& d, float* c) {
    c[0] = c[1] = c[2] = static_cast<float>(0.5 + 0.5 * d.y);
  });
  PrefilterReport withoutLamp, withLamp;
  PrefilterOptions options;
  prefilterGgx(plain, options, &withoutLamp);
  prefilterGgx(lampOverSky(size), options, &withLamp);
  const double ratio = withLamp.levels[1].groupsPerTexel / withoutLamp.levels[1].groupsPerTexel;
  std::printf(
      "level 1 (roughness %.2f): %.1f groups per texel without the lamp, %.1f with it (x %.3f)\n",
      withLamp.levels[1].roughness, withoutLamp.levels[1].groupsPerTexel,
      withLamp.levels[1].groupsPerTexel, ratio);
  // Measured: x 1.001. Opening every hot horizon group down to its texels (kHorizonShare 0, the
  // old rule): x 1.060. The counts are exact (no timing), so the bound can sit between.
  EXPECT_LT(ratio, 1.03);
}

TEST(Prefilter, ASharedLatLongAtEveryLevel) {
  const Image probe = readImage(test::sharedData() / "probes/latlong/studio.exr");
  const Cubemap cube = convertToCubemap(
      Environment(probe, LayoutGeometry::of(Layout::LatLong, probe.width, probe.height)), 32);
  expectNearReference("studio", cube);
}

TEST(Prefilter, TheResultDoesNotDependOnTheThreadCount) {
  const Image probe = readImage(test::sharedData() / "probes/latlong/city.exr");
  const Cubemap cube = convertToCubemap(
      Environment(probe, LayoutGeometry::of(Layout::LatLong, probe.width, probe.height)), 32);
  const auto a = prefilterGgx(cube, {}, nullptr, 1), b = prefilterGgx(cube, {}, nullptr, 2);
  ASSERT_EQ(a.size(), b.size());
  for (std::size_t l = 0; l < a.size(); ++l)
    for (int f = 0; f < 6; ++f)
      EXPECT_EQ(a[l].faces[f].pixels, b[l].faces[f].pixels) << "level " << l;
}

TEST(Prefilter, RefusesWhatItCannotFilter) {
  EXPECT_THROW(prefilterGgx(Cubemap(24, 3)), Error);
  EXPECT_THROW(prefilterGgx(Cubemap(16, 1)), Error);
  PrefilterOptions many;
  many.levels = 6;
  EXPECT_THROW(prefilterGgx(Cubemap(16, 3), many), Error);
}

}  // namespace
}  // namespace probe
