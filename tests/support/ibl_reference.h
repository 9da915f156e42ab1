// References for the image-based lighting tests and benchmark (issue 13): every level of a
// prefiltered chain against the brute-force sum, and the DFG integral by a plain quadrature over
// l. Shared by tests/unit/prefilter_test.cpp, tests/unit/dfg_test.cpp and
// tests/bench/prefilter_bench.cpp.
#pragma once

#include <algorithm>
#include <array>
#include <cmath>
#include <glm/geometric.hpp>
#include <numbers>

#include "probe/lighting/prefilter.h"

namespace probe::test {

struct LevelError {
  double rms = 0,
         worst = 0;  // relative RMS over the level's texels (RGB), the worst texel's relative error
};

// Every texel of one level against prefilterReference over `source`.
inline LevelError levelAgainstReference(const Cubemap& source, const Cubemap& level,
                                        double roughness) {
  double num = 0, den = 0, worst = 0;
  const int n = level.size;
  for (int f = 0; f < 6; ++f)
    for (int y = 0; y < n; ++y)
      for (int x = 0; x < n; ++x) {
        const Vec3 d =
            glm::normalize(cubeDirection(static_cast<CubeFace>(f), (x + 0.5) / n, (y + 0.5) / n));
        const auto want = prefilterReference(source, roughness, d);
        const float* got = level.faces[f].pixel(x, y);
        double e2 = 0, w2 = 0;
        for (int c = 0; c < 3; ++c)
          e2 += (got[c] - want[c]) * (got[c] - want[c]), w2 += want[c] * want[c];
        num += e2, den += w2;
        worst = std::max(worst, std::sqrt(e2 / std::max(w2, 1e-30)));
      }
  return {std::sqrt(num / den), worst};
}

// A and B of the DFG table (lighting/dfg.h) by a midpoint rule over (cos theta_l, phi_l) of
// D V F (n.l), steps x 2 steps points: the plain reference, good from roughness 0.3 at 600 steps.
inline std::array<double, 2> dfgQuadrature(double nv, double roughness, int steps) {
  const double alpha = roughness * roughness, a2 = alpha * alpha, pi = std::numbers::pi;
  const double vx = std::sqrt(1 - nv * nv), vz = nv;
  double a = 0, b = 0;
  for (int i = 0; i < steps; ++i) {
    const double nl = (i + 0.5) / steps, sl = std::sqrt(1 - nl * nl);
    for (int k = 0; k < 2 * steps; ++k) {
      const double phi = 2 * pi * (k + 0.5) / (2 * steps);
      double hx = sl * std::cos(phi) + vx, hy = sl * std::sin(phi), hz = nl + vz;
      const double len = std::sqrt(hx * hx + hy * hy + hz * hz);
      hx /= len, hy /= len, hz /= len;
      const double q = hz * hz * (a2 - 1) + 1, vh = vx * hx + vz * hz;
      const double v =
          0.5 / (nl * std::sqrt(nv * nv * (1 - a2) + a2) + nv * std::sqrt(nl * nl * (1 - a2) + a2));
      const double w =
          a2 / (pi * q * q) * v * nl * (1.0 / steps) * (pi / steps);  // d(cos theta) d(phi)
      const double fc = std::pow(1 - vh, 5);
      a += w * (1 - fc), b += w * fc;
    }
  }
  return {a, b};
}

}  // namespace probe::test
