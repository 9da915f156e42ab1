#include "probe/layout/convert.h"

#include <algorithm>
#include <cmath>
#include <memory>
#include <numbers>
#include <optional>
#include <variant>

#include "probe/core/error.h"
#include "probe/core/overloaded.h"
#include "resample_kernel.h"
#include "source_prep.h"

// The public verbs: defaults and sizes, the exact cube copy, and conversions to cube maps and
// layouts through the kernel (resample_kernel.h) over a prepared source (source_prep.h).
namespace probe {
namespace {

int roundTo8(double v) { return std::max(8, static_cast<int>(std::lround(v / 8.0)) * 8); }

}  // namespace

int defaultFaceSize(const Environment& source) {
  return std::visit(Overloaded{[](const Cubemap& cube) { return cube.size; },
                               [](const LayoutImage& layoutImage) {
                                 const LayoutGeometry& g = layoutImage.geometry;
                                 switch (g.layout) {
                                   case Layout::LatLong:
                                     return roundTo8(g.width / 4.0);
                                   case Layout::Angular:
                                     return roundTo8(2 * g.disc.radius / std::numbers::pi);
                                   case Layout::MirrorBall:
                                     return roundTo8(g.disc.radius / std::numbers::sqrt2);
                                   default:
                                     return g.faceSize();
                                 }
                               }},
                    source.source);
}

std::array<int, 2> layoutSizeForFace(Layout layout, int n) {
  switch (layout) {
    case Layout::LatLong:
      return {4 * n, 2 * n};
    case Layout::Angular: {
      const int d = roundTo8(std::numbers::pi * n);
      return {d, d};
    }
    case Layout::MirrorBall: {
      const int d = 2 * roundTo8(std::numbers::sqrt2 * n);
      return {d, d};
    }
    case Layout::VCross:
      return {3 * n, 4 * n};
    case Layout::HCross:
      return {4 * n, 3 * n};
    case Layout::Cube:
      return {n, 6 * n};
    case Layout::HStrip:
      return {6 * n, n};
  }
  return {n, n};
}

namespace {

using detail::checkGeometry;
using detail::checkSource;
using detail::makeSource;
using detail::Matrix;
using detail::SourceState;
using detail::TileStats;

Matrix matrixOf(const ConvertOptions& options) {
  // A rotation: finite and orthonormal (R R^T = I to 1e-6), so no direction becomes NaN or zero.
  const auto& r = options.rotation.m;
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) {
      const double dot =
          r[3 * i] * r[3 * j] + r[3 * i + 1] * r[3 * j + 1] + r[3 * i + 2] * r[3 * j + 2];
      if (!(std::fabs(dot - (i == j ? 1.0 : 0.0)) <= 1e-6))
        throw Error("the rotation is not a rotation matrix");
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
TileStats run(const SourceState& state, const Dst& dst, const Matrix& m, float* out,
              const ConvertOptions& o, int threads) {
  const int cap = std::clamp(o.maxSamplesPerAxis, 1, 64);
  const float above = o.filter ? static_cast<float>(std::max(1.0, o.supersampleAbove)) : -1.0f;
  return std::visit(
      [&](const auto& src) { return resampleInto(src, dst, m, out, cap, above, threads); },
      state.sampler);
}

Cubemap toCubemap(const SourceState& state, int n, const ConvertOptions& options,
                  ConvertReport* report, int threads) {
  Cubemap cube(n, 4);
  cube.faces[0].channelNames = {"R", "G", "B", "A"};
  const Matrix m = matrixOf(options);
  // Threads split each face's tile rows; the six faces run one after another.
  for (int f = 0; f < 6; ++f) {
    const detail::CubeFaceTarget dst{n, n, f};
    addStats(report, run(state, dst, m, cube.faces[f].pixels.data(), options, threads));
  }
  return cube;
}

bool sameCubeCopy(const Environment& env, int faceSize, const ConvertOptions& options) {
  if (!options.rotation.isIdentity()) return false;
  return std::visit(
      Overloaded{[&](const Cubemap& cube) { return cube.size == faceSize; },
                 [&](const LayoutImage& layoutImage) {
                   const Layout l = layoutImage.geometry.layout;
                   return (l == Layout::VCross || l == Layout::HCross || l == Layout::HStrip) &&
                          layoutImage.geometry.faceSize() == faceSize;
                 }},
      env.source);
}

// Exact copy of a cube-type source into an RGBA cube map (no resampling), after the same
// invalid-pixel treatment a resampled source gets.
Cubemap copyCube(const Environment& env, const ConvertOptions& options, ConvertReport* report,
                 int threads) {
  checkSource(env);
  Cubemap faces = std::visit(Overloaded{[](const Cubemap& cube) { return cube; },
                                        [](const LayoutImage& layoutImage) {
                                          return unpackCubeLayout(layoutImage.image,
                                                                  layoutImage.geometry.layout);
                                        }},
                             env.source);
  Cubemap out(faces.size, 4);
  for (int f = 0; f < 6; ++f) {
    Image& face = faces.faces[f];
    prepareSource(face, LayoutGeometry{}, options.invalid, report, threads);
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

// A lat-long or OpenEXR cube source converted to its own layout and size without rotation: copied
// texel for texel into RGBA (resampling would still filter near a lat-long's poles), so that an
// LDR input written back keeps its codes. Nothing for other cases (discs are resampled).
std::optional<Image> sameLayoutCopy(const Environment& env, const LayoutGeometry& target,
                                    const ConvertOptions& options, ConvertReport* report,
                                    int threads) {
  if (!options.rotation.isIdentity()) return std::nullopt;
  const auto* layoutImage = std::get_if<LayoutImage>(&env.source);
  if (!layoutImage) return std::nullopt;
  const LayoutGeometry& g = layoutImage->geometry;
  if (g.layout != target.layout || (g.layout != Layout::LatLong && g.layout != Layout::Cube) ||
      g.width != target.width || g.height != target.height ||
      g.openexrLatLong != target.openexrLatLong)
    return std::nullopt;
  checkSource(env);
  const Image& in = layoutImage->image.get();
  const int c = in.channels;
  Image rgb = Image::uninitialised(in.width, in.height, 3);  // every sample written below
  for (std::size_t i = 0; i < in.pixelCount(); ++i)
    for (int k = 0; k < 3; ++k) rgb.pixels[i * 3 + k] = in.pixels[i * c + (c >= 3 ? k : 0)];
  if (!env.prepared) prepareSource(rgb, g, options.invalid, report, threads);
  Image out = Image::uninitialised(in.width, in.height, 4);
  for (std::size_t i = 0; i < in.pixelCount(); ++i) {
    for (int k = 0; k < 3; ++k) out.pixels[i * 4 + k] = rgb.pixels[i * 3 + k];
    out.pixels[i * 4 + 3] = 1;
  }
  if (report) report->targetTexels += out.pixelCount();
  return out;
}

void checkTarget(const LayoutGeometry& target) {
  if (target.width <= 0 || target.height <= 0) throw Error("empty target size");
  checkGeometry(target, "target");
  if (static_cast<std::uint64_t>(target.width) * target.height > (std::uint64_t{1} << 30))
    throw Error("target of " + std::to_string(target.width) + " x " +
                std::to_string(target.height) + " is too large");
}

}  // namespace

struct FaceConverter::State {
  SourceState source;
  ConvertOptions options;
  ConvertReport* report = nullptr;
  int threads = 0;
  Matrix matrix{};
  std::optional<Cubemap> exact;  // same-size cube source without rotation: copied, not resampled
  int exactSize = 0;
};

FaceConverter::FaceConverter(const Environment& source, int faceSize, const ConvertOptions& options,
                             ConvertReport* report, int threads)
    : state_(std::make_unique<State>()), size_(faceSize) {
  if (faceSize <= 0 || faceSize > 16384) throw Error("face size must be 1 .. 16384");
  state_->options = options;
  state_->report = report;
  state_->threads = threads;
  state_->matrix = matrixOf(options);
  if (sameCubeCopy(source, faceSize, options)) {
    state_->exact = copyCube(source, options, report, threads);
    return;
  }
  makeSource(source, options, report, threads, state_->source);
}

FaceConverter::~FaceConverter() = default;

void FaceConverter::convert(CubeFace face, Image& out) {
  // The kernel writes every texel (those outside a target's domain as 0): no clearing first.
  if (out.width != size_ || out.height != size_ || out.channels != 4)
    out = Image::uninitialised(size_, size_, 4);
  if (state_->exact) {
    out.pixels = state_->exact->face(face).pixels;
    return;
  }
  const detail::CubeFaceTarget dst{size_, size_, static_cast<int>(face)};
  addStats(state_->report, run(state_->source, dst, state_->matrix, out.pixels.data(),
                               state_->options, state_->threads));
}

Cubemap convertToCubemap(const Environment& source, int faceSize, const ConvertOptions& options,
                         ConvertReport* report, int threads) {
  if (faceSize <= 0 || faceSize > 16384) throw Error("face size must be 1 .. 16384");
  if (sameCubeCopy(source, faceSize, options)) return copyCube(source, options, report, threads);
  SourceState state;
  makeSource(source, options, report, threads, state);
  return toCubemap(state, faceSize, options, report, threads);
}

Image convertLayout(const Environment& source, const LayoutGeometry& target,
                    const ConvertOptions& options, ConvertReport* report, int threads) {
  checkTarget(target);
  const Layout l = target.layout;
  if (l == Layout::VCross || l == Layout::HCross || l == Layout::HStrip) {
    const Cubemap cube = convertToCubemap(source, target.faceSize(), options, report, threads);
    Image out = packCubeLayout(cube, l);
    out.channelNames = {"R", "G", "B", "A"};
    return out;
  }
  if (std::optional<Image> copy = sameLayoutCopy(source, target, options, report, threads)) {
    if (l == Layout::Cube)
      copy->attributes.set("textureformat", std::string("CubeFace Environment"));
    return std::move(*copy);
  }
  SourceState state;
  makeSource(source, options, report, threads, state);
  Image out =
      Image::uninitialised(target.width, target.height, 4);  // the kernel writes every texel
  const Matrix m = matrixOf(options);
  TileStats stats;
  switch (l) {
    case Layout::LatLong:
      if (target.openexrLatLong)
        throw Error("writing OpenEXR-convention lat-longs is not supported");
      stats = run(state, detail::LatLongTarget{target.width, target.height}, m, out.pixels.data(),
                  options, threads);
      break;
    case Layout::Angular:
    case Layout::MirrorBall:
      stats = run(state,
                  detail::DiscTarget{
                      target.width, target.height, static_cast<float>(target.disc.cx),
                      static_cast<float>(target.disc.cy), static_cast<float>(target.disc.radius),
                      l == Layout::MirrorBall,
                      l == Layout::MirrorBall ? static_cast<float>(2 * target.ballDistance) : 0.0f},
                  m, out.pixels.data(), options, threads);
      break;
    case Layout::Cube:
      stats = run(state, detail::OpenExrCubeTarget{target.width, target.height}, m,
                  out.pixels.data(), options, threads);
      out.attributes.set("textureformat", std::string("CubeFace Environment"));
      break;
    default:
      break;
  }
  addStats(report, stats);
  return out;
}

}  // namespace probe
