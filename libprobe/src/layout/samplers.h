// The resampler's inner parts: sources (direction -> bilinear radiance) and targets (texel ->
// direction and solid angle), in float, inlined into one kernel per pair (convert.cpp).
//
// Every source maps a direction to continuous coordinates of its own pixels, fetches bilinearly
// with its layout's edge rule (lat-long wrap and poles; cube faces padded with their
// neighbours' texels; discs clamped inside their edge-extended rim), and measures how many of
// its texels lie between two nearby directions (the footprint that decides supersampling).
// Directions need not be unit length except where a source says so.
#pragma once

#include <ImfEnvmap.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <type_traits>
#include <utility>
#include <vector>

#include "face_frames.h"
#include "probe/core/image.h"
#include "probe/layout/cubemap.h"

namespace probe::detail {

#define PROBE_HOT inline __attribute__((always_inline))

struct V3 {
  float x, y, z;
};

constexpr float kPiF = 3.14159265358979f;

// atan2 to within 2e-6 rad (a minimax polynomial on [0, 1] with octant folding): 1/700 of a
// texel of a 4096-wide lat-long, at a fifth of std::atan2's cost.
PROBE_HOT float fastAtan2(float y, float x) {
  const float ax = std::fabs(x), ay = std::fabs(y);
  const float mx = ax > ay ? ax : ay, mn = ax > ay ? ay : ax;
  const float a = mx > 0 ? mn / mx : 0.0f;
  const float s = a * a;
  float r = (((((-0.01172120f * s + 0.05265332f) * s - 0.11643287f) * s + 0.19354346f) * s -
              0.33262347f) * s + 0.99997726f) * a;
  if (ay > ax) r = 0.5f * kPiF - r;
  if (x < 0) r = kPiF - r;
  return std::copysign(r, y);
}

// A convex combination of finite floats can round past float's largest value (weights that sum
// to 1 + 1 ulp over values near 3.4e38): such a sum is held at the largest value, never +Inf.
constexpr float kFloatMax = 3.40282347e+38f;  // std::numeric_limits<float>::max()
PROBE_HOT float finiteMax(float v) { return std::min(v, kFloatMax); }

// Bilinear fetch of RGB at (x0 + tx, y0 + ty) between two rows of c-channel texels, given
// column indices. Texels of one or two channels are grey (their first channel, on all three):
// never read past a texel's own channels.
PROBE_HOT void lerpRows(const float* r0, const float* r1, int c, int x0, int x1, float tx, float ty,
                     float* out) {
  const float* a = r0 + x0 * c;
  const float* b = r0 + x1 * c;
  const float* d = r1 + x0 * c;
  const float* e = r1 + x1 * c;
  const float w00 = (1 - tx) * (1 - ty), w10 = tx * (1 - ty), w01 = (1 - tx) * ty, w11 = tx * ty;
  if (c >= 3) {
    for (int k = 0; k < 3; ++k) out[k] = finiteMax(w00 * a[k] + w10 * b[k] + w01 * d[k] + w11 * e[k]);
  } else {
    out[0] = out[1] = out[2] = finiteMax(w00 * a[0] + w10 * b[0] + w01 * d[0] + w11 * e[0]);
  }
}

// v clamped to [0, hi], with NaN taken as 0: positions become indices only through this.
PROBE_HOT float clampIndex(float v, float hi) { return std::max(0.0f, std::min(v, hi)); }

// Clamped bilinear over a w x h, c-channel buffer at continuous position (X, Y).
PROBE_HOT void clampedFetch(const float* p, int w, int h, int c, float X, float Y, float* out) {
  const float fx = clampIndex(X - 0.5f, static_cast<float>(w - 1));
  const float fy = clampIndex(Y - 0.5f, static_cast<float>(h - 1));
  const int x0 = static_cast<int>(fx), y0 = static_cast<int>(fy);
  const int x1 = std::min(x0 + 1, w - 1), y1 = std::min(y0 + 1, h - 1);
  lerpRows(p + static_cast<std::size_t>(y0) * w * c, p + static_cast<std::size_t>(y1) * w * c, c,
           x0, x1, fx - x0, fy - y0, out);
}

// ---------------------------------------------------------------------------------- sources

// Horizontal-only reductions of a lat-long's polar rows (|latitude| >= 45 degrees): level l
// averages 2^l neighbouring texels of a row (equal solid angles, so energy is kept exactly).
// Near the poles a target texel spans many source columns but few rows; sampling a level
// where columns are as wide as rows keeps the sample count small without losing energy.
struct LatLongLevels {
  int band = 0;  // rows stored per pole: rows [0, band) and [h - band, h)
  std::vector<std::vector<float>> levels;  // levels[l - 1]: (w >> l) x 2 band x 3
};

struct LatLongSource {
  const float* p;
  int w, h, c;
  const LatLongLevels* polar = nullptr;

  __attribute__((always_inline)) void coords(V3 d, float& X, float& Y) const {
    const float lon = fastAtan2(d.x, -d.z);
    const float lat = fastAtan2(d.y, std::sqrt(d.x * d.x + d.z * d.z));
    X = std::clamp((lon * (0.5f / kPiF) + 0.5f) * w, 0.0f, static_cast<float>(w));
    Y = std::clamp((0.5f - lat * (1 / kPiF)) * h, 0.0f, static_cast<float>(h));
  }
  // Bilinear in a w x h grid (rows through `row`), wrapping in x, continuing across the poles.
  template <class RowOf>
  __attribute__((always_inline)) static void fetchGrid(RowOf&& row, int w, int h, int c, float X, float Y, float* out) {
    const float fx = X - 0.5f, fy = Y - 0.5f;  // >= -0.5: truncation of (f + 1) is floor + 1
    int x0 = static_cast<int>(fx + 1.0f) - 1, y0 = static_cast<int>(fy + 1.0f) - 1;
    const float tx = fx - x0, ty = fy - y0;
    int x1 = x0 + 1, y1 = y0 + 1;
    if (x0 < 0) x0 += w;
    if (x1 >= w) x1 -= w;
    if (y0 >= 0 && y1 < h) {
      lerpRows(row(y0), row(y1), c, x0, x1, tx, ty, out);
      return;
    }
    // Beyond a pole the row continues half way round: row 0 (or h-1) at longitude + pi.
    float top[3], bottom[3];
    const int half = w / 2;
    auto rowFetch = [&](int y, float* o) {
      const bool over = y < 0 || y >= h;
      const int yy = y < 0 ? 0 : (y >= h ? h - 1 : y);
      const int a = over ? (x0 + half) % w : x0, b = over ? (x1 + half) % w : x1;
      const float* r = row(yy);
      for (int k = 0; k < 3; ++k) {
        const int ch = c >= 3 ? k : 0;  // grey texels: one channel on all three
        o[k] = finiteMax((1 - tx) * r[a * c + ch] + tx * r[b * c + ch]);
      }
    };
    rowFetch(y0, top);
    rowFetch(y1, bottom);
    for (int k = 0; k < 3; ++k) out[k] = finiteMax((1 - ty) * top[k] + ty * bottom[k]);
  }
  __attribute__((always_inline)) void fetch(float X, float Y, float* out) const {
    const std::size_t stride = static_cast<std::size_t>(w) * c;
    fetchGrid([&](int y) { return p + y * stride; }, w, h, c, X, Y, out);
  }
  int maxLevel() const { return polar ? static_cast<int>(polar->levels.size()) : 0; }
  __attribute__((always_inline)) bool sample(V3 d, float* out, int level = 0) const {
    float X, Y;
    coords(d, X, Y);
    const int band = polar ? polar->band : 0;
    if (level == 0 || (Y > band - 1 && Y < h - band + 1)) {
      fetch(X, Y, out);
      return false;
    }
    const int lw = w >> level;
    const float* base = polar->levels[level - 1].data();
    const std::size_t stride = static_cast<std::size_t>(lw) * 3;
    // Polar rows only; the tile chose this level because all its rows are there.
    fetchGrid([&](int y) { return base + (y < band ? y : y - (h - 2 * band)) * stride; }, lw, h, 3,
              X * lw / w, Y, out);
    return false;
  }
  void delta(V3 a, V3 b, float& dx, float& dy) const {
    float xa, ya, xb, yb;
    coords(a, xa, ya);
    coords(b, xb, yb);
    dx = std::fabs(xb - xa);
    if (dx > 0.5f * w) dx = w - dx;
    dy = std::fabs(yb - ya);
  }
  // The footprint of a target texel (its two axes, as source column and row spans) and the
  // level that suits it: the one whose columns are as wide as the footprint is tall (0 away
  // from the polar band).
  void footprint(V3 d, V3 du, V3 dv, float* spans, int& level) const {
    float& xu = spans[0];
    float& yu = spans[1];
    float& xv = spans[2];
    float& yv = spans[3];
    delta(d, du, xu, yu);
    delta(d, dv, xv, yv);
    const float fx = std::max(xu, xv), fy = std::max({yu, yv, 1.0f});
    level = 0;
    float X, Y;
    coords(d, X, Y);
    const int band = polar ? polar->band : 0;
    const bool inBand = Y < band - 2 - fy || Y > h - band + 2 + fy;
    if (inBand) {
      while (level < maxLevel() && fx / static_cast<float>(2 << level) >= fy) ++level;
    }
  }
};

// ImfEnvmap's lat-long, through its own helpers (first and last columns both at longitude pi).
struct OpenExrLatLongSource {
  const float* p;
  int w, h, c;

  __attribute__((always_inline)) void coords(V3 d, float& X, float& Y) const {
    const Imath::V2f q = Imf::LatLongMap::pixelPosition(
        Imath::Box2i(Imath::V2i(0, 0), Imath::V2i(w - 1, h - 1)), Imath::V3f(d.x, d.y, d.z));
    X = q.x + 0.5f;
    Y = q.y + 0.5f;
  }
  __attribute__((always_inline)) bool sample(V3 d, float* out) const {
    float X, Y;
    coords(d, X, Y);
    clampedFetch(p, w, h, c, X, Y, out);
    return false;
  }
  float distance(V3 a, V3 b) const {
    float xa, ya, xb, yb;
    coords(a, xa, ya);
    coords(b, xb, yb);
    float dx = std::fabs(xb - xa);
    if (dx > 0.5f * (w - 1)) dx = (w - 1) - dx;
    return std::hypot(dx, yb - ya);
  }
};

// Angular map or mirror ball inside a circle; the image is edge-extended past the rim.
struct DiscSource {
  const float* p;
  int w, h, c;
  float cx, cy, radius;
  bool ball;
  float maxBallRadius;  // ball: positions beyond this fraction of the radius are clamped to it

  // Returns true when the position was clamped (mirror-ball rim).
  __attribute__((always_inline)) bool coords(V3 d, float& X, float& Y) const {
    const float t = std::sqrt(d.x * d.x + d.y * d.y);
    float r;
    bool clamped = false;
    if (ball) {
      const float len = std::sqrt(t * t + d.z * d.z);
      r = std::sqrt(std::max(0.0f, 0.5f * (1 + d.z / len)));
      if (r > maxBallRadius) {
        r = maxBallRadius;
        clamped = true;
      }
    } else {
      r = fastAtan2(t, -d.z) * (1 / kPiF);
    }
    if (t <= 1e-12f) {
      X = cx + (d.z > 0 ? radius * r : 0.0f);
      Y = cy;
    } else {
      const float k = radius * r / t;
      X = cx + k * d.x;
      Y = cy - k * d.y;
    }
    return clamped;
  }
  __attribute__((always_inline)) bool sample(V3 d, float* out) const {
    float X, Y;
    const bool clamped = coords(d, X, Y);
    clampedFetch(p, w, h, c, X, Y, out);
    return clamped;
  }
  float distance(V3 a, V3 b) const {
    float xa, ya, xb, yb;
    coords(a, xa, ya);
    coords(b, xb, yb);
    return std::hypot(xb - xa, yb - ya);
  }
};

// Six GL faces, each padded by one texel taken from its neighbours, so bilinear never needs to
// know where a face ends.
struct PaddedCube {
  int n = 0;
  std::array<std::vector<float>, 6> faces;  // (n + 2)^2 x 3
};

// The GL face holding a direction and its (a, b) in [-1, 1] (face frame coordinates).
PROBE_HOT int glFace(V3 d, float& a, float& b) {
  const float ax = std::fabs(d.x), ay = std::fabs(d.y), az = std::fabs(d.z);
  if (ax >= ay && ax >= az) {
    const float inv = 1 / ax;
    b = -d.y * inv;
    if (d.x >= 0) { a = -d.z * inv; return 0; }
    a = d.z * inv;
    return 1;
  }
  if (ay >= az) {
    const float inv = 1 / ay;
    a = d.x * inv;
    if (d.y >= 0) { b = d.z * inv; return 2; }
    b = -d.z * inv;
    return 3;
  }
  const float inv = 1 / az;
  b = -d.y * inv;
  if (d.z >= 0) { a = d.x * inv; return 4; }
  a = -d.x * inv;
  return 5;
}

// (a, b) of a direction on a given face's plane (extended past its edges).
inline void onFace(int face, V3 d, float& a, float& b) {
  const FaceFrame& f = glFrames()[face];
  auto dotf = [](V3 v, const Vec3& u) {
    return v.x * static_cast<float>(u.x) + v.y * static_cast<float>(u.y) + v.z * static_cast<float>(u.z);
  };
  const float major = dotf(d, f.n);
  const float inv = major > 1e-6f ? 1 / major : 1e6f;
  a = dotf(d, f.r) * inv;
  b = dotf(d, f.d) * inv;
}

struct CubeSource {
  const PaddedCube* cube;

  __attribute__((always_inline)) bool sample(V3 d, float* out) const {
    float a, b;
    const int f = glFace(d, a, b);
    const int n = cube->n, stride = n + 2;
    const float X = 0.5f * (a + 1) * n + 1, Y = 0.5f * (b + 1) * n + 1;  // padded coordinates
    const float fx = clampIndex(X - 0.5f, n + 0.999f), fy = clampIndex(Y - 0.5f, n + 0.999f);
    const int x0 = static_cast<int>(fx), y0 = static_cast<int>(fy);
    const float* p = cube->faces[f].data();
    lerpRows(p + static_cast<std::size_t>(y0) * stride * 3, p + static_cast<std::size_t>(y0 + 1) * stride * 3,
             3, x0, x0 + 1, fx - x0, fy - y0, out);
    return false;
  }
  float distance(V3 p, V3 q) const {
    float a0, b0, a1, b1;
    const int f = glFace(p, a0, b0);
    onFace(f, q, a1, b1);
    return 0.5f * cube->n * std::hypot(a1 - a0, b1 - b0);
  }
};

// ImfEnvmap's cube (faces stacked, texel centres on the face edges), through its helpers:
// direction -> face and positionInFace -> image position, as exrenvmap looks a direction up.
struct OpenExrCubeSource {
  const float* p;
  int n, c;  // face size; the image is n x 6n

  __attribute__((always_inline)) bool sample(V3 d, float* out) const {
    const Imath::Box2i window(Imath::V2i(0, 0), Imath::V2i(n - 1, 6 * n - 1));
    Imf::CubeMapFace face;
    Imath::V2f inFace;
    Imf::CubeMap::faceAndPixelPosition(Imath::V3f(d.x, d.y, d.z), window, face, inFace);
    // positionInFace is not the texel's place in the slot: pixelPosition turns or flips it.
    const Imath::V2f pos = Imf::CubeMap::pixelPosition(face, window, inFace);
    // Edges are shared between faces, so clamping inside the face is seamless.
    const float* base = p + static_cast<std::size_t>(face) * n * n * c;
    clampedFetch(base, n, n, c, pos.x + 0.5f, pos.y - static_cast<float>(face * n) + 0.5f, out);
    return false;
  }
  float distance(V3 p0, V3 q) const {
    float a0, b0, a1, b1;
    const int f = glFace(p0, a0, b0);
    onFace(f, q, a1, b1);
    return 0.5f * (n - 1) * std::hypot(a1 - a0, b1 - b0);
  }
};

// Sources without reduced levels: spacing is the distance between the directions.
// Column and row spans of a footprint (spans: u column, u row, v column, v row, in source
// texels) and the reduced level that suits it; sources without levels report the whole
// distance as a column span at level 0.
template <class Src>
PROBE_HOT void footprintOf(const Src& src, V3 d, V3 du, V3 dv, float* spans, int& level) {
  if constexpr (requires { src.footprint(d, du, dv, spans, level); }) {
    src.footprint(d, du, dv, spans, level);
  } else {
    spans[0] = src.distance(d, du);
    spans[1] = 0;
    spans[2] = src.distance(d, dv);
    spans[3] = 0;
    level = 0;
  }
}

template <class Src>
PROBE_HOT bool sampleAt(const Src& src, V3 d, float* out, int level) {
  if constexpr (requires { src.sample(d, out, level); }) {
    return src.sample(d, out, level);
  } else {
    return src.sample(d, out);
  }
}

// ---------------------------------------------------------------------------------- targets
// A target is a width x height grid of texels: dir() gives the direction through a continuous
// position (false outside the environment), solidAngle() the steradians per unit texel area.

struct LatLongTarget {
  int width, height;
  __attribute__((always_inline)) bool dir(float x, float y, V3& d) const {
    const float phi = 2 * kPiF * (x / width - 0.5f), theta = kPiF * (0.5f - y / height);
    const float ct = std::cos(theta);
    d = {std::sin(phi) * ct, std::sin(theta), -std::cos(phi) * ct};
    return true;
  }
  __attribute__((always_inline)) float solidAngle(float, float y) const {
    return (2 * kPiF / width) * (kPiF / height) * std::cos(kPiF * (0.5f - y / height));
  }
};

struct DiscTarget {
  int width, height;
  float cx, cy, radius;
  bool ball;
  __attribute__((always_inline)) bool dir(float x, float y, V3& d) const {
    const float a = (x - cx) / radius, b = (cy - y) / radius;
    const float r = std::sqrt(a * a + b * b);
    if (r > 1) return false;
    if (r <= 0) {
      d = {0, 0, -1};
      return true;
    }
    const float theta = ball ? 2 * std::asin(r) : kPiF * r;
    const float s = std::sin(theta) / r;
    d = {s * a, s * b, -std::cos(theta)};
    return true;
  }
  __attribute__((always_inline)) float solidAngle(float x, float y) const {
    const float a = (x - cx) / radius, b = (cy - y) / radius;
    const float r = std::sqrt(a * a + b * b);
    if (r > 1) return 0;
    const float perArea = ball ? 4.0f : (r > 1e-6f ? kPiF * std::sin(kPiF * r) / r : kPiF * kPiF);
    return perArea / (radius * radius);
  }
};

// One GL face of a cube map.
struct CubeFaceTarget {
  int width, height;  // both the face size
  int face;
  __attribute__((always_inline)) bool dir(float x, float y, V3& d) const {
    const FaceFrame& f = glFrames()[face];
    const float a = 2 * x / width - 1, b = 2 * y / height - 1;
    d = {static_cast<float>(f.n.x + a * f.r.x + b * f.d.x), static_cast<float>(f.n.y + a * f.r.y + b * f.d.y),
         static_cast<float>(f.n.z + a * f.r.z + b * f.d.z)};
    return true;
  }
  __attribute__((always_inline)) float solidAngle(float x, float y) const {
    const float a = 2 * x / width - 1, b = 2 * y / height - 1;
    const float q = 1 + a * a + b * b;
    return (4.0f / (static_cast<float>(width) * width)) / (q * std::sqrt(q));
  }
};

// ImfEnvmap's cube, n x 6n, through its helpers: a texel's image position goes back to its
// face's positionInFace (the inverse of CubeMap::pixelPosition) before CubeMap::direction, as
// exrenvmap fills a cube.
struct OpenExrCubeTarget {
  int width, height;
  std::array<ExrFaceInverse, 6> faces = exrFaceInverses(width);  // from width (n) above
  __attribute__((always_inline)) bool dir(float x, float y, V3& d) const {
    const int n = width;
    const int f = std::clamp(static_cast<int>(y) / n, 0, 5);
    const Imath::V3f v = Imf::CubeMap::direction(
        static_cast<Imf::CubeMapFace>(f), Imath::Box2i(Imath::V2i(0, 0), Imath::V2i(n - 1, 6 * n - 1)),
        faces[f].positionInFace(x - 0.5f, y - f * n - 0.5f));
    d = {v.x, v.y, v.z};
    return true;
  }
  __attribute__((always_inline)) float solidAngle(float x, float y) const {
    const int n = width;
    const float fy = y - std::floor(y / n) * n;
    const float span = n - 1.0f;
    const float a = 2 * (x - 0.5f) / span - 1, b = 2 * (fy - 0.5f) / span - 1;
    const float q = 1 + a * a + b * b;
    return (4.0f / (span * span)) / (q * std::sqrt(q));
  }
};

}  // namespace probe::detail
