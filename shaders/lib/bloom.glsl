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

// One axis of the tent: the three bilinear taps at p - r, p, p + r (coarse texels, r <= 0.5)
// with weights 1/4, 1/2, 1/4 put their weight on three adjacent texels at most, base .. base + 2
// (they span 2r <= 1 texel). Two bilinear taps give those three weights exactly: the first takes
// texel base and a share x of base + 1, the second the rest of base + 1 and base + 2. Returns
// (position 1, weight 1, position 2, weight 2), positions in coarse texels.
vec4 tentAxis(float p, float r) {
    float base = floor(p - r - 0.5);
    vec3 w = vec3(0.0);
    for (int t = 0; t < 3; ++t) {
        float q = p + float(t - 1) * r - 0.5;
        float i = floor(q);
        float f = q - i;
        float s = i - base;  // 0 or 1
        float wt = t == 1 ? 0.5 : 0.25;
        w += wt * vec3((1.0 - s) * (1.0 - f), (1.0 - s) * f + s * (1.0 - f), s * f);
    }
    float x = w.y * w.x / (w.x + w.z);  // w.x > 0: the first tap always weighs on base
    float w1 = w.x + x, w2 = w.y - x + w.z;
    return vec4(base + 0.5 + x / w1, w1, base + 1.5 + (w2 > 0.0 ? w.z / w2 : 0.0), w2);
}

// uv: the destination texel's centre (normalized); radius: one destination texel, 1 / dst size.
// The 3x3 tent of bilinear taps at uv + {-1, 0, 1} radius (CPU twin: display::bloomUpsampleTent),
// as 2 x 2 bilinear taps (the tent is separable; see tentAxis).
vec3 bloomUpsampleTent(sampler2D coarse, vec2 uv, vec2 radius) {
    vec2 size = vec2(textureSize(coarse, 0));
    vec2 p = uv * size, r = radius * size;
    vec4 ax = tentAxis(p.x, r.x), ay = tentAxis(p.y, r.y);
    vec2 inv = 1.0 / size;
    vec3 sum = texture(coarse, vec2(ax.x, ay.x) * inv).rgb * (ax.y * ay.y);
    sum += texture(coarse, vec2(ax.z, ay.x) * inv).rgb * (ax.w * ay.y);
    sum += texture(coarse, vec2(ax.x, ay.z) * inv).rgb * (ax.y * ay.w);
    sum += texture(coarse, vec2(ax.z, ay.z) * inv).rgb * (ax.w * ay.w);
    return sum;
}
