// The simulator's pieces shared by simulate.cpp (a tripod), simulate_motion.cpp (moving objects)
// and simulate_shake.cpp (hand-held), not public API.
#pragma once

#include <cstddef>

#include "probe/simulate/simulate.h"

namespace probe::detail {

// Throws probe::Error for an empty image, a bit depth other than 8 or 16, or fewer than 2 stops.
void checkSimulateOptions(const Image& radiance, const SimulateOptions& options);
// Irradiance at stop 0 per unit radiance: the image's median luminance at options.medianIrradiance.
double simulationScale(const Image& radiance, const SimulateOptions& options);
// Frame j of the bracket (options.stops[j]), photographed from `radiance` with frame j's noise.
CodeImage photograph(const Image& radiance, const CameraCurve& camera,
                     const SimulateOptions& options, std::size_t j, double scale);
// Appends the frame with its exposure time (listed, off by options.timeError, and true) and file
// name.
void addFrame(SimulatedBracket& sim, CodeImage image, const SimulateOptions& options,
              std::size_t j);
// A hand-held bracket (options.shake active): simulate_shake.cpp.
SimulatedBracket simulateShakenBracket(const Image& radiance, const CameraCurve& camera,
                                       const SimulateOptions& options);

}  // namespace probe::detail
