#include "probe/layout/convert.h"

#include <algorithm>
#include <atomic>
#include <cmath>
#include <cstring>
#include <limits>
#include <memory>
#include <numbers>
#include <optional>
#include <type_traits>
#include <variant>

#include "../core/parallel.h"
#include "../core/bulk_memory.h"
#include "probe/core/error.h"
#include "probe/core/overloaded.h"
#include "samplers.h"
#include "simd_latlong.h"

namespace probe {
namespace {

constexpr int kTile = 16;  // footprints are measured per tile; SIMD groups are 8 texels

int roundTo8(double v) { return std::max(8, static_cast<int>(std::lround(v / 8.0)) * 8); }

struct Matrix {
  float m[9];
  bool identity;
  __attribute__((always_inline)) glm::vec3 apply(glm::vec3 v) const {
    if (identity) return v;
    return {m[0] * v.x + m[1] * v.y + m[2] * v.z, m[3] * v.x + m[4] * v.y + m[5] * v.z,
            m[6] * v.x + m[7] * v.y + m[8] * v.z};
  }
};

// Output of a kernel run: RGBA texels, alpha 1 where the target holds environment.
struct TileStats {
  std::uint64_t supersampled = 0;
  std::uint64_t samples = 0;
  std::uint64_t texels = 0;
  double clampedSolidAngle = 0;
  int maxK = 1;
};

// Samples per axis for one tile: the most source texels one target texel spans along each of its
// axes, over a 3 x 3 grid of the tile's texels.
template <class Src, class Dst>
void tileSampleCounts(const Src& src, const Dst& dst, const Matrix& m, int x0, int y0, int x1,
                      int y1, int cap, float above, int& ku, int& kv, int& level) {
  float spans[9][4];
  int np = 0;
  level = 64;
  for (int j = 0; j < 3; ++j)
    for (int i = 0; i < 3; ++i) {
      const float x = x0 + 0.5f + (x1 - x0 - 1) * 0.5f * i, y = y0 + 0.5f + (y1 - y0 - 1) * 0.5f * j;
      glm::vec3 d, du, dv;
      if (!dst.dir(x, y, d)) continue;
      const float sx = x + 1 <= dst.width ? 1.0f : -1.0f, sy = y + 1 <= dst.height ? 1.0f : -1.0f;
      if (!dst.dir(x + sx, y, du)) du = d;
      if (!dst.dir(x, y + sy, dv)) dv = d;
      int l;
      detail::footprintOf(src, m.apply(d), m.apply(du), m.apply(dv), spans[np], l);
      level = std::min(level, l);
      ++np;
    }
  if (level == 64 || above < 0) level = 0;  // unfiltered: every tap at full resolution
  // Spans at the tile's level (the lowest any point chose): columns are 2^level texels wide there.
  const float scale = 1.0f / static_cast<float>(1 << level);
  float lu = 0, lv = 0;
  for (int i = 0; i < np; ++i) {
    const float* p = spans[i];
    lu = std::max(lu, std::sqrt(p[0] * p[0] * scale * scale + p[1] * p[1]));
    lv = std::max(lv, std::sqrt(p[2] * p[2] * scale * scale + p[3] * p[3]));
  }
  if (above < 0 || (lu <= above && lv <= above)) {
    ku = kv = 1;
    return;
  }
  // Within 2 % of a texel counts as one: float noise must not double the work.
  ku = std::clamp(static_cast<int>(std::ceil(lu - 0.02f)), 1, cap);
  kv = std::clamp(static_cast<int>(std::ceil(lv - 0.02f)), 1, cap);
}

template <class Src, class Dst>
TileStats resampleInto(const Src& src, const Dst& dst, const Matrix& m, float* out, int cap, float above,
                       int threads) {
  const int tilesX = (dst.width + kTile - 1) / kTile, tilesY = (dst.height + kTile - 1) / kTile;
  std::vector<TileStats> rowStats(tilesY);
  detail::parallelFor(tilesY, threads, [&](int ty) {
    TileStats& stats = rowStats[ty];
    const int y0 = ty * kTile, y1 = std::min(dst.height, y0 + kTile);
    for (int tx = 0; tx < tilesX; ++tx) {
      const int x0 = tx * kTile, x1 = std::min(dst.width, x0 + kTile);
      int ku, kv, level;
      tileSampleCounts(src, dst, m, x0, y0, x1, y1, cap, above, ku, kv, level);
      // One tap, at the reduced level where one was chosen (its texels already average the
      // columns the footprint spans), or a grid of taps.
      const bool filtered = ku > 1 || kv > 1 || level > 0;
      stats.maxK = std::max({stats.maxK, ku, kv});
      stats.samples += static_cast<std::uint64_t>(ku) * kv * (x1 - x0) * (y1 - y0);
      for (int y = y0; y < y1; ++y) {
        float* o = out + (static_cast<std::size_t>(y) * dst.width + x0) * 4;
        int x = x0;
#if defined(__x86_64__)
        if constexpr (std::is_same_v<Src, detail::LatLongSource> &&
                      (std::is_same_v<Dst, detail::CubeFaceTarget> || std::is_same_v<Dst, detail::LatLongTarget>)) {
          // One tap per texel: eight at a time where the CPU allows (the same arithmetic).
          if (ku == 1 && kv == 1 && level == 0 && detail::cpuHasAvx2Fma()) {
            while (x + 8 <= x1 && detail::latLongTap8(src, dst, m.m, m.identity, x, y, o)) {
              stats.texels += 8;
              x += 8;
              o += 32;
            }
          }
        }
#endif
        for (; x < x1; ++x, o += 4) {
          glm::vec3 d;
          const float cx = x + 0.5f, cy = y + 0.5f;
          if (!dst.dir(cx, cy, d)) {
            o[0] = o[1] = o[2] = o[3] = 0;
            continue;
          }
          ++stats.texels;
          bool clamped;
          if (filtered) ++stats.supersampled;
          if (ku == 1 && kv == 1) {
            clamped = detail::sampleAt(src, m.apply(d), o, level);
          } else {
            double acc[3] = {0, 0, 0}, wsum = 0;
            clamped = false;
            for (int j = 0; j < kv; ++j) {
              const float sy = y + (j + 0.5f) / kv;
              for (int i = 0; i < ku; ++i) {
                const float sx = x + (i + 0.5f) / ku;
                glm::vec3 e;
                if (!dst.dir(sx, sy, e)) continue;
                const float w = dst.solidAngle(sx, sy);
                float v[3];
                clamped |= detail::sampleAt(src, m.apply(e), v, level);
                // In double: solid-angle weights exceed 1 for tiny targets, and weight x value
                // in float overflows for finite values near float's largest.
                const double wd = w;
                acc[0] += wd * v[0];
                acc[1] += wd * v[1];
                acc[2] += wd * v[2];
                wsum += wd;
              }
            }
            const double inv = wsum > 0 ? 1 / wsum : 0;
            // A weighted mean lies within its samples' range; the clamp only absorbs rounding at
            // float's largest value, which would otherwise become +Inf.
            for (int k = 0; k < 3; ++k)
              o[k] = static_cast<float>(std::min(acc[k] * inv, static_cast<double>(detail::kFloatMax)));
          }
          o[3] = 1;
          if (clamped) stats.clampedSolidAngle += dst.solidAngle(cx, cy);
        }
      }
    }
  });
  TileStats total;
  for (const TileStats& s : rowStats) {
    total.supersampled += s.supersampled;
    total.samples += s.samples;
    total.texels += s.texels;
    total.clampedSolidAngle += s.clampedSolidAngle;
    total.maxK = std::max(total.maxK, s.maxK);
  }
  return total;
}

// ------------------------------------------------------------------------ source preparation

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

// A source the kernel can read: a 3+-channel image prepared in place, or our own copy.
struct PreparedSource {
  Image own;          // used when the caller's image could not be read as it is
  const Image* image = nullptr;
  detail::LatLongLevels polar;
  detail::PaddedCube cube;
};

// The promises a caller's Image and Cubemap must keep before any texel is read.
void checkImage(const Image& image) {
  if (image.width <= 0 || image.height <= 0 || image.channels <= 0 ||
      image.pixels.size() != image.pixelCount() * static_cast<std::size_t>(image.channels))
    throw Error("image buffer does not match its size (" + std::to_string(image.width) + " x " +
                std::to_string(image.height) + " x " + std::to_string(image.channels) + ")");
}

void checkCube(const Cubemap& cube) {
  if (cube.size <= 0) throw Error("empty cube map");
  if (cube.size > 16384) throw Error("cube map faces of " + std::to_string(cube.size) + " exceed 16384");
  for (const Image& face : cube.faces) {
    checkImage(face);
    if (face.width != cube.size || face.height != cube.size || face.channels != cube.channels)
      throw Error("cube map faces differ from its size or channel count");
  }
}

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
}

// Everything a conversion reads from its source, checked once before any texel is read (both
// the resampling and the exact-copy paths).
void checkSource(const Environment& env) {
  std::visit(Overloaded{[](const Cubemap& cube) { checkCube(cube); },
                        [](const LayoutImage& source) {
                          const Image& image = source.image;
                          if (image.empty()) throw Error("empty source image");
                          checkImage(image);
                          if (source.geometry.width != image.width || source.geometry.height != image.height)
                            throw Error("source geometry does not match the image");
                          checkGeometry(source.geometry, "source");
                        }},
             env.source);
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
          detail::clampedFetch(face.pixels.data(), n, n, c, static_cast<float>(s * n), static_cast<float>(t * n), v);
        } else {
          float g[3];
          detail::clampedFetch(face.pixels.data(), n, n, c, static_cast<float>(s * n), static_cast<float>(t * n), g);
          v[0] = v[1] = v[2] = g[0];
        }
        float* o = out.data() + (static_cast<std::size_t>(j + 1) * stride + i + 1) * 3;
        std::copy(v, v + 3, o);
      }
    // Corners: three faces meet; the mean of the corner texel and its two border neighbours.
    for (int cj : {-1, n})
      for (int ci : {-1, n}) {
        const int ii = ci < 0 ? 0 : n - 1, jj = cj < 0 ? 0 : n - 1;
        auto at = [&](int x, int y) { return out.data() + (static_cast<std::size_t>(y + 1) * stride + x + 1) * 3; };
        float* o = at(ci, cj);
        for (int k = 0; k < 3; ++k)  // in double: three values near float's largest overflow
          o[k] = static_cast<float>((static_cast<double>(at(ii, jj)[k]) + at(ci, jj)[k] + at(ii, cj)[k]) / 3.0);
      }
  });
  return padded;
}

// Polar rows (|latitude| >= 45 degrees) of a lat-long, halved in width per level while the width
// stays even and at least 16.
const detail::LatLongLevels* buildPolarLevels(const Image& image, detail::LatLongLevels& polar, int threads) {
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
        for (int k = 0; k < 3; ++k) o[x * 3 + k] = 0.5f * in[(2 * x) * ic + k] + 0.5f * in[(2 * x + 1) * ic + k];  // halves first: no overflow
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

int defaultFaceSize(const Environment& source) {
  return std::visit(Overloaded{[](const Cubemap& cube) { return cube.size; },
                               [](const LayoutImage& layoutImage) {
                                 const LayoutGeometry& g = layoutImage.geometry;
                                 switch (g.layout) {
                                   case Layout::LatLong: return roundTo8(g.width / 4.0);
                                   case Layout::Angular: return roundTo8(2 * g.disc.radius / std::numbers::pi);
                                   case Layout::MirrorBall: return roundTo8(g.disc.radius / std::numbers::sqrt2);
                                   default: return g.faceSize();
                                 }
                               }},
                    source.source);
}

std::array<int, 2> layoutSizeForFace(Layout layout, int n) {
  switch (layout) {
    case Layout::LatLong: return {4 * n, 2 * n};
    case Layout::Angular: {
      const int d = roundTo8(std::numbers::pi * n);
      return {d, d};
    }
    case Layout::MirrorBall: {
      const int d = 2 * roundTo8(std::numbers::sqrt2 * n);
      return {d, d};
    }
    case Layout::VCross: return {3 * n, 4 * n};
    case Layout::HCross: return {4 * n, 3 * n};
    case Layout::Cube: return {n, 6 * n};
    case Layout::HStrip: return {6 * n, n};
  }
  return {n, n};
}

namespace {

using AnySource = std::variant<detail::LatLongSource, detail::OpenExrLatLongSource, detail::DiscSource,
                               detail::CubeSource, detail::OpenExrCubeSource>;

// Everything a conversion reads, owning what it had to copy.
struct SourceState {
  PreparedSource prepared;
  AnySource sampler;
};

void makeSource(const Environment& env, const ConvertOptions& options, ConvertReport* report,
                SourceState& state) {
  PreparedSource& ps = state.prepared;
  checkSource(env);
  if (const auto* given = std::get_if<std::reference_wrapper<const Cubemap>>(&env.source)) {
    const Cubemap& cube = *given;
    if (env.prepared) {
      ps.cube = padCube(cube, options.threads);
    } else {
      // The caller's faces may hold anything: clean a copy, as for images.
      Cubemap clean(cube.size, std::min(cube.channels, 3));
      for (int f = 0; f < 6; ++f) {
        const Image& in = cube.faces[f];
        Image& face = clean.faces[f];
        const int c = in.channels, oc = face.channels;
        for (std::size_t i = 0; i < in.pixelCount(); ++i)
          for (int k = 0; k < oc; ++k) face.pixels[i * oc + k] = in.pixels[i * c + k];
        prepareSource(face, LayoutGeometry{}, options.invalid, report, options.threads);
      }
      ps.cube = padCube(clean, options.threads);
    }
    state.sampler = detail::CubeSource{&ps.cube};
    return;
  }
  const LayoutImage& source = std::get<LayoutImage>(env.source);
  const LayoutGeometry& g = source.geometry;
  const Image* img = &source.image.get();
  if (!env.prepared || img->channels < 3) {
    ps.own = Image(img->width, img->height, 3);
    const int c = img->channels;
    for (std::size_t i = 0; i < img->pixelCount(); ++i)
      for (int k = 0; k < 3; ++k) ps.own.pixels[i * 3 + k] = img->pixels[i * c + (c >= 3 ? k : 0)];
    prepareSource(ps.own, g, options.invalid, report, options.threads);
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
                                              buildPolarLevels(*img, ps.polar, options.threads)};
      return;
    case Layout::Angular:
    case Layout::MirrorBall: {
      const double maxAngle = std::clamp(options.mirrorBallMaxAngleDegrees, 1.0, 180.0) * std::numbers::pi / 180;
      state.sampler = detail::DiscSource{p, img->width, img->height, c,
                                         static_cast<float>(g.disc.cx), static_cast<float>(g.disc.cy),
                                         static_cast<float>(g.disc.radius), g.layout == Layout::MirrorBall,
                                         static_cast<float>(std::sin(0.5 * maxAngle))};
      return;
    }
    case Layout::Cube:
      state.sampler = detail::OpenExrCubeSource{p, g.faceSize(), c};
      return;
    case Layout::VCross:
    case Layout::HCross:
    case Layout::HStrip: {
      const Cubemap faces = unpackCubeLayout(*img, g.layout);
      ps.cube = padCube(faces, options.threads);
        state.sampler = detail::CubeSource{&ps.cube};
      return;
    }
  }
}

Matrix matrixOf(const ConvertOptions& options) {
  // A rotation: finite and orthonormal (R R^T = I to 1e-6), so no direction becomes NaN or zero.
  const auto& r = options.rotation.m;
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) {
      const double dot = r[3 * i] * r[3 * j] + r[3 * i + 1] * r[3 * j + 1] + r[3 * i + 2] * r[3 * j + 2];
      if (!(std::fabs(dot - (i == j ? 1.0 : 0.0)) <= 1e-6)) throw Error("the rotation is not a rotation matrix");
    }
  // Output direction d shows what the source shows in R^T d.
  const Rotation t = options.rotation.transposed();
  Matrix m{};
  for (int i = 0; i < 9; ++i) m.m[i] = static_cast<float>(t.m[i]);
  m.identity = options.rotation.isIdentity();
  return m;
}

void addStats(ConvertReport* report, const TileStats& s) {
  if (!report) return;
  report->supersampledTexels += s.supersampled;
  report->samples += s.samples;
  report->targetTexels += s.texels;
  report->clampedSolidAngle += s.clampedSolidAngle;
  report->maxSamplesPerAxisUsed = std::max(report->maxSamplesPerAxisUsed, s.maxK);
}

template <class Dst>
TileStats run(const SourceState& state, const Dst& dst, const Matrix& m, float* out, const ConvertOptions& o) {
  const int cap = std::clamp(o.maxSamplesPerAxis, 1, 64);
  const float above = o.filter ? static_cast<float>(std::max(1.0, o.supersampleAbove)) : -1.0f;
  return std::visit([&](const auto& src) { return resampleInto(src, dst, m, out, cap, above, o.threads); },
                    state.sampler);
}

Cubemap toCubemap(const SourceState& state, int n, const ConvertOptions& options, ConvertReport* report) {
  Cubemap cube(n, 4);
  cube.faces[0].channelNames = {"R", "G", "B", "A"};
  const Matrix m = matrixOf(options);
  // Threads split each face's tile rows; the six faces run one after another.
  for (int f = 0; f < 6; ++f) {
    const detail::CubeFaceTarget dst{n, n, f};
    addStats(report, run(state, dst, m, cube.faces[f].pixels.data(), options));
  }
  return cube;
}

bool sameCubeCopy(const Environment& env, int faceSize, const ConvertOptions& options) {
  if (!options.rotation.isIdentity()) return false;
  return std::visit(Overloaded{[&](const Cubemap& cube) { return cube.size == faceSize; },
                               [&](const LayoutImage& layoutImage) {
                                 const Layout l = layoutImage.geometry.layout;
                                 return (l == Layout::VCross || l == Layout::HCross || l == Layout::HStrip) &&
                                        layoutImage.geometry.faceSize() == faceSize;
                               }},
                    env.source);
}

// Exact copy of a cube-type source into an RGBA cube map (no resampling), after the same
// invalid-pixel treatment a resampled source gets.
Cubemap copyCube(const Environment& env, const ConvertOptions& options, ConvertReport* report) {
  checkSource(env);
  Cubemap faces = std::visit(Overloaded{[](const Cubemap& cube) { return cube; },
                                        [](const LayoutImage& layoutImage) {
                                          return unpackCubeLayout(layoutImage.image, layoutImage.geometry.layout);
                                        }},
                             env.source);
  Cubemap out(faces.size, 4);
  for (int f = 0; f < 6; ++f) {
    Image& face = faces.faces[f];
    prepareSource(face, LayoutGeometry{}, options.invalid, report, options.threads);
    const int c = face.channels;
    for (std::size_t i = 0; i < face.pixelCount(); ++i) {
      float* o = out.faces[f].pixels.data() + i * 4;
      const float* p = face.pixels.data() + i * c;
      for (int k = 0; k < 3; ++k) o[k] = p[c >= 3 ? k : 0];
      o[3] = 1;
    }
  }
  if (report) report->targetTexels += 6ull * faces.size * faces.size;
  return out;
}

void checkTarget(const LayoutGeometry& target) {
  if (target.width <= 0 || target.height <= 0) throw Error("empty target size");
  checkGeometry(target, "target");
  if (static_cast<std::uint64_t>(target.width) * target.height > (std::uint64_t{1} << 30))
    throw Error("target of " + std::to_string(target.width) + " x " + std::to_string(target.height) +
                " is too large");
}

}  // namespace

struct FaceConverter::State {
  SourceState source;
  ConvertOptions options;
  ConvertReport* report = nullptr;
  Matrix matrix{};
  std::optional<Cubemap> exact;  // same-size cube source without rotation: copied, not resampled
  int exactSize = 0;
};

FaceConverter::FaceConverter(const Environment& source, int faceSize, const ConvertOptions& options,
                             ConvertReport* report)
    : state_(std::make_unique<State>()), size_(faceSize) {
  if (faceSize <= 0 || faceSize > 16384) throw Error("face size must be 1 .. 16384");
  state_->options = options;
  state_->report = report;
  state_->matrix = matrixOf(options);
  if (sameCubeCopy(source, faceSize, options)) {
    state_->exact = copyCube(source, options, report);
    return;
  }
  makeSource(source, options, report, state_->source);
}

FaceConverter::~FaceConverter() = default;

void FaceConverter::convert(CubeFace face, Image& out) {
  if (out.width != size_ || out.height != size_ || out.channels != 4) out = Image(size_, size_, 4);
  if (state_->exact) {
    out.pixels = state_->exact->face(face).pixels;
    return;
  }
  const detail::CubeFaceTarget dst{size_, size_, static_cast<int>(face)};
  addStats(state_->report, run(state_->source, dst, state_->matrix, out.pixels.data(), state_->options));
}

Cubemap convertToCubemap(const Environment& source, int faceSize, const ConvertOptions& options,
                         ConvertReport* report) {
  if (faceSize <= 0 || faceSize > 16384) throw Error("face size must be 1 .. 16384");
  if (sameCubeCopy(source, faceSize, options)) return copyCube(source, options, report);
  SourceState state;
  makeSource(source, options, report, state);
  return toCubemap(state, faceSize, options, report);
}

Image convertLayout(const Environment& source, const LayoutGeometry& target, const ConvertOptions& options,
                    ConvertReport* report) {
  checkTarget(target);
  const Layout l = target.layout;
  if (l == Layout::VCross || l == Layout::HCross || l == Layout::HStrip) {
    const Cubemap cube = convertToCubemap(source, target.faceSize(), options, report);
    Image out = packCubeLayout(cube, l);
    out.channelNames = {"R", "G", "B", "A"};
    return out;
  }
  SourceState state;
  makeSource(source, options, report, state);
  Image out(target.width, target.height, 4);
  const Matrix m = matrixOf(options);
  TileStats stats;
  switch (l) {
    case Layout::LatLong:
      if (target.openexrLatLong) throw Error("writing OpenEXR-convention lat-longs is not supported");
      stats = run(state, detail::LatLongTarget{target.width, target.height}, m, out.pixels.data(), options);
      break;
    case Layout::Angular:
    case Layout::MirrorBall:
      stats = run(state,
                  detail::DiscTarget{target.width, target.height, static_cast<float>(target.disc.cx),
                                     static_cast<float>(target.disc.cy), static_cast<float>(target.disc.radius),
                                     l == Layout::MirrorBall},
                  m, out.pixels.data(), options);
      break;
    case Layout::Cube:
      stats = run(state, detail::OpenExrCubeTarget{target.width, target.height}, m, out.pixels.data(), options);
      out.attributes.set("textureformat", std::string("CubeFace Environment"));
      break;
    default:
      break;
  }
  addStats(report, stats);
  return out;
}

}  // namespace probe
