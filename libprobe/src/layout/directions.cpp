#include "probe/layout/directions.h"

#include <ImfEnvmap.h>

#include <algorithm>
#include <cmath>
#include <glm/geometric.hpp>
#include <numbers>

#include "face_frames.h"
#include "probe/core/error.h"
#include "probe/layout/cubemap.h"

namespace probe {
namespace {

constexpr double kPi = std::numbers::pi;

Vec3 normalized(Vec3 v) {
  const double n = glm::length(v);
  return n > 0 ? v / n : Vec3{0, 0, -1};
}

Vec3 fromExr(const Imath::V3f& d) { return normalized({d.x, d.y, d.z}); }
Imath::V3f toExr(const Vec3& d) {
  return Imath::V3f(static_cast<float>(d.x), static_cast<float>(d.y), static_cast<float>(d.z));
}

// Disc coordinates (a, b) of continuous pixel position (x, y).
void discCoordinates(const LayoutGeometry& g, double x, double y, double& a, double& b) {
  a = (x - g.disc.cx) / g.disc.radius;
  b = (g.disc.cy - y) / g.disc.radius;
}

}  // namespace

bool isCubeLayout(Layout layout) {
  return layout == Layout::VCross || layout == Layout::HCross || layout == Layout::Cube ||
         layout == Layout::HStrip;
}

LayoutGeometry LayoutGeometry::of(Layout layout, int width, int height) {
  LayoutGeometry g;
  g.layout = layout;
  g.width = width;
  g.height = height;
  if (width <= 0 || height <= 0) throw Error("empty image");
  const std::string size = std::to_string(width) + " x " + std::to_string(height);
  const std::string name(layoutName(layout));
  if (layout == Layout::LatLong && width != 2 * height)
    throw Error(size + " does not fit latlong (width must be twice the height)");
  if (layout == Layout::Angular && width != height)
    throw Error(size + " does not fit angular (the disc must fill a square image)");
  if (isCubeLayout(layout)) {
    const auto [cols, rows] = detail::cellGrid(layout);
    if (width % cols != 0 || height % rows != 0 || width / cols != height / rows)
      throw Error(size + " does not fit " + name + " (" + std::to_string(cols) + " x " +
                  std::to_string(rows) + " square faces)");
    if (layout == Layout::Cube && width < 2)
      throw Error(size + ": an OpenEXR cube needs faces of at least 2 x 2");
  }
  if (layout == Layout::Angular || layout == Layout::MirrorBall)
    g.disc = {0.5 * width, 0.5 * height, 0.5 * std::min(width, height)};
  return g;
}

int LayoutGeometry::faceSize() const {
  const auto [cols, rows] = detail::cellGrid(layout);
  (void)rows;
  return cols > 0 ? width / cols : 0;
}

std::optional<Vec3> pixelToDirection(const LayoutGeometry& g, double x, double y) {
  switch (g.layout) {
    case Layout::LatLong:
      if (g.openexrLatLong)
        return fromExr(detail::exrLatLongDirection(g.width, g.height, static_cast<float>(x),
                                                   static_cast<float>(y)));
      return detail::latLongDirection(x, y, g.width, g.height);
    case Layout::Angular:
    case Layout::MirrorBall: {
      double a, b;
      discCoordinates(g, x, y, a, b);
      Vec3 d;
      if (g.layout == Layout::MirrorBall && g.ballDistance > 0) {
        if (!detail::perspectiveBallDirection(a, b, 2 * g.ballDistance, d)) return std::nullopt;
        return d;
      }
      if (!detail::discDirection(a, b, g.layout == Layout::MirrorBall, d)) return std::nullopt;
      return d;
    }
    case Layout::Cube: {
      const int n = g.faceSize();
      const int f = std::clamp(static_cast<int>(std::floor(y / n)), 0, 5);
      return fromExr(detail::exrCubeDirection(n, f, detail::exrFaceInverse(f, n),
                                              static_cast<float>(x), static_cast<float>(y)));
    }
    case Layout::VCross:
    case Layout::HCross:
    case Layout::HStrip: {
      const int n = g.faceSize();
      const int col = static_cast<int>(std::floor(x / n)),
                row = static_cast<int>(std::floor(y / n));
      for (const detail::FaceCell& cell : detail::faceCells(g.layout)) {
        if (cell.col != col || cell.row != row) continue;
        const double a = 2 * (x - col * n) / n - 1, b = 2 * (y - row * n) / n - 1;
        return normalized(detail::faceDirection(cell.frame, a, b));
      }
      return std::nullopt;
    }
  }
  return std::nullopt;
}

std::array<double, 2> directionToPixel(const LayoutGeometry& g, Vec3 dir) {
  switch (g.layout) {
    case Layout::LatLong: {
      if (g.openexrLatLong) {
        const Imath::V2f p = detail::exrLatLongPosition(g.width, g.height, toExr(dir));
        return {p.x, p.y};
      }
      double x, y;
      detail::latLongPosition(dir, g.width, g.height, x, y);
      return {x, y};
    }
    case Layout::Angular:
    case Layout::MirrorBall: {
      double a, b;
      if (g.layout == Layout::MirrorBall && g.ballDistance > 0) {
        const double theta = std::atan2(std::hypot(dir.x, dir.y), -dir.z);
        detail::discPosition(dir, detail::perspectiveBallRadius(theta, 2 * g.ballDistance), a, b);
        return {g.disc.cx + g.disc.radius * a, g.disc.cy - g.disc.radius * b};
      }
      detail::discPosition(dir, detail::discRadius(dir, g.layout == Layout::MirrorBall), a, b);
      return {g.disc.cx + g.disc.radius * a, g.disc.cy - g.disc.radius * b};
    }
    case Layout::Cube: {
      int face;
      const Imath::V2f p = detail::exrCubePosition(g.faceSize(), toExr(dir), face);
      return {p.x, p.y};
    }
    case Layout::VCross:
    case Layout::HCross:
    case Layout::HStrip: {
      double ga, gb;
      const auto face = static_cast<CubeFace>(detail::glFace(dir, ga, gb));
      const int n = g.faceSize();
      for (const detail::FaceCell& cell : detail::faceCells(g.layout)) {
        if (cell.face != face) continue;
        double a, b;
        detail::onFace(cell.frame, dir, a, b);
        return {(cell.col + 0.5 * (a + 1)) * n, (cell.row + 0.5 * (b + 1)) * n};
      }
      return {0, 0};
    }
  }
  return {0, 0};
}

double solidAnglePerPixel(const LayoutGeometry& g, double x, double y) {
  switch (g.layout) {
    case Layout::LatLong: {
      if (g.openexrLatLong) {
        // Texel centres on the seam: the first and last columns share it (trapezoid weights).
        const double up = pixelToDirection(g, x, y)->y;
        const double cosLat = std::sqrt(std::max(0.0, 1 - up * up));
        const int xi = static_cast<int>(std::floor(x));
        const double edge = (xi == 0 || xi == g.width - 1) ? 0.5 : 1.0;
        return edge * (2 * kPi / (g.width - 1)) * (kPi / (g.height - 1)) * cosLat;
      }
      return detail::latLongSolidAngle(y, g.width, g.height);
    }
    case Layout::Angular:
    case Layout::MirrorBall: {
      double a, b;
      discCoordinates(g, x, y, a, b);
      if (g.layout == Layout::MirrorBall && g.ballDistance > 0)
        return detail::perspectiveBallSolidAngle(a, b, 2 * g.ballDistance) /
               (g.disc.radius * g.disc.radius);
      return detail::discSolidAngle(a, b, g.layout == Layout::MirrorBall) /
             (g.disc.radius * g.disc.radius);
    }
    case Layout::Cube: {
      // Texel centres on the face edges, each edge stored by both faces: trapezoid weights.
      const int n = g.faceSize();
      const double span = n - 1.0;
      const double fy = y - std::floor(y / n) * n;
      const int xi = static_cast<int>(std::floor(x)), yi = static_cast<int>(std::floor(fy));
      const double edge =
          (xi == 0 || xi == n - 1 ? 0.5 : 1.0) * (yi == 0 || yi == n - 1 ? 0.5 : 1.0);
      return edge * detail::faceSolidAngle(2 * xi / span - 1, 2 * yi / span - 1, span);
    }
    case Layout::VCross:
    case Layout::HCross:
    case Layout::HStrip: {
      if (!pixelToDirection(g, x, y)) return 0;
      const double n = g.faceSize();
      const double a = 2 * (x - std::floor(x / n) * n) / n - 1,
                   b = 2 * (y - std::floor(y / n) * n) / n - 1;
      return detail::faceSolidAngle(a, b, n);
    }
  }
  return 0;
}

Rotation Rotation::fromYawPitchRoll(double yaw, double pitch, double roll) {
  const double k = kPi / 180;
  const double cy = std::cos(yaw * k), sy = std::sin(yaw * k);
  const double cp = std::cos(pitch * k), sp = std::sin(pitch * k);
  const double cr = std::cos(-roll * k), sr = std::sin(-roll * k);
  const std::array<double, 9> ry{cy, 0, sy, 0, 1, 0, -sy, 0, cy};
  const std::array<double, 9> rx{1, 0, 0, 0, cp, -sp, 0, sp, cp};
  const std::array<double, 9> rz{cr, -sr, 0, sr, cr, 0, 0, 0, 1};
  auto mul = [](const std::array<double, 9>& a, const std::array<double, 9>& b) {
    std::array<double, 9> c{};
    for (int i = 0; i < 3; ++i)
      for (int j = 0; j < 3; ++j)
        for (int l = 0; l < 3; ++l) c[i * 3 + j] += a[i * 3 + l] * b[l * 3 + j];
    return c;
  };
  Rotation r;
  r.m = mul(mul(ry, rx), rz);
  return r;
}

Vec3 Rotation::apply(Vec3 v) const {
  return {m[0] * v.x + m[1] * v.y + m[2] * v.z, m[3] * v.x + m[4] * v.y + m[5] * v.z,
          m[6] * v.x + m[7] * v.y + m[8] * v.z};
}

Rotation Rotation::transposed() const {
  Rotation t;
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) t.m[i * 3 + j] = m[j * 3 + i];
  return t;
}

bool Rotation::isIdentity() const {
  const std::array<double, 9> id{1, 0, 0, 0, 1, 0, 0, 0, 1};
  for (int i = 0; i < 9; ++i)
    if (std::abs(m[i] - id[i]) > 1e-12) return false;
  return true;
}

}  // namespace probe
