#include "probe/display/tonemap.h"

#include <algorithm>
#include <array>
#include <cctype>
#include <cmath>
#include <glm/common.hpp>
#include <glm/geometric.hpp>
#include <glm/mat3x3.hpp>

namespace probe::display {
namespace {

constexpr std::array<std::string_view, static_cast<int>(ToneMap::Count)> kNames = {
    "seed", "reinhard", "aces", "neutral", "linear", "false-colour"};

// The false-colour ramp's anchors: stops around mid grey and their display colours (the same
// numbers as falseColour() in shaders/lib/tonemap.glsl).
constexpr std::array<float, 6> kFalseStops = {-8.0f, -5.0f, -2.0f, 0.0f, 1.5f, 2.5f};
constexpr std::array<std::array<float, 3>, 6> kFalseColours = {{{0.05f, 0.05f, 0.35f},
                                                                {0.1f, 0.3f, 1.0f},
                                                                {0.0f, 0.8f, 0.8f},
                                                                {0.1f, 0.8f, 0.1f},
                                                                {1.0f, 0.9f, 0.0f},
                                                                {1.0f, 0.35f, 0.0f}}};

std::string lowercase(std::string_view s) {
  std::string out(s);
  for (char& ch : out) ch = static_cast<char>(std::tolower(static_cast<unsigned char>(ch)));
  return out;
}

// BakingLab's ACES.hlsl matrices, whose rows are written there; GLM (like GLSL) takes columns,
// so each constructor line below is one column: element k of it is row k's coefficient.
const glm::mat3 kAcesInput(0.59719f, 0.07600f, 0.02840f,  //
                           0.35458f, 0.90834f, 0.13383f,  //
                           0.04823f, 0.01566f,
                           0.83777f);  // sRGB -> ACES AP1 with the RRT's saturation
const glm::mat3 kAcesOutput(1.60475f, -0.10208f, -0.00327f,   //
                            -0.53108f, 1.10813f, -0.07276f,   //
                            -0.07367f, -0.00605f, 1.07602f);  // ODT saturation, AP1 -> sRGB

glm::vec3 rrtAndOdtFit(glm::vec3 v) {
  const glm::vec3 a = v * (v + 0.0245786f) - 0.000090537f;
  const glm::vec3 b = v * (0.983729f * v + 0.4329510f) + 0.238081f;
  return a / b;
}

}  // namespace

std::string_view toneMapName(ToneMap op) { return kNames[static_cast<int>(op)]; }

std::optional<ToneMap> parseToneMap(std::string_view name) {
  const std::string n = lowercase(name);
  if (n == "pbr-neutral") return ToneMap::PbrNeutral;
  if (n == "none") return ToneMap::Linear;
  if (n == "false-color") return ToneMap::FalseColour;
  for (int i = 0; i < static_cast<int>(ToneMap::Count); ++i)
    if (n == kNames[i]) return static_cast<ToneMap>(i);
  return std::nullopt;
}

std::string toneMapChoices() {
  std::string out;
  for (std::string_view n : kNames) out += (out.empty() ? "" : ", ") + std::string(n);
  return out;
}

float luminance(glm::vec3 c) { return glm::dot(c, glm::vec3(0.2126f, 0.7152f, 0.0722f)); }

glm::vec3 toneMapSeed(glm::vec3 c, float exposureStops, float maxBrightness) {
  const float e = std::exp2(exposureStops);
  const float yd = e * (e / maxBrightness + 1.0f) / (e + 1.0f);
  return c * yd;
}

glm::vec3 toneMapReinhard(glm::vec3 x, float whitePoint) {
  const float l = luminance(x);
  const float ld = l * (1.0f + l / (whitePoint * whitePoint)) / (1.0f + l);
  return l > 0.0f ? x * (ld / l) : glm::vec3(0.0f);
}

glm::vec3 toneMapAces(glm::vec3 x) {
  x = kAcesInput * x;
  x = rrtAndOdtFit(x);
  x = kAcesOutput * x;
  return x;
}

glm::vec3 toneMapNeutral(glm::vec3 c) {
  const float startCompression = 0.8f - 0.04f;
  const float desaturation = 0.15f;
  const float x = std::min(c.r, std::min(c.g, c.b));
  const float offset = x < 0.08f ? x - 6.25f * x * x : 0.04f;
  c -= offset;
  const float peak = std::max(c.r, std::max(c.g, c.b));
  if (peak < startCompression) return c;
  const float d = 1.0f - startCompression;
  const float newPeak = 1.0f - d * d / (peak + d - startCompression);
  c *= newPeak / peak;
  const float g = 1.0f - 1.0f / (desaturation * (peak - newPeak) + 1.0f);
  return glm::mix(c, glm::vec3(newPeak), g);
}

glm::vec3 applyToneMap(ToneMap op, const ToneMapParams& p, glm::vec3 linear) {
  if (op == ToneMap::Seed) return toneMapSeed(linear, p.exposureStops, p.maxBrightness);
  const glm::vec3 x = linear * std::exp2(p.exposureStops);
  switch (op) {
    case ToneMap::Reinhard:
      return toneMapReinhard(x, p.whitePoint);
    case ToneMap::Aces:
      return toneMapAces(x);
    case ToneMap::PbrNeutral:
      return toneMapNeutral(x);
    case ToneMap::FalseColour:
      return falseColour(x);
    default:
      return x;
  }
}

glm::vec3 falseColour(glm::vec3 x) {
  const float l = luminance(x);
  if (!(l > kFalseColourBlack)) return glm::vec3(0.0f);
  if (std::max(x.r, std::max(x.g, x.b)) >= 1.0f) return glm::vec3(1.0f, 0.0f, 1.0f);
  const float s = std::clamp(std::log2(l / 0.18f), kFalseStops[0], kFalseStops[5]);
  glm::vec3 c(kFalseColours[0][0], kFalseColours[0][1], kFalseColours[0][2]);
  for (std::size_t i = 0; i + 1 < kFalseStops.size(); ++i)
    if (s >= kFalseStops[i]) {
      const float t =
          std::clamp((s - kFalseStops[i]) / (kFalseStops[i + 1] - kFalseStops[i]), 0.0f, 1.0f);
      const glm::vec3 a(kFalseColours[i][0], kFalseColours[i][1], kFalseColours[i][2]);
      const glm::vec3 b(kFalseColours[i + 1][0], kFalseColours[i + 1][1], kFalseColours[i + 1][2]);
      c = glm::mix(a, b, t);
    }
  return glm::vec3(srgbDecode(c.r), srgbDecode(c.g), srgbDecode(c.b));
}

float srgbEncode(float v) {
  return v <= 0.0031308f ? 12.92f * v : 1.055f * std::pow(v, 1.0f / 2.4f) - 0.055f;
}

float srgbDecode(float v) {
  return v <= 0.04045f ? v / 12.92f : std::pow((v + 0.055f) / 1.055f, 2.4f);
}

glm::vec3 displayEncode(glm::vec3 v) {
  // Written as a comparison rather than clamp so that NaN becomes 0 (GLSL's clamp of NaN is
  // undefined; the shader uses the same comparison).
  glm::vec3 out;
  for (int i = 0; i < 3; ++i) out[i] = srgbEncode(v[i] > 0.0f ? std::min(v[i], 1.0f) : 0.0f);
  return out;
}

}  // namespace probe::display
