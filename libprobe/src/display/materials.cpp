#include "probe/display/materials.h"

#include <glm/exponential.hpp>
#include <glm/geometric.hpp>

#include <algorithm>
#include <array>
#include <cctype>
#include <cmath>

namespace probe::display {
namespace {

constexpr std::array<std::string_view, static_cast<int>(Material::Count)> kNames = {
    "reflect", "refract", "fresnel", "dispersion"};

}  // namespace

std::string_view materialName(Material material) { return kNames[static_cast<int>(material)]; }

std::optional<Material> parseMaterial(std::string_view name) {
  std::string n(name);
  for (char& ch : n) ch = static_cast<char>(std::tolower(static_cast<unsigned char>(ch)));
  for (int i = 0; i < static_cast<int>(Material::Count); ++i)
    if (n == kNames[i]) return static_cast<Material>(i);
  return std::nullopt;
}

std::string materialChoices() {
  std::string out;
  for (std::string_view n : kNames) out += (out.empty() ? "" : ", ") + std::string(n);
  return out;
}

glm::vec3 reflectDirection(glm::vec3 I, glm::vec3 N) { return I - 2.0f * glm::dot(N, I) * N; }

glm::vec3 refractDirection(glm::vec3 I, glm::vec3 N, float eta) {
  const float cosI = glm::dot(N, I);
  const float k = 1.0f - eta * eta * (1.0f - cosI * cosI);
  if (k < 0.0f) return glm::vec3(0.0f);
  return eta * I - (eta * cosI + std::sqrt(k)) * N;
}

glm::vec3 refractOrReflect(glm::vec3 I, glm::vec3 N, float eta) {
  const float cosI = glm::dot(N, I);
  const float k = 1.0f - eta * eta * (1.0f - cosI * cosI);
  if (k < 0.0f) return reflectDirection(I, N);
  return eta * I - (eta * cosI + std::sqrt(k)) * N;
}

float fresnelRatio(glm::vec3 I, glm::vec3 N, float bias, float scale, float power) {
  const float base = std::max(1.0f + glm::dot(I, N), 0.0f);
  return std::clamp(bias + scale * std::pow(base, power), 0.0f, 1.0f);
}

}  // namespace probe::display
