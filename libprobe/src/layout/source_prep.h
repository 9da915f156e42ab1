// Source preparation for the resampler: the checks a caller's source must pass before any texel
// is read, invalid samples cleaned (prepareSource, public), disc rims extended, cube faces padded
// with their neighbours' texels and lat-long polar rows reduced; makeSource turns an Environment
// into the sampler the kernel reads (samplers.h), owning whatever it had to copy.
#pragma once

#include <variant>

#include "probe/layout/convert.h"
#include "samplers.h"

namespace probe::detail {

using AnySource =
    std::variant<LatLongSource, OpenExrLatLongSource, DiscSource, CubeSource, OpenExrCubeSource>;

// A source the kernel can read: a 3+-channel image prepared in place, or our own copy.
struct PreparedSource {
  Image own;  // used when the caller's image could not be read as it is
  const Image* image = nullptr;
  LatLongLevels polar;
  PaddedCube cube;
  BallTable ball;  // a mirror ball's perspective map or reflectance, when it has either
};

// Everything a conversion reads, owning what it had to copy.
struct SourceState {
  PreparedSource prepared;
  AnySource sampler;
};

// Throws probe::Error unless the image, cube map or geometry keeps the library's promises
// (buffer sizes, face sizes, a finite disc of 1 to 2^24 pixels).
void checkSource(const Environment& env);
void checkGeometry(const LayoutGeometry& g, const char* what);

// threads: 0 = one per hardware thread (probe/core/parallel.h).
void makeSource(const Environment& env, const ConvertOptions& options, ConvertReport* report,
                int threads, SourceState& state);

}  // namespace probe::detail
