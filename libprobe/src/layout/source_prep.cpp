#include "source_prep.h"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <numbers>

#include "../core/bulk_memory.h"
#include "../core/parallel.h"
#include "probe/core/error.h"
#include "probe/core/overloaded.h"

namespace probe {
namespace {

// Fills the pixels just outside a disc (a 3-pixel band) from the rim inwards, so bilinear taps
// at the rim never mix in the black (or the photo) around it.
void extendDiscEdge(Image& image, const Circle& disc) {
  const int c = image.channels;
  for (int y = 0; y < image.height; ++y)
    for (int x = 0; x < image.width; ++x) {
      const double dx = x + 0.5 - disc.cx, dy = y + 0.5 - disc.cy;
      const double r = std::hypot(dx, dy);
      if (r <= disc.radius - 0.5 || r > disc.radius + 3 || r <= 0) continue;
      const double k = (disc.radius - 1.0) / r;
      const int sx = std::clamp(static_cast<int>(disc.cx + dx * k), 0, image.width - 1);
      const int sy = std::clamp(static_cast<int>(disc.cy + dy * k), 0, image.height - 1);
      if (sx == x && sy == y) continue;
      std::memcpy(image.pixel(x, y), image.pixel(sx, sy), sizeof(float) * c);
    }
}

bool isDisc(Layout l) { return l == Layout::Angular || l == Layout::MirrorBall; }

// The promises a caller's Image and Cubemap must keep before any texel is read.
void checkImage(const Image& image) {
  if (image.width <= 0 || image.height <= 0 || image.channels <= 0 ||
      image.pixels.size() != image.pixelCount() * static_cast<std::size_t>(image.channels))
    throw Error("image buffer does not match its size (" + std::to_string(image.width) + " x " +
                std::to_string(image.height) + " x " + std::to_string(image.channels) + ")");
}

void checkCube(const Cubemap& cube) {
  if (cube.size <= 0) throw Error("empty cube map");
  if (cube.size > 16384)
    throw Error("cube map faces of " + std::to_string(cube.size) + " exceed 16384");
  for (const Image& face : cube.faces) {
    checkImage(face);
    if (face.width != cube.size || face.height != cube.size || face.channels != cube.channels)
      throw Error("cube map faces differ from its size or channel count");
  }
}

detail::PaddedCube padCube(const Cubemap& cube, int threads) {
  const int n = cube.size, stride = n + 2, c = cube.channels;
  detail::PaddedCube padded;
  padded.n = n;
  auto src = [&](int f, int i, int j) -> const float* { return cube.faces[f].pixel(i, j); };
  auto channel = [&](const float* p, int k) { return c >= 3 ? p[k] : p[0]; };
  detail::parallelFor(6, threads, [&](int f) {
    std::vector<float>& out = padded.faces[f];
    out.assign(static_cast<std::size_t>(stride) * stride * 3, 0.0f);
    for (int j = 0; j < n; ++j)
      for (int i = 0; i < n; ++i) {
        float* o = out.data() + (static_cast<std::size_t>(j + 1) * stride + i + 1) * 3;
        const float* p = src(f, i, j);
        for (int k = 0; k < 3; ++k) o[k] = channel(p, k);
      }
    // Border texels: the neighbour face's content in the direction the border texel looks at.
    for (int j = -1; j <= n; ++j)
      for (int i = -1; i <= n; ++i) {
        const bool edgeI = i < 0 || i >= n, edgeJ = j < 0 || j >= n;
        if (!edgeI && !edgeJ) continue;
        if (edgeI && edgeJ) continue;  // corners below
        const Vec3 d = cubeDirection(static_cast<CubeFace>(f), (i + 0.5) / n, (j + 0.5) / n);
        CubeFace nf;
        double s, t;
        cubeFaceCoordinates(d, nf, s, t);
        float v[3];
        const Image& face = cube.faces[static_cast<int>(nf)];
        if (c >= 3) {
          detail::clampedFetch(face.pixels.data(), n, n, c, static_cast<float>(s * n),
                               static_cast<float>(t * n), v);
        } else {
          float g[3];
          detail::clampedFetch(face.pixels.data(), n, n, c, static_cast<float>(s * n),
                               static_cast<float>(t * n), g);
          v[0] = v[1] = v[2] = g[0];
        }
        float* o = out.data() + (static_cast<std::size_t>(j + 1) * stride + i + 1) * 3;
        std::copy(v, v + 3, o);
      }
    // Corners: three faces meet; the mean of the corner texel and its two border neighbours.
    for (int cj : {-1, n})
      for (int ci : {-1, n}) {
        const int ii = ci < 0 ? 0 : n - 1, jj = cj < 0 ? 0 : n - 1;
        auto at = [&](int x, int y) {
          return out.data() + (static_cast<std::size_t>(y + 1) * stride + x + 1) * 3;
        };
        float* o = at(ci, cj);
        for (int k = 0; k < 3; ++k)  // in double: three values near float's largest overflow
          o[k] = static_cast<float>(
              (static_cast<double>(at(ii, jj)[k]) + at(ci, jj)[k] + at(ii, cj)[k]) / 3.0);
      }
  });
  return padded;
}

// Polar rows (|latitude| >= 45 degrees) of a lat-long, halved in width per level while the width
// stays even and at least 16.
const detail::LatLongLevels* buildPolarLevels(const Image& image, detail::LatLongLevels& polar,
                                              int threads) {
  const int w = image.width, h = image.height, c = image.channels;
  polar.band = h / 4;
  polar.levels.clear();
  if (polar.band < 1 || w < 32 || w % 2) return nullptr;
  const int band = polar.band;
  int levels = 0;
  while ((w >> (levels + 1)) >= 16 && ((w >> levels) % 2 == 0)) ++levels;
  polar.levels.resize(levels);
  for (int l = 1; l <= levels; ++l)
    detail::resizeBulk(polar.levels[l - 1], static_cast<std::size_t>(w >> l) * 2 * band * 3);
  // Row by row, every level at once: each level's row is made from the one above while it is
  // still in cache, and the source is read once.
  detail::parallelFor(2 * band, threads, [&](int r) {
    const int y = r < band ? r : h - 2 * band + r;
    const float* in = image.pixels.data() + static_cast<std::size_t>(y) * w * c;
    int ic = c;
    for (int l = 1; l <= levels; ++l) {
      const int lw = w >> l;
      float* o = polar.levels[l - 1].data() + static_cast<std::size_t>(r) * lw * 3;
      for (int x = 0; x < lw; ++x)
        for (int k = 0; k < 3; ++k)
          o[x * 3 + k] = 0.5f * in[(2 * x) * ic + k] +
                         0.5f * in[(2 * x + 1) * ic + k];  // halves first: no overflow
      in = o;
      ic = 3;
    }
  });
  return polar.levels.empty() ? nullptr : &polar;
}

}  // namespace

void prepareSource(Image& image, const LayoutGeometry& geometry, InvalidPixels policy,
                   ConvertReport* report, int threads) {
  const std::size_t n = image.pixelCount();
  const int c = image.channels;
  const int colour = std::min(c, 3);
  constexpr float kMax = std::numeric_limits<float>::max();
  const float lowest = policy == InvalidPixels::Clamp ? 0.0f : -kMax;
  const int chunks = 64;
  // Counts per chunk: negative, NaN, +Inf, -Inf. The common case (every sample valid) is one
  // compare pair per sample; +Inf needs the largest finite value, found only when one is seen.
  std::vector<std::array<std::uint64_t, 5>> counts(chunks, {0, 0, 0, 0, 0});
  detail::parallelFor(chunks, threads, [&](int chunk) {
    const std::size_t begin = n * chunk / chunks, end = n * (chunk + 1) / chunks;
    auto& cnt = counts[chunk];
    for (std::size_t i = begin; i < end; ++i) {
      float* p = image.pixels.data() + i * c;
      for (int k = 0; k < colour; ++k) {
        float& v = p[k];
        if (v >= 0.0f && v <= kMax) continue;  // false for NaN and Inf
        if (std::isnan(v)) {
          ++cnt[1];
          v = 0;
        } else if (v > kMax) {
          ++cnt[2];  // fixed below
        } else if (v < -kMax) {
          ++cnt[3];
          v = 0;
        } else {
          ++cnt[0];
          v = std::max(v, lowest);
        }
      }
    }
  });
  std::uint64_t positiveInf = 0;
  for (const auto& cnt : counts) positiveInf += cnt[2];
  if (positiveInf) {
    float largest = 0;
    for (std::size_t i = 0; i < n * c; ++i)
      if (image.pixels[i] <= kMax) largest = std::max(largest, image.pixels[i]);
    for (float& v : image.pixels)
      if (v > kMax) v = largest;
  }
  if (report)
    for (const auto& cnt : counts) {
      report->negativeSamples += cnt[0];
      report->nanSamples += cnt[1];
      report->infSamples += cnt[2] + cnt[3];
    }
  if (isDisc(geometry.layout)) extendDiscEdge(image, geometry.disc);
}

namespace detail {

// Disc layouts: a finite centre and a radius of 1 to 2^24 pixels (beyond, float positions lose
// whole pixels and overflow to NaN: never indices).
void checkGeometry(const LayoutGeometry& g, const char* what) {
  if (g.layout != Layout::Angular && g.layout != Layout::MirrorBall) return;
  const Circle& d = g.disc;
  constexpr double kMax = 16777216.0;
  if (!(d.radius >= 1) || !(d.radius <= kMax))
    throw Error(std::string(what) + " disc's radius must be 1 to 16777216 pixels");
  if (!(std::fabs(d.cx) <= kMax) || !(std::fabs(d.cy) <= kMax))
    throw Error(std::string(what) + " disc's centre must be finite and within 16777216 pixels");
  if (g.layout != Layout::MirrorBall) return;
  if (!(g.ballDistance == 0 || (g.ballDistance > 0.5 && g.ballDistance <= 1e6)))
    throw Error(std::string(what) +
                " mirror ball: the camera is more than 0.5 (and at most 1e6) ball diameters "
                "from the ball's centre, not " +
                std::to_string(g.ballDistance));
  if (!(g.ballReflectance > 0 && g.ballReflectance <= 1))
    throw Error(std::string(what) + " mirror ball: the reflectance is above 0 and at most 1, not " +
                std::to_string(g.ballReflectance));
}

// The mirror ball's table (samplers.h BallTable), from the Newton solution in double.
static void buildBallTable(const LayoutGeometry& g, BallTable& table, float& sClamp) {
  constexpr int kEntries = 4096;
  const double L = 2 * g.ballDistance;
  table.perspective = g.ballDistance > 0;
  const double rimAngle =
      table.perspective ? std::numbers::pi - std::asin(1 / L) : std::numbers::pi;
  table.sMax = static_cast<float>(std::sin(0.5 * rimAngle));
  table.scale = kEntries / table.sMax;
  table.rho.resize(kEntries + 1);
  table.gain.resize(kEntries + 1);
  for (int i = 0; i <= kEntries; ++i) {
    const double s = std::min(1.0, static_cast<double>(table.sMax) * i / kEntries);
    const double theta = 2 * std::asin(s);
    double incidence = 0.5 * theta, rho = s;
    if (table.perspective) rho = perspectiveBallRadius(theta, L, &incidence);
    table.rho[i] = static_cast<float>(rho);
    table.gain[i] = static_cast<float>(1 / schlickReflectance(g.ballReflectance, incidence));
  }
  sClamp = std::min(sClamp, table.sMax);
}

// Everything a conversion reads from its source, checked once before any texel is read (both
// the resampling and the exact-copy paths).
void checkSource(const Environment& env) {
  std::visit(Overloaded{[](const Cubemap& cube) { checkCube(cube); },
                        [](const LayoutImage& source) {
                          const Image& image = source.image;
                          if (image.empty()) throw Error("empty source image");
                          checkImage(image);
                          if (source.geometry.width != image.width ||
                              source.geometry.height != image.height)
                            throw Error("source geometry does not match the image");
                          checkGeometry(source.geometry, "source");
                        }},
             env.source);
}

void makeSource(const Environment& env, const ConvertOptions& options, ConvertReport* report,
                int threads, SourceState& state) {
  PreparedSource& ps = state.prepared;
  checkSource(env);
  if (const auto* given = std::get_if<std::reference_wrapper<const Cubemap>>(&env.source)) {
    const Cubemap& cube = *given;
    if (env.prepared) {
      ps.cube = padCube(cube, threads);
    } else {
      // The caller's faces may hold anything: clean a copy, as for images.
      Cubemap clean(cube.size, std::min(cube.channels, 3));
      for (int f = 0; f < 6; ++f) {
        const Image& in = cube.faces[f];
        Image& face = clean.faces[f];
        const int c = in.channels, oc = face.channels;
        for (std::size_t i = 0; i < in.pixelCount(); ++i)
          for (int k = 0; k < oc; ++k) face.pixels[i * oc + k] = in.pixels[i * c + k];
        prepareSource(face, LayoutGeometry{}, options.invalid, report, threads);
      }
      ps.cube = padCube(clean, threads);
    }
    state.sampler = detail::CubeSource{&ps.cube};
    return;
  }
  const LayoutImage& source = std::get<LayoutImage>(env.source);
  const LayoutGeometry& g = source.geometry;
  const Image* img = &source.image.get();
  if (!env.prepared || img->channels < 3) {
    ps.own = Image::uninitialised(img->width, img->height, 3);  // every sample written below
    const int c = img->channels;
    for (std::size_t i = 0; i < img->pixelCount(); ++i)
      for (int k = 0; k < 3; ++k) ps.own.pixels[i * 3 + k] = img->pixels[i * c + (c >= 3 ? k : 0)];
    prepareSource(ps.own, g, options.invalid, report, threads);
    img = &ps.own;
  }
  ps.image = img;
  const float* p = img->pixels.data();
  const int c = img->channels;
  switch (g.layout) {
    case Layout::LatLong:
      if (g.openexrLatLong)
        state.sampler = detail::OpenExrLatLongSource{p, img->width, img->height, c};
      else
        state.sampler = detail::LatLongSource{p, img->width, img->height, c,
                                              buildPolarLevels(*img, ps.polar, threads)};
      return;
    case Layout::Angular:
    case Layout::MirrorBall: {
      const double maxAngle =
          std::clamp(options.mirrorBallMaxAngleDegrees, 1.0, 180.0) * std::numbers::pi / 180;
      const bool ball = g.layout == Layout::MirrorBall;
      float sClamp = static_cast<float>(std::sin(0.5 * maxAngle));
      const BallTable* table = nullptr;
      if (ball && (g.ballDistance > 0 || g.ballReflectance != 1)) {
        buildBallTable(g, ps.ball, sClamp);
        table = &ps.ball;
      }
      state.sampler = detail::DiscSource{p,
                                         img->width,
                                         img->height,
                                         c,
                                         static_cast<float>(g.disc.cx),
                                         static_cast<float>(g.disc.cy),
                                         static_cast<float>(g.disc.radius),
                                         ball,
                                         sClamp,
                                         table};
      return;
    }
    case Layout::Cube:
      state.sampler = detail::OpenExrCubeSource{p, g.faceSize(), c};
      return;
    case Layout::VCross:
    case Layout::HCross:
    case Layout::HStrip: {
      const Cubemap faces = unpackCubeLayout(*img, g.layout);
      ps.cube = padCube(faces, threads);
      state.sampler = detail::CubeSource{&ps.cube};
      return;
    }
  }
}

}  // namespace detail
}  // namespace probe
