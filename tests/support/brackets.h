// Simulated brackets for tests: a known scene through a known camera at given stops.
#pragma once

#include <cstdint>
#include <utility>
#include <vector>

#include "probe/core/image.h"
#include "probe/simulate/simulate.h"

namespace probe::test {

// `radiance` shot at `stops` (relative to the middle exposure) through `camera`, with `noise`
// code levels of noise, quantised to `bits`; deterministic for `seed`.
inline SimulatedBracket simulateStops(const Image& radiance, const CameraCurve& camera,
                                      std::vector<double> stops, double noise, int bits = 8,
                                      double medianIrradiance = 0.18, std::uint32_t seed = 3) {
  SimulateOptions options;
  options.stops = std::move(stops);
  options.noise = noise;
  options.bits = bits;
  options.seed = seed;
  options.medianIrradiance = medianIrradiance;
  return simulateBracket(radiance, camera, options);
}

}  // namespace probe::test
