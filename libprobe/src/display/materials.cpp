#include "probe/display/materials.h"

#include <algorithm>
#include <array>
#include <cctype>
#include <cmath>
#include <glm/exponential.hpp>
#include <glm/geometric.hpp>

#include "probe/core/error.h"
#include "probe/display/bloom.h"

namespace probe::display {
namespace {

constexpr std::array<std::string_view, static_cast<int>(Material::Count)> kNames = {
    "reflect", "refract", "fresnel", "dispersion", "pbr", "chrome-grey"};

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

std::array<ReferenceBall, 2> referenceBalls() {
  ReferenceBall chrome, grey;
  chrome.offset = -0.55f, grey.offset = 0.55f;
  chrome.radius = grey.radius = 0.45f;
  chrome.surface = {glm::vec3(kChromeBallF0), 0.0f, 1.0f, 0.5f};
  grey.surface = {glm::vec3(kGreyBallAlbedo), 1.0f, 0.0f, 0.0f, 0.0f};
  return {chrome, grey};
}

float specularLod(float roughness, int levels) {
  return std::clamp(roughness, 0.0f, 1.0f) * static_cast<float>(std::max(levels - 1, 0));
}

glm::vec3 irradianceFromSh(const std::array<glm::vec3, 9>& sh, glm::vec3 n) {
  const float x = n.x, y = n.y, z = n.z;
  glm::vec3 e = sh[0] * 0.282095f;
  e += sh[1] * (0.488603f * y);
  e += sh[2] * (0.488603f * z);
  e += sh[3] * (0.488603f * x);
  e += sh[4] * (1.092548f * x * y);
  e += sh[5] * (1.092548f * y * z);
  e += sh[6] * (0.315392f * (3.0f * z * z - 1.0f));
  e += sh[7] * (1.092548f * x * z);
  e += sh[8] * (0.546274f * (x * x - y * y));
  return e;
}

glm::vec2 sampleDfg(const Image& table, float nDotV, float roughness) {
  if (table.channels < 3)
    throw Error("sampleDfg: the DFG table needs probe::dfgTable's three channels");
  const glm::vec3 v = sampleBilinear(table, nDotV * static_cast<float>(table.width),
                                     roughness * static_cast<float>(table.height));
  return {v.x, v.y};
}

}  // namespace probe::display
