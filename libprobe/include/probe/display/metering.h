// Metering a whole environment: the exposure a light meter reading the sphere would set, so that
// a probe is shown at a sensible brightness however its values are scaled. The previewer and
// `probe render` start from it. Not a shader twin: it runs once per probe, on the CPU.
#pragma once

#include <vector>

#include "probe/layout/cubemap.h"

namespace probe::display {

// autoExposureStops (default EyeAdaptationParams) of the log-average luminance over the sphere,
// each texel weighted by its solid angle (cubeTexelSolidAngle): the exposure that brings it to
// middle grey 0.18. Measured on a coarse level, the first of at most 64 texels a side: the
// average of logs is insensitive to the detail, and the solid-angle mip chain keeps the energy of
// small bright sources. Negative and non-finite luminance counts as black; black itself is read
// as 1e-6 of the mean luminance, so that a few black texels do not drag the average to -inf. A
// black (or empty) environment gives 0.
//
// `cube` larger than 64 texels is first reduced as cubemapMipChain would (on `threads`; the
// result does not depend on them).
float meterEnvironment(const Cubemap& cube, int threads = 0);
// The same from a mip chain already made (cubemapMipChain, level 0 first): the first level of at
// most 64 texels a side, or the last.
float meterEnvironment(const std::vector<Cubemap>& mips);

// The distribution of log2 luminance over the sphere, each texel weighted by its solid angle:
// what the previewer's histogram shows, with the exposure and the bloom threshold marked on it.
struct LuminanceHistogram {
  // The bins cover [loStops, hiStops) of log2 luminance in equal steps: whole stops around the
  // darkest and brightest lit texel, at most 32 stops (the darkest end is cut there; what lies
  // below falls in the first bin).
  float loStops = 0, hiStops = 0;
  std::vector<float> fraction;  // of the sphere's solid angle, per bin
  float unlit = 0;              // the fraction with no light: luminance <= 0 or not finite
  // Where log2 luminance `stops` falls, as a continuous bin position (0 at loStops).
  float position(float stops) const;
};

// Over level 0 of `cube`, in `bins` bins (at least 1).
LuminanceHistogram luminanceHistogram(const Cubemap& cube, int bins = 64);

}  // namespace probe::display
