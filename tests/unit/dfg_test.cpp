// The split-sum DFG table (lighting/dfg.h) against a direct quadrature of the same integral over
// the hemisphere of l, and its known limits.
#include "probe/lighting/dfg.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <numbers>

#include "probe/core/error.h"
#include "support/ibl_reference.h"

namespace probe {
namespace {

TEST(Dfg, MatchesADirectQuadratureOfTheIntegral) {
  double worst = 0;
  for (double nv : {0.1, 0.3, 0.6, 0.9})
    for (double r : {0.3, 0.5, 0.7, 1.0}) {
      const auto s = dfgAt(nv, r), q = test::dfgQuadrature(nv, r, 600);
      const double e = std::max(std::abs(s[0] - q[0]), std::abs(s[1] - q[1])) / (q[0] + q[1]);
      worst = std::max(worst, e);
      std::printf("n.v %.1f roughness %.1f: A %.5f B %.5f (quadrature %.5f %.5f)\n", nv, r, s[0],
                  s[1], q[0], q[1]);
    }
  std::printf("worst difference %.3f %% of A + B\n", 100 * worst);
  // 1024 Hammersley samples against a 600 x 1200 grid: both converge to the integral; 0.5 %.
  EXPECT_LT(worst, 0.005);
}

TEST(Dfg, AMirrorReflectsEverythingAndTheTableIsLaidOutAsStated) {
  // Roughness near 0: the lobe is a mirror, so A + B = 1 (all of F0 = 1 comes back).
  for (double nv : {0.2, 0.5, 1.0}) {
    const auto s = dfgAt(nv, 0.02);
    EXPECT_NEAR(s[0] + s[1], 1.0, 0.01) << nv;
  }
  const Image t = dfgTable(8, 256);
  ASSERT_EQ(t.width, 8);
  ASSERT_EQ(t.channels, 3);
  const auto corner = dfgAt((6 + 0.5) / 8, (1 + 0.5) / 8, 256);
  EXPECT_FLOAT_EQ(t.pixel(6, 1)[0], static_cast<float>(corner[0]));  // column: n.v, row: roughness
  EXPECT_FLOAT_EQ(t.pixel(6, 1)[1], static_cast<float>(corner[1]));
  EXPECT_EQ(t.pixel(6, 1)[2], 0.0f);
  EXPECT_THROW(dfgTable(1), Error);
  EXPECT_THROW(dfgTable(16, 4), Error);
}

}  // namespace
}  // namespace probe
