// The spherical harmonics of a loaded probe, integrated where no resampling comes between the file
// and the coefficients: a lat-long over its own pixels, a cube map over its texels, any other
// layout over its cube map at the size it fills. Shared by `probe sh` and `probe prefilter`.
#pragma once

#include <string>

#include "probe/layout/convert.h"
#include "probe/layout/probe_file.h"
#include "probe/lighting/sh.h"

namespace probe::cli {

inline SphericalHarmonics probeSh(const LoadedProbe& probe, int bands, int threads,
                                  std::string* how = nullptr) {
  const auto* image = std::get_if<LayoutImageProbe>(&probe.source);
  if (image && image->geometry.layout == Layout::LatLong && !image->geometry.openexrLatLong) {
    if (how) *how = "over the lat-long's own pixels";
    return projectShLatLong(image->image, bands, threads);
  }
  if (const auto* cube = std::get_if<Cubemap>(&probe.source)) {
    if (how) *how = "over the cube map's texels";
    return projectSh(*cube, bands, threads);
  }
  const int size = probe.defaultFaceSize();
  if (how) *how = "over its " + std::to_string(size) + "-texel cube map";
  return projectSh(convertToCubemap(probe.environment(), size, {}, nullptr, threads), bands,
                   threads);
}

}  // namespace probe::cli
