// Tone mapping and display encoding: the CPU twins of shaders/lib/tonemap.glsl and
// shaders/lib/color.glsl, written with the same operations in the same order in float, so that a
// headless GL render can be checked pixel by pixel against the CPU.
#pragma once

#include <glm/vec3.hpp>
#include <optional>
#include <string>
#include <string_view>

namespace probe::display {

// The numbering is shared with the TONEMAP_* constants of tonemap.glsl.
enum class ToneMap {
  Seed,         // the seed demo's exposure and maximum brightness scale (no curve)
  Reinhard,     // extended Reinhard on luminance, hue preserved
  Aces,         // Stephen Hill's fitted ACES (BakingLab)
  PbrNeutral,   // Khronos PBR Neutral
  Linear,       // exposure only: the HDR output and tests
  FalseColour,  // exposed luminance in stops around mid grey as colours; clipped and black marked
  Count,        // sentinel, not an operator
};

// "seed", "reinhard", "aces", "neutral", "linear", "false-colour".
std::string_view toneMapName(ToneMap op);
// Case-insensitive; also "pbr-neutral" for PbrNeutral, "none" for Linear and "false-color" for
// FalseColour.
std::optional<ToneMap> parseToneMap(std::string_view name);
// "seed, reinhard, aces, neutral, linear", for error messages.
std::string toneMapChoices();

struct ToneMapParams {
  float exposureStops = 0;
  float maxBrightness = 1.5f;  // Seed only
  float whitePoint = 4.0f;     // Reinhard only, in exposed units: the luminance that maps to 1
};

// Rec.709 / sRGB primaries.
float luminance(glm::vec3 c);

// The operator's curve on scene-linear colour, exposure included, before display encoding.
glm::vec3 applyToneMap(ToneMap op, const ToneMapParams& params, glm::vec3 linear);

// The individual curves on already exposed colour (Seed takes the exposure itself, because its
// formula is not a function of exposed colour).
glm::vec3 toneMapSeed(glm::vec3 c, float exposureStops, float maxBrightness);
glm::vec3 toneMapReinhard(glm::vec3 x, float whitePoint);
glm::vec3 toneMapAces(glm::vec3 x);
glm::vec3 toneMapNeutral(glm::vec3 x);

// The false-colour view of exposed colour x, as linear values for displayEncode: a pixel whose
// brightest channel reaches 1 (what an 8-bit picture at this exposure clips) is magenta; one
// whose luminance is below 2^-12 (under the first 8-bit sRGB code) or not a number is black;
// the rest is a ramp over log2(luminance / 0.18), the stops around mid grey, from dark blue at
// -8 stops or less through blue (-5), cyan (-2), green (0, mid grey) and yellow (+1.5) to orange
// at +2.5 (about where a channel clips). The anchors' colours are display (sRGB-encoded) values.
glm::vec3 falseColour(glm::vec3 x);
inline constexpr float kFalseColourBlack = 1.0f / 4096.0f;

// IEC 61966-2-1 transfer function, unclamped (negative values go through the linear segment).
float srgbEncode(float linear);
float srgbDecode(float encoded);
// What is written to an 8-bit sRGB display: clamped to [0, 1] (NaN to 0), then sRGB encoded.
glm::vec3 displayEncode(glm::vec3 linear);

}  // namespace probe::display
