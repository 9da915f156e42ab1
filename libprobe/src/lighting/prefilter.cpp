#include "probe/lighting/prefilter.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <glm/geometric.hpp>
#include <numbers>
#include <string>

#include "../core/parallel.h"
#include "probe/core/error.h"
#include "probe/core/stats.h"

namespace probe {
namespace {

constexpr double kPi = std::numbers::pi;
constexpr int kTile = 8;                // output texels per tile edge
constexpr float kHorizonShare = 1e-3f;  // Walk::sum

// GGX's D times n.l as a function of s = sin(theta / 2), theta the angle between R and l (with
// n = v = R: n.h = cos(theta / 2), n.l = cos theta = 1 - 2 s^2); 0 past the horizon.
double kernel(double alpha, double s) {
  const double cosTheta = 1 - 2 * s * s;
  if (cosTheta <= 0) return 0;
  const double a2 = alpha * alpha, nh2 = 1 - s * s;
  const double q = nh2 * (a2 - 1) + 1;
  return a2 / (kPi * q * q) * cosTheta;
}

// The kernel and a quarter of its Laplacian on the sphere, tabulated over s in [0, sqrt(1/2)]
// (the hemisphere), linearly interpolated: value(s) + spread^2 x quarter(s) is the mean of the
// kernel over a group of directions round the one at s with that spread (second order).
class KernelTable {
 public:
  static constexpr int kEntries = 16384;
  static constexpr double kEnd = 0.70710678118654752;

  explicit KernelTable(double alpha) : alpha_(alpha), value_(kEntries + 2), quarter_(kEntries + 2) {
    auto k = [&](double theta) {
      return kernel(alpha, std::sin(0.5 * std::clamp(theta, 0.0, kPi / 2)));
    };
    for (int i = 0; i <= kEntries + 1; ++i) {
      const double s = std::min(kEnd, i * kEnd / kEntries);
      const double theta = 2 * std::asin(s);
      value_[i] = static_cast<float>(k(theta));
      // The Laplace-Beltrami operator of a function of theta alone: K'' + cot(theta) K' (2 K''
      // at theta = 0). Steps small against the lobe, away from the horizon's kink.
      const double h = std::max(1e-6, 0.01 * std::min(std::max(theta, alpha), 0.05));
      if (theta + h >= kPi / 2) {
        quarter_[i] = 0;
        continue;
      }
      const double t = std::max(theta, h);
      const double kp = k(t + h), k0 = k(t), km = k(t - h);
      const double second = (kp - 2 * k0 + km) / (h * h), first = (kp - km) / (2 * h);
      const double laplacian = theta < h ? 2 * second : second + first / std::tan(t);
      quarter_[i] = static_cast<float>(0.25 * laplacian);
    }
  }
  // The group's weight factor at s with spread^2 `spread2` (never below 0).
  float at(float s, float spread2) const {
    if (s >= static_cast<float>(kEnd)) return 0.0f;
    const float x = s * static_cast<float>(kEntries / kEnd);
    const int i = static_cast<int>(x);
    const float t = x - static_cast<float>(i);
    const float v = value_[i] + t * (value_[i + 1] - value_[i]);
    const float q = quarter_[i] + t * (quarter_[i + 1] - quarter_[i]);
    return std::max(0.0f, v + spread2 * q);
  }
  double alpha() const { return alpha_; }
  // The most a group whose mean direction is at cos(theta) = cosTheta and whose size is `extent`
  // radians can weigh, per unit of its solid angle, as it straddles the horizon: D at its nearest
  // point (D falls away from R) times the largest n.l in it.
  float horizonBound(float cosTheta, float extent) const {
    const float c = std::min(1.0f, cosTheta + extent);
    const float a2 = static_cast<float>(alpha_ * alpha_), q = 1 + 0.5f * (a2 - 1) * (1 + c);
    return a2 / (static_cast<float>(kPi) * q * q) * std::max(0.0f, c);
  }

  // The same near the horizon, where the clip of n.l at 0 is a kink the second-order term cannot
  // follow: there the group's n.l is taken as normally spread about its mean (its spread^2 / 2
  // across the horizon), clipped at 0, E[max(n.l, 0)] = u Phi(u / d) + d phi(u / d), times D at
  // its mean. A group holding a sun that straddles a texel's horizon thus adds the part of the sun
  // above it, without the group being opened.
  // deviation: sqrt(spread2 / 2), the spread of n.l across the horizon.
  float weight(float s, float spread2, float deviation) const {
    const float cosTheta = 1 - 2 * s * s;
    const float d = deviation;
    if (std::abs(cosTheta) >= 3 * d) return at(s, spread2);
    const float a2 = static_cast<float>(alpha_ * alpha_), nh2 = 1 - s * s;
    const float q = nh2 * (a2 - 1) + 1;
    const float D = a2 / (static_cast<float>(kPi) * q * q);
    const float z = cosTheta / d;
    const float clipped = cosTheta * 0.5f * (1 + std::erf(z * 0.70710678f)) +
                          d * 0.39894228f * std::exp(-0.5f * z * z);
    return D * clipped;
  }

 private:
  double alpha_;
  std::vector<float> value_, quarter_;
};

// One level of the group pyramid, structure of arrays, index face * n * n + y * n + x.
struct Group {
  float solid;                   // solid angle
  float gx, gy, gz, gSpread2;    // geometric mean direction (unit) and spread^2
  float extent;                  // the group's size in radians (sqrt(6 gSpread2))
  float r, g, b;                 // radiance times solid angle
  float cx, cy, cz, cSpread2;    // luminance-weighted mean direction and spread^2
  float lum;                     // luminance times solid angle
  float gDeviation, cDeviation;  // sqrt(spread^2 / 2) of each: one 64-byte line per group
};
static_assert(sizeof(Group) == 64);

struct GroupLevel {
  int size = 0;
  std::vector<Group> groups;  // index face * size * size + y * size + x
  void resize(std::size_t n) { groups.assign(n, Group{}); }
};

std::vector<GroupLevel> buildPyramid(const Cubemap& source, int threads) {
  const int top = static_cast<int>(std::log2(source.size));
  std::vector<GroupLevel> levels(top + 1);
  // Level 0: the texels, each a point at its centre.
  GroupLevel& base = levels[0];
  const int n0 = source.size;
  base.size = n0;
  base.resize(static_cast<std::size_t>(6) * n0 * n0);
  detail::parallelFor(6 * n0, threads, [&](int row) {
    const int f = row / n0, y = row % n0;
    const Image& face = source.faces[f];
    for (int x = 0; x < n0; ++x) {
      const std::size_t i = (static_cast<std::size_t>(f) * n0 + y) * n0 + x;
      const Vec3 d =
          glm::normalize(cubeDirection(static_cast<CubeFace>(f), (x + 0.5) / n0, (y + 0.5) / n0));
      const float w = static_cast<float>(cubeTexelSolidAngle(n0, x, y));
      const float* c = face.pixel(x, y);
      base.groups[i].solid = w;
      base.groups[i].gx = base.groups[i].cx = static_cast<float>(d.x);
      base.groups[i].gy = base.groups[i].cy = static_cast<float>(d.y);
      base.groups[i].gz = base.groups[i].cz = static_cast<float>(d.z);
      base.groups[i].r = c[0] * w, base.groups[i].g = c[1] * w, base.groups[i].b = c[2] * w;
      base.groups[i].lum = std::max(0.0f, luminance(c[0], c[1], c[2])) * w;
    }
  });
  for (int m = 1; m <= top; ++m) {
    const GroupLevel& up = levels[m - 1];
    GroupLevel& lv = levels[m];
    const int n = up.size / 2;
    lv.size = n;
    lv.resize(static_cast<std::size_t>(6) * n * n);
    detail::parallelFor(6 * n, threads, [&](int row) {
      const int f = row / n, y = row % n;
      for (int x = 0; x < n; ++x) {
        const std::size_t i = (static_cast<std::size_t>(f) * n + y) * n + x;
        // Each child's directions have mean length sqrt(1 - spread^2) along its unit mean; the
        // group's mean is the weighted mean of those, its spread^2 one minus its squared length.
        double w = 0, G[3] = {0, 0, 0}, rgb[3] = {0, 0, 0}, lum = 0, M[3] = {0, 0, 0};
        for (int j = 0; j < 2; ++j)
          for (int k = 0; k < 2; ++k) {
            const std::size_t c =
                (static_cast<std::size_t>(f) * up.size + 2 * y + j) * up.size + 2 * x + k;
            const double wc = up.groups[c].solid, gl = wc * std::sqrt(1.0 - up.groups[c].gSpread2);
            w += wc;
            G[0] += gl * up.groups[c].gx, G[1] += gl * up.groups[c].gy,
                G[2] += gl * up.groups[c].gz;
            rgb[0] += up.groups[c].r, rgb[1] += up.groups[c].g, rgb[2] += up.groups[c].b;
            const double l = up.groups[c].lum;
            const double ll = l * std::sqrt(1.0 - up.groups[c].cSpread2);
            lum += l;
            M[0] += ll * up.groups[c].cx, M[1] += ll * up.groups[c].cy,
                M[2] += ll * up.groups[c].cz;
          }
        const double gLen = std::sqrt(G[0] * G[0] + G[1] * G[1] + G[2] * G[2]);
        const double gSpread = std::clamp(1 - (gLen / w) * (gLen / w), 0.0, 1.0);
        lv.groups[i].solid = static_cast<float>(w);
        lv.groups[i].gx = static_cast<float>(G[0] / gLen),
        lv.groups[i].gy = static_cast<float>(G[1] / gLen),
        lv.groups[i].gz = static_cast<float>(G[2] / gLen);
        lv.groups[i].gSpread2 = static_cast<float>(gSpread);
        lv.groups[i].extent = static_cast<float>(std::sqrt(6 * gSpread));
        lv.groups[i].r = static_cast<float>(rgb[0]), lv.groups[i].g = static_cast<float>(rgb[1]),
        lv.groups[i].b = static_cast<float>(rgb[2]);
        lv.groups[i].lum = static_cast<float>(lum);
        const double mLen = std::sqrt(M[0] * M[0] + M[1] * M[1] + M[2] * M[2]);
        if (lum > 0 && mLen > 0) {
          lv.groups[i].cx = static_cast<float>(M[0] / mLen),
          lv.groups[i].cy = static_cast<float>(M[1] / mLen),
          lv.groups[i].cz = static_cast<float>(M[2] / mLen);
          lv.groups[i].cSpread2 =
              static_cast<float>(std::clamp(1 - (mLen / lum) * (mLen / lum), 0.0, 1.0));
        } else {
          lv.groups[i].cx = lv.groups[i].gx, lv.groups[i].cy = lv.groups[i].gy,
          lv.groups[i].cz = lv.groups[i].gz;
          lv.groups[i].cSpread2 = lv.groups[i].gSpread2;
        }
        lv.groups[i].gDeviation = std::sqrt(0.5f * lv.groups[i].gSpread2);
        lv.groups[i].cDeviation = std::sqrt(0.5f * lv.groups[i].cSpread2);
      }
    });
  }
  return levels;
}

// s = sin(theta / 2) = |R - d| / 2 for unit R, d.
inline float halfChord(float rx, float ry, float rz, float dx, float dy, float dz) {
  const float ex = rx - dx, ey = ry - dy, ez = rz - dz;
  return 0.5f * std::sqrt(ex * ex + ey * ey + ez * ez);
}

struct Walk {
  const std::vector<GroupLevel>& pyramid;
  const KernelTable& table;
  float tolerance, lobe;
  float hot;  // luminance per steradian above which a group counts as hot: 10x the sphere's mean
  float horizonExtent;

  struct Item {
    int level;
    std::size_t index;
  };

  // The sums over the groups under `roots` (added to num and den); returns the groups visited.
  // num holds what the texel has summed already (the tile's list), a lower bound of its value.
  int sum(float rx, float ry, float rz, const Item* roots, int rootCount, double* num,
          double& den) const {
    // A hot group on the horizon need not be opened when all it can add is under this share of
    // what the texel already has: its closed form is then off by less than a fraction of that.
    const float floor =
        kHorizonShare *
        std::max(0.0f, static_cast<float>(0.2126 * num[0] + 0.7152 * num[1] + 0.0722 * num[2]));
    Item stack[256];
    int top = 0;
    int visited = 0;
    for (int r = 0; r < rootCount; ++r) {
      stack[top++] = roots[r];
      while (top > 0) {
        const Item it = stack[--top];
        ++visited;
        const GroupLevel& lv = pyramid[it.level];
        const std::size_t i = it.index;
        const float sg = halfChord(rx, ry, rz, lv.groups[i].gx, lv.groups[i].gy, lv.groups[i].gz);
        const float cosTheta = 1 - 2 * sg * sg;
        if (it.level > 0) {
          const float extent = lv.groups[i].extent;
          if (cosTheta < -extent) continue;  // wholly below R's horizon: adds nothing
          // 2 s = 2 sin(theta / 2) <= theta: the group is opened at least as often as the rule
          // asks.
          const bool large = extent > tolerance * std::max(2 * sg, lobe);
          // A group straddling the horizon much brighter than the sky's mean (a sun on it) is
          // opened down to its texels: the clip there is then the texels' own, as the brute-force
          // sum has it. For wide lobes, whose kernel is large at the horizon, every straddling
          // group is opened down to horizonExtent.
          const bool onHorizon = std::abs(cosTheta) < extent;
          const bool hotHorizon =
              onHorizon && ((lv.groups[i].lum > hot * lv.groups[i].solid &&
                             lv.groups[i].lum * table.horizonBound(cosTheta, extent) > floor) ||
                            extent > horizonExtent);
          if (large || hotHorizon) {
            const int n = lv.size, f = static_cast<int>(i / (static_cast<std::size_t>(n) * n));
            const int y = static_cast<int>(i / n % n), x = static_cast<int>(i % n);
            const int m = 2 * n;
            for (int j = 0; j < 2; ++j)
              for (int k = 0; k < 2; ++k)
                stack[top++] = {it.level - 1,
                                (static_cast<std::size_t>(f) * m + 2 * y + j) * m + 2 * x + k};
            continue;
          }
        }
        den +=
            lv.groups[i].solid * table.weight(sg, lv.groups[i].gSpread2, lv.groups[i].gDeviation);
        const float sc = halfChord(rx, ry, rz, lv.groups[i].cx, lv.groups[i].cy, lv.groups[i].cz);
        const float k = table.weight(sc, lv.groups[i].cSpread2, lv.groups[i].cDeviation);
        num[0] += lv.groups[i].r * k, num[1] += lv.groups[i].g * k, num[2] += lv.groups[i].b * k;
      }
    }
    return visited;
  }
};

// The groups one tile of output texels shares, as structure of arrays for the vector loop.
struct InteractionList {
  std::vector<float> gx, gy, gz, gSpread2, solid, cx, cy, cz, cSpread2, r, g, b;
  std::size_t size = 0;
  void clear() { size = 0; }
  void push(const Group& q) {
    if (size == gx.size()) {
      const std::size_t n = std::max<std::size_t>(1024, 2 * size);
      for (std::vector<float>* v :
           {&gx, &gy, &gz, &gSpread2, &solid, &cx, &cy, &cz, &cSpread2, &r, &g, &b})
        v->resize(n + 8);  // padded to a whole vector past the end
    }
    gx[size] = q.gx, gy[size] = q.gy, gz[size] = q.gz, gSpread2[size] = q.gSpread2,
    solid[size] = q.solid;
    cx[size] = q.cx, cy[size] = q.cy, cz[size] = q.cz, cSpread2[size] = q.cSpread2;
    r[size] = q.r, g[size] = q.g, b[size] = q.b;
    ++size;
  }
  // Zero weights past the end up to a multiple of 8, so the vector loop needs no tail.
  void pad() {
    for (std::size_t i = size; i % 8 != 0; ++i)
      for (std::vector<float>* v :
           {&gx, &gy, &gz, &gSpread2, &solid, &cx, &cy, &cz, &cSpread2, &r, &g, &b})
        (*v)[i] = 0.0f;
  }
};

// The kernel at c = cos(theta) = R.d above the horizon, with the second-order spread term, in
// closed form: f(c) = a2 c / (pi q^2), q = 1 + b (1 + c), b = (a2 - 1) / 2 (n.h^2 = (1 + c) / 2);
// the Laplace-Beltrami operator of a function of c alone is (1 - c^2) f'' - 2 c f', with
// f' = A (q - 2 b c) / q^3 and f'' = A (6 b^2 c - 4 b q) / q^4, A = a2 / pi. Weight
// f + spread^2 x Laplacian / 4, never below 0 (the table's rule, without the table).
using Float8 = float __attribute__((vector_size(32)));

#define PROBE_KERNEL_WITH_SPREAD(c, spread2, out)                                             \
  do {                                                                                        \
    const Float8 q_ = 1.0f + bq * (1.0f + (c));                                               \
    const Float8 inv_ = 1.0f / q_;                                                            \
    const Float8 inv2_ = inv_ * inv_;                                                         \
    const Float8 f_ = A * (c)*inv2_;                                                          \
    const Float8 f1_ = A * (q_ - 2.0f * bq * (c)) * inv2_ * inv_;                             \
    const Float8 f2_ = A * (6.0f * bq * bq * (c)-4.0f * bq * q_) * inv2_ * inv2_;             \
    const Float8 w_ = f_ + (spread2) * (0.25f * ((1.0f - (c) * (c)) * f2_ - 2.0f * (c)*f1_)); \
    (out) = w_ > 0.0f ? w_ : Float8{};                                                        \
  } while (false)

// num (3) and den of one direction over the whole list, eight groups at a time. The order of the
// additions is fixed by the list, so the result does not depend on the thread count.
__attribute__((always_inline)) inline void sumList(const InteractionList& L, float rx, float ry,
                                                   float rz, float A, float bq, double* num,
                                                   double& den) {
  Float8 n0{}, n1{}, n2{}, d{};
  for (std::size_t i = 0; i < L.size; i += 8) {
    Float8 gx, gy, gz, gs, w, cx, cy, cz, cs, r, g, b;
    __builtin_memcpy(&gx, &L.gx[i], 32), __builtin_memcpy(&gy, &L.gy[i], 32),
        __builtin_memcpy(&gz, &L.gz[i], 32);
    __builtin_memcpy(&gs, &L.gSpread2[i], 32), __builtin_memcpy(&w, &L.solid[i], 32);
    __builtin_memcpy(&cx, &L.cx[i], 32), __builtin_memcpy(&cy, &L.cy[i], 32),
        __builtin_memcpy(&cz, &L.cz[i], 32);
    __builtin_memcpy(&cs, &L.cSpread2[i], 32);
    __builtin_memcpy(&r, &L.r[i], 32), __builtin_memcpy(&g, &L.g[i], 32),
        __builtin_memcpy(&b, &L.b[i], 32);
    const Float8 cg = rx * gx + ry * gy + rz * gz;
    const Float8 cc = rx * cx + ry * cy + rz * cz;
    Float8 kg, k;
    PROBE_KERNEL_WITH_SPREAD(cg, gs, kg);
    PROBE_KERNEL_WITH_SPREAD(cc, cs, k);
    d += w * kg;
    n0 += r * k, n1 += g * k, n2 += b * k;
  }
  for (int j = 0; j < 8; ++j) num[0] += n0[j], num[1] += n1[j], num[2] += n2[j], den += d[j];
}

__attribute__((target("avx2,fma"))) void sumListAvx2(const InteractionList& L, float rx, float ry,
                                                     float rz, float A, float bq, double* num,
                                                     double& den) {
  sumList(L, rx, ry, rz, A, bq, num, den);
}
void sumListDefault(const InteractionList& L, float rx, float ry, float rz, float A, float bq,
                    double* num, double& den) {
  sumList(L, rx, ry, rz, A, bq, num, den);
}

// One tile of output texels (directions dirs[0..count)): the pyramid is walked once for the
// tile's centre, with every distance taken at the tile's nearest texel (s - sTile), so a group
// left unopened is small enough for every texel in it. Groups wholly above every texel's horizon
// go to the shared list (the vector loop); groups straddling some texel's horizon are walked
// again for each texel by the scalar walk (which opens them as it would on its own); groups
// below every texel's horizon are skipped. Returns the groups summed per texel, summed.
long long walkTile(const Walk& walk, const Vec3* dirs, int count, float* const* outs,
                   InteractionList& list, std::vector<Walk::Item>& horizon) {
  Vec3 centre(0.0);
  for (int i = 0; i < count; ++i) centre += dirs[i];
  centre = glm::normalize(centre);
  const float Cx = static_cast<float>(centre.x), Cy = static_cast<float>(centre.y),
              Cz = static_cast<float>(centre.z);
  float sTile = 0;
  for (int i = 0; i < count; ++i)
    sTile =
        std::max(sTile, halfChord(Cx, Cy, Cz, static_cast<float>(dirs[i].x),
                                  static_cast<float>(dirs[i].y), static_cast<float>(dirs[i].z)));
  const float thetaTile = 2 * std::asin(std::min(sTile, 1.0f)) + 1e-6f;
  const bool wideLobe = walk.table.alpha() >= 0.1;
  list.clear();
  horizon.clear();
  const auto& pyramid = walk.pyramid;
  Walk::Item stack[256];
  int top = 0;
  const int coarsest = static_cast<int>(pyramid.size()) - 1;
  for (int f = 0; f < 6; ++f) stack[top++] = {coarsest, static_cast<std::size_t>(f)};
  while (top > 0) {
    const Walk::Item it = stack[--top];
    const GroupLevel& lv = pyramid[it.level];
    const Group& q = lv.groups[it.index];
    const float sg = halfChord(Cx, Cy, Cz, q.gx, q.gy, q.gz);
    const float cosTheta = 1 - 2 * sg * sg;
    const float margin = q.extent + thetaTile;
    if (cosTheta < -margin) continue;  // below every texel's horizon
    const float sNear = std::max(0.0f, sg - sTile);
    const bool large = it.level > 0 && q.extent > walk.tolerance * std::max(2 * sNear, walk.lobe);
    if (large) {
      const int n = lv.size, f = static_cast<int>(it.index / (static_cast<std::size_t>(n) * n));
      const int y = static_cast<int>(it.index / n % n), x = static_cast<int>(it.index % n);
      const int m = 2 * n;
      for (int j = 0; j < 2; ++j)
        for (int k = 0; k < 2; ++k)
          stack[top++] = {it.level - 1,
                          (static_cast<std::size_t>(f) * m + 2 * y + j) * m + 2 * x + k};
      continue;
    }
    // Across some texel's horizon the closed form (clipped at 0, spread to second order) is not
    // the clip the brute force makes. That matters where the kernel is not small at the horizon
    // (alpha >= 0.1: D(45 degrees) / D(0) ~ 4 alpha^4 > 4e-4) or the group is hot (a sun on the
    // horizon, 10^5 x that tail): those are walked texel by texel. Elsewhere the straddling
    // group's weight is under 4e-4 of the peak's and the closed form does.
    // The luminance centroid may sit anywhere in the group: both directions are tested.
    const float sc = halfChord(Cx, Cy, Cz, q.cx, q.cy, q.cz);
    const bool straddles = std::abs(cosTheta) <= margin || 1 - 2 * sc * sc <= margin;
    if (straddles && (wideLobe || q.lum > walk.hot * q.solid))
      horizon.push_back(it);
    else
      list.push(q);
  }
  list.pad();
  const double a2 = walk.table.alpha() * walk.table.alpha();
  const float A = static_cast<float>(a2 / kPi), bq = static_cast<float>(0.5 * (a2 - 1));
  static const bool avx2 = __builtin_cpu_supports("avx2") && __builtin_cpu_supports("fma");
  long long visited = 0;
  for (int i = 0; i < count; ++i) {
    const float rx = static_cast<float>(dirs[i].x), ry = static_cast<float>(dirs[i].y),
                rz = static_cast<float>(dirs[i].z);
    double num[3] = {0, 0, 0}, den = 0;
    if (avx2)
      sumListAvx2(list, rx, ry, rz, A, bq, num, den);
    else
      sumListDefault(list, rx, ry, rz, A, bq, num, den);
    visited += static_cast<long long>(list.size);
    if (!horizon.empty())
      visited += walk.sum(rx, ry, rz, horizon.data(), static_cast<int>(horizon.size()), num, den);
    float* o = outs[i];
    for (int c = 0; c < 3; ++c) o[c] = den > 0 ? static_cast<float>(num[c] / den) : 0.0f;
  }
  return visited;
}

}  // namespace

double prefilterRoughness(int level, int levels) {
  return levels <= 1 ? 0.0 : static_cast<double>(level) / (levels - 1);
}

std::vector<Cubemap> prefilterGgx(const Cubemap& source, const PrefilterOptions& options,
                                  PrefilterReport* report, int threads) {
  const int size = source.size;
  if (size < 1 || (size & (size - 1)) != 0)
    throw Error("prefiltering: the face size " + std::to_string(size) + " is not a power of two");
  if (source.channels < 3) throw Error("prefiltering needs RGB faces");
  const int most = static_cast<int>(std::log2(size)) + 1;
  const int levels = options.levels > 0 ? options.levels : most;
  if (levels > most)
    throw Error("prefiltering: " + std::to_string(levels) + " levels from " + std::to_string(size) +
                "-texel faces (at most " + std::to_string(most) + ")");
  using Clock = std::chrono::steady_clock;
  if (report) report->levels.clear();

  auto t0 = Clock::now();
  std::vector<Cubemap> out;
  Cubemap base(size, 4);
  for (int f = 0; f < 6; ++f)
    for (int y = 0; y < size; ++y)
      for (int x = 0; x < size; ++x) {
        const float* c = source.faces[f].pixel(x, y);
        float* o = base.faces[f].pixel(x, y);
        o[0] = c[0], o[1] = c[1], o[2] = c[2], o[3] = 1.0f;
      }
  out.push_back(std::move(base));
  if (levels == 1) {  // the probe alone: no group pyramid to build
    if (report)
      report->levels.push_back(
          {size, 0.0, std::chrono::duration<double, std::milli>(Clock::now() - t0).count(), 0.0});
    return out;
  }
  const std::vector<GroupLevel> pyramid = buildPyramid(source, threads);
  if (report)
    report->levels.push_back(
        {size, 0.0, std::chrono::duration<double, std::milli>(Clock::now() - t0).count(), 0.0});

  double sphereLuminance = 0;
  for (const Group& top : pyramid.back().groups) sphereLuminance += top.lum;
  const float hot = static_cast<float>(10 * std::max(0.0, sphereLuminance) / (4 * kPi));
  for (int level = 1; level < levels; ++level) {
    t0 = Clock::now();
    const double roughness = prefilterRoughness(level, levels), alpha = roughness * roughness;
    const KernelTable table(alpha);
    // The kernel at the horizon against its peak is D(45 degrees) / D(0), about 4 alpha^4: from
    // alpha 0.2 on (roughness 0.45) the horizon's groups are opened to 0.1 radians.
    const float horizonExtent = alpha >= 0.2 ? 0.1f : 1e9f;
    const Walk walk{pyramid,
                    table,
                    static_cast<float>(options.tolerance),
                    static_cast<float>(std::min(1.29 * alpha, 0.35)),
                    hot,
                    horizonExtent};
    const int n = std::max(1, size >> level);
    Cubemap cube(n, 4);
    // Tiles of kTile x kTile texels share one walk of the pyramid (walkTile).
    const int tile = std::min(n, kTile), tilesPerRow = (n + tile - 1) / tile;
    std::vector<long long> visits(static_cast<std::size_t>(6) * tilesPerRow, 0);
    detail::parallelFor(6 * tilesPerRow, threads, [&](int row) {
      const int f = row / tilesPerRow, ty = row % tilesPerRow;
      Image& face = cube.faces[f];
      thread_local InteractionList list;
      thread_local std::vector<Walk::Item> horizon;
      long long count = 0;
      for (int tx = 0; tx < tilesPerRow; ++tx) {
        Vec3 dirs[kTile * kTile];
        float* outs[kTile * kTile];
        int k = 0;
        for (int y = ty * tile; y < std::min(n, (ty + 1) * tile); ++y)
          for (int x = tx * tile; x < std::min(n, (tx + 1) * tile); ++x) {
            dirs[k] = glm::normalize(
                cubeDirection(static_cast<CubeFace>(f), (x + 0.5) / n, (y + 0.5) / n));
            outs[k] = face.pixel(x, y);
            outs[k][3] = 1.0f;
            ++k;
          }
        count += walkTile(walk, dirs, k, outs, list, horizon);
      }
      visits[row] = count;
    });
    long long all = 0;
    for (long long v : visits) all += v;
    out.push_back(std::move(cube));
    if (report)
      report->levels.push_back(
          {n, roughness, std::chrono::duration<double, std::milli>(Clock::now() - t0).count(),
           static_cast<double>(all) / (6.0 * n * n)});
  }
  return out;
}

std::array<double, 3> prefilterReference(const Cubemap& source, double roughness,
                                         const Vec3& direction) {
  const double alpha = roughness * roughness;
  const int n = source.size;
  double num[3] = {0, 0, 0}, den = 0;
  for (int f = 0; f < 6; ++f)
    for (int y = 0; y < n; ++y)
      for (int x = 0; x < n; ++x) {
        const Vec3 d =
            glm::normalize(cubeDirection(static_cast<CubeFace>(f), (x + 0.5) / n, (y + 0.5) / n));
        const double s = 0.5 * glm::length(direction - d);
        const double k = kernel(alpha, s) * cubeTexelSolidAngle(n, x, y);
        if (k <= 0) continue;
        const float* c = source.faces[f].pixel(x, y);
        for (int i = 0; i < 3; ++i) num[i] += k * c[i];
        den += k;
      }
  return {num[0] / den, num[1] / den, num[2] / den};
}

}  // namespace probe
