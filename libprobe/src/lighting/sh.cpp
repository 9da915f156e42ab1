#include "probe/lighting/sh.h"

#include <cmath>
#include <cstdio>
#include <glm/geometric.hpp>
#include <numbers>

#include "../core/parallel.h"
#include "probe/core/error.h"
#include "probe/layout/directions.h"

namespace probe {
namespace {

constexpr double kPi = std::numbers::pi;

void checkBands(int bands) {
  if (bands < 1 || bands > 3)
    throw Error("spherical harmonics: " + std::to_string(bands) + " bands (1, 2 or 3)");
}

}  // namespace

namespace {

// The basis into b[0 .. bands^2), no allocation (the projections call it per texel).
inline void basisInto(int bands, const Vec3& d, double* b) {
  const double x = d.x, y = d.y, z = d.z;
  b[0] = 0.282095;
  if (bands >= 2) b[1] = 0.488603 * y, b[2] = 0.488603 * z, b[3] = 0.488603 * x;
  if (bands >= 3) {
    b[4] = 1.092548 * x * y, b[5] = 1.092548 * y * z, b[6] = 0.315392 * (3 * z * z - 1);
    b[7] = 1.092548 * x * z, b[8] = 0.546274 * (x * x - y * y);
  }
}

}  // namespace

std::vector<double> shBasis(int bands, const Vec3& d) {
  checkBands(bands);
  std::vector<double> b(static_cast<std::size_t>(bands * bands));
  basisInto(bands, d, b.data());
  return b;
}

namespace {

// sum over `rows` rows of `each(row, add)`, where each calls add(direction, solid angle, rgb) per
// sample: per-row sums added in a fixed order, so the result does not depend on the thread count.
template <typename Each>
SphericalHarmonics accumulate(int bands, int rows, int threads, Each&& each) {
  const int count = bands * bands;
  std::vector<std::vector<std::array<double, 3>>> sums(
      rows, std::vector<std::array<double, 3>>(count, {0, 0, 0}));
  detail::parallelFor(rows, threads, [&](int row) {
    auto& s = sums[row];
    each(row, [&](const Vec3& d, double w, const float* c) {
      double basis[9];
      basisInto(bands, d, basis);
      for (int i = 0; i < count; ++i)
        for (int k = 0; k < 3; ++k) s[i][k] += w * basis[i] * c[k];
    });
  });
  SphericalHarmonics sh;
  sh.bands = bands;
  sh.coefficients.assign(count, {0, 0, 0});
  for (const auto& s : sums)
    for (int i = 0; i < count; ++i)
      for (int k = 0; k < 3; ++k) sh.coefficients[i][k] += s[i][k];
  return sh;
}

}  // namespace

SphericalHarmonics projectSh(const Cubemap& cube, int bands, int threads) {
  checkBands(bands);
  if (cube.size < 1 || cube.channels < 3) throw Error("spherical harmonics need an RGB cube map");
  const int n = cube.size;
  return accumulate(bands, 6 * n, threads, [&](int row, auto&& add) {
    const int f = row / n, y = row % n;
    for (int x = 0; x < n; ++x)
      add(glm::normalize(cubeDirection(static_cast<CubeFace>(f), (x + 0.5) / n, (y + 0.5) / n)),
          cubeTexelSolidAngle(n, x, y), cube.faces[f].pixel(x, y));
  });
}

SphericalHarmonics projectShLatLong(const Image& latlong, int bands, int threads) {
  checkBands(bands);
  if (latlong.width < 2 || latlong.height < 1 || latlong.channels < 3)
    throw Error("spherical harmonics need an RGB lat-long");
  const LayoutGeometry g = LayoutGeometry::of(Layout::LatLong, latlong.width, latlong.height);
  // A lat-long's direction is a column's horizontal heading times the row's cos(latitude), with
  // the row's height as y (+Y up), and its solid angle the row's: both tabulated once, from
  // pixelToDirection and solidAnglePerPixel themselves, so the sum is theirs without per-pixel
  // trigonometry.
  const int w = latlong.width, h = latlong.height;
  std::vector<double> hx(static_cast<std::size_t>(w)), hz(static_cast<std::size_t>(w));
  for (int x = 0; x < w; ++x) {
    const Vec3 d = pixelToDirection(g, x + 0.5, 0.5 * h).value_or(Vec3(0.0));
    const double len = std::hypot(d.x, d.z);
    hx[static_cast<std::size_t>(x)] = len > 0 ? d.x / len : 0.0;
    hz[static_cast<std::size_t>(x)] = len > 0 ? d.z / len : 0.0;
  }
  return accumulate(bands, h, threads, [&](int y, auto&& add) {
    const std::optional<Vec3> first = pixelToDirection(g, 0.5, y + 0.5);
    if (!first) return;
    const double up = first->y, across = std::sqrt(std::max(0.0, 1 - up * up));
    const double solid = solidAnglePerPixel(g, 0.5, y + 0.5);
    for (int x = 0; x < w; ++x)
      add(Vec3(hx[static_cast<std::size_t>(x)] * across, up,
               hz[static_cast<std::size_t>(x)] * across),
          solid, latlong.pixel(x, y));
  });
}

SphericalHarmonics irradianceSh(const SphericalHarmonics& radiance) {
  checkBands(radiance.bands);
  const double a[3] = {kPi, 2 * kPi / 3, kPi / 4};
  SphericalHarmonics e = radiance;
  for (int l = 0, i = 0; l < radiance.bands; ++l)
    for (int m = -l; m <= l; ++m, ++i)
      for (int k = 0; k < 3; ++k) e.coefficients[i][k] *= a[l];
  return e;
}

std::array<double, 3> evaluateSh(const SphericalHarmonics& sh, const Vec3& d) {
  const std::vector<double> basis = shBasis(sh.bands, d);
  std::array<double, 3> out{0, 0, 0};
  for (std::size_t i = 0; i < basis.size() && i < sh.coefficients.size(); ++i)
    for (int k = 0; k < 3; ++k) out[k] += basis[i] * sh.coefficients[i][k];
  return out;
}

std::array<double, 3> directIrradiance(const Cubemap& cube, const Vec3& normal) {
  const int n = cube.size;
  double sum[3] = {0, 0, 0};
  for (int f = 0; f < 6; ++f)
    for (int y = 0; y < n; ++y)
      for (int x = 0; x < n; ++x) {
        const Vec3 d =
            glm::normalize(cubeDirection(static_cast<CubeFace>(f), (x + 0.5) / n, (y + 0.5) / n));
        const double c = glm::dot(normal, d);
        if (c <= 0) continue;
        const double w = c * cubeTexelSolidAngle(n, x, y);
        const float* p = cube.faces[f].pixel(x, y);
        for (int k = 0; k < 3; ++k) sum[k] += w * p[k];
      }
  return {sum[0], sum[1], sum[2]};
}

Cubemap irradianceCube(const Cubemap& source, int size, int threads) {
  if (size < 1) throw Error("an irradiance cube map needs faces of at least 1 texel");
  // The source's texels once: direction, and radiance times solid angle.
  const int n = source.size;
  struct Texel {
    float x, y, z, r, g, b;
  };
  std::vector<Texel> texels;
  texels.reserve(static_cast<std::size_t>(6) * n * n);
  for (int f = 0; f < 6; ++f)
    for (int y = 0; y < n; ++y)
      for (int x = 0; x < n; ++x) {
        const Vec3 d =
            glm::normalize(cubeDirection(static_cast<CubeFace>(f), (x + 0.5) / n, (y + 0.5) / n));
        const double w = cubeTexelSolidAngle(n, x, y);
        const float* p = source.faces[f].pixel(x, y);
        texels.push_back({static_cast<float>(d.x), static_cast<float>(d.y), static_cast<float>(d.z),
                          static_cast<float>(w * p[0]), static_cast<float>(w * p[1]),
                          static_cast<float>(w * p[2])});
      }
  Cubemap out(size, 4);
  detail::parallelFor(6 * size, threads, [&](int row) {
    const int f = row / size, y = row % size;
    for (int x = 0; x < size; ++x) {
      const Vec3 d = glm::normalize(
          cubeDirection(static_cast<CubeFace>(f), (x + 0.5) / size, (y + 0.5) / size));
      const float nx = static_cast<float>(d.x), ny = static_cast<float>(d.y),
                  nz = static_cast<float>(d.z);
      double e[3] = {0, 0, 0};
      for (const Texel& t : texels) {
        const float c = nx * t.x + ny * t.y + nz * t.z;
        if (c <= 0) continue;
        e[0] += c * t.r, e[1] += c * t.g, e[2] += c * t.b;
      }
      float* o = out.faces[f].pixel(x, y);
      for (int k = 0; k < 3; ++k) o[k] = static_cast<float>(e[k] / kPi);
      o[3] = 1.0f;
    }
  });
  return out;
}

std::string shJson(const SphericalHarmonics& radiance, const SphericalHarmonics& irradiance) {
  auto list = [](const SphericalHarmonics& sh) {
    std::string out = "[";
    for (std::size_t i = 0; i < sh.coefficients.size(); ++i) {
      char text[96];
      std::snprintf(text, sizeof text, "%s[%.7g, %.7g, %.7g]", i ? ", " : "", sh.coefficients[i][0],
                    sh.coefficients[i][1], sh.coefficients[i][2]);
      out += text;
    }
    return out + "]";
  };
  return "{\"bands\": " + std::to_string(radiance.bands) + ", \"radiance\": " + list(radiance) +
         ", \"irradiance\": " + list(irradiance) + "}";
}

std::string_view shWindowName(ShWindow w) {
  switch (w) {
    case ShWindow::Hann:
      return "hann";
    case ShWindow::Lanczos:
      return "lanczos";
    case ShWindow::None:
      break;
  }
  return "none";
}

std::optional<ShWindow> parseShWindow(std::string_view name) {
  for (ShWindow w : {ShWindow::None, ShWindow::Hann, ShWindow::Lanczos})
    if (name == shWindowName(w)) return w;
  return std::nullopt;
}

double shWindowFactor(ShWindow w, int l, int bands) {
  if (l <= 0 || w == ShWindow::None) return 1.0;
  const double x = std::numbers::pi * l / bands;
  return w == ShWindow::Hann ? 0.5 * (1 + std::cos(x)) : std::sin(x) / x;
}

SphericalHarmonics windowSh(const SphericalHarmonics& sh, ShWindow w) {
  SphericalHarmonics out = sh;
  for (std::size_t i = 0; i < out.coefficients.size(); ++i) {
    const int l = i == 0 ? 0 : (i < 4 ? 1 : 2);
    const double f = shWindowFactor(w, l, sh.bands);
    for (double& c : out.coefficients[i]) c *= f;
  }
  return out;
}

}  // namespace probe
