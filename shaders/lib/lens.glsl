// Streaks (Kawase, GDC 2003 / 2004) and pseudo lens flare (Chapman 2013), read from their own
// reduced images of bloom's bright pass. CPU twins and the whole description:
// probe/display/lens.h. The sampler state provides GL_LINEAR + GL_CLAMP_TO_EDGE.

// The effects' own downsample of the bright pass (display::lensDownsample): a separable tent two
// destination texels wide, by 4 x 4 bilinear taps at offsets in quarters of the scale.
const float kLensTapOffsets[4] = float[4](-2.75, -11.0 / 12.0, 11.0 / 12.0, 2.75);
const float kLensTapWeights[4] = float[4](2.0 / 16.0, 6.0 / 16.0, 6.0 / 16.0, 2.0 / 16.0);
vec3 lensDownsample(sampler2D src, vec2 uv, vec2 srcTexel, vec2 scale) {
    vec3 sum = vec3(0.0);
    for (int b = 0; b < 4; ++b)
        for (int a = 0; a < 4; ++a)
            sum += texture(src, uv + vec2(kLensTapOffsets[a] * scale.x, kLensTapOffsets[b] * scale.y) * 0.25 * srcTexel).rgb *
                   (kLensTapWeights[a] * kLensTapWeights[b]);
    return sum;
}

// One streak pass: taps s = 0..3 at s x 4^pass texels back along `dir` (unit, texel space),
// with weights a^(4^pass s) normalised (`weights`, made once per pass on the CPU: pow() per
// fragment cost llvmpipe more than the taps). `step` = 4^pass; `texel` = 1 / source size.
vec3 streakPass(sampler2D src, vec2 uv, vec2 texel, vec2 dir, float step, vec4 weights) {
    vec2 d = dir * step * texel;
    return texture(src, uv).rgb * weights.x + texture(src, uv - d).rgb * weights.y +
           texture(src, uv - 2.0 * d).rgb * weights.z + texture(src, uv - 3.0 * d).rgb * weights.w;
}

float flareFalloff(vec2 offset) {
    return max(0.0, 1.0 - length(vec2(0.5) - offset) / 0.70710678);
}

bool flareInside(vec2 t) { return t.x >= 0.0 && t.x <= 1.0 && t.y >= 0.0 && t.y <= 1.0; }

vec3 chromaticSample(sampler2D src, vec2 at, vec2 shift) {
    return vec3(texture(src, at + shift).r, texture(src, at).g, texture(src, at - shift).b);
}

// uv: the flare texel's centre (normalised); aspect: the screen's width / height.
vec3 lensFlare(sampler2D src, vec2 uv, vec2 texel, int ghosts, float dispersal, float haloWidth,
               float chromatic, float aspect) {
    vec2 t = vec2(1.0) - uv;
    vec2 ghostVec = (vec2(0.5) - t) * dispersal;
    vec2 onScreen = vec2(ghostVec.x * aspect, ghostVec.y);
    float len = length(onScreen);
    vec2 dir = len > 0.0 ? vec2(onScreen.x / aspect, onScreen.y) / len : vec2(0.0);
    vec2 shift = dir * (chromatic * texel.y);
    vec3 sum = vec3(0.0);
    for (int i = 0; i < ghosts; ++i) {
        vec2 offset = t + ghostVec * float(i);
        if (!flareInside(offset)) continue;
        sum += chromaticSample(src, offset, shift) * pow(flareFalloff(offset), 2.0);  // kGhostFalloffPower
    }
    if (haloWidth > 0.0 && len > 0.0) {
        vec2 offset = t + dir * haloWidth;
        if (flareInside(offset)) sum += chromaticSample(src, offset, shift) * pow(flareFalloff(offset), 5.0);  // kHaloFalloffPower
    }
    return sum;
}
