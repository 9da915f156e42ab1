// Environment materials of the previewer's object, per fragment in world space: the CPU twins of
// shaders/lib/materials.glsl. I is the normalized direction from the eye to the surface point, N
// the normalized surface normal on the eye's side (dot(I, N) <= 0).
#pragma once

#include <glm/common.hpp>
#include <glm/vec3.hpp>

#include <optional>
#include <string>
#include <string_view>

namespace probe::display {

// The numbering is shared with the MATERIAL_* constants of materials.glsl.
enum class Material { Reflect, Refract, Fresnel, Dispersion, Count /* sentinel */ };

// "reflect", "refract", "fresnel", "dispersion".
std::string_view materialName(Material material);
std::optional<Material> parseMaterial(std::string_view name);  // case-insensitive
std::string materialChoices();  // "reflect, refract, fresnel, dispersion"

struct MaterialParams {
  glm::vec3 color{1.0f, 1.0f, 1.0f};      // the object's own colour (keys 1/2/3)
  float reflectFactor = 1.0f;             // 0 = own colour, 1 = pure mirror or glass (key R)
  float eta = 0.66f;                      // n_outside / n_inside: air to glass (key A)
  glm::vec3 etaRgb{0.67f, 0.66f, 0.65f};  // per channel for Dispersion: blue bends most (5/6/7)
  float fresnelBias = 0.1f;               // keys B/S/P of the empirical Fresnel term
  float fresnelScale = 1.0f;
  float fresnelPower = 2.0f;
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

// The shaded colour, with env(direction) -> glm::vec3 the environment's radiance; looks up only
// the directions the material needs.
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
    case Material::Count:
      break;
  }
  return glm::mix(p.color, e, p.reflectFactor);
}

}  // namespace probe::display
