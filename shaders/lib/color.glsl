// Colour helpers of the previewer's shaders. CPU twins: probe/display/tonemap.h (luminance,
// srgbEncode, srgbDecode, displayEncode), written with the same operations in the same order.

// Rec.709 / sRGB primaries.
float luminance(vec3 c) {
    return dot(c, vec3(0.2126, 0.7152, 0.0722));
}

// IEC 61966-2-1, unclamped. mix() with a bvec selects without arithmetic, so the pow() of a
// negative value in the other branch never reaches the result.
vec3 srgbEncode(vec3 v) {
    return mix(1.055 * pow(v, vec3(1.0 / 2.4)) - 0.055, 12.92 * v,
               lessThanEqual(v, vec3(0.0031308)));
}

vec3 srgbDecode(vec3 v) {
    return mix(pow((v + 0.055) / 1.055, vec3(2.4)), v / 12.92, lessThanEqual(v, vec3(0.04045)));
}

// What an 8-bit sRGB target receives. The comparison maps NaN to 0, which clamp() would not
// guarantee (its result for NaN is undefined).
vec3 displayEncode(vec3 v) {
    return srgbEncode(mix(vec3(0.0), min(v, vec3(1.0)), greaterThan(v, vec3(0.0))));
}
