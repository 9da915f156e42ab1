#include "probe/lighting/dfg.h"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <string>

#include "../core/parallel.h"
#include "probe/core/error.h"

namespace probe {
namespace {

double visibility(double nv, double nl, double a2) {
  const double gv = nl * std::sqrt(nv * nv * (1 - a2) + a2),
               gl = nv * std::sqrt(nl * nl * (1 - a2) + a2);
  return 0.5 / (gv + gl);
}

}  // namespace

std::array<double, 2> dfgAt(double nDotV, double roughness, int samples) {
  const double nv = std::clamp(nDotV, 1e-4, 1.0);
  const double alpha = roughness * roughness, a2 = alpha * alpha;
  // v in the x-z plane, n = +z; h from D(h) (n.h) through u: cos^2 theta_h = (1 - u) / (1 + (a2 -
  // 1) u), and phi. A midpoint rule in u, and in phi over exactly the arc where l = 2 (v.h) h - v
  // lies above the horizon (cos phi > c0, below), so that the rule never straddles the horizon's
  // cut: a smooth integrand, which the rule integrates to second order.
  const double vx = std::sqrt(1 - nv * nv), vz = nv;
  const int m = std::max(4, static_cast<int>(std::lround(std::sqrt(2.0 * samples))));
  const int k = std::max(2, samples / m);
  double a = 0, b = 0;
  for (int i = 0; i < m; ++i) {
    // u = 1 - (1 - w)^2 for w on the midpoint grid (weight du/dw = 2 (1 - w)): the integrand holds
    // 1 / (n.h), which grows as (1 - u)^(-1/2) near u = 1 (h towards the horizon; it matters at
    // grazing n.v) and is smooth in w.
    const double w = (i + 0.5) / m, u = 1 - (1 - w) * (1 - w), du = 2 * (1 - w);
    const double cos2 = (1 - u) / (1 + (a2 - 1) * u);
    const double ch = std::sqrt(cos2), sh = std::sqrt(std::max(0.0, 1 - cos2));
    // l.z > 0  <=>  vx sh cos(phi) > vz / (2 ch) - vz ch.
    double phiMax = std::numbers::pi;
    if (vx * sh > 1e-12) {
      const double c0 = (vz / (2 * ch) - vz * ch) / (vx * sh);
      if (c0 >= 1) continue;
      if (c0 > -1) phiMax = std::acos(c0);
    } else if (2 * ch * ch <= 1) {
      continue;  // v = n or h = n: l.z = vz (2 ch^2 - 1) is one value for every phi
    }
    double sa = 0, sb = 0;
    for (int j = 0; j < k; ++j) {
      const double phi =
          phiMax * (j + 0.5) / k;  // symmetric in phi: [0, phiMax] stands for both halves
      const double vh = vx * sh * std::cos(phi) + vz * ch;
      const double lz = 2 * vh * ch - vz;
      if (lz <= 0 || vh <= 0) continue;
      const double g = visibility(nv, lz, a2) * 4 * lz * vh / ch;
      const double fc = std::pow(1 - vh, 5);
      sa += g * (1 - fc), sb += g * fc;
    }
    const double share = phiMax / std::numbers::pi;  // the arc's share of the full turn
    a += du * share * sa / k, b += du * share * sb / k;
  }
  return {a / m, b / m};
}

Image dfgTable(int size, int samples, int threads) {
  if (size < 2 || size > 4096)
    throw Error("the DFG table's size is 2 to 4096, not " + std::to_string(size));
  if (samples < 16) throw Error("the DFG table needs at least 16 samples per texel");
  Image table(size, size, 3);
  detail::parallelFor(size, threads, [&](int j) {
    const double roughness = (j + 0.5) / size;
    for (int i = 0; i < size; ++i) {
      const auto ab = dfgAt((i + 0.5) / size, roughness, samples);
      float* p = table.pixel(i, j);
      p[0] = static_cast<float>(ab[0]), p[1] = static_cast<float>(ab[1]), p[2] = 0.0f;
    }
  });
  return table;
}

}  // namespace probe
