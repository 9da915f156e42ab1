#include "probe/layout/directions.h"

#include <ImfEnvmap.h>

#include <algorithm>
#include <cmath>
#include <numbers>

#include "face_frames.h"
#include "probe/core/error.h"
#include "probe/layout/cubemap.h"

namespace probe {
namespace {

constexpr double kPi = std::numbers::pi;

Vec3 normalized(Vec3 v) {
  const double n = std::sqrt(detail::dot(v, v));
  return n > 0 ? Vec3{v.x / n, v.y / n, v.z / n} : Vec3{0, 0, -1};
}

Vec3 fromFrame(const detail::FaceFrame& f, double a, double b) {
  return normalized({f.n.x + a * f.r.x + b * f.d.x, f.n.y + a * f.r.y + b * f.d.y,
                     f.n.z + a * f.r.z + b * f.d.z});
}

Imath::Box2i windowOf(const LayoutGeometry& g) {
  return Imath::Box2i(Imath::V2i(0, 0), Imath::V2i(g.width - 1, g.height - 1));
}

// The angle from forward (-Z) and the unit direction of the disc position it is seen at.
Vec3 discDirection(double theta, double a, double b, double r) {
  if (r <= 0) return {0, 0, -1};
  const double s = std::sin(theta) / r;
  return {s * a, s * b, -std::cos(theta)};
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
    case Layout::LatLong: {
      if (g.openexrLatLong) {
        const Imath::V3f d = Imf::LatLongMap::direction(
            windowOf(g), Imath::V2f(static_cast<float>(x - 0.5), static_cast<float>(y - 0.5)));
        return normalized({d.x, d.y, d.z});
      }
      const double phi = 2 * kPi * (x / g.width - 0.5);
      const double theta = kPi * (0.5 - y / g.height);
      return Vec3{std::sin(phi) * std::cos(theta), std::sin(theta), -std::cos(phi) * std::cos(theta)};
    }
    case Layout::Angular:
    case Layout::MirrorBall: {
      const double a = (x - g.disc.cx) / g.disc.radius, b = (g.disc.cy - y) / g.disc.radius;
      const double r = std::hypot(a, b);
      if (r > 1) return std::nullopt;
      const double theta = g.layout == Layout::Angular ? kPi * r : 2 * std::asin(std::min(1.0, r));
      return discDirection(theta, a, b, r);
    }
    case Layout::Cube: {
      const int n = g.faceSize();
      const int f = std::clamp(static_cast<int>(std::floor(y / n)), 0, 5);
      // The texel's place in its face's slot back to the face's positionInFace (the inverse of
      // CubeMap::pixelPosition, which directionToPixel goes through), then its direction.
      const Imath::V3f d = Imf::CubeMap::direction(
          static_cast<Imf::CubeMapFace>(f), windowOf(g),
          detail::exrFaceInverse(f, n).positionInFace(static_cast<float>(x - 0.5),
                                                      static_cast<float>(y - f * n - 0.5)));
      return normalized({d.x, d.y, d.z});
    }
    case Layout::VCross:
    case Layout::HCross:
    case Layout::HStrip: {
      const int n = g.faceSize();
      const int col = static_cast<int>(std::floor(x / n)), row = static_cast<int>(std::floor(y / n));
      for (const detail::FaceCell& cell : detail::faceCells(g.layout)) {
        if (cell.col != col || cell.row != row) continue;
        const double a = 2 * (x - col * n) / n - 1, b = 2 * (y - row * n) / n - 1;
        return fromFrame(cell.frame, a, b);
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
        const Imath::V2f p = Imf::LatLongMap::pixelPosition(
            windowOf(g), Imath::V3f(static_cast<float>(dir.x), static_cast<float>(dir.y),
                                    static_cast<float>(dir.z)));
        return {p.x + 0.5, p.y + 0.5};
      }
      const double phi = std::atan2(dir.x, -dir.z);
      const double theta = std::atan2(dir.y, std::hypot(dir.x, dir.z));
      return {(phi / (2 * kPi) + 0.5) * g.width, (0.5 - theta / kPi) * g.height};
    }
    case Layout::Angular:
    case Layout::MirrorBall: {
      const Vec3 d = normalized(dir);
      const double t = std::hypot(d.x, d.y);
      const double theta = std::atan2(t, -d.z);
      const double r = g.layout == Layout::Angular ? theta / kPi : std::sin(0.5 * theta);
      if (t <= 0) return {g.disc.cx + (d.z > 0 ? g.disc.radius : 0.0), g.disc.cy};
      return {g.disc.cx + g.disc.radius * r * d.x / t, g.disc.cy - g.disc.radius * r * d.y / t};
    }
    case Layout::Cube: {
      Imf::CubeMapFace face;
      Imath::V2f inFace;
      const Imath::Box2i window = windowOf(g);
      Imf::CubeMap::faceAndPixelPosition(
          Imath::V3f(static_cast<float>(dir.x), static_cast<float>(dir.y), static_cast<float>(dir.z)),
          window, face, inFace);
      const Imath::V2f p = Imf::CubeMap::pixelPosition(face, window, inFace);
      return {p.x + 0.5, p.y + 0.5};
    }
    case Layout::VCross:
    case Layout::HCross:
    case Layout::HStrip: {
      CubeFace face;
      double s, t;
      cubeFaceCoordinates(dir, face, s, t);
      const Vec3 d = dir;
      const int n = g.faceSize();
      for (const detail::FaceCell& cell : detail::faceCells(g.layout)) {
        if (cell.face != face) continue;
        const double major = detail::dot(d, cell.frame.n);
        const double a = detail::dot(d, cell.frame.r) / major, b = detail::dot(d, cell.frame.d) / major;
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
      const auto d = pixelToDirection(g, x, y);
      const double cosLat = std::sqrt(std::max(0.0, 1 - d->y * d->y));
      if (g.openexrLatLong) {
        // Texel centres on the seam: the first and last columns share it (trapezoid weights).
        const int xi = static_cast<int>(std::floor(x));
        const double edge = (xi == 0 || xi == g.width - 1) ? 0.5 : 1.0;
        return edge * (2 * kPi / (g.width - 1)) * (kPi / (g.height - 1)) * cosLat;
      }
      return (2 * kPi / g.width) * (kPi / g.height) * cosLat;
    }
    case Layout::Angular:
    case Layout::MirrorBall: {
      const double a = (x - g.disc.cx) / g.disc.radius, b = (g.disc.cy - y) / g.disc.radius;
      const double r = std::hypot(a, b);
      if (r > 1) return 0;
      const double perArea = g.layout == Layout::MirrorBall
                                 ? 4.0
                                 : (r > 1e-9 ? kPi * std::sin(kPi * r) / r : kPi * kPi);
      return perArea / (g.disc.radius * g.disc.radius);
    }
    case Layout::Cube:
    case Layout::VCross:
    case Layout::HCross:
    case Layout::HStrip: {
      if (!pixelToDirection(g, x, y)) return 0;
      const int n = g.faceSize();
      const double span = g.layout == Layout::Cube ? n - 1.0 : n;
      double a, b, edge = 1;
      if (g.layout == Layout::Cube) {
        // Texel centres on the face edges, each edge stored by both faces: trapezoid weights.
        const double fy = y - std::floor(y / n) * n;
        const int xi = static_cast<int>(std::floor(x)), yi = static_cast<int>(std::floor(fy));
        if (xi == 0 || xi == n - 1) edge *= 0.5;
        if (yi == 0 || yi == n - 1) edge *= 0.5;
        a = 2 * (std::floor(x) + 0.5 - 0.5) / span - 1;
        b = 2 * (std::floor(fy) + 0.5 - 0.5) / span - 1;
      } else {
        a = 2 * (x - std::floor(x / n) * n) / n - 1;
        b = 2 * (y - std::floor(y / n) * n) / n - 1;
      }
      return edge * (4 / (span * span)) / std::pow(1 + a * a + b * b, 1.5);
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
