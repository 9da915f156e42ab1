// Spherical harmonics (lighting/sh.h): the basis is orthonormal and in the stated order and
// convention, the radiance coefficients match a numerical integration over the lat-long itself,
// and the irradiance from 9 coefficients is within Ramamoorthi & Hanrahan's few percent of the
// irradiance summed directly, on the shared probes.
#include "probe/lighting/sh.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <glm/geometric.hpp>
#include <string>
#include <vector>

#include "probe/core/error.h"
#include "probe/core/image_io.h"
#include "probe/layout/convert.h"
#include "probe/layout/directions.h"
#include "support/paths.h"

namespace probe {
namespace {

Cubemap cubeOf(const Image& latlong, int size) {
  return convertToCubemap(
      Environment(latlong, LayoutGeometry::of(Layout::LatLong, latlong.width, latlong.height)),
      size);
}

TEST(SphericalHarmonics, TheBasisIsOrthonormalInTheStatedOrder) {
  // Each basis function as a probe: its projection is 1 on itself and 0 elsewhere.
  constexpr int kSize = 64;
  for (int i = 0; i < 9; ++i) {
    Cubemap cube(kSize, 3);
    for (int f = 0; f < 6; ++f)
      for (int y = 0; y < kSize; ++y)
        for (int x = 0; x < kSize; ++x) {
          const Vec3 d = glm::normalize(
              cubeDirection(static_cast<CubeFace>(f), (x + 0.5) / kSize, (y + 0.5) / kSize));
          float* c = cube.faces[f].pixel(x, y);
          c[0] = c[1] = c[2] = static_cast<float>(shBasis(3, d)[i]);
        }
    const SphericalHarmonics sh = projectSh(cube);
    for (int j = 0; j < 9; ++j)
      EXPECT_NEAR(sh.coefficients[j][0], i == j ? 1.0 : 0.0, 2e-3)
          << "basis " << i << " projected on " << j;
  }
  // The order and signs: (1,-1) is y, (1,0) z, (1,1) x.
  const auto b = shBasis(3, Vec3(0.6, 0.0, 0.8));
  EXPECT_NEAR(b[1], 0.0, 1e-12);
  EXPECT_NEAR(b[2], 0.488603 * 0.8, 1e-12);
  EXPECT_NEAR(b[3], 0.488603 * 0.6, 1e-12);
  EXPECT_NEAR(b[7], 1.092548 * 0.6 * 0.8, 1e-12);
  EXPECT_THROW(shBasis(4, Vec3(0, 1, 0)), Error);
}

TEST(SphericalHarmonics, RadianceCoefficientsMatchNumericalIntegration) {
  for (const char* name : {"city", "studio", "sunset"}) {
    const Image probe =
        readImage(test::sharedData() / "probes/latlong" / (std::string(name) + ".exr"));
    // The numerical integration, written out here: every lat-long pixel at its centre direction
    // with its exact solid angle (the band of latitudes it spans, over its share of longitude).
    double direct[9][3] = {};
    const double pi = std::numbers::pi;
    for (int y = 0; y < probe.height; ++y) {
      const double top = pi / 2 - pi * y / probe.height,
                   bottom = pi / 2 - pi * (y + 1) / probe.height;
      const double w = (std::sin(top) - std::sin(bottom)) * 2 * pi / probe.width;
      const double lat = 0.5 * (top + bottom);
      for (int x = 0; x < probe.width; ++x) {
        // Longitude 0 looks forward (-Z) at the centre column, increasing to the right (+X).
        const double lon = 2 * pi * ((x + 0.5) / probe.width - 0.5);
        const Vec3 d(std::cos(lat) * std::sin(lon), std::sin(lat), -std::cos(lat) * std::cos(lon));
        const auto basis = shBasis(3, d);
        for (int i = 0; i < 9; ++i)
          for (int k = 0; k < 3; ++k) direct[i][k] += w * basis[i] * probe.pixel(x, y)[k];
      }
    }
    const SphericalHarmonics own = projectShLatLong(probe);
    const SphericalHarmonics cube = projectSh(cubeOf(probe, probe.width / 4));
    double worstOwn = 0, worstCube = 0;
    for (int i = 0; i < 9; ++i)
      for (int k = 0; k < 3; ++k) {
        worstOwn = std::max(
            worstOwn, std::abs(own.coefficients[i][k] - direct[i][k]) / std::abs(direct[0][k]));
        worstCube = std::max(
            worstCube, std::abs(cube.coefficients[i][k] - direct[i][k]) / std::abs(direct[0][k]));
      }
    std::printf(
        "%s: against the numerical integration, worst coefficient off by %.5f %% of L00 from the "
        "lat-long's "
        "own pixels, %.3f %% from its %d-texel cube map\n",
        name, 100 * worstOwn, 100 * worstCube, probe.width / 4);
    // Issue 13: within 0.5 %. From the file's own pixels the sums are the same up to rounding;
    // through a cube map, resampling moves bright lamps' energy by up to about 1 %.
    EXPECT_LT(worstOwn, 1e-5) << name;
    EXPECT_LT(worstCube, 0.02) << name;
  }
}

TEST(SphericalHarmonics, IrradianceFromNineCoefficientsIsWithinAFewPercent) {
  for (const char* name : {"city", "forest", "lobby", "night", "studio", "sunset"}) {
    const Image probe =
        readImage(test::sharedData() / "probes/latlong" / (std::string(name) + ".exr"));
    const Cubemap cube = cubeOf(probe, 32);
    const SphericalHarmonics e = irradianceSh(projectSh(cube));
    // Ramamoorthi & Hanrahan bound the error of 9 coefficients against the irradiance's scale,
    // not texel by texel (a dark direction beside a bright lamp rings): measured here as the RMS
    // difference over directions relative to the RMS irradiance, and the worst direction against
    // the mean irradiance.
    double num = 0, den = 0, mean = 0, worst = 0;
    int count = 0;
    constexpr int kN = 8;
    std::vector<double> diffs;
    for (int f = 0; f < 6; ++f)
      for (int y = 0; y < kN; ++y)
        for (int x = 0; x < kN; ++x) {
          const Vec3 n = glm::normalize(
              cubeDirection(static_cast<CubeFace>(f), (x + 0.5) / kN, (y + 0.5) / kN));
          const auto want = directIrradiance(cube, n), got = evaluateSh(e, n);
          const double lw = 0.2126 * want[0] + 0.7152 * want[1] + 0.0722 * want[2];
          const double lg = 0.2126 * got[0] + 0.7152 * got[1] + 0.0722 * got[2];
          num += (lg - lw) * (lg - lw), den += lw * lw, mean += lw, ++count;
          diffs.push_back(std::abs(lg - lw));
        }
    mean /= count;
    for (double d : diffs) worst = std::max(worst, d / mean);
    const double rms = std::sqrt(num / den);
    std::printf(
        "%s: irradiance from 9 coefficients against the direct sum: relative RMS %.2f %%, worst "
        "direction "
        "%.2f %% of the mean\n",
        name, 100 * rms, 100 * worst);
    // Measured: 0.9-1.7 % on the five natural probes, 7.7 % on the studio, whose light is a few
    // lamps (the nearer the lighting is to one point, the more 9 coefficients ring). Bound: 10 %.
    EXPECT_LT(rms, 0.10) << name;
  }
}

TEST(SphericalHarmonics, IrradianceConvolutionAndJson) {
  // A uniform sky of radiance 1: E = pi everywhere, and a white Lambertian surface reflects 1
  // (to the texel quadrature's 0.2 % at 32-texel faces).
  Cubemap cube(32, 3);
  for (Image& face : cube.faces) std::fill(face.pixels.begin(), face.pixels.end(), 1.0f);
  const SphericalHarmonics e = irradianceSh(projectSh(cube));
  EXPECT_NEAR(evaluateSh(e, Vec3(0, 1, 0))[1], std::numbers::pi, 2e-3 * std::numbers::pi);
  EXPECT_NEAR(directIrradiance(cube, Vec3(0, 0, -1))[0], std::numbers::pi, 2e-3 * std::numbers::pi);
  const Cubemap diffuse = irradianceCube(cube, 4);
  EXPECT_NEAR(diffuse.faces[2].pixel(1, 2)[0], 1.0, 2e-3);
  const std::string json = shJson(projectSh(cube, 1), irradianceSh(projectSh(cube, 1)));
  EXPECT_EQ(json.substr(0, 27), "{\"bands\": 1, \"radiance\": [[") << json;
}

}  // namespace
}  // namespace probe

namespace probe {
namespace {

TEST(ShWindow, FactorsAndTheirEffectOnAPointLight) {
  EXPECT_DOUBLE_EQ(shWindowFactor(ShWindow::None, 2, 3), 1.0);
  EXPECT_NEAR(shWindowFactor(ShWindow::Hann, 1, 3), 0.75, 1e-12);
  EXPECT_NEAR(shWindowFactor(ShWindow::Hann, 2, 3), 0.25, 1e-12);
  EXPECT_NEAR(shWindowFactor(ShWindow::Lanczos, 1, 3),
              std::sin(std::numbers::pi / 3) / (std::numbers::pi / 3), 1e-12);
  EXPECT_DOUBLE_EQ(shWindowFactor(ShWindow::Lanczos, 0, 3), 1.0);
  EXPECT_EQ(parseShWindow("hann"), ShWindow::Hann);
  EXPECT_EQ(parseShWindow("gauss"), std::nullopt);
  // One hot texel: nine coefficients of its radiance ring far below zero (a fifth of the peak),
  // and a window lifts that lobe (Hann most), at the price of blurring the light. For the
  // irradiance, whose convolution already cuts band 2 to a quarter, the same windows ring more
  // (band 1 is cut against band 0): prefilter_bench measures that on the shared probes.
  Cubemap cube(16, 3);
  cube.faces[2].pixel(8, 8)[0] = cube.faces[2].pixel(8, 8)[1] = cube.faces[2].pixel(8, 8)[2] =
      1000.0f;
  const SphericalHarmonics radiance = projectSh(cube);
  const Vec3 light = glm::normalize(cubeDirection(CubeFace::PosY, 8.5 / 16, 8.5 / 16));
  auto lowest = [&](const SphericalHarmonics& sh) {
    double low = 1e30;
    for (int f = 0; f < 6; ++f)
      for (int y = 0; y < 16; ++y)
        for (int x = 0; x < 16; ++x)
          low = std::min(low, evaluateSh(sh, glm::normalize(cubeDirection(static_cast<CubeFace>(f),
                                                                          (x + 0.5) / 16,
                                                                          (y + 0.5) / 16)))[1]);
    return low / evaluateSh(sh, light)[1];  // against the value towards the light
  };
  const double none = lowest(radiance), hann = lowest(windowSh(radiance, ShWindow::Hann)),
               lanczos = lowest(windowSh(radiance, ShWindow::Lanczos));
  std::printf(
      "radiance's lowest over its peak: none %.4f, hann %.4f, lanczos %.4f; irradiance's: none "
      "%.4f, hann %.4f\n",
      none, hann, lanczos, lowest(irradianceSh(radiance)),
      lowest(irradianceSh(windowSh(radiance, ShWindow::Hann))));
  // Closed forms for a point: 1 + 3 w1 c + 5 w2 P2(c) at its minimum over the peak 1 + 3 w1 + 5 w2:
  // -0.20 unwindowed, -0.067 Hann, -0.096 Lanczos; the texel's size moves them a little.
  EXPECT_NEAR(none, -0.20, 0.01);
  EXPECT_NEAR(hann, -0.067, 0.01);
  EXPECT_NEAR(lanczos, -0.096, 0.01);
}

}  // namespace
}  // namespace probe
