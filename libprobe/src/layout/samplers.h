// The resampler's inner parts: sources (direction -> bilinear radiance) and targets (texel ->
// direction and solid angle), in float, inlined into one kernel per pair (convert.cpp). The
// layouts' maps are layout_maps.h's float instances, the fetch is core/bilinear.h's.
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

#include "../core/bilinear.h"
#include "face_frames.h"
#include "layout_maps.h"
#include "probe/core/image.h"
#include "probe/layout/cubemap.h"

namespace probe::detail {

constexpr float kPiF = kPiOf<float>;

// Clamped bilinear over a w x h, c-channel buffer at continuous position (X, Y).
PROBE_HOT void clampedFetch(const float* p, int w, int h, int c, float X, float Y, float* out) {
  bilinear<Edge::Clamp>(p, w, h, c, X, Y, out);
}

// ---------------------------------------------------------------------------------- sources

// Horizontal-only reductions of a lat-long's polar rows (|latitude| >= 45 degrees): level l
// averages 2^l neighbouring texels of a row (equal solid angles, so energy is kept exactly).
// Near the poles a target texel spans many source columns but few rows; sampling a level
// where columns are as wide as rows keeps the sample count small without losing energy.
struct LatLongLevels {
  int band = 0;                            // rows stored per pole: rows [0, band) and [h - band, h)
  std::vector<std::vector<float>> levels;  // levels[l - 1]: (w >> l) x 2 band x 3
};

struct LatLongSource {
  const float* p;
  int w, h, c;
  const LatLongLevels* polar = nullptr;

  __attribute__((always_inline)) void coords(glm::vec3 d, float& X, float& Y) const {
    latLongPosition(d, w, h, X, Y);
    X = std::clamp(X, 0.0f, static_cast<float>(w));
    Y = std::clamp(Y, 0.0f, static_cast<float>(h));
  }
  // Bilinear in a w x h grid (rows through `row`), wrapping in x, continuing across the poles.
  template <class RowOf>
  __attribute__((always_inline)) static void fetchGrid(RowOf&& row, int w, int h, int c, float X,
                                                       float Y, float* out) {
    bilinearRows<Edge::LatLong>(row, w, h, c, X, Y, out);
  }
  __attribute__((always_inline)) void fetch(float X, float Y, float* out) const {
    bilinear<Edge::LatLong>(p, w, h, c, X, Y, out);
  }
  int maxLevel() const { return polar ? static_cast<int>(polar->levels.size()) : 0; }
  __attribute__((always_inline)) bool sample(glm::vec3 d, float* out, int level = 0) const {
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
  void delta(glm::vec3 a, glm::vec3 b, float& dx, float& dy) const {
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
  void footprint(glm::vec3 d, glm::vec3 du, glm::vec3 dv, float* spans, int& level) const {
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

  __attribute__((always_inline)) void coords(glm::vec3 d, float& X, float& Y) const {
    const Imath::V2f q = exrLatLongPosition(w, h, Imath::V3f(d.x, d.y, d.z));
    X = q.x;
    Y = q.y;
  }
  __attribute__((always_inline)) bool sample(glm::vec3 d, float* out) const {
    float X, Y;
    coords(d, X, Y);
    clampedFetch(p, w, h, c, X, Y, out);
    return false;
  }
  float distance(glm::vec3 a, glm::vec3 b) const {
    float xa, ya, xb, yb;
    coords(a, xa, ya);
    coords(b, xb, yb);
    float dx = std::fabs(xb - xa);
    if (dx > 0.5f * (w - 1)) dx = (w - 1) - dx;
    return std::hypot(dx, yb - ya);
  }
};

// A mirror ball's perspective map and reflectance, tabulated once against the orthographic radius
// s = sin(theta / 2) (what discRadius gives without trigonometry): the disc radius rho(s) and the
// gain 1 / F(incidence) (layout_maps.h). Both are smooth in s up to the rim's angle (rho has zero
// slope there, as the orthographic ball has at straight back), so linear interpolation between
// 4096 entries is within 1e-7 radii of the Newton solution (convert_test checks it).
struct BallTable {
  bool perspective = false;
  float sMax = 1;   // s of the rim's angle (1 orthographic)
  float scale = 0;  // entries per unit of s
  std::vector<float> rho, gain;

  __attribute__((always_inline)) void lookup(float s, float& r, float* g) const {
    const float u = std::clamp(s, 0.0f, sMax) * scale;
    const int last = static_cast<int>(rho.size()) - 1;
    const int i = std::min(static_cast<int>(u), last - 1);
    const float t = u - static_cast<float>(i);
    if (perspective) r = rho[i] + t * (rho[i + 1] - rho[i]);
    if (g) *g = gain[i] + t * (gain[i + 1] - gain[i]);
  }
};

// Angular map or mirror ball inside a circle; the image is edge-extended past the rim.
struct DiscSource {
  const float* p;
  int w, h, c;
  float cx, cy, radius;
  bool ball;
  // ball: directions whose orthographic radius sin(theta / 2) is beyond this are clamped to it
  float maxBallRadius;
  const BallTable* table = nullptr;  // ball: the perspective map and reflectance; null: neither

  // Returns true when the position was clamped (mirror-ball rim).
  __attribute__((always_inline)) bool coords(glm::vec3 d, float& X, float& Y,
                                             float* gain = nullptr) const {
    float r = discRadius(d, ball);
    const bool clamped = ball && r > maxBallRadius;
    if (clamped) r = maxBallRadius;
    if (table) table->lookup(r, r, gain);
    float a, b;
    discPosition(d, r, a, b);
    X = cx + radius * a;
    Y = cy - radius * b;
    return clamped;
  }
  __attribute__((always_inline)) bool sample(glm::vec3 d, float* out) const {
    float X, Y, gain = 1;
    const bool clamped = coords(d, X, Y, &gain);
    clampedFetch(p, w, h, c, X, Y, out);
    if (table)
      for (int k = 0; k < 3; ++k) out[k] *= gain;
    return clamped;
  }
  float distance(glm::vec3 a, glm::vec3 b) const {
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

struct CubeSource {
  const PaddedCube* cube;

  __attribute__((always_inline)) bool sample(glm::vec3 d, float* out) const {
    float a, b;
    const int f = glFace(d, a, b);
    const int n = cube->n;
    // Padded coordinates: the border texels are the neighbours', so clamping is seamless.
    clampedFetch(cube->faces[f].data(), n + 2, n + 2, 3, 0.5f * (a + 1) * n + 1,
                 0.5f * (b + 1) * n + 1, out);
    return false;
  }
  float distance(glm::vec3 p, glm::vec3 q) const {
    float a0, b0, a1, b1;
    const int f = glFace(p, a0, b0);
    onFace(glFramesOf<float>()[f], q, a1, b1);
    return 0.5f * cube->n * std::hypot(a1 - a0, b1 - b0);
  }
};

// ImfEnvmap's cube (faces stacked, texel centres on the face edges), through its helpers:
// direction -> face and positionInFace -> image position, as exrenvmap looks a direction up.
struct OpenExrCubeSource {
  const float* p;
  int n, c;  // face size; the image is n x 6n

  __attribute__((always_inline)) bool sample(glm::vec3 d, float* out) const {
    int face;
    const Imath::V2f pos = exrCubePosition(n, Imath::V3f(d.x, d.y, d.z), face);
    // Edges are shared between faces, so clamping inside the face is seamless.
    const float* base = p + static_cast<std::size_t>(face) * n * n * c;
    clampedFetch(base, n, n, c, pos.x, pos.y - static_cast<float>(face * n), out);
    return false;
  }
  float distance(glm::vec3 p0, glm::vec3 q) const {
    float a0, b0, a1, b1;
    const int f = glFace(p0, a0, b0);
    onFace(glFramesOf<float>()[f], q, a1, b1);
    return 0.5f * (n - 1) * std::hypot(a1 - a0, b1 - b0);
  }
};

// Sources without reduced levels: spacing is the distance between the directions.
// Column and row spans of a footprint (spans: u column, u row, v column, v row, in source
// texels) and the reduced level that suits it; sources without levels report the whole
// distance as a column span at level 0.
template <class Src>
PROBE_HOT void footprintOf(const Src& src, glm::vec3 d, glm::vec3 du, glm::vec3 dv, float* spans,
                           int& level) {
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
PROBE_HOT bool sampleAt(const Src& src, glm::vec3 d, float* out, int level) {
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
  __attribute__((always_inline)) bool dir(float x, float y, glm::vec3& d) const {
    d = latLongDirection(x, y, width, height);
    return true;
  }
  __attribute__((always_inline)) float solidAngle(float, float y) const {
    return latLongSolidAngle(y, width, height);
  }
};

struct DiscTarget {
  int width, height;
  float cx, cy, radius;
  bool ball;
  float ballRadii = 0;  // ball: the camera's distance in ball radii; 0: orthographic
  __attribute__((always_inline)) bool dir(float x, float y, glm::vec3& d) const {
    if (ballRadii > 0)
      return perspectiveBallDirection((x - cx) / radius, (cy - y) / radius, ballRadii, d);
    return discDirection((x - cx) / radius, (cy - y) / radius, ball, d);
  }
  __attribute__((always_inline)) float solidAngle(float x, float y) const {
    if (ballRadii > 0)
      return perspectiveBallSolidAngle((x - cx) / radius, (cy - y) / radius, ballRadii) /
             (radius * radius);
    return discSolidAngle((x - cx) / radius, (cy - y) / radius, ball) / (radius * radius);
  }
};

// One GL face of a cube map.
struct CubeFaceTarget {
  int width, height;  // both the face size
  int face;
  FaceFrameOf<float> frame = glFramesOf<float>()[face];
  __attribute__((always_inline)) bool dir(float x, float y, glm::vec3& d) const {
    d = faceDirection(frame, 2 * x / width - 1, 2 * y / height - 1);
    return true;
  }
  __attribute__((always_inline)) float solidAngle(float x, float y) const {
    return faceSolidAngle(2 * x / width - 1, 2 * y / height - 1, static_cast<float>(width));
  }
};

// ImfEnvmap's cube, n x 6n, through its helpers: a texel's image position goes back to its
// face's positionInFace (the inverse of CubeMap::pixelPosition) before CubeMap::direction, as
// exrenvmap fills a cube.
struct OpenExrCubeTarget {
  int width, height;
  std::array<ExrFaceInverse, 6> faces = exrFaceInverses(width);  // from width (n) above
  __attribute__((always_inline)) bool dir(float x, float y, glm::vec3& d) const {
    const int n = width;
    const int f = std::clamp(static_cast<int>(y) / n, 0, 5);
    const Imath::V3f v = exrCubeDirection(n, f, faces[f], x, y);
    d = {v.x, v.y, v.z};
    return true;
  }
  __attribute__((always_inline)) float solidAngle(float x, float y) const {
    const int n = width;
    const float fy = y - std::floor(y / n) * n;
    const float span = n - 1.0f;
    return faceSolidAngle(2 * (x - 0.5f) / span - 1, 2 * (fy - 0.5f) / span - 1, span);
  }
};

}  // namespace probe::detail
