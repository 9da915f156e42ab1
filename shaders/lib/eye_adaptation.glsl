// Auto-exposure. CPU twins: probe/display/eye_adaptation.h. logAverage is the natural-log mean
// of luminance, log(Lavg), as a reduction of log(epsilon + luminance) produces it.

float autoExposureStops(float logAverage, float key, float compensationStops) {
    return log2(key) - logAverage / 0.69314718 + compensationStops;
}

// As the CPU's autoExposureStops(logAverage, EyeAdaptationParams), clamped to the stop range.
float autoExposureStops(float logAverage, float key, float compensationStops, float minStops,
                        float maxStops) {
    return clamp(autoExposureStops(logAverage, key, compensationStops), minStops, maxStops);
}

// One frame of exponential adaptation; independent of how time is split into frames.
float adaptStops(float current, float target, float dt, float tau) {
    if (tau <= 0.0) return target;
    return current + (target - current) * (1.0 - exp(-dt / tau));
}
