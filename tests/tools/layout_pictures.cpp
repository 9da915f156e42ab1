// layout_pictures DIR: writes docs/images/layout-<name>.png, one analytic "compass" environment
// converted into each layout by the library (see docs/layouts.md for the colours).
#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <string>

#include "probe/core/image_io.h"
#include "probe/layout/convert.h"
#include "probe/layout/directions.h"

namespace {

constexpr double kPi = 3.14159265358979323846;

// Colour of the dominant axis, darker on a 15-degree longitude / latitude grid, a white dot
// 10 degrees above forward.
std::array<float, 3> compass(const probe::Vec3& d) {
  const double ax = std::abs(d.x), ay = std::abs(d.y), az = std::abs(d.z);
  std::array<float, 3> c;
  if (ax >= ay && ax >= az)
    c = d.x > 0 ? std::array<float, 3>{0.9f, 0.15f, 0.1f} : std::array<float, 3>{0.1f, 0.8f, 0.85f};
  else if (ay >= az)
    c = d.y > 0 ? std::array<float, 3>{0.15f, 0.8f, 0.15f}
                : std::array<float, 3>{0.8f, 0.15f, 0.8f};
  else
    c = d.z > 0 ? std::array<float, 3>{0.15f, 0.25f, 0.9f}
                : std::array<float, 3>{0.95f, 0.85f, 0.1f};
  const double lon = std::atan2(d.x, -d.z) * 180 / kPi,
               lat = std::asin(std::clamp(d.y, -1.0, 1.0)) * 180 / kPi;
  auto nearLine = [](double deg, double width) {
    const double r = std::fmod(std::abs(deg) + 7.5, 15.0) - 7.5;
    return std::abs(r) < width;
  };
  const bool grid =
      nearLine(lat, 0.6) ||
      (std::abs(lat) < 80 && nearLine(lon, 0.6 / std::max(0.2, std::cos(lat * kPi / 180))));
  if (grid)
    for (float& v : c) v *= 0.45f;
  const probe::Vec3 mark{0, std::sin(10 * kPi / 180), -std::cos(10 * kPi / 180)};
  if (d.x * mark.x + d.y * mark.y + d.z * mark.z > std::cos(3 * kPi / 180)) c = {1, 1, 1};
  return c;
}

}  // namespace

int main(int argc, char** argv) {
  using namespace probe;
  const std::filesystem::path dir = argc > 1 ? argv[1] : "docs/images";
  std::filesystem::create_directories(dir);
  const LayoutGeometry g = LayoutGeometry::of(Layout::LatLong, 2048, 1024);
  Image source(g.width, g.height, 3);
  for (int y = 0; y < g.height; ++y)
    for (int x = 0; x < g.width; ++x) {
      const auto c = compass(*pixelToDirection(g, x + 0.5, y + 0.5));
      for (int k = 0; k < 3; ++k) source.at(x, y, k) = c[k];
    }
  Environment env{source, g};
  for (Layout l : {Layout::LatLong, Layout::Angular, Layout::MirrorBall, Layout::VCross,
                   Layout::HCross, Layout::HStrip, Layout::Cube}) {
    const int face =
        l == Layout::LatLong ? 128 : (l == Layout::HStrip || l == Layout::Cube ? 96 : 112);
    auto size = layoutSizeForFace(l, face);
    if (l == Layout::Angular || l == Layout::MirrorBall) size = {320, 320};
    Image out = convertLayout(env, LayoutGeometry::of(l, size[0], size[1]));
    // Empty cells and the outside of discs: white, so the shape reads on any page.
    for (std::size_t i = 0; i < out.pixelCount(); ++i)
      if (out.pixels[i * 4 + 3] == 0)
        out.pixels[i * 4] = out.pixels[i * 4 + 1] = out.pixels[i * 4 + 2] = 1;
    Image rgb(out.width, out.height, 3);
    for (std::size_t i = 0; i < out.pixelCount(); ++i)
      for (int k = 0; k < 3; ++k) rgb.pixels[i * 3 + k] = out.pixels[i * 4 + k];
    const auto path = dir / ("layout-" + std::string(layoutName(l)) + ".png");
    writeImage(path, rgb);
    std::printf("%s\n", path.c_str());
  }
  return 0;
}
