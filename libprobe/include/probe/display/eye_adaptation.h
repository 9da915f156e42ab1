// Auto-exposure: the exposure that brings a frame's log-average luminance to a key value
// (Reinhard et al. 2002), approached over time the way an eye adapts. The CPU reference for the
// renderer's GPU side and for shaders/lib/eye_adaptation.glsl.
#pragma once

#include "probe/core/image.h"

namespace probe::display {

struct EyeAdaptationParams {
  float key = 0.18f;            // the luminance the log average is exposed to (middle grey)
  float compensationStops = 0;  // added after metering
  float tauSeconds = 1.0f;      // time constant of the adaptation
  float minStops = -16;
  float maxStops = 16;
};

// exp(mean(log(epsilon + luminance))) over the pixels of a 3+ channel image; negative luminance
// counts as 0, pixels with a non-finite channel are skipped. An image with no valid pixel gives
// epsilon, as a black one does.
float logAverageLuminance(const Image& image, float epsilon = 1e-4f);

// logAverage is the natural-log mean, log(Lavg), as the GPU reduction produces it:
// clamp(log2(key) - logAverage / ln 2 + compensation, minStops, maxStops).
float autoExposureStops(float logAverage, const EyeAdaptationParams& params);

// One frame of exponential adaptation: current + (target - current) * (1 - exp(-dt / tau)), so
// that the result does not depend on how time is split into frames; tau <= 0 jumps to target.
float adaptStops(float current, float target, float dtSeconds, float tauSeconds);

}  // namespace probe::display
