// The one direction map per layout (libprobe/src/layout/layout_maps.h), its two instantiations,
// the AVX2 lat-long tap that repeats it eight lanes at a time, and the one bilinear fetch
// (libprobe/src/core/bilinear.h): private headers, tested directly.
#include <gtest/gtest.h>

#include <cmath>
#include <random>
#include <vector>

#include "core/bilinear.h"
#include "layout/samplers.h"
#include "layout/simd_latlong.h"

namespace probe::detail {
namespace {

double angleBetween(Dir<double> a, Dir<double> b) {
  return std::acos(std::clamp(glm::dot(glm::normalize(a), glm::normalize(b)), -1.0, 1.0));
}

// The float instantiation (fast arc tangent, float trigonometry) against the double one, over
// random positions: directions within 3e-6 rad (the polynomial's 2e-6 plus float rounding) and
// positions within 1e-3 texel of a 4096-texel image, and each map's inverse returns the position.
TEST(LayoutMaps, FloatAndDoubleInstancesAgree) {
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  const int w = 4096, h = 2048;
  double worstLatLong = 0, worstDisc = 0, worstFace = 0, worstPosition = 0;
  for (int i = 0; i < 20000; ++i) {
    const double x = unit(rng) * w, y = unit(rng) * h;
    const Dir<double> dd = latLongDirection(x, y, w, h);
    const Dir<float> df = latLongDirection(static_cast<float>(x), static_cast<float>(y), w, h);
    worstLatLong = std::max(worstLatLong, angleBetween(dd, Dir<double>(df)));
    float xf, yf;
    latLongPosition(Dir<float>(dd), w, h, xf, yf);
    double xd, yd;
    latLongPosition(dd, w, h, xd, yd);
    worstPosition = std::max({worstPosition, std::abs(xd - x), std::abs(yd - y)});
    if (y > 1 && y < h - 1)
      worstPosition = std::max({worstPosition, std::abs(xf - x) / 4, std::abs(yf - y) / 4});

    for (bool ball : {false, true}) {
      const double a = 2 * unit(rng) - 1, b = 2 * unit(rng) - 1;
      Dir<double> pd{};
      Dir<float> pf{};
      const bool inside = discDirection(a, b, ball, pd);
      ASSERT_EQ(inside, discDirection(static_cast<float>(a), static_cast<float>(b), ball, pf))
          << a << ", " << b;
      if (!inside || std::hypot(a, b) > 0.99) continue;  // the rim: one direction, any position
      worstDisc = std::max(worstDisc, angleBetween(pd, Dir<double>(pf)));
      double ra, rb;
      discPosition(pd, discRadius(pd, ball), ra, rb);
      worstPosition = std::max({worstPosition, std::abs(ra - a) * 1000, std::abs(rb - b) * 1000});
    }
    const int face = static_cast<int>(unit(rng) * 6) % 6;
    const double a = 2 * unit(rng) - 1, b = 2 * unit(rng) - 1;
    const Dir<double> fd = faceDirection(glFrames()[face], a, b);
    const Dir<float> ff =
        faceDirection(glFramesOf<float>()[face], static_cast<float>(a), static_cast<float>(b));
    worstFace = std::max(worstFace, angleBetween(fd, Dir<double>(ff)));
    double ga, gb;
    ASSERT_EQ(glFace(fd, ga, gb), face) << a << ", " << b;
    worstPosition = std::max({worstPosition, std::abs(ga - a) * 1000, std::abs(gb - b) * 1000});
  }
  EXPECT_LT(worstLatLong, 3e-6) << "rad";
  EXPECT_LT(worstDisc, 3e-6) << "rad";
  EXPECT_LT(worstFace, 3e-6) << "rad";
  EXPECT_LT(worstPosition, 1e-3)
      << "texels (lat-long; disc and face positions in 1/1000 of their span)";
}

// Each layout's solid angle integrates to the sphere's 4 pi (midpoint rule, double).
TEST(LayoutMaps, SolidAnglesIntegrateToTheSphere) {
  const int n = 256;
  double latLong = 0, angular = 0, ball = 0, cube = 0;
  for (int y = 0; y < n; ++y)
    for (int x = 0; x < 2 * n; ++x) latLong += latLongSolidAngle(y + 0.5, 2 * n, n);
  for (int y = 0; y < n; ++y)
    for (int x = 0; x < n; ++x) {
      const double a = 2 * (x + 0.5) / n - 1, b = 1 - 2 * (y + 0.5) / n, area = 4.0 / (n * n);
      angular += discSolidAngle(a, b, false) * area;
      ball += discSolidAngle(a, b, true) * area;
      cube += 6 * faceSolidAngle(a, b, 2.0) * area;
    }
  const double sphere = 4 * kPiOf<double>;
  EXPECT_NEAR(latLong, sphere, 1e-4);
  EXPECT_NEAR(cube, sphere, 1e-4);
  // Discs: the midpoint rule at a rim cut by the square grid is good to about a texel ring.
  EXPECT_NEAR(angular, sphere, 0.05);
  EXPECT_NEAR(ball, sphere, 0.05);
}

// The eight-lane lat-long tap gives what the scalar source gives, texel by texel, on every face
// and with a rotation. FMA rounds differently from the scalar order, so positions may differ by
// about two float ulps of the width (2 x 1.5e-5 texel at 256); with neighbouring texels up to 10
// apart that is 3e-4 in value: the bound is 1e-3 absolute (a wrong texel or weight is off by
// several units).
TEST(LayoutMaps, Avx2TapMatchesTheScalarSource) {
#if defined(__x86_64__)
  if (!cpuHasAvx2Fma())
    GTEST_FAIL() << "this test needs a CPU with AVX2 and FMA (the path it checks)";
  const int w = 256, h = 128, c = 3;
  std::vector<float> pixels(static_cast<std::size_t>(w) * h * c);
  std::mt19937 rng(3);
  std::uniform_real_distribution<float> value(0.0f, 10.0f);
  for (float& v : pixels) v = value(rng);
  const LatLongSource src{pixels.data(), w, h, c, nullptr};
  const float rot[9] = {0.36f, 0.48f, -0.8f, -0.8f, 0.6f, 0.0f, 0.48f, 0.64f, 0.6f};
  const float id[9] = {1, 0, 0, 0, 1, 0, 0, 0, 1};
  int compared = 0, vectorGroups = 0;
  double worst = 0;
  for (bool identity : {true, false}) {
    const float* m = identity ? id : rot;
    for (int face = 0; face < 6; ++face) {
      const CubeFaceTarget dst{64, 64, face};
      for (int y = 0; y < 64; ++y)
        for (int x0 = 0; x0 < 64; x0 += 8) {
          float lanes[32];
          if (!latLongTap8(src, dst, m, identity, x0, y, lanes)) continue;  // past a pole: scalar
          ++vectorGroups;
          for (int i = 0; i < 8; ++i) {
            glm::vec3 d;
            dst.dir(x0 + i + 0.5f, y + 0.5f, d);
            if (!identity)
              d = {m[0] * d.x + m[1] * d.y + m[2] * d.z, m[3] * d.x + m[4] * d.y + m[5] * d.z,
                   m[6] * d.x + m[7] * d.y + m[8] * d.z};
            float scalar[3];
            src.sample(d, scalar);
            for (int k = 0; k < 3; ++k) {
              worst = std::max(worst, std::abs(static_cast<double>(lanes[4 * i + k]) - scalar[k]));
              ++compared;
            }
            EXPECT_EQ(lanes[4 * i + 3], 1.0f);
          }
        }
    }
  }
  EXPECT_GT(vectorGroups, 700) << "of 768 groups: the vector path must cover all but the poles";
  EXPECT_LT(worst, 1e-3) << "over " << compared << " samples";
#else
  GTEST_SKIP() << "x86-64 only";
#endif
}

// The one bilinear: clamp to edge, lat-long wrap and poles, grey texels.
TEST(Bilinear, EdgesAndGreyTexels) {
  // A 4 x 2 grid, value = 10 x + y (one channel: grey).
  std::vector<float> g(8);
  for (int y = 0; y < 2; ++y)
    for (int x = 0; x < 4; ++x) g[y * 4 + x] = static_cast<float>(10 * x + y);
  float out[3];
  bilinear<Edge::Clamp>(g.data(), 4, 2, 1, 1.0f, 1.0f,
                        out);  // midway between (0,0),(1,0),(0,1),(1,1)
  EXPECT_FLOAT_EQ(out[0], 5.5f);
  EXPECT_FLOAT_EQ(out[1], 5.5f);
  EXPECT_FLOAT_EQ(out[2], 5.5f);
  bilinear<Edge::Clamp>(g.data(), 4, 2, 1, -3.0, 9.0, out);  // clamps to texel (0, 1)
  EXPECT_FLOAT_EQ(out[0], 1.0f);
  bilinear<Edge::Clamp>(g.data(), 4, 2, 1, std::nan(""), 0.5, out);  // NaN positions read texel 0
  EXPECT_FLOAT_EQ(out[0], 0.0f);
  // Lat-long: x = 0 lies half way between the last and first columns.
  bilinear<Edge::LatLong>(g.data(), 4, 2, 1, 0.0f, 0.5f, out);
  EXPECT_FLOAT_EQ(out[0], 15.0f);  // (30 + 0) / 2
  // Above the top row, the row continues at longitude + pi: y = 0 is half way between row 0 at
  // x and row 0 at x + 2 columns.
  bilinear<Edge::LatLong>(g.data(), 4, 2, 1, 0.5f, 0.0f, out);
  EXPECT_FLOAT_EQ(out[0], 10.0f);  // (0 + 20) / 2
  // Three channels read as RGB, the largest finite value stays finite.
  const std::vector<float> big(4 * 3, 3.4e38f);
  bilinear<Edge::Clamp>(big.data(), 2, 2, 3, 1.3f, 0.7f, out);
  for (float v : out) EXPECT_TRUE(std::isfinite(v)) << v;
}

}  // namespace
}  // namespace probe::detail
