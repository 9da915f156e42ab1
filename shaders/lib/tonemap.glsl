// Tone mapping operators. CPU twins: probe/display/tonemap.h; the TONEMAP_* numbers are those of
// probe::display::ToneMap.
#include "lib/color.glsl"

const int TONEMAP_SEED = 0;
const int TONEMAP_REINHARD = 1;
const int TONEMAP_ACES = 2;
const int TONEMAP_NEUTRAL = 3;
const int TONEMAP_LINEAR = 4;
const int TONEMAP_FALSE_COLOUR = 5;

// The seed demo's "exposure and maximum brightness": a scale from the exposure alone.
vec3 toneMapSeed(vec3 c, float exposureStops, float maxBrightness) {
    float e = exp2(exposureStops);
    float yd = e * (e / maxBrightness + 1.0) / (e + 1.0);
    return c * yd;
}

// Extended Reinhard on luminance (Reinhard et al. 2002, eq. 4): whitePoint maps to 1.
vec3 toneMapReinhard(vec3 x, float whitePoint) {
    float l = luminance(x);
    float ld = l * (1.0 + l / (whitePoint * whitePoint)) / (1.0 + l);
    return l > 0.0 ? x * (ld / l) : vec3(0.0);
}

// Stephen Hill's fitted ACES (BakingLab ACES.hlsl). The matrices are written there by rows; GLSL
// constructors take columns, so each line below is one column.
const mat3 ACES_INPUT = mat3(0.59719, 0.07600, 0.02840,
                             0.35458, 0.90834, 0.13383,
                             0.04823, 0.01566, 0.83777);
const mat3 ACES_OUTPUT = mat3(1.60475, -0.10208, -0.00327,
                              -0.53108, 1.10813, -0.07276,
                              -0.07367, -0.00605, 1.07602);

vec3 rrtAndOdtFit(vec3 v) {
    vec3 a = v * (v + 0.0245786) - 0.000090537;
    vec3 b = v * (0.983729 * v + 0.4329510) + 0.238081;
    return a / b;
}

vec3 toneMapAces(vec3 x) {
    x = ACES_INPUT * x;
    x = rrtAndOdtFit(x);
    x = ACES_OUTPUT * x;
    return x;
}

// Khronos PBR Neutral (KhronosGroup/ToneMapping reference).
vec3 toneMapNeutral(vec3 c) {
    const float startCompression = 0.8 - 0.04;
    const float desaturation = 0.15;
    float x = min(c.r, min(c.g, c.b));
    float offset = x < 0.08 ? x - 6.25 * x * x : 0.04;
    c -= offset;
    float peak = max(c.r, max(c.g, c.b));
    if (peak < startCompression) return c;
    const float d = 1.0 - startCompression;
    float newPeak = 1.0 - d * d / (peak + d - startCompression);
    c *= newPeak / peak;
    float g = 1.0 - 1.0 / (desaturation * (peak - newPeak) + 1.0);
    return mix(c, vec3(newPeak), g);
}

// The false-colour view (probe::display::falseColour): clipped magenta, black below 2^-12, else
// a ramp over the stops around mid grey between these anchors (display colours).
const float kFalseStops[6] = float[6](-8.0, -5.0, -2.0, 0.0, 1.5, 2.5);
const vec3 kFalseColours[6] = vec3[6](vec3(0.05, 0.05, 0.35), vec3(0.1, 0.3, 1.0), vec3(0.0, 0.8, 0.8),
                                      vec3(0.1, 0.8, 0.1), vec3(1.0, 0.9, 0.0), vec3(1.0, 0.35, 0.0));
vec3 falseColour(vec3 x) {
    float l = luminance(x);
    if (!(l > 1.0 / 4096.0)) return vec3(0.0);
    if (max(x.r, max(x.g, x.b)) >= 1.0) return vec3(1.0, 0.0, 1.0);
    float s = clamp(log2(l / 0.18), kFalseStops[0], kFalseStops[5]);
    vec3 c = kFalseColours[0];
    for (int i = 0; i < 5; ++i)
        if (s >= kFalseStops[i])
            c = mix(kFalseColours[i], kFalseColours[i + 1],
                    clamp((s - kFalseStops[i]) / (kFalseStops[i + 1] - kFalseStops[i]), 0.0, 1.0));
    return srgbDecode(c);
}

// The curve, exposure included, before displayEncode().
vec3 applyToneMap(int op, vec3 c, float exposureStops, float maxBrightness, float whitePoint) {
    if (op == TONEMAP_SEED) return toneMapSeed(c, exposureStops, maxBrightness);
    vec3 x = c * exp2(exposureStops);
    if (op == TONEMAP_REINHARD) return toneMapReinhard(x, whitePoint);
    if (op == TONEMAP_ACES) return toneMapAces(x);
    if (op == TONEMAP_NEUTRAL) return toneMapNeutral(x);
    if (op == TONEMAP_FALSE_COLOUR) return falseColour(x);
    return x;
}
