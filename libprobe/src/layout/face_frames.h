// The six faces of each cube-type layout: where each sits in the image and how it is oriented.
// A face's frame maps its position (a, b) in [-1, 1]^2 (a to the right, b down the image) to the
// direction n + a r + b d. The OpenGL frames follow the cube map specification's (sc, tc, ma)
// table; the cross frames unfold the cube round the forward (-Z) face.
#pragma once

#include <ImfEnvmap.h>

#include <array>

#include "probe/layout/cubemap.h"
#include "probe/layout/directions.h"

namespace probe::detail {

struct FaceFrame {
  Vec3 n, r, d;
};

struct FaceCell {
  CubeFace face;
  int col, row;
  FaceFrame frame;
};

inline double dot(Vec3 a, Vec3 b) { return a.x * b.x + a.y * b.y + a.z * b.z; }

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
    case Layout::VCross: return vcross;
    case Layout::HCross: return hcross;
    default: return hstrip;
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
  float ox = 0, oy = 0;                    // the slot position of positionInFace (0, 0)
  float xx = 1, xy = 0, yx = 0, yy = 1;    // pif.x = xx dx + xy dy, pif.y = yx dx + yy dy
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

// Faces across and down in a cube-type layout's image.
inline std::array<int, 2> cellGrid(Layout layout) {
  switch (layout) {
    case Layout::VCross: return {3, 4};
    case Layout::HCross: return {4, 3};
    case Layout::HStrip: return {6, 1};
    case Layout::Cube: return {1, 6};
    default: return {0, 0};
  }
}

}  // namespace probe::detail
