// The six faces of each cube-type layout: where each sits in the image and how it is oriented.
// A face's frame maps its position (a, b) in [-1, 1]^2 (a to the right, b down the image) to the
// direction n + a r + b d. The OpenGL frames follow the cube map specification's (sc, tc, ma)
// table; the cross frames unfold the cube round the forward (-Z) face.
#pragma once

#include <ImfEnvmap.h>

#include <array>
#include <glm/geometric.hpp>

#include "layout_maps.h"
#include "probe/layout/cubemap.h"
#include "probe/layout/directions.h"

namespace probe::detail {

using FaceFrame = FaceFrameOf<double>;

struct FaceCell {
  CubeFace face;
  int col, row;
  FaceFrame frame;
};

// OpenGL / KTX frames, indexed by CubeFace.
inline const std::array<FaceFrame, 6>& glFrames() {
  static const std::array<FaceFrame, 6> frames = {{
      {{1, 0, 0}, {0, 0, -1}, {0, -1, 0}},   // +X: sc = -z, tc = -y
      {{-1, 0, 0}, {0, 0, 1}, {0, -1, 0}},   // -X: sc = +z, tc = -y
      {{0, 1, 0}, {1, 0, 0}, {0, 0, 1}},     // +Y: sc = +x, tc = +z
      {{0, -1, 0}, {1, 0, 0}, {0, 0, -1}},   // -Y: sc = +x, tc = -z
      {{0, 0, 1}, {1, 0, 0}, {0, -1, 0}},    // +Z: sc = +x, tc = -y
      {{0, 0, -1}, {-1, 0, 0}, {0, -1, 0}},  // -Z: sc = -x, tc = -y
  }};
  return frames;
}

// The same frames in another precision (the resampler's float), converted once.
template <class T>
const std::array<FaceFrameOf<T>, 6>& glFramesOf() {
  static const std::array<FaceFrameOf<T>, 6> frames = [] {
    std::array<FaceFrameOf<T>, 6> out;
    for (int i = 0; i < 6; ++i)
      out[i] = {Dir<T>(glFrames()[i].n), Dir<T>(glFrames()[i].r), Dir<T>(glFrames()[i].d)};
    return out;
  }();
  return frames;
}

// The cells of vcross, hcross and hstrip (columns and rows in faces).
inline const std::array<FaceCell, 6>& faceCells(Layout layout) {
  static const std::array<FaceCell, 6> vcross = {{
      {CubeFace::PosY, 1, 0, {{0, 1, 0}, {1, 0, 0}, {0, 0, -1}}},
      {CubeFace::NegX, 0, 1, {{-1, 0, 0}, {0, 0, -1}, {0, -1, 0}}},
      {CubeFace::NegZ, 1, 1, {{0, 0, -1}, {1, 0, 0}, {0, -1, 0}}},
      {CubeFace::PosX, 2, 1, {{1, 0, 0}, {0, 0, 1}, {0, -1, 0}}},
      {CubeFace::NegY, 1, 2, {{0, -1, 0}, {1, 0, 0}, {0, 0, 1}}},
      {CubeFace::PosZ, 1, 3, {{0, 0, 1}, {1, 0, 0}, {0, 1, 0}}},  // upside down
  }};
  static const std::array<FaceCell, 6> hcross = {{
      {CubeFace::PosY, 1, 0, {{0, 1, 0}, {1, 0, 0}, {0, 0, -1}}},
      {CubeFace::NegX, 0, 1, {{-1, 0, 0}, {0, 0, -1}, {0, -1, 0}}},
      {CubeFace::NegZ, 1, 1, {{0, 0, -1}, {1, 0, 0}, {0, -1, 0}}},
      {CubeFace::PosX, 2, 1, {{1, 0, 0}, {0, 0, 1}, {0, -1, 0}}},
      {CubeFace::PosZ, 3, 1, {{0, 0, 1}, {-1, 0, 0}, {0, -1, 0}}},
      {CubeFace::NegY, 1, 2, {{0, -1, 0}, {1, 0, 0}, {0, 0, 1}}},
  }};
  static const std::array<FaceCell, 6> hstrip = [] {
    std::array<FaceCell, 6> cells{};
    for (int i = 0; i < 6; ++i) cells[i] = {kCubeFaces[i], i, 0, glFrames()[i]};
    return cells;
  }();
  switch (layout) {
    case Layout::VCross:
      return vcross;
    case Layout::HCross:
      return hcross;
    default:
      return hstrip;
  }
}

// OpenEXR's envmap=cube: ImfEnvmap's CubeMap::direction and faceAndPixelPosition work in a
// face's positionInFace, which is not where the texel sits in the face's slot of the image:
// CubeMap::pixelPosition turns it into the image position, turning or flipping it per face
// (+X: column = pif.y, row = n-1 - pif.x; -X: column = n-1 - pif.y, row = n-1 - pif.x;
// +Y: row flipped; -Y: as is; +Z: both flipped; -Z: row flipped). exrenvmap reads and writes
// through that map, so probe must too. This is its inverse, read off pixelPosition itself:
// positionInFace = m * (position in the slot - origin), m a signed permutation.
struct ExrFaceInverse {
  float ox = 0, oy = 0;                  // the slot position of positionInFace (0, 0)
  float xx = 1, xy = 0, yx = 0, yy = 1;  // pif.x = xx dx + xy dy, pif.y = yx dx + yy dy
  Imath::V2f positionInFace(float x, float y) const {
    const float dx = x - ox, dy = y - oy;
    return Imath::V2f(xx * dx + xy * dy, yx * dx + yy * dy);
  }
};

// For face f of an n x 6n cube; positions in the slot are (x, y - f n), in OpenEXR's pixel
// coordinates (texel centres on integers).
inline ExrFaceInverse exrFaceInverse(int f, int n) {
  const Imath::Box2i window(Imath::V2i(0, 0), Imath::V2i(n - 1, 6 * n - 1));
  const auto face = static_cast<Imf::CubeMapFace>(f);
  const Imath::V2f o = Imf::CubeMap::pixelPosition(face, window, Imath::V2f(0, 0));
  const Imath::V2f ex = Imf::CubeMap::pixelPosition(face, window, Imath::V2f(1, 0)) - o;
  const Imath::V2f ey = Imf::CubeMap::pixelPosition(face, window, Imath::V2f(0, 1)) - o;
  const float det = ex.x * ey.y - ex.y * ey.x;
  ExrFaceInverse inv;
  inv.ox = o.x;
  inv.oy = o.y - static_cast<float>(f * n);
  inv.xx = ey.y / det;
  inv.xy = -ey.x / det;
  inv.yx = -ex.y / det;
  inv.yy = ex.x / det;
  return inv;
}

inline std::array<ExrFaceInverse, 6> exrFaceInverses(int n) {
  std::array<ExrFaceInverse, 6> all;
  for (int f = 0; f < 6; ++f) all[f] = exrFaceInverse(f, n);
  return all;
}

// ImfEnvmap's two layouts through its own helpers, in its float, in this project's continuous
// pixel coordinates (OpenEXR's put texel centres on integers: half a texel apart).
inline Imath::Box2i exrWindow(int width, int height) {
  return Imath::Box2i(Imath::V2i(0, 0), Imath::V2i(width - 1, height - 1));
}

// envmap=cube, n x 6n: the direction through position (x, y) of face f's slot (inv: face f's
// exrFaceInverse), as exrenvmap fills a cube.
inline Imath::V3f exrCubeDirection(int n, int f, const ExrFaceInverse& inv, float x, float y) {
  return Imf::CubeMap::direction(
      static_cast<Imf::CubeMapFace>(f), exrWindow(n, 6 * n),
      inv.positionInFace(x - 0.5f, y - static_cast<float>(f * n) - 0.5f));
}

// envmap=cube: the image position where a direction is stored, and its face, as exrenvmap looks
// a direction up (positionInFace is not the texel's place in the slot: pixelPosition turns it).
inline Imath::V2f exrCubePosition(int n, Imath::V3f d, int& f) {
  const Imath::Box2i window = exrWindow(n, 6 * n);
  Imf::CubeMapFace face;
  Imath::V2f inFace;
  Imf::CubeMap::faceAndPixelPosition(d, window, face, inFace);
  f = static_cast<int>(face);
  return Imf::CubeMap::pixelPosition(face, window, inFace) + Imath::V2f(0.5f, 0.5f);
}

// envmap=latlong (LatLongMap: the first and last columns both at longitude pi).
inline Imath::V3f exrLatLongDirection(int width, int height, float x, float y) {
  return Imf::LatLongMap::direction(exrWindow(width, height), Imath::V2f(x - 0.5f, y - 0.5f));
}
inline Imath::V2f exrLatLongPosition(int width, int height, Imath::V3f d) {
  return Imf::LatLongMap::pixelPosition(exrWindow(width, height), d) + Imath::V2f(0.5f, 0.5f);
}

// Faces across and down in a cube-type layout's image.
inline std::array<int, 2> cellGrid(Layout layout) {
  switch (layout) {
    case Layout::VCross:
      return {3, 4};
    case Layout::HCross:
      return {4, 3};
    case Layout::HStrip:
      return {6, 1};
    case Layout::Cube:
      return {1, 6};
    default:
      return {0, 0};
  }
}

}  // namespace probe::detail
