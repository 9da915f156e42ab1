// The six faces of each cube-type layout: where each sits in the image and how it is oriented.
// A face's frame maps its position (a, b) in [-1, 1]^2 (a to the right, b down the image) to the
// direction n + a r + b d. The OpenGL frames follow the cube map specification's (sc, tc, ma)
// table; the cross frames unfold the cube round the forward (-Z) face.
#pragma once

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
