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
