// The one bilinear fetch of the CPU code: the resampler's sources (samplers.h), bloom's CPU twin
// (bloom.cpp) and layout detection (detect.cpp). Continuous coordinates: texel (i, j) covers
// [i, i+1) x [j, j+1), its centre at (i + 0.5, j + 0.5). RGB comes out; texels of one or two
// channels are grey (their first channel on all three), and no texel is read past its own
// channels. Weights and sums are in T (float in the hot paths, double where precision is cheap).
#pragma once

#include <algorithm>
#include <cstddef>

namespace probe::detail {

#define PROBE_BILINEAR_HOT inline __attribute__((always_inline))

// What lies beyond the grid's edges.
enum class Edge {
  Clamp,    // the outermost texels extend outwards (positions clamp to the outer texel centres)
  LatLong,  // columns wrap; past the first or last row the grid continues half way round, as a
            // lat-long does over its poles (the position must lie in [0, w] x [0, h])
};

// A convex combination of finite floats can round past float's largest value (weights that sum
// to 1 + 1 ulp over values near 3.4e38): such a sum is held at the largest value, never +Inf.
constexpr float kFloatMax = 3.40282347e+38f;  // std::numeric_limits<float>::max()
template <class T>
PROBE_BILINEAR_HOT float finiteMax(T v) {
  return static_cast<float>(std::min(v, static_cast<T>(kFloatMax)));
}

// v clamped to [0, hi], with NaN taken as 0: positions become indices only through this.
template <class T>
PROBE_BILINEAR_HOT T clampIndex(T v, T hi) {
  return std::max(T(0), std::min(v, hi));
}

// Channel k of a c-channel texel, grey texels on all three.
PROBE_BILINEAR_HOT float channelOf(const float* texel, int c, int k) {
  return texel[c >= 3 ? k : 0];
}

// Bilinear blend of RGB at (x0 + tx, y0 + ty) between two rows of c-channel texels.
template <class T>
PROBE_BILINEAR_HOT void lerpRows(const float* r0, const float* r1, int c, int x0, int x1, T tx,
                                 T ty, float* out) {
  const float* a = r0 + x0 * c;
  const float* b = r0 + x1 * c;
  const float* d = r1 + x0 * c;
  const float* e = r1 + x1 * c;
  const T w00 = (1 - tx) * (1 - ty), w10 = tx * (1 - ty), w01 = (1 - tx) * ty, w11 = tx * ty;
  if (c >= 3) {
    for (int k = 0; k < 3; ++k)
      out[k] = finiteMax(w00 * a[k] + w10 * b[k] + w01 * d[k] + w11 * e[k]);
  } else {
    out[0] = out[1] = out[2] = finiteMax(w00 * a[0] + w10 * b[0] + w01 * d[0] + w11 * e[0]);
  }
}

// Bilinear RGB at continuous position (X, Y) of a w x h grid of c-channel texels whose rows
// `row(y)` returns.
template <Edge E, class T, class RowOf>
PROBE_BILINEAR_HOT void bilinearRows(RowOf&& row, int w, int h, int c, T X, T Y, float* out) {
  if constexpr (E == Edge::Clamp) {
    const T fx = clampIndex(X - T(0.5), static_cast<T>(w - 1));
    const T fy = clampIndex(Y - T(0.5), static_cast<T>(h - 1));
    const int x0 = static_cast<int>(fx), y0 = static_cast<int>(fy);
    const int x1 = std::min(x0 + 1, w - 1), y1 = std::min(y0 + 1, h - 1);
    lerpRows(row(y0), row(y1), c, x0, x1, fx - x0, fy - y0, out);
  } else {
    const T fx = X - T(0.5), fy = Y - T(0.5);  // >= -0.5: truncation of (f + 1) is floor + 1
    int x0 = static_cast<int>(fx + 1) - 1, y0 = static_cast<int>(fy + 1) - 1;
    const T tx = fx - x0, ty = fy - y0;
    int x1 = x0 + 1;
    const int y1 = y0 + 1;
    if (x0 < 0) x0 += w;
    if (x1 >= w) x1 -= w;
    if (y0 >= 0 && y1 < h) {
      lerpRows(row(y0), row(y1), c, x0, x1, tx, ty, out);
      return;
    }
    // Beyond a pole the row continues half way round: row 0 (or h-1) at longitude + pi.
    T top[3], bottom[3];
    const int half = w / 2;
    auto rowFetch = [&](int y, T* o) {
      const bool over = y < 0 || y >= h;
      const int yy = y < 0 ? 0 : (y >= h ? h - 1 : y);
      const int a = over ? (x0 + half) % w : x0, b = over ? (x1 + half) % w : x1;
      const float* r = row(yy);
      for (int k = 0; k < 3; ++k)
        o[k] = finiteMax((1 - tx) * channelOf(r + a * c, c, k) + tx * channelOf(r + b * c, c, k));
    };
    rowFetch(y0, top);
    rowFetch(y1, bottom);
    for (int k = 0; k < 3; ++k) out[k] = finiteMax((1 - ty) * top[k] + ty * bottom[k]);
  }
}

// The same over a packed w x h x c buffer.
template <Edge E, class T>
PROBE_BILINEAR_HOT void bilinear(const float* p, int w, int h, int c, T X, T Y, float* out) {
  const std::size_t stride = static_cast<std::size_t>(w) * c;
  bilinearRows<E>([&](int y) { return p + static_cast<std::size_t>(y) * stride; }, w, h, c, X, Y,
                  out);
}

}  // namespace probe::detail
