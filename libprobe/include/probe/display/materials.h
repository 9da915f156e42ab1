// Materials of the previewer's object, per fragment in world space: the CPU twins of
// shaders/lib/materials.glsl. I is the normalized direction from the eye to the surface point, N
// the normalized surface normal on the eye's side (dot(I, N) <= 0).
//
// Two families: the environment materials (reflect, refract, fresnel, dispersion: one or a few
// lookups of the probe itself), and the image-based-lighting ones (pbr, chrome-grey), lit by the
// probe's GGX-prefiltered cube map, its spherical-harmonic irradiance and the DFG table
// (docs/ibl.md).
#pragma once

#include <array>
#include <glm/common.hpp>
#include <glm/geometric.hpp>
#include <glm/vec2.hpp>
#include <glm/vec3.hpp>
#include <optional>
#include <string>
#include <string_view>

#include "probe/core/image.h"

namespace probe::display {

// The numbering is shared with the MATERIAL_* constants of materials.glsl. ChromeGrey is a scene
// rather than a shader: two Pbr spheres side by side (referenceBalls).
enum class Material {
  Reflect,
  Refract,
  Fresnel,
  Dispersion,
  Pbr,
  ChromeGrey,
  Count /* sentinel */
};

// Whether the material is lit by the prefiltered lighting (Pbr, ChromeGrey) rather than by
// lookups of the probe alone.
constexpr bool usesImageBasedLighting(Material m) {
  return m == Material::Pbr || m == Material::ChromeGrey;
}

// "reflect", "refract", "fresnel", "dispersion", "pbr", "chrome-grey".
std::string_view materialName(Material material);
std::optional<Material> parseMaterial(std::string_view name);  // case-insensitive
std::string materialChoices();  // "reflect, refract, fresnel, dispersion, pbr, chrome-grey"

struct MaterialParams {
  glm::vec3 color{1.0f, 1.0f, 1.0f};      // the object's own colour (keys 1/2/3)
  float reflectFactor = 1.0f;             // 0 = own colour, 1 = pure mirror or glass (key R)
  float eta = 0.66f;                      // n_outside / n_inside: air to glass (key A)
  glm::vec3 etaRgb{0.67f, 0.66f, 0.65f};  // per channel for Dispersion: blue bends most (5/6/7)
  float fresnelBias = 0.1f;               // keys B/S/P of the empirical Fresnel term
  float fresnelScale = 1.0f;
  float fresnelPower = 2.0f;
  // Pbr (Filament's parameters): base colour is `color`; perceptual roughness (alpha = r^2),
  // metalness, and a dielectric's reflectance, F0 = 0.16 reflectance^2 (0.5: F0 = 0.04).
  float roughness = 0.3f;  // keys G / Ctrl+G
  float metallic = 1.0f;   // keys J / Ctrl+J
  float reflectance = 0.5f;
};

// GLSL reflect().
glm::vec3 reflectDirection(glm::vec3 I, glm::vec3 N);
// GLSL refract(): vec3(0) on total internal reflection.
glm::vec3 refractDirection(glm::vec3 I, glm::vec3 N, float eta);
// The refracted direction, or the reflected one where refraction is impossible, so that an
// environment lookup always gets a unit direction.
glm::vec3 refractOrReflect(glm::vec3 I, glm::vec3 N, float eta);
// The empirical approximation of the seed demo (OpenGL Shading Language, "Fresnel" shader):
// clamp(bias + scale * (1 + dot(I, N))^power, 0, 1), the base clamped to >= 0.
float fresnelRatio(glm::vec3 I, glm::vec3 N, float bias, float scale, float power);

// The Pbr surface, as shadePbr takes it.
// specular: 1 for the split sum below, 0 for a Lambertian surface with no specular at all (the
// grey reference ball: Schlick's grazing term would otherwise remain even at F0 = 0).
struct PbrSurface {
  glm::vec3 baseColor{1.0f};
  float roughness = 0.3f, metallic = 1.0f, reflectance = 0.5f;
  float specular = 1.0f;
};
inline PbrSurface pbrSurface(const MaterialParams& p) {
  return {p.color, p.roughness, p.metallic, p.reflectance, 1.0f};
}

// The two balls of chrome-grey, as lighting artists shoot them beside their probes: a mirror
// chrome ball (metal, roughness 0, F0 0.6, the reflectance probe::kPolishedSteelReflectance that
// the ball reader divides out) on the left and an 18 % grey Lambertian ball (specular 0) on the
// right. Each is a unit sphere scaled by `radius` and moved by `offset` along the camera's right
// axis (world units; the camera orbits the origin).
struct ReferenceBall {
  float offset = 0, radius = 1;
  PbrSurface surface;
};
inline constexpr float kChromeBallF0 = 0.6f;
inline constexpr float kGreyBallAlbedo = 0.18f;
std::array<ReferenceBall, 2> referenceBalls();

// The specular cube map's level for a perceptual roughness: level i of `levels` holds roughness
// i / (levels - 1) (probe::prefilterRoughness), so lod = roughness (levels - 1).
float specularLod(float roughness, int levels);

// The irradiance E(n) from nine irradiance SH coefficients (probe::irradianceSh's basis and
// order), in float as the shader sums it.
glm::vec3 irradianceFromSh(const std::array<glm::vec3, 9>& sh, glm::vec3 n);

// Bilinear lookup of a DFG table image (probe::dfgTable's layout and three channels: column n.v,
// row roughness, texel centres at (i + 0.5) / size), clamped at the edges as GL_CLAMP_TO_EDGE
// samples it: probe::display::sampleBilinear at texel position (n.v w, roughness h).
glm::vec2 sampleDfg(const Image& table, float nDotV, float roughness);

// The split-sum image-based lighting of a GGX surface (Karis 2013, with Filament's conventions):
//   f0 = mix(0.16 reflectance^2, base, metallic), diffuse colour = base (1 - metallic),
//   (A, B) = dfg(n.v, roughness), E = (f0 A + B) x specular,
//   specular = LD(R, roughness) E (1 + f0 (1 / (A + B) - 1)),
//   diffuse = diffuse colour x max(E_sh(N), 0) / pi x (1 - E).
// The factor 1 + f0 (1 / (A + B) - 1) puts back the energy single scattering loses at high
// roughness (Fdez-Aguera 2019, as Filament applies it), and 1 - E takes from the diffuse what the
// specular reflects: a white metal of any roughness in a uniform environment returns exactly that
// environment (the white furnace), a white dielectric within 0.5 %. LD is read from the
// prefiltered chain at lod = specularLod(roughness); below lod 1 it is blended from the probe
// itself (the mirror, at full resolution) towards level 1, so a polished surface is as sharp as
// the skybox. Lookups: env(dir) the probe, specular(dir, lod) the chain, irradiance(n) E(n),
// dfg(n.v, roughness) -> (A, B).
template <class Env, class Specular, class Irradiance, class Dfg>
glm::vec3 shadePbr(const PbrSurface& m, glm::vec3 I, glm::vec3 N, int levels, Env&& env,
                   Specular&& specular, Irradiance&& irradiance, Dfg&& dfg) {
  const float nv = glm::clamp(-glm::dot(N, I), 1e-4f, 1.0f);
  const glm::vec3 R = reflectDirection(I, N);
  const float lod = specularLod(m.roughness, levels);
  const glm::vec3 ld = lod >= 1.0f ? specular(R, lod) : glm::mix(env(R), specular(R, 1.0f), lod);
  const glm::vec3 f0 =
      glm::mix(glm::vec3(0.16f * m.reflectance * m.reflectance), m.baseColor, m.metallic);
  const glm::vec2 ab = dfg(nv, m.roughness);
  const glm::vec3 e = (f0 * ab.x + ab.y) * m.specular;
  const glm::vec3 compensation = 1.0f + f0 * (1.0f / (ab.x + ab.y) - 1.0f);
  const glm::vec3 diffuseColor = m.baseColor * (1.0f - m.metallic);
  const glm::vec3 diffuse =
      diffuseColor * glm::max(irradiance(N), glm::vec3(0.0f)) * 0.31830988618f * (1.0f - e);
  return diffuse + ld * e * compensation;
}

// The shaded colour of an environment material (not Pbr or ChromeGrey), with env(direction) ->
// glm::vec3 the environment's radiance; looks up only the directions the material needs.
template <class EnvLookup>
glm::vec3 shadeMaterial(Material material, const MaterialParams& p, glm::vec3 I, glm::vec3 N,
                        EnvLookup&& env) {
  auto fresnel = [&] { return fresnelRatio(I, N, p.fresnelBias, p.fresnelScale, p.fresnelPower); };
  glm::vec3 e(0.0f);
  switch (material) {
    case Material::Reflect:
      e = env(reflectDirection(I, N));
      break;
    case Material::Refract:
      e = env(refractOrReflect(I, N, p.eta));
      break;
    case Material::Fresnel:
      e = glm::mix(env(refractOrReflect(I, N, p.eta)), env(reflectDirection(I, N)), fresnel());
      break;
    case Material::Dispersion: {
      const glm::vec3 refracted(env(refractOrReflect(I, N, p.etaRgb.r)).r,
                                env(refractOrReflect(I, N, p.etaRgb.g)).g,
                                env(refractOrReflect(I, N, p.etaRgb.b)).b);
      e = glm::mix(refracted, env(reflectDirection(I, N)), fresnel());
      break;
    }
    case Material::Pbr:
    case Material::ChromeGrey:
    case Material::Count:
      break;
  }
  return glm::mix(p.color, e, p.reflectFactor);
}

}  // namespace probe::display
