// Environment materials, per fragment in world space. CPU twins: probe/display/materials.h; the
// MATERIAL_* numbers are those of probe::display::Material. I is the normalized direction from
// the eye to the surface point, N the normalized normal on the eye's side.

const int MATERIAL_REFLECT = 0;
const int MATERIAL_REFRACT = 1;
const int MATERIAL_FRESNEL = 2;
const int MATERIAL_DISPERSION = 3;

// reflect() and refract() written out, so that the operations match the CPU twins.
vec3 reflectDirection(vec3 I, vec3 N) {
    return I - 2.0 * dot(N, I) * N;
}

vec3 refractDirection(vec3 I, vec3 N, float eta) {
    float cosI = dot(N, I);
    float k = 1.0 - eta * eta * (1.0 - cosI * cosI);
    if (k < 0.0) return vec3(0.0);
    return eta * I - (eta * cosI + sqrt(k)) * N;
}

// Refraction, or reflection where it is total, so that a lookup always gets a unit direction.
vec3 refractOrReflect(vec3 I, vec3 N, float eta) {
    float cosI = dot(N, I);
    float k = 1.0 - eta * eta * (1.0 - cosI * cosI);
    if (k < 0.0) return reflectDirection(I, N);
    return eta * I - (eta * cosI + sqrt(k)) * N;
}

// The seed demo's empirical Fresnel term; the base is clamped so pow() never sees a negative.
float fresnelRatio(vec3 I, vec3 N, float bias, float scale, float power) {
    float base = max(1.0 + dot(I, N), 0.0);
    return clamp(bias + scale * pow(base, power), 0.0, 1.0);
}

vec3 shadeMaterial(int material, vec3 I, vec3 N, samplerCube env, vec3 color, float reflectFactor,
                   float eta, vec3 etaRgb, float bias, float scale, float power) {
    vec3 e = vec3(0.0);
    if (material == MATERIAL_REFLECT) {
        e = texture(env, reflectDirection(I, N)).rgb;
    } else if (material == MATERIAL_REFRACT) {
        e = texture(env, refractOrReflect(I, N, eta)).rgb;
    } else if (material == MATERIAL_FRESNEL) {
        e = mix(texture(env, refractOrReflect(I, N, eta)).rgb,
                texture(env, reflectDirection(I, N)).rgb, fresnelRatio(I, N, bias, scale, power));
    } else if (material == MATERIAL_DISPERSION) {
        vec3 refracted = vec3(texture(env, refractOrReflect(I, N, etaRgb.r)).r,
                              texture(env, refractOrReflect(I, N, etaRgb.g)).g,
                              texture(env, refractOrReflect(I, N, etaRgb.b)).b);
        e = mix(refracted, texture(env, reflectDirection(I, N)).rgb,
                fresnelRatio(I, N, bias, scale, power));
    }
    return mix(color, e, reflectFactor);
}

// Image-based lighting (CPU twins: probe::display::shadePbr, irradianceFromSh, specularLod).
const int MATERIAL_PBR = 4;

vec3 irradianceFromSh(vec3 sh[9], vec3 n) {
    vec3 e = sh[0] * 0.282095;
    e += sh[1] * (0.488603 * n.y);
    e += sh[2] * (0.488603 * n.z);
    e += sh[3] * (0.488603 * n.x);
    e += sh[4] * (1.092548 * n.x * n.y);
    e += sh[5] * (1.092548 * n.y * n.z);
    e += sh[6] * (0.315392 * (3.0 * n.z * n.z - 1.0));
    e += sh[7] * (1.092548 * n.x * n.z);
    e += sh[8] * (0.546274 * (n.x * n.x - n.y * n.y));
    return e;
}

// base, roughness (perceptual), metallic, reflectance: Filament's parameters; specularWeight 0
// for a Lambertian surface. levels: the
// prefiltered chain's level count (level i holds roughness i / (levels - 1)); below lod 1 the
// probe itself (env, the mirror) is blended towards level 1. The DFG table's texel centres sit at
// (i + 0.5) / size in both n.v (s) and roughness (t), so the table is sampled at (n.v, roughness).
vec3 shadePbr(vec3 I, vec3 N, vec3 base, float roughness, float metallic, float reflectance,
              float specularWeight, samplerCube env, samplerCube prefiltered, float levels, sampler2D dfgTable,
              vec3 sh[9]) {
    float nv = clamp(-dot(N, I), 1e-4, 1.0);
    vec3 R = reflectDirection(I, N);
    float lod = clamp(roughness, 0.0, 1.0) * max(levels - 1.0, 0.0);
    vec3 ld = lod >= 1.0 ? textureLod(prefiltered, R, lod).rgb
                         : mix(texture(env, R).rgb, textureLod(prefiltered, R, 1.0).rgb, lod);
    vec3 f0 = mix(vec3(0.16 * reflectance * reflectance), base, metallic);
    vec2 ab = texture(dfgTable, vec2(nv, roughness)).rg;
    vec3 e = (f0 * ab.x + ab.y) * specularWeight;
    vec3 compensation = 1.0 + f0 * (1.0 / (ab.x + ab.y) - 1.0);
    vec3 diffuseColor = base * (1.0 - metallic);
    vec3 diffuse = diffuseColor * max(irradianceFromSh(sh, N), vec3(0.0)) * 0.31830988618 * (1.0 - e);
    return diffuse + ld * e * compensation;
}
