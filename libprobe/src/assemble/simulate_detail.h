// The simulator's pieces shared by simulate.cpp (a tripod) and simulate_shake.cpp (hand-held).
#pragma once

#include <cstddef>

#include "probe/assemble/simulate.h"

namespace probe::detail {

// Irradiance at stop 0 per unit radiance: the scene's median luminance at medianIrradiance.
double simulationScale(const Image& radiance, const SimulateOptions& options);

// Frame `index` of a bracket: `radiance` photographed at `factor` (irradiance per radiance),
// with the frame's own noise seed.
CodeImage photograph(const Image& radiance, const CameraCurve& camera, const SimulateOptions& options,
                     double factor, std::size_t index);

SimulatedBracket simulateShakenBracket(const Image& radiance, const CameraCurve& camera,
                                       const SimulateOptions& options);

}  // namespace probe::detail
