// Bloom filters (Jimenez, "Next Generation Post Processing in Call of Duty: Advanced Warfare",
// 2014), without the Karis average so that energy is conserved. CPU twins: probe/display/bloom.h,
// which also gives the level sizes and the order of the passes. The sampler state provides
// GL_LINEAR + GL_CLAMP_TO_EDGE.
#include "lib/color.glsl"

// Hard luminance threshold, hue preserved; 0 at or below it and for non-finite colour.
vec3 brightPass(vec3 c, float threshold) {
    float l = luminance(c);
    if (isnan(l) || isinf(l) || !(l > threshold)) return vec3(0.0);
    return c * ((l - threshold) / l);
}

// uv: the destination texel's centre (normalized); srcTexel: 1 / source size.
vec3 bloomDownsample13(sampler2D src, vec2 uv, vec2 srcTexel) {
    vec3 sum = texture(src, uv + vec2(-2.0, -2.0) * srcTexel).rgb * 0.03125;  // a
    sum += texture(src, uv + vec2(0.0, -2.0) * srcTexel).rgb * 0.0625;        // b
    sum += texture(src, uv + vec2(2.0, -2.0) * srcTexel).rgb * 0.03125;       // c
    sum += texture(src, uv + vec2(-1.0, -1.0) * srcTexel).rgb * 0.125;        // d
    sum += texture(src, uv + vec2(1.0, -1.0) * srcTexel).rgb * 0.125;         // e
    sum += texture(src, uv + vec2(-2.0, 0.0) * srcTexel).rgb * 0.0625;        // f
    sum += texture(src, uv).rgb * 0.125;                                      // g
    sum += texture(src, uv + vec2(2.0, 0.0) * srcTexel).rgb * 0.0625;         // h
    sum += texture(src, uv + vec2(-1.0, 1.0) * srcTexel).rgb * 0.125;         // i
    sum += texture(src, uv + vec2(1.0, 1.0) * srcTexel).rgb * 0.125;          // j
    sum += texture(src, uv + vec2(-2.0, 2.0) * srcTexel).rgb * 0.03125;       // k
    sum += texture(src, uv + vec2(0.0, 2.0) * srcTexel).rgb * 0.0625;         // l
    sum += texture(src, uv + vec2(2.0, 2.0) * srcTexel).rgb * 0.03125;        // m
    return sum;
}

// uv: the destination texel's centre (normalized); radius: one destination texel, 1 / dst size.
vec3 bloomUpsampleTent(sampler2D coarse, vec2 uv, vec2 radius) {
    vec3 sum = texture(coarse, uv + vec2(-1.0, -1.0) * radius).rgb * 0.0625;
    sum += texture(coarse, uv + vec2(0.0, -1.0) * radius).rgb * 0.125;
    sum += texture(coarse, uv + vec2(1.0, -1.0) * radius).rgb * 0.0625;
    sum += texture(coarse, uv + vec2(-1.0, 0.0) * radius).rgb * 0.125;
    sum += texture(coarse, uv).rgb * 0.25;
    sum += texture(coarse, uv + vec2(1.0, 0.0) * radius).rgb * 0.125;
    sum += texture(coarse, uv + vec2(-1.0, 1.0) * radius).rgb * 0.0625;
    sum += texture(coarse, uv + vec2(0.0, 1.0) * radius).rgb * 0.125;
    sum += texture(coarse, uv + vec2(1.0, 1.0) * radius).rgb * 0.0625;
    return sum;
}
