#include "probe/layout/cubemap.h"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <glm/geometric.hpp>

#include "face_frames.h"
#include "probe/core/error.h"
#include "probe/layout/convert.h"

namespace probe {

std::string_view cubeFaceName(CubeFace face) {
  static constexpr std::array<std::string_view, 6> kNames = {"px", "nx", "py", "ny", "pz", "nz"};
  return kNames[static_cast<int>(face)];
}

Cubemap::Cubemap(int size_, int channels_) : size(size_), channels(channels_) {
  for (Image& f : faces) f = Image(size_, size_, channels_);
}

Vec3 cubeDirection(CubeFace face, double s, double t) {
  return glm::normalize(
      detail::faceDirection(detail::glFrames()[static_cast<int>(face)], 2 * s - 1, 2 * t - 1));
}

void cubeFaceCoordinates(Vec3 d, CubeFace& face, double& s, double& t) {
  double a, b;
  face = static_cast<CubeFace>(detail::glFace(d, a, b));
  s = 0.5 * (a + 1);
  t = 0.5 * (b + 1);
}

double cubeTexelSolidAngle(int size, int x, int y) {
  const double n = size;
  return detail::faceSolidAngle(2 * (x + 0.5) / n - 1, 2 * (y + 0.5) / n - 1, n);
}

namespace {

// For a layout cell and the GL face it holds: the GL texel (i, j) of cell texel (ci, cj). Both
// frames share the normal; their in-face axes differ by a signed swap, so in units of half a
// texel the mapping is exact integer arithmetic.
struct CellMap {
  int ra_r, ra_d, rb_r, rb_d;  // GL a = ra_r * a_cell + ra_d * b_cell; GL b likewise
};

CellMap cellMap(const detail::FaceCell& cell) {
  const detail::FaceFrame& gl = detail::glFrames()[static_cast<int>(cell.face)];
  auto i = [](double v) { return static_cast<int>(std::lround(v)); };
  return {i(glm::dot(cell.frame.r, gl.r)), i(glm::dot(cell.frame.d, gl.r)),
          i(glm::dot(cell.frame.r, gl.d)), i(glm::dot(cell.frame.d, gl.d))};
}

void checkExactLayout(Layout layout) {
  if (layout != Layout::VCross && layout != Layout::HCross && layout != Layout::HStrip)
    throw Error(std::string("cannot repack ") + std::string(layoutName(layout)) +
                " face by face (only vcross, hcross and hstrip)");
}

template <typename Copy>
void forEachCellTexel(Layout layout, int n, Copy&& copy) {
  for (const detail::FaceCell& cell : detail::faceCells(layout)) {
    const CellMap m = cellMap(cell);
    for (int cj = 0; cj < n; ++cj) {
      const int b = 2 * cj + 1 - n;
      for (int ci = 0; ci < n; ++ci) {
        const int a = 2 * ci + 1 - n;
        const int ga = m.ra_r * a + m.ra_d * b, gb = m.rb_r * a + m.rb_d * b;
        copy(cell, cell.col * n + ci, cell.row * n + cj, (ga + n - 1) / 2, (gb + n - 1) / 2);
      }
    }
  }
}

}  // namespace

Cubemap unpackCubeLayout(const Image& image, Layout layout) {
  checkExactLayout(layout);
  const LayoutGeometry g = LayoutGeometry::of(layout, image.width, image.height);
  const int n = g.faceSize();
  Cubemap cube(n, image.channels);
  const std::size_t bytes = sizeof(float) * image.channels;
  forEachCellTexel(layout, n, [&](const detail::FaceCell& cell, int x, int y, int i, int j) {
    std::memcpy(cube.face(cell.face).pixel(i, j), image.pixel(x, y), bytes);
  });
  return cube;
}

Image packCubeLayout(const Cubemap& cube, Layout layout) {
  checkExactLayout(layout);
  const auto [cols, rows] = detail::cellGrid(layout);
  Image image(cols * cube.size, rows * cube.size, cube.channels);
  const std::size_t bytes = sizeof(float) * cube.channels;
  forEachCellTexel(layout, cube.size,
                   [&](const detail::FaceCell& cell, int x, int y, int i, int j) {
                     std::memcpy(image.pixel(x, y), cube.face(cell.face).pixel(i, j), bytes);
                   });
  return image;
}

Cubemap cubemapNextMip(const Cubemap& above, int threads) {
  ConvertOptions options;
  options.invalid = InvalidPixels::Keep;
  return convertToCubemap(Environment(above), std::max(1, above.size / 2), options, nullptr,
                          threads);
}

std::vector<Cubemap> cubemapMipChain(const Cubemap& cube, int threads) {
  std::vector<Cubemap> chain;
  chain.push_back(cube);
  while (chain.back().size > 1) chain.push_back(cubemapNextMip(chain.back(), threads));
  return chain;
}

}  // namespace probe
