// Converting a probe from one layout to another.
//
// Resampling is direct (source layout -> target layout, never through an intermediate), pixel
// centre correct, seamless (bilinear across cube-face edges, the lat-long wrap and its poles) and
// chosen per 16 x 16 tile of the target: where a target texel covers more than 2 source texels
// along either of its axes (ConvertOptions::supersampleAbove), it is the solid-angle-weighted
// mean of a grid of bilinear samples at most one source texel apart (up to 16 x 16), so small
// bright sources keep their energy; elsewhere one bilinear sample. Every texel is computed
// independently: the result does not depend on the thread count. Cube-type layouts of the same
// face size with no rotation are copied, not resampled.
#pragma once

#include <cstdint>
#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <variant>
#include <vector>

#include "probe/core/image.h"
#include "probe/layout/cubemap.h"
#include "probe/layout/directions.h"

namespace probe {

// What happens to samples no radiance can have, before any resampling.
enum class InvalidPixels {
  Clamp,  // negative, NaN and -Inf become 0, +Inf the largest finite value; all counted
  Keep,   // negative values kept (ringing in filtered probes); NaN/Inf still replaced and counted
};

// A source image in a known layout, borrowed from the caller.
struct LayoutImage {
  std::reference_wrapper<const Image> image;
  LayoutGeometry geometry;
};

// What a conversion reads: an image in a known layout, or six faces (face files, KTX2). It
// borrows the caller's pixels and always refers to one source (there is no empty environment).
struct Environment {
  using Source = std::variant<LayoutImage, std::reference_wrapper<const Cubemap>>;

  Environment(const Image& image, const LayoutGeometry& geometry)
      : source(LayoutImage{image, geometry}) {}
  explicit Environment(const Cubemap& cube) : source(std::cref(cube)) {}
  // It would outlive a temporary source.
  Environment(Image&&, const LayoutGeometry&) = delete;
  explicit Environment(Cubemap&&) = delete;

  Source source;
  // The pixels went through prepareSource() with the same policy: read them as they are.
  // Otherwise the converter works on its own prepared copy.
  bool prepared = false;
};

struct ConvertOptions {
  InvalidPixels invalid = InvalidPixels::Clamp;
  Rotation rotation;  // applied to the environment
  int maxSamplesPerAxis = 16;
  // A tile is filtered where a target texel spans more than this many source texels along
  // either axis; below it one bilinear tap (itself a 2-texel tent) is used. The default is that
  // tent's width. 1 filters wherever
  // the target is coarser (the most faithful energy for one-texel suns, at the cost of a
  // softer result: see docs/layouts.md).
  double supersampleAbove = 2.0;
  bool filter = true;  // false: one bilinear tap per texel everywhere (for comparisons)
  // Mirror balls: directions closer than this to straight back come from a ring of the ball so
  // thin that a pixel spans more than four times the angle it spans at the centre; they are taken
  // from the ring at this angle instead (clamped) and reported.
  double mirrorBallMaxAngleDegrees = 151.0;
};

struct ConvertReport;

// Makes a source image safe to resample, in place: invalid samples replaced per the policy and
// counted into `report`, and for disc layouts the pixels just outside the rim filled from the rim
// inwards (so bilinear taps there see the rim, not the background). Saves the converter a copy.
void prepareSource(Image& image, const LayoutGeometry& geometry, InvalidPixels policy,
                   ConvertReport* report, int threads = 0);

struct ConvertReport {
  std::uint64_t negativeSamples = 0;  // found in the source (clamped unless kept)
  std::uint64_t nanSamples = 0;
  std::uint64_t infSamples = 0;
  std::uint64_t supersampledTexels = 0;  // target texels filtered over their source area
  std::uint64_t targetTexels = 0;
  std::uint64_t samples = 0;     // bilinear source samples taken
  double clampedSolidAngle = 0;  // steradians of the target taken from a mirror ball's safe ring
  int maxSamplesPerAxisUsed = 1;
};

// The face edge that holds the source's detail without inventing any: the source's angular
// resolution at the centre of its view (a W-wide lat-long: W/4 faces; a cross its own face size;
// an angular map of diameter D: D/pi), for a mirror ball of radius R at 90 degrees from forward
// (R/sqrt(2): its resolution falls from the centre towards the rim), rounded to a multiple of 8
// (at least 8).
int defaultFaceSize(const Environment& source);
// The output's size for a layout given a face size: latlong 4N x 2N, angular pi N square,
// mirrorball of radius sqrt(2) N (so it holds the faces' detail out to 90 degrees from forward,
// where a ball has half the resolution of its centre), vcross 3N x 4N, hcross 4N x 3N, cube
// N x 6N, hstrip 6N x N. Disc sizes are multiples of 8.
std::array<int, 2> layoutSizeForFace(Layout layout, int faceSize);

// Source -> image in `target` layout of the given size (width, height; the geometry's disc is
// inscribed). RGBA output, alpha 1 where the layout holds environment, 0 elsewhere. The source is
// modified only through its own copy (invalid pixels); the input is const.
// threads (here and below): 0 = one per hardware thread (probe/core/parallel.h); the result does
// not depend on it.
Image convertLayout(const Environment& source, const LayoutGeometry& target,
                    const ConvertOptions& options = {}, ConvertReport* report = nullptr,
                    int threads = 0);

// Source -> RGBA Cubemap of the given face size.
Cubemap convertToCubemap(const Environment& source, int faceSize,
                         const ConvertOptions& options = {}, ConvertReport* report = nullptr,
                         int threads = 0);

// A source made ready once (reduced levels, padded faces), converted face by face into a
// buffer the caller reuses: for writers that stream faces out without holding a whole cube map.
// Same results as convertToCubemap. `threads` serves the preparation and every convert().
class FaceConverter {
 public:
  FaceConverter(const Environment& source, int faceSize, const ConvertOptions& options = {},
                ConvertReport* report = nullptr, int threads = 0);
  ~FaceConverter();
  FaceConverter(const FaceConverter&) = delete;
  FaceConverter& operator=(const FaceConverter&) = delete;
  int size() const { return size_; }
  // `out` becomes size x size RGBA (its buffer reused when it already is).
  void convert(CubeFace face, Image& out);

 private:
  struct State;
  std::unique_ptr<State> state_;
  int size_;
};

}  // namespace probe
