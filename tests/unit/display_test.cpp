// Display maths, the CPU twins of shaders/lib/*.glsl: tone mapping and sRGB encoding, environment
// materials, bloom and eye adaptation, checked against formulas written out independently here,
// physical laws (Snell, energy conservation) and the properties the renderer relies on (NaN in,
// no NaN out; no sun flicker; frame-rate independent adaptation); and metering a whole
// environment against the sphere's analytic averages.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <glm/geometric.hpp>
#include <limits>
#include <numbers>
#include <vector>

#include "probe/display/bloom.h"
#include "probe/display/eye_adaptation.h"
#include "probe/display/lens.h"
#include "probe/display/materials.h"
#include "probe/display/metering.h"
#include "probe/display/tonemap.h"
#include "probe/layout/cubemap.h"
#include "probe/lighting/dfg.h"
#include "probe/lighting/sh.h"

namespace probe::display {
namespace {

constexpr float kNaN = std::numeric_limits<float>::quiet_NaN();
constexpr float kInf = std::numeric_limits<float>::infinity();

// ---------------------------------------------------------------------------------------------
// Tone mapping

TEST(ToneMapNames, RoundTripAndAliases) {
  for (int i = 0; i < static_cast<int>(ToneMap::Count); ++i) {
    const auto op = static_cast<ToneMap>(i);
    EXPECT_EQ(parseToneMap(toneMapName(op)), op) << toneMapName(op);
  }
  EXPECT_EQ(parseToneMap("ACES"), ToneMap::Aces);
  EXPECT_EQ(parseToneMap("Pbr-Neutral"), ToneMap::PbrNeutral);
  EXPECT_EQ(parseToneMap("none"), ToneMap::Linear);
  EXPECT_EQ(parseToneMap(""), std::nullopt);
  EXPECT_EQ(parseToneMap("filmic"), std::nullopt);
  EXPECT_EQ(parseToneMap("False-Color"), ToneMap::FalseColour);
  EXPECT_EQ(toneMapChoices(), "seed, reinhard, aces, neutral, linear, false-colour");
}

TEST(FalseColour, MarksClippedAndBlackAndRampsTheStopsAroundMidGrey) {
  // Through displayEncode, as the screen gets it: the anchors' display colours come back.
  auto shown = [](glm::vec3 exposed) { return displayEncode(falseColour(exposed)); };
  auto near = [](glm::vec3 a, glm::vec3 b) { return glm::length(a - b) < 1e-4f; };
  EXPECT_TRUE(near(shown(glm::vec3(0.18f)), {0.1f, 0.8f, 0.1f})) << "mid grey is green";
  EXPECT_TRUE(near(shown(glm::vec3(0.18f * std::exp2(-5.0f))), {0.1f, 0.3f, 1.0f}))
      << "-5 stops blue";
  EXPECT_TRUE(near(shown(glm::vec3(0.18f * std::exp2(1.5f))), {1.0f, 0.9f, 0.0f}))
      << "+1.5 stops yellow";
  const glm::vec3 half = shown(glm::vec3(0.18f * std::exp2(-1.0f)));  // halfway from cyan to green
  EXPECT_TRUE(near(half, {0.05f, 0.8f, 0.45f})) << half.r << " " << half.g << " " << half.b;
  // Clipped: any channel at 1 or more, even when the luminance is modest.
  EXPECT_TRUE(near(shown({1.0f, 0.0f, 0.0f}), {1.0f, 0.0f, 1.0f}));
  EXPECT_FALSE(near(shown({0.9f, 0.9f, 0.9f}), {1.0f, 0.0f, 1.0f})) << "0.9 is not clipped";
  EXPECT_TRUE(near(shown({1e6f, 1e6f, 1e6f}), {1.0f, 0.0f, 1.0f}));
  // Black: no light, under the first 8-bit code, negative or not a number.
  for (const glm::vec3 dark :
       {glm::vec3(0.0f), glm::vec3(-1.0f), glm::vec3(kFalseColourBlack * 0.5f), glm::vec3(kNaN)})
    EXPECT_TRUE(near(shown(dark), glm::vec3(0.0f))) << dark.r;
  // Just above the black mark: the darkest ramp colour, not black.
  EXPECT_TRUE(near(shown(glm::vec3(kFalseColourBlack * 1.01f)), {0.05f, 0.05f, 0.35f}));
  // Through applyToneMap, exposure first: 0.09 at +1 stop is mid grey.
  EXPECT_TRUE(
      near(displayEncode(applyToneMap(ToneMap::FalseColour, {1.0f, 1.5f, 4.0f}, glm::vec3(0.09f))),
           {0.1f, 0.8f, 0.1f}));
}

TEST(Luminance, Rec709WeightsSumToOne) {
  constexpr float kTol = 1e-6f;  // three float constants rounded and summed
  EXPECT_NEAR(luminance(glm::vec3(1.0f)), 1.0f, kTol);
  EXPECT_FLOAT_EQ(luminance({0, 1, 0}), 0.7152f);
}

TEST(ToneMapSeed, IsTheDemosExposureScale) {
  const glm::vec3 c(0.5f, 2.0f, 8.0f);
  for (float stops : {-2.0f, 0.0f, 1.0f, 3.5f})
    for (float maxBright : {1.0f, 1.5f, 4.0f}) {
      const double e = std::pow(2.0, stops);
      const double yd = e * (e / maxBright + 1) / (e + 1);
      const glm::vec3 out = applyToneMap(ToneMap::Seed, {stops, maxBright, 4.0f}, c);
      constexpr double kTol = 1e-6;  // relative: float rounding of ~6 operations
      for (int k = 0; k < 3; ++k)
        EXPECT_NEAR(out[k], c[k] * yd, kTol * c[k] * yd)
            << "stops " << stops << " max " << maxBright;
    }
}

TEST(ToneMapReinhard, WhitePointMapsToOne) {
  constexpr float kTol = 2e-6f;  // luminance's dot product twice and a few divisions, in float
  for (float w : {1.0f, 2.0f, 4.0f, 11.2f})
    for (glm::vec3 hue : {glm::vec3(1.0f), glm::vec3(0.2f, 1.0f, 3.0f)}) {
      const glm::vec3 x = hue * (w / luminance(hue));
      const float out = luminance(toneMapReinhard(x, w));
      EXPECT_NEAR(out, 1.0f, kTol) << "w " << w << " out " << out;
      // Exposure comes first: two stops up from a quarter of the white point.
      const float exposed = luminance(applyToneMap(ToneMap::Reinhard, {2.0f, 1.5f, w}, x * 0.25f));
      EXPECT_NEAR(exposed, 1.0f, kTol) << "w " << w;
    }
}

TEST(ToneMapReinhard, PreservesHueAndIsMonotonic) {
  const glm::vec3 hue(0.2f, 1.0f, 3.0f);
  float previous = 0;
  for (float s = 0.01f; s < 100.0f; s *= 1.5f) {
    const glm::vec3 out = toneMapReinhard(hue * s, 4.0f);
    constexpr float kTol = 1e-5f;  // relative: one scale factor, float
    EXPECT_NEAR(out.r / out.b, hue.r / hue.b, kTol) << "s " << s;
    EXPECT_GT(luminance(out), previous) << "s " << s;
    previous = luminance(out);
  }
  EXPECT_EQ(toneMapReinhard(glm::vec3(0.0f), 4.0f), glm::vec3(0.0f));
  EXPECT_EQ(toneMapReinhard(glm::vec3(-1.0f), 4.0f), glm::vec3(0.0f));  // negative luminance
}

// BakingLab's ACESFitted written out by rows, in double, independent of the matrix layout.
glm::dvec3 acesFittedByRows(glm::dvec3 v) {
  const double in[3][3] = {
      {0.59719, 0.35458, 0.04823}, {0.07600, 0.90834, 0.01566}, {0.02840, 0.13383, 0.83777}};
  const double out[3][3] = {
      {1.60475, -0.53108, -0.07367}, {-0.10208, 1.10813, -0.00605}, {-0.00327, -0.07276, 1.07602}};
  glm::dvec3 a, b;
  for (int r = 0; r < 3; ++r) a[r] = in[r][0] * v[0] + in[r][1] * v[1] + in[r][2] * v[2];
  for (int k = 0; k < 3; ++k)
    a[k] = (a[k] * (a[k] + 0.0245786) - 0.000090537) /
           (a[k] * (0.983729 * a[k] + 0.4329510) + 0.238081);
  for (int r = 0; r < 3; ++r) b[r] = out[r][0] * a[0] + out[r][1] * a[1] + out[r][2] * a[2];
  return b;
}

TEST(ToneMapAces, MatchesBakingLabWrittenOutByRows) {
  constexpr float kTol = 2e-6f;  // float vs double over two 3x3 products and the rational fit
  const glm::dvec3 grey = acesFittedByRows(glm::dvec3(0.18));
  // By hand: the matrices' rows sum to 1, so grey stays grey through them, and the fit gives
  // (0.18 * 0.2045786 - 0.000090537) / (0.18 * 0.6100222 + 0.238081) = 0.0367336 / 0.3478850.
  EXPECT_NEAR(grey.g, 0.105591, 1e-5);
  for (glm::vec3 c : {glm::vec3(0.18f), glm::vec3(0.5f, 0.2f, 0.05f), glm::vec3(0.01f, 0.3f, 4.0f),
                      glm::vec3(20.0f)}) {
    const glm::vec3 got = applyToneMap(ToneMap::Aces, {}, c);
    const glm::dvec3 want = acesFittedByRows(glm::dvec3(c));
    for (int k = 0; k < 3; ++k)
      EXPECT_NEAR(got[k], want[k], kTol) << "c " << c.r << "," << c.g << "," << c.b << " ch " << k;
  }
}

TEST(ToneMapNeutral, IdentityAfterTheOffsetBelowCompression) {
  // min >= 0.08: offset 0.04; peak after the offset below 0.76: nothing else happens.
  const glm::vec3 c(0.3f, 0.5f, 0.2f);
  EXPECT_EQ(toneMapNeutral(c), c - 0.04f);
  // min < 0.08: the offset is x - 6.25 x^2, which meets 0.04 at x = 0.08.
  const glm::vec3 d(0.05f, 0.4f, 0.6f);
  const float offset = 0.05f - 6.25f * 0.05f * 0.05f;
  EXPECT_EQ(toneMapNeutral(d), d - offset);
  EXPECT_NEAR(0.08f - 6.25f * 0.08f * 0.08f, 0.04f, 1e-7f);
}

TEST(ToneMapNeutral, CompressesContinuouslyTowardsOne) {
  constexpr float kStart =
      0.76f + 0.04f;  // input peak where compression starts (grey, offset 0.04)
  const float below = toneMapNeutral(glm::vec3(std::nextafter(kStart, 0.0f))).r;
  const float above = toneMapNeutral(glm::vec3(std::nextafter(kStart, 1.0f))).r;
  constexpr float kTol = 1e-6f;  // two neighbouring floats and float rounding of the curve
  EXPECT_NEAR(below, above, kTol) << below << " " << above;
  float previous = 0;
  for (float v = 0.9f; v < 1e6f; v *= 2) {
    const glm::vec3 out = toneMapNeutral(glm::vec3(v, v * 0.5f, v * 0.25f));
    EXPECT_LE(out.r, 1.0f) << v;
    EXPECT_GT(out.r, previous) << v;
    previous = out.r;
  }
  EXPECT_GT(previous, 0.999f);
}

TEST(ToneMapLinear, IsExposureOnly) {
  const glm::vec3 c(0.1f, 1.0f, 10.0f);
  EXPECT_EQ(applyToneMap(ToneMap::Linear, {3.0f, 1.5f, 4.0f}, c), c * 8.0f);
}

TEST(Srgb, ContinuousAtTheSegmentJoin) {
  const float t = 0.0031308f;
  const float linearSide = srgbEncode(t), powerSide = srgbEncode(std::nextafter(t, 1.0f));
  constexpr float kTol = 1e-6f;  // the standard's rounded constants join to ~1e-7
  EXPECT_NEAR(linearSide, powerSide, kTol) << linearSide << " " << powerSide;
  EXPECT_EQ(srgbEncode(0.0f), 0.0f);
  EXPECT_NEAR(srgbEncode(1.0f), 1.0f, 1e-6f);
  EXPECT_NEAR(srgbEncode(0.18f), 0.4613561, 1e-6);  // 1.055 * 0.18^(1/2.4) - 0.055 in double
}

TEST(Srgb, EncodeDecodeRoundTrip) {
  constexpr float kTol = 2e-6f;  // relative: two float pow() calls
  for (float v = 1e-6f; v <= 1.0f; v *= 1.1f)
    EXPECT_NEAR(srgbDecode(srgbEncode(v)), v, kTol * v) << v;
  for (int code = 0; code <= 255; ++code) {
    const float e = static_cast<float>(code) / 255.0f;
    EXPECT_NEAR(srgbEncode(srgbDecode(e)), e, 1e-6f) << code;
  }
}

TEST(DisplayEncode, ClampsAndMapsNaNToZero) {
  const glm::vec3 out = displayEncode({kNaN, -3.0f, 7.0f});
  EXPECT_EQ(out.r, 0.0f);
  EXPECT_EQ(out.g, 0.0f);
  EXPECT_NEAR(out.b, 1.0f, 1e-6f);
  const glm::vec3 inf = displayEncode({kInf, -kInf, 0.5f});
  EXPECT_NEAR(inf.r, 1.0f, 1e-6f);
  EXPECT_EQ(inf.g, 0.0f);
  EXPECT_EQ(inf.b, srgbEncode(0.5f));
}

// ---------------------------------------------------------------------------------------------
// Materials

constexpr double kDeg = std::numbers::pi / 180.0;
const glm::vec3 kNormal(0.0f, 0.0f, 1.0f);

// Eye-to-surface direction at angle of incidence theta from the normal.
glm::vec3 incident(double thetaDeg) {
  return {static_cast<float>(std::sin(thetaDeg * kDeg)), 0.0f,
          static_cast<float>(-std::cos(thetaDeg * kDeg))};
}

double angleBetween(glm::vec3 a, glm::vec3 b) {
  const double c = glm::dot(glm::dvec3(a), glm::dvec3(b)) /
                   (glm::length(glm::dvec3(a)) * glm::length(glm::dvec3(b)));
  return std::acos(std::clamp(c, -1.0, 1.0));
}

TEST(MaterialNames, RoundTrip) {
  for (int i = 0; i < static_cast<int>(Material::Count); ++i) {
    const auto m = static_cast<Material>(i);
    EXPECT_EQ(parseMaterial(materialName(m)), m) << materialName(m);
  }
  EXPECT_EQ(parseMaterial("Fresnel"), Material::Fresnel);
  EXPECT_EQ(parseMaterial("glass"), std::nullopt);
  EXPECT_EQ(parseMaterial("Chrome-Grey"), Material::ChromeGrey);
  EXPECT_EQ(materialChoices(), "reflect, refract, fresnel, dispersion, pbr, chrome-grey");
}

TEST(Reflect, MirrorsAboutTheNormal) {
  constexpr float kTol = 1e-6f;  // float rounding of a dot product and an axpy
  for (double theta : {0.0, 10.0, 45.0, 89.0}) {
    const glm::vec3 I = incident(theta), R = reflectDirection(I, kNormal);
    EXPECT_NEAR(R.x, I.x, kTol) << theta;
    EXPECT_NEAR(R.z, -I.z, kTol) << theta;
    EXPECT_NEAR(glm::length(R), 1.0f, kTol) << theta;
  }
}

TEST(Refract, ObeysSnellsLaw) {
  constexpr double kTol = 1e-6;  // float rounding of refract's ~10 operations
  for (float eta : {0.66f, 0.9f, 1.0f, 1.2f})
    for (double theta : {0.0, 5.0, 30.0, 40.0, 55.0, 80.0}) {
      const double sinI = std::sin(theta * kDeg);
      if (eta * sinI >= 1.0) continue;  // beyond the critical angle: see the next test
      const glm::vec3 T = refractDirection(incident(theta), kNormal, eta);
      EXPECT_NEAR(glm::length(T), 1.0, kTol) << "eta " << eta << " theta " << theta;
      EXPECT_NEAR(T.x, eta * sinI, kTol) << "eta " << eta << " theta " << theta;  // sin(theta_t)
      EXPECT_LT(T.z, 0.0f) << "goes on through the surface";
    }
}

TEST(Refract, FallsBackToReflectionOnTotalInternalReflection) {
  const float eta = 1.0f / 0.66f;  // glass to air: critical angle asin(0.66) = 41.3 degrees
  const glm::vec3 below = incident(41.0), beyond = incident(41.6);
  EXPECT_NE(refractDirection(below, kNormal, eta), glm::vec3(0.0f));
  EXPECT_EQ(refractOrReflect(below, kNormal, eta), refractDirection(below, kNormal, eta));
  EXPECT_EQ(refractDirection(beyond, kNormal, eta), glm::vec3(0.0f));
  EXPECT_EQ(refractOrReflect(beyond, kNormal, eta), reflectDirection(beyond, kNormal));
}

TEST(Fresnel, IsTheBiasAtNormalIncidenceAndClamped) {
  const glm::vec3 I = incident(0.0);
  EXPECT_EQ(fresnelRatio(I, kNormal, 0.1f, 1.0f, 2.0f), 0.1f);
  EXPECT_EQ(fresnelRatio(I, kNormal, -0.5f, 1.0f, 2.0f), 0.0f);
  EXPECT_EQ(fresnelRatio(I, kNormal, 1.5f, 1.0f, 2.0f), 1.0f);
  // Grazing: bias + scale = 1.1, clamped.
  EXPECT_EQ(fresnelRatio(incident(90.0), kNormal, 0.1f, 1.0f, 2.0f), 1.0f);
  // At 60 degrees 1 + dot(I, N) = 0.5: 0.1 + 0.5^2.
  constexpr float kTol = 1e-6f;  // cos(60) through float
  EXPECT_NEAR(fresnelRatio(incident(60.0), kNormal, 0.1f, 1.0f, 2.0f), 0.35f, kTol);
  // A slightly long I makes 1 + dot(I, N) negative; a fractional power of it would be NaN.
  const float r = fresnelRatio(-kNormal * 1.000001f, kNormal, 0.1f, 1.0f, 2.5f);
  EXPECT_EQ(r, 0.1f);
}

// Colour that encodes the lookup direction, so a result shows which directions were used.
struct DirectionEnv {
  int* lookups;
  glm::vec3 operator()(glm::vec3 d) const {
    ++*lookups;
    return d * 0.5f + 0.5f;
  }
};

TEST(ShadeMaterial, UsesTheRightDirectionsAndMixes) {
  const glm::vec3 I = incident(35.0);
  int n = 0;
  const DirectionEnv env{&n};
  MaterialParams p;
  const glm::vec3 R = reflectDirection(I, kNormal), T = refractOrReflect(I, kNormal, p.eta);
  EXPECT_EQ(shadeMaterial(Material::Reflect, p, I, kNormal, env), env(R));
  n = 0;
  shadeMaterial(Material::Reflect, p, I, kNormal, env);
  EXPECT_EQ(n, 1);
  EXPECT_EQ(shadeMaterial(Material::Refract, p, I, kNormal, env), env(T));
  const float f = fresnelRatio(I, kNormal, p.fresnelBias, p.fresnelScale, p.fresnelPower);
  EXPECT_EQ(shadeMaterial(Material::Fresnel, p, I, kNormal, env), glm::mix(env(T), env(R), f));
  n = 0;
  shadeMaterial(Material::Dispersion, p, I, kNormal, env);
  EXPECT_EQ(n, 4);

  // Mix endpoints: 0 is the object's own colour, 1 the environment alone, both exact.
  p.color = {0.8f, 0.1f, 0.3f};
  for (int m = 0; m <= static_cast<int>(Material::Dispersion); ++m) {
    p.reflectFactor = 0.0f;
    EXPECT_EQ(shadeMaterial(static_cast<Material>(m), p, I, kNormal, env), p.color) << m;
  }
  p.reflectFactor = 1.0f;
  EXPECT_EQ(shadeMaterial(Material::Reflect, p, I, kNormal, env), env(R));
  // Fresnel weight 1 is the mirror, 0 the glass.
  p.fresnelBias = 1.0f;
  p.fresnelScale = 0.0f;
  EXPECT_EQ(shadeMaterial(Material::Fresnel, p, I, kNormal, env), env(R));
  p.fresnelBias = 0.0f;
  EXPECT_EQ(shadeMaterial(Material::Fresnel, p, I, kNormal, env), env(T));
  // Dispersion with one eta for all channels is Fresnel.
  p.fresnelBias = 0.1f;
  p.fresnelScale = 1.0f;
  p.etaRgb = glm::vec3(p.eta);
  EXPECT_EQ(shadeMaterial(Material::Dispersion, p, I, kNormal, env),
            shadeMaterial(Material::Fresnel, p, I, kNormal, env));
}

TEST(ShadeMaterial, DispersionBendsBlueMost) {
  const MaterialParams p;
  for (double theta : {15.0, 45.0, 75.0}) {
    const glm::vec3 I = incident(theta);
    const double r = angleBetween(I, refractOrReflect(I, kNormal, p.etaRgb.r));
    const double g = angleBetween(I, refractOrReflect(I, kNormal, p.etaRgb.g));
    const double b = angleBetween(I, refractOrReflect(I, kNormal, p.etaRgb.b));
    EXPECT_GT(b, g) << "theta " << theta;
    EXPECT_GT(g, r) << "theta " << theta;
    EXPECT_GT(r, 0.0) << "theta " << theta;
  }
}

// ---------------------------------------------------------------------------------------------
// Bloom

Image blackImage(int w, int h) { return Image(w, h, 3); }

void setTexel(Image& image, int x, int y, glm::vec3 v) {
  for (int k = 0; k < 3; ++k) image.at(x, y, k) = v[k];
}

double maxValue(const Image& image) {
  return *std::max_element(image.pixels.begin(), image.pixels.end());
}

// Largest |a(x, y) - b(map(x, y))| over all texels and channels.
template <class Map>
double maxMismatch(const Image& a, const Image& b, Map&& map) {
  double worst = 0;
  for (int y = 0; y < a.height; ++y)
    for (int x = 0; x < a.width; ++x) {
      const auto [mx, my] = map(x, y);
      for (int k = 0; k < 3; ++k)
        worst = std::max(worst, static_cast<double>(std::abs(a.at(x, y, k) - b.at(mx, my, k))));
    }
  return worst;
}

// The split-sum shading with lookups of a uniform environment of radiance 1: LD = 1, E = pi.
struct UniformLookups {
  Image dfg = dfgTable(32, 256);
  glm::vec3 operator()(const PbrSurface& m, glm::vec3 I, glm::vec3 N) const {
    return shadePbr(
        m, I, N, 6, [](glm::vec3) { return glm::vec3(1.0f); },
        [](glm::vec3, float) { return glm::vec3(1.0f); },
        [](glm::vec3) { return glm::vec3(std::numbers::pi_v<float>); },
        [&](float nv, float r) { return sampleDfg(dfg, nv, r); });
  }
};

TEST(ShadePbr, WhiteFurnace) {
  const UniformLookups shade;
  double metalWorst = 0, dielectricWorst = 0;
  for (double angle : {0.0, 30.0, 60.0, 80.0, 89.0})
    for (float r : {0.0f, 0.25f, 0.5f, 0.75f, 1.0f}) {
      const glm::vec3 I = incident(angle);
      const glm::vec3 metal = shade({glm::vec3(1.0f), r, 1.0f, 0.5f, 1.0f}, I, kNormal);
      const glm::vec3 plastic = shade({glm::vec3(1.0f), r, 0.0f, 0.5f, 1.0f}, I, kNormal);
      metalWorst = std::max(metalWorst, std::abs(double(metal.g) - 1));
      dielectricWorst = std::max(dielectricWorst, std::abs(double(plastic.g) - 1));
    }
  // A white metal returns the environment exactly (float rounding of the compensation's
  // reciprocal); a white dielectric to within its Fresnel-weighted diffuse's 0.5 %.
  EXPECT_LE(metalWorst, 1e-5);
  EXPECT_LE(dielectricWorst, 0.005);
}

TEST(ShadePbr, MetalIsItsF0AtNormalIncidenceAndTheGreyBallIsLambertian) {
  const UniformLookups shade;
  const auto balls = referenceBalls();
  EXPECT_LT(balls[0].offset, 0.0f);  // chrome on the left
  EXPECT_GT(balls[1].offset, 0.0f);
  // Chrome at normal incidence and roughness 0: F0 A + B with A ~ 1, B ~ 0 (the DFG table's first
  // texels, roughness 1/64): within 1 %.
  const glm::vec3 chrome = shade(balls[0].surface, incident(0), kNormal);
  EXPECT_NEAR(chrome.g, kChromeBallF0, 0.01f * kChromeBallF0);
  // The grey ball is albedo x E / pi at every angle: nothing specular.
  for (double angle : {0.0, 45.0, 85.0})
    EXPECT_NEAR(shade(balls[1].surface, incident(angle), kNormal).g, kGreyBallAlbedo, 1e-6f)
        << angle;
}

TEST(ShadePbr, RoughnessPicksTheLevelAndBlendsTheMirrorBelowLevelOne) {
  EXPECT_FLOAT_EQ(specularLod(0.5f, 5), 2.0f);
  EXPECT_FLOAT_EQ(specularLod(2.0f, 5), 4.0f);  // clamped
  const Image dfg = dfgTable(8, 64);
  float lodSeen = -1;
  const auto shade = [&](float roughness) {
    return shadePbr(
        PbrSurface{glm::vec3(1.0f), roughness, 1.0f, 0.5f, 1.0f}, incident(20), kNormal, 5,
        [&](glm::vec3) { return glm::vec3(4.0f); },
        [&](glm::vec3, float lod) {
          lodSeen = lod;
          return glm::vec3(2.0f);
        },
        [](glm::vec3) { return glm::vec3(0.0f); },
        [&](float nv, float r) { return sampleDfg(dfg, nv, r); });
  };
  // lod 0.25: three quarters of the mirror (4) and a quarter of level 1 (2), times the split-sum
  // factor of lod 1 (the DFG table barely changes between roughness 1/16 and 1/4 at 20 degrees).
  const float quarter = shade(0.0625f).g, one = shade(0.25f).g;
  EXPECT_FLOAT_EQ(lodSeen, 1.0f);
  EXPECT_NEAR(quarter / one * 2.0f, 3.5f, 0.05f) << quarter << " " << one;
  shade(0.6f);
  EXPECT_FLOAT_EQ(lodSeen, 2.4f);
}

TEST(ShadePbr, ShIrradianceAndDfgLookupsAgreeWithTheLibrary) {
  // irradianceFromSh sums the library's basis in float.
  SphericalHarmonics sh;
  sh.coefficients.resize(9);
  std::array<glm::vec3, 9> f{};
  for (int i = 0; i < 9; ++i) {
    sh.coefficients[static_cast<std::size_t>(i)] = {0.3 + 0.1 * i, -0.2 + 0.05 * i, 0.7 - 0.03 * i};
    for (int c = 0; c < 3; ++c)
      f[static_cast<std::size_t>(i)][c] = static_cast<float>(
          sh.coefficients[static_cast<std::size_t>(i)][static_cast<std::size_t>(c)]);
  }
  for (glm::vec3 d : {glm::vec3(0, 1, 0), glm::normalize(glm::vec3(0.3f, -0.5f, 0.8f)),
                      glm::normalize(glm::vec3(-1, 0.2f, -0.4f))}) {
    const auto want = evaluateSh(sh, Vec3{d.x, d.y, d.z});
    const glm::vec3 got = irradianceFromSh(f, d);
    for (int c = 0; c < 3; ++c) EXPECT_NEAR(got[c], want[static_cast<std::size_t>(c)], 1e-5) << c;
  }
  // sampleDfg is exact at texel centres and linear between them.
  const Image t = dfgTable(8, 64);
  const glm::vec2 at = sampleDfg(t, 2.5f / 8, 5.5f / 8);
  EXPECT_FLOAT_EQ(at.x, t.at(2, 5, 0));
  EXPECT_FLOAT_EQ(at.y, t.at(2, 5, 1));
  const glm::vec2 mid = sampleDfg(t, 3.0f / 8, 5.5f / 8);
  EXPECT_NEAR(mid.x, 0.5f * (t.at(2, 5, 0) + t.at(3, 5, 0)), 1e-6f);
}

// The published kernels, written out independently of the twins. Jimenez 2014 (slides 146-149):
// the 13-tap downsample is five overlapping 4 x 4 boxes of source texels, the one centred on the
// destination texel weighted 0.5 and the four offset by one source texel diagonally 0.125 each;
// the upsample is the 3 x 3 tent (1 2 1; 2 4 2; 1 2 1) / 16 at one destination texel's spacing.
float boxMean4(const Image& src, int x0, int y0, int c) {
  double sum = 0;
  for (int y = y0; y < y0 + 4; ++y)
    for (int x = x0; x < x0 + 4; ++x)
      sum += src.at(std::clamp(x, 0, src.width - 1), std::clamp(y, 0, src.height - 1), c);
  return static_cast<float>(sum / 16);
}

float bilinearClamped(const Image& img, double x, double y,
                      int c) {  // x, y in texels; centres at k + 0.5
  const double fx = x - 0.5, fy = y - 0.5;
  const int x0 = static_cast<int>(std::floor(fx)), y0 = static_cast<int>(std::floor(fy));
  const double tx = fx - x0, ty = fy - y0;
  auto at = [&](int xx, int yy) {
    return static_cast<double>(
        img.at(std::clamp(xx, 0, img.width - 1), std::clamp(yy, 0, img.height - 1), c));
  };
  return static_cast<float>((1 - ty) * ((1 - tx) * at(x0, y0) + tx * at(x0 + 1, y0)) +
                            ty * ((1 - tx) * at(x0, y0 + 1) + tx * at(x0 + 1, y0 + 1)));
}

TEST(Bloom, TheFiltersAreThePublishedKernels) {
  Image src(16, 12, 3);
  std::uint32_t seed = 12345;
  for (float& v : src.pixels) {
    seed = seed * 1664525u + 1013904223u;
    v = static_cast<float>(seed >> 8) / 16777216.0f * 10.0f;
  }
  const Image down = bloomDownsample(src, 8, 6);
  double worstDown = 0;
  for (int j = 0; j < 6; ++j)
    for (int i = 0; i < 8; ++i)
      for (int c = 0; c < 3; ++c) {
        const float want =
            0.5f * boxMean4(src, 2 * i - 1, 2 * j - 1, c) +
            0.125f * (boxMean4(src, 2 * i - 2, 2 * j - 2, c) + boxMean4(src, 2 * i, 2 * j - 2, c) +
                      boxMean4(src, 2 * i - 2, 2 * j, c) + boxMean4(src, 2 * i, 2 * j, c));
        worstDown = std::max(worstDown, std::abs(double(down.at(i, j, c)) - want));
      }
  const Image up = bloomUpsampleTent(down, 16, 12);
  double worstUp = 0;
  const double tent[3] = {0.25, 0.5, 0.25};
  for (int j = 0; j < 12; ++j)
    for (int i = 0; i < 16; ++i)
      for (int c = 0; c < 3; ++c) {
        double want = 0;
        for (int b = -1; b <= 1; ++b)
          for (int a = -1; a <= 1; ++a)  // one destination texel = half a coarse texel
            want += tent[a + 1] * tent[b + 1] *
                    bilinearClamped(down, (i + 0.5 + a) / 2, (j + 0.5 + b) / 2, c);
        worstUp = std::max(worstUp, std::abs(double(up.at(i, j, c)) - want));
      }
  std::printf("published kernels: downsample within %.3g, tent within %.3g (values up to 10)\n",
              worstDown, worstUp);
  EXPECT_LT(worstDown, 1e-5);  // float rounding of sums of values up to 10
  EXPECT_LT(worstUp, 1e-5);
}

TEST(BloomLevels, CountAndSizes) {
  EXPECT_EQ(bloomLevelCount(1280, 720), 6);
  EXPECT_EQ(bloomLevelCount(1920, 1080), 7);
  EXPECT_EQ(bloomLevelCount(64, 64), 3);
  EXPECT_EQ(bloomLevelCount(32, 4000), 2);
  EXPECT_EQ(bloomLevelCount(16, 16), 1);
  EXPECT_EQ(bloomLevelCount(15, 15), 1);
  EXPECT_EQ(bloomLevelCount(1, 1), 1);
  EXPECT_EQ(bloomLevelCount(65536, 32768), 8);
  const std::vector<std::array<int, 2>> want = {{640, 360}, {320, 180}, {160, 90},
                                                {80, 45},   {40, 22},   {20, 11}};
  EXPECT_EQ(bloomLevelSizes(1280, 720), want);
  EXPECT_EQ(bloomLevelSizes(3, 200000), (std::vector<std::array<int, 2>>{{1, 100000}}));
}

TEST(BrightPass, ThresholdsLuminanceAndKeepsHue) {
  const glm::vec3 c(0.5f, 2.0f, 1.0f);
  const float l = luminance(c);
  EXPECT_EQ(brightPass(c, l), glm::vec3(0.0f));  // at the threshold: nothing
  EXPECT_EQ(brightPass(c, l + 0.1f), glm::vec3(0.0f));
  const glm::vec3 out = brightPass(c, 1.0f);
  constexpr float kTol = 1e-6f;  // relative: one scale factor in float
  EXPECT_NEAR(luminance(out), l - 1.0f, kTol * l);
  EXPECT_NEAR(out.g / out.r, 4.0f, kTol * 4);
  for (glm::vec3 bad : {glm::vec3(kNaN, 0, 0), glm::vec3(kInf, 1, 1), glm::vec3(-kInf, kInf, 0),
                        glm::vec3(kNaN, 5, 5)})
    EXPECT_EQ(brightPass(bad, 0.5f), glm::vec3(0.0f)) << bad.r << " " << bad.g << " " << bad.b;
}

TEST(BloomSampling, IsGlLinearWithClampToEdge) {
  Image img = blackImage(4, 3);
  for (int y = 0; y < 3; ++y)
    for (int x = 0; x < 4; ++x) setTexel(img, x, y, glm::vec3(static_cast<float>(x + 10 * y)));
  EXPECT_EQ(sampleBilinear(img, 2.5f, 1.5f).r, 12.0f);                     // a centre
  EXPECT_EQ(sampleBilinear(img, 2.0f, 1.0f).r, (1 + 2 + 11 + 12) / 4.0f);  // a corner
  EXPECT_EQ(sampleBilinear(img, 3.25f, 1.5f).r, 12.75f);
  EXPECT_EQ(sampleBilinear(img, -5.0f, -5.0f).r, 0.0f);  // clamped corner texel
  EXPECT_EQ(sampleBilinear(img, 10.0f, 2.5f).r, 23.0f);
  EXPECT_EQ(sampleBilinear(img, 0.25f, 1.5f).r, 10.0f);  // inside the edge texel
}

// A smooth blob, far enough from the borders that no level's filter reaches them.
Image blob(int w, int h, float cx, float cy, float radius, float peak) {
  Image img = blackImage(w, h);
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) {
      const float dx = static_cast<float>(x) + 0.5f - cx, dy = static_cast<float>(y) + 0.5f - cy;
      const float v = peak * std::max(0.0f, 1.0f - (dx * dx + dy * dy) / (radius * radius));
      setTexel(img, x, y, glm::vec3(v, 0.5f * v, 0.25f * v));
    }
  return img;
}

// Sums of ~1e4 float texels, each from a few hundred float operations whose rounding errors
// mostly cancel: 1e-5 relative is ~100x the observed error and far below any real leak.
constexpr double kEnergyTol = 1e-5;

TEST(Bloom, EveryLevelCarriesTheSameEnergy) {
  const Image level0 = blob(96, 96, 48.0f, 48.0f, 6.0f, 10.0f);
  const double e0 = imageEnergy(level0, 0, 96, 96);
  for (const Image& level : bloomPyramid(level0)) {
    const double e = imageEnergy(level, 0, 96, 96);
    EXPECT_NEAR(e / e0, 1.0, kEnergyTol) << level.width << "x" << level.height << " energy " << e;
  }
}

TEST(Bloom, ConservesTheBrightPassEnergy) {
  const float threshold = 1.0f;
  for (auto [cx, cy] : {std::array<float, 2>{32.0f, 32.0f}, {29.5f, 35.0f}}) {
    const Image scene = blob(64, 64, cx, cy, 4.0f, 50.0f);
    const Image bright = brightPassImage(scene, threshold);
    const Image bloom = computeBloom(scene, threshold);
    for (int k = 0; k < 3; ++k) {
      const double want = imageEnergy(bright, k, 64, 64), got = imageEnergy(bloom, k, 64, 64);
      EXPECT_GT(want, 0.0);
      EXPECT_NEAR(got / want, 1.0, kEnergyTol)
          << "centre " << cx << "," << cy << " ch " << k << " bloom " << got << " bright " << want;
    }
  }
}

// The split screen's chain computes only the columns that reach its HDR side
// (bloomSplitColumns). Left of the divider that must be the bloom of the HDR side alone, bit for
// bit: every level's lit texels lie in the columns computed, and everything the tent and the
// final tap read is computed. Sizes whose levels are not exact halves (250, 97) and dividers at,
// beside and far from level boundaries; a scene lit on both sides, so that the LDR side's light
// would show if it leaked.
TEST(Bloom, TheSplitScreensChainComputesOnlyTheColumnsThatReachTheHdrSide) {
  for (auto [w, h] : {std::array<int, 2>{250, 96}, {97, 80}, {256, 64}}) {
    Image scene = blackImage(w, h);
    for (int y = 0; y < h; ++y)
      for (int x = 0; x < w; ++x)  // texels lit far over the threshold, in every column
        if ((x * 7 + y * 3) % 5 == 0)
          setTexel(scene, x, y, glm::vec3(40.0f + static_cast<float>(x % 11), 30.0f, 9.0f));
    for (int hdrWidth : {w / 2, w / 2 + 1, w / 3, 17, w - 3, 1}) {
      Image hdrOnly = scene;
      for (int y = 0; y < h; ++y)
        for (int x = hdrWidth; x < w; ++x) setTexel(hdrOnly, x, y, glm::vec3(0.0f));
      const Image want = computeBloom(hdrOnly, 1.0f);
      const Image got = computeBloom(scene, 1.0f, hdrWidth);
      const Image leaky = computeBloom(scene, 1.0f);
      double worst = 0, leak = 0, beyond = 0;
      for (int y = 0; y < h; ++y)
        for (int x = 0; x < w; ++x)
          for (int k = 0; k < 3; ++k) {
            if (x >= hdrWidth) {
              beyond = std::max(beyond, static_cast<double>(std::abs(got.at(x, y, k))));
              continue;
            }
            worst =
                std::max(worst, static_cast<double>(std::abs(got.at(x, y, k) - want.at(x, y, k))));
            leak =
                std::max(leak, static_cast<double>(std::abs(leaky.at(x, y, k) - want.at(x, y, k))));
          }
      int computed = 0, all = 0;
      for (const auto& [lw, lh] : bloomLevelSizes(w, h)) {
        computed += bloomSplitColumns(w, hdrWidth, lw) * lh;
        all += lw * lh;
      }
      EXPECT_EQ(worst, 0.0) << w << "x" << h << " divider at " << hdrWidth;
      EXPECT_EQ(beyond, 0.0) << "no bloom on the LDR side";
      EXPECT_GT(leak, 0.1) << "the LDR side's light reaches the HDR side when not masked";
      if (hdrWidth == w / 2)
        std::printf("%dx%d split at %d: %d of %d level texels computed\n", w, h, hdrWidth, computed,
                    all);
    }
  }
  EXPECT_EQ(bloomSplitColumns(1280, 1280, 640), 640);
  EXPECT_EQ(bloomSplitColumns(1280, 640, 320), 160 + kBloomSplitMargin);
  EXPECT_EQ(bloomSplitColumns(250, 125, 15), 8 + kBloomSplitMargin);  // 7.5 rounded up
  EXPECT_EQ(bloomSplitColumns(1280, 1279, 20), 20);
}

TEST(Bloom, NothingAtOrBelowTheThreshold) {
  Image scene = blob(64, 64, 20.0f, 40.0f, 10.0f, 3.0f);
  float threshold = 0;
  for (int y = 0; y < 64; ++y)
    for (int x = 0; x < 64; ++x) {
      const float* p = scene.pixel(x, y);
      threshold = std::max(threshold, luminance({p[0], p[1], p[2]}));
    }
  const Image bloom = computeBloom(scene, threshold);
  EXPECT_EQ(maxValue(bloom), 0.0) << "threshold " << threshold;
  EXPECT_GT(maxValue(computeBloom(scene, 0.99f * threshold)), 0.0);
}

// The chain is built from exact 2:1 levels and filters symmetric about each destination texel's
// footprint centre, so it commutes with the mirror x -> W - x of the whole image (and likewise
// in y, and with the transpose for a square image). A 2x2 block centred on the image centre
// (a corner of every level) is its own mirror image, so its bloom is symmetric. A single texel
// cannot be: the chain only repeats with a period of 2^N texels, not 1, so mirroring about a
// texel centre is no symmetry of the level grids; what holds is that the texel's mirror image
// blooms into the mirror image of its bloom.
TEST(Bloom, SymmetricWhereTheSetupIs) {
  constexpr int kSize = 64;
  constexpr double kTol = 1e-6;  // relative to the peak: float sums taken in mirrored order
  auto mirrorX = [](int x, int y) { return std::array<int, 2>{kSize - 1 - x, y}; };
  auto mirrorY = [](int x, int y) { return std::array<int, 2>{x, kSize - 1 - y}; };
  auto transpose = [](int x, int y) { return std::array<int, 2>{y, x}; };

  Image block = blackImage(kSize, kSize);
  for (int y : {31, 32})
    for (int x : {31, 32}) setTexel(block, x, y, glm::vec3(100.0f));
  const Image b = computeBloom(block, 1.0f);
  const double peak = maxValue(b);
  EXPECT_LE(maxMismatch(b, b, mirrorX), kTol * peak);
  EXPECT_LE(maxMismatch(b, b, mirrorY), kTol * peak);
  EXPECT_LE(maxMismatch(b, b, transpose), kTol * peak);

  Image single = blackImage(kSize, kSize), mirrored = blackImage(kSize, kSize);
  setTexel(single, 29, 30, glm::vec3(100.0f));
  setTexel(mirrored, kSize - 1 - 29, 30, glm::vec3(100.0f));
  const Image s = computeBloom(single, 1.0f), m = computeBloom(mirrored, 1.0f);
  EXPECT_LE(maxMismatch(s, m, mirrorX), kTol * maxValue(s));
  // About its own centre the single texel's bloom is lopsided, by far more than rounding.
  auto aboutTexel = [](int x, int y) { return std::array<int, 2>{2 * 29 - x, y}; };
  double selfMismatch = 0;
  for (int y = 0; y < kSize; ++y)
    for (int x = 1; x < kSize; ++x) {
      const auto [mx, my] = aboutTexel(x, y);
      if (mx < 0 || mx >= kSize) continue;
      selfMismatch =
          std::max(selfMismatch, static_cast<double>(std::abs(s.at(x, y, 0) - s.at(mx, my, 0))));
    }
  std::printf("single texel: asymmetry about its own centre %.3g of the peak\n",
              selfMismatch / maxValue(s));
  EXPECT_GT(selfMismatch, 1e-3 * maxValue(s));
}

TEST(Bloom, ShiftsExactlyWithThePeriodOfTheLevels) {
  constexpr int kSize = 96, kPeriod = 8;  // 3 levels: the grids repeat every 2^3 texels
  Image a = blackImage(kSize, kSize), b = blackImage(kSize, kSize);
  setTexel(a, 37, 45, glm::vec3(1000.0f, 10.0f, 1.0f));
  setTexel(b, 37 + kPeriod, 45 + kPeriod, glm::vec3(1000.0f, 10.0f, 1.0f));
  const Image ba = computeBloom(a, 1.0f), bb = computeBloom(b, 1.0f);
  double worst = 0;
  for (int y = 0; y + kPeriod < kSize; ++y)
    for (int x = 0; x + kPeriod < kSize; ++x)
      for (int k = 0; k < 3; ++k)
        worst = std::max(worst, static_cast<double>(
                                    std::abs(ba.at(x, y, k) - bb.at(x + kPeriod, y + kPeriod, k))));
  EXPECT_EQ(worst, 0.0) << "the same arithmetic on the same values";
}

// A sun that moves by one texel must not make the bloom pulse: over every position within one
// period of the level grids, the total energy stays put (the peak may change shape; printed).
TEST(Bloom, NoFlickerWhenAHotTexelMoves) {
  constexpr int kSize = 96, kPeriod = 8;
  constexpr float kHot = 1e5f, kThreshold = 1.0f;
  double minEnergy = 1e300, maxEnergy = 0, minPeak = 1e300, maxPeak = 0;
  for (int dy = 0; dy < kPeriod; ++dy)
    for (int dx = 0; dx < kPeriod; ++dx) {
      Image scene = blackImage(kSize, kSize);
      setTexel(scene, 44 + dx, 44 + dy, glm::vec3(kHot));
      const Image bloom = computeBloom(scene, kThreshold);
      const double e = imageEnergy(bloom, 1, kSize, kSize), peak = maxValue(bloom);
      minEnergy = std::min(minEnergy, e);
      maxEnergy = std::max(maxEnergy, e);
      minPeak = std::min(minPeak, peak);
      maxPeak = std::max(maxPeak, peak);
    }
  const double energyVariation = (maxEnergy - minEnergy) / maxEnergy;
  const double peakVariation = (maxPeak - minPeak) / maxPeak;
  std::printf("hot texel over an 8x8 block: energy variation %.3g, peak %.4g..%.4g (%.3g)\n",
              energyVariation, minPeak, maxPeak, peakVariation);
  EXPECT_LT(energyVariation, 1e-3);  // the brief's bar; energy conservation makes it ~1e-7
  EXPECT_LT(peakVariation, 0.02) << "the peak's shape changes with the position (measured 0.55%)";
}

TEST(Bloom, RejectsImagesWithoutColour) {
  EXPECT_THROW(computeBloom(Image(8, 8, 1), 1.0f), std::exception);
  EXPECT_THROW(computeBloom(Image(), 1.0f), std::exception);
}

// ---------------------------------------------------------------------------------------------
// Eye adaptation

Image uniformImage(int w, int h, glm::vec3 c) {
  Image img = blackImage(w, h);
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) setTexel(img, x, y, c);
  return img;
}

TEST(EyeAdaptation, ExposesAUniformImageToTheKey) {
  const EyeAdaptationParams p;
  constexpr float kEps = 1e-4f;
  for (float l : {0.01f, 0.18f, 1.0f, 50.0f, 4000.0f}) {
    const Image img = uniformImage(16, 8, glm::vec3(l / luminance(glm::vec3(1.0f))));
    const float avg = logAverageLuminance(img, kEps);
    // epsilon raises the average by kEps; in stops, log2(1 + eps / L) <= eps / (L ln 2).
    const double tol = kEps / (l * std::numbers::ln2) + 1e-5;  // + float rounding of log/exp
    const float stops = autoExposureStops(std::log(avg), p);
    EXPECT_NEAR(stops, std::log2(0.18 / l), tol) << "L " << l << " avg " << avg;
    EXPECT_NEAR(autoExposureStops(std::log(logAverageLuminance(img, 0.0f)), p), std::log2(0.18 / l),
                1e-5)
        << "L " << l;
  }
}

TEST(EyeAdaptation, LogAverageIsGeometricAndSkipsNonFinitePixels) {
  Image img = uniformImage(4, 4, glm::vec3(0.0f));
  for (int y = 0; y < 4; ++y)
    for (int x = 0; x < 4; ++x) setTexel(img, x, y, glm::vec3(x < 2 ? 0.01f : 1.0f));
  setTexel(img, 0, 0, glm::vec3(kNaN, 1, 1));  // dropping one pixel of each brightness keeps
  setTexel(img, 3, 3, glm::vec3(kInf, 1, 1));  // the geometric mean where it was
  const double lo = 0.01 * luminance(glm::vec3(1.0f)) + 1e-4,
               hi = luminance(glm::vec3(1.0f)) + 1e-4;
  constexpr double kTol = 1e-6;  // relative: log/exp in double of float luminances
  EXPECT_NEAR(logAverageLuminance(img), std::sqrt(lo * hi), kTol);
  EXPECT_EQ(logAverageLuminance(uniformImage(2, 2, glm::vec3(kNaN))), 1e-4f);
  EXPECT_NEAR(logAverageLuminance(uniformImage(2, 2, glm::vec3(-1.0f))), 1e-4f, 1e-10f);
}

TEST(EyeAdaptation, CompensationAndClamp) {
  EyeAdaptationParams p;
  p.compensationStops = 1.5f;
  constexpr float kTol = 1e-5f;  // float log2 and a division
  EXPECT_NEAR(autoExposureStops(std::log(0.18f), p), 1.5f, kTol);
  p.minStops = -2;
  p.maxStops = 3;
  EXPECT_EQ(autoExposureStops(std::log(1e-9f), p), 3.0f);
  EXPECT_EQ(autoExposureStops(std::log(1e9f), p), -2.0f);
}

TEST(EyeAdaptation, AdaptsExponentiallyAndIndependentlyOfFrameRate) {
  constexpr float kTol = 1e-6f;  // float exp and an axpy
  EXPECT_NEAR(adaptStops(0.0f, 1.0f, 1.0f, 1.0f), 1.0 - std::exp(-1.0), kTol);  // 63.2 %
  EXPECT_NEAR(adaptStops(2.0f, -4.0f, 0.5f, 0.5f), 2.0 - 6.0 * (1.0 - std::exp(-1.0)), 8 * kTol);
  EXPECT_NEAR(adaptStops(3.0f, -5.0f, 100.0f, 1.0f), -5.0f, kTol);
  EXPECT_EQ(adaptStops(3.0f, -5.0f, 0.0f, 1.0f), 3.0f);
  EXPECT_EQ(adaptStops(3.0f, -5.0f, 0.016f, 0.0f), -5.0f);
  EXPECT_EQ(adaptStops(3.0f, -5.0f, 0.016f, -1.0f), -5.0f);

  for (float dt : {0.016f, 0.1f, 0.7f, 3.0f}) {
    const float once = adaptStops(-3.0f, 5.0f, dt, 0.8f);
    const float twice = adaptStops(adaptStops(-3.0f, 5.0f, dt / 2, 0.8f), 5.0f, dt / 2, 0.8f);
    constexpr float kSplitTol = 1e-5f;  // exact in exact arithmetic; float rounding of two steps
    EXPECT_NEAR(once, twice, kSplitTol) << "dt " << dt;
  }
  float stepped = -3.0f;
  for (int i = 0; i < 60; ++i) stepped = adaptStops(stepped, 5.0f, 1.0f / 60.0f, 0.8f);
  constexpr float kSixtyTol = 1e-4f;  // sixty float steps accumulate rounding
  EXPECT_NEAR(stepped, adaptStops(-3.0f, 5.0f, 1.0f, 0.8f), kSixtyTol);
}

// ---------------------------------------------------------------------------------------------
// Metering a whole environment

// A grey cube map whose luminance is f(direction) at each texel centre.
template <typename F>
Cubemap grayCube(int size, F&& f) {
  Cubemap cube(size, 3);
  for (CubeFace face : kCubeFaces)
    for (int y = 0; y < size; ++y)
      for (int x = 0; x < size; ++x) {
        const float v =
            static_cast<float>(f(cubeDirection(face, (x + 0.5) / size, (y + 0.5) / size)));
        float* p = cube.face(face).pixel(x, y);
        p[0] = p[1] = p[2] = v;
      }
  return cube;
}

// The exposure that brings log-average luminance exp(logAverage) to middle grey.
float expectedStops(double logAverage) {
  return static_cast<float>(std::log2(0.18) - logAverage / std::numbers::ln2);
}

TEST(Metering, ExposesAUniformEnvironmentToMiddleGrey) {
  // 1e-6 of the mean is added to every texel: 1.4e-6 stops.
  constexpr float kTol = 1e-5f;
  EXPECT_NEAR(meterEnvironment(grayCube(16, [](Vec3) { return 0.18; })), 0.0f, kTol);
  EXPECT_NEAR(meterEnvironment(grayCube(16, [](Vec3) { return 0.72; })), -2.0f, kTol);
  EXPECT_EQ(meterEnvironment(Cubemap(16, 3)), 0.0f) << "black";
  EXPECT_EQ(meterEnvironment(std::vector<Cubemap>{}), 0.0f) << "no levels";
}

TEST(Metering, WeightsTexelsBySolidAngle) {
  // log L = 5 y^4 averages 5 / 5 = 1 over the sphere; weighting every cube texel alike would give
  // 0.90 (0.14 stops off). The texel-centre solid angles at 64 texels are within 4e-6 of it.
  constexpr float kTol = 1e-4f;  // stops
  const Cubemap cube = grayCube(64, [](Vec3 d) { return std::exp(5 * std::pow(d.y, 4)); });
  const float stops = meterEnvironment(cube);
  EXPECT_NEAR(stops, expectedStops(1.0), kTol) << "measured " << stops;
}

TEST(Metering, ACubeAndItsMipChainMeterAlike) {
  // Larger than 64 texels: metered on the 64-texel level of the solid-angle mip chain, whether
  // the chain is given or made inside.
  const Cubemap cube = grayCube(256, [](Vec3 d) { return d.x > 0.97 ? 5000.0 : 0.5 + 0.3 * d.y; });
  const std::vector<Cubemap> mips = cubemapMipChain(cube, 2);
  const float fromChain = meterEnvironment(mips);
  EXPECT_EQ(meterEnvironment(cube, 1), fromChain);
  EXPECT_EQ(meterEnvironment(cube, 3), fromChain) << "independent of the thread count";
  EXPECT_EQ(meterEnvironment(mips[2]), fromChain) << "the 64-texel level itself";
}

}  // namespace
}  // namespace probe::display

namespace probe::display {
namespace {

TEST(LuminanceHistogram, SolidAngleFractionsPerStopAndTheUnlitPart) {
  // +Y at 4, -Y unlit (0, and one NaN texel), the four sides at 1/4: a sixth of the sphere in the
  // brightest bin, two thirds in the darkest, a sixth unlit; bins cover the whole stops around
  // them.
  Cubemap cube(16, 3);
  for (int f = 0; f < 6; ++f)
    for (float& v : cube.faces[f].pixels)
      v = f == static_cast<int>(CubeFace::PosY)   ? 4.0f
          : f == static_cast<int>(CubeFace::NegY) ? 0.0f
                                                  : 0.25f;
  cube.faces[static_cast<int>(CubeFace::NegY)].at(3, 3, 1) =
      std::numeric_limits<float>::quiet_NaN();
  const LuminanceHistogram h = luminanceHistogram(cube, 16);
  EXPECT_EQ(h.loStops, -2.0f);
  EXPECT_EQ(h.hiStops, 2.0f);
  ASSERT_EQ(h.fraction.size(), 16u);
  EXPECT_NEAR(h.fraction.front(), 4.0 / 6, 1e-5);
  EXPECT_NEAR(h.fraction.back(), 1.0 / 6, 1e-5);
  EXPECT_NEAR(h.unlit, 1.0 / 6, 1e-5);
  float sum = h.unlit;
  for (float f : h.fraction) sum += f;
  EXPECT_NEAR(sum, 1.0f, 1e-5f);
  EXPECT_FLOAT_EQ(h.position(0.0f), 8.0f) << "0 stops is halfway";
  // A sun 10^5 over the rest widens the range, capped at 32 stops below its top.
  cube.faces[static_cast<int>(CubeFace::PosX)].at(8, 8, 0) = 1e5f;
  cube.faces[static_cast<int>(CubeFace::PosX)].at(8, 8, 1) = 1e5f;
  cube.faces[static_cast<int>(CubeFace::PosX)].at(8, 8, 2) = 1e5f;
  for (int c = 0; c < 3; ++c) cube.faces[static_cast<int>(CubeFace::NegX)].at(1, 1, c) = 1e-12f;
  const LuminanceHistogram sun = luminanceHistogram(cube, 64);
  EXPECT_EQ(sun.hiStops, 17.0f);
  EXPECT_EQ(sun.loStops, -15.0f);
  EXPECT_GT(sun.fraction.back(), 0.0f) << "the sun's texel";
}

}  // namespace
}  // namespace probe::display

namespace probe::display {
namespace {

TEST(Streaks, ThePassesComposeToKawasesKernelAlongEachDirection) {
  // One hot texel, streaks to the right and to the left (angle 0, two directions): texel t to the
  // right of it holds half of a^t / sum(a^0..a^63) (the other direction's half goes left), which
  // is the composition of the three four-tap passes, every t < 64 one base-4 number; none at 64.
  Image hot(200, 9, 3);
  const int x0 = 80, y0 = 4;
  for (int c = 0; c < 3; ++c) hot.at(x0, y0, c) = 1.0f;
  StreakParams p;
  p.count = 2;
  p.angleDegrees = 0;
  const Image s = computeStreaks(hot, p);
  double worst = 0, total = 0;
  for (int t = 1; t < 70; ++t) {
    const double want = 0.5 * streakKernel(p.attenuation, t);
    worst = std::max(
        {worst, std::abs(s.at(x0 + t, y0, 1) - want), std::abs(s.at(x0 - t, y0, 1) - want)});
  }
  EXPECT_NEAR(s.at(x0, y0, 1), streakKernel(p.attenuation, 0), 1e-6);
  EXPECT_LT(worst, 1e-6) << "worst difference from a^t / sum";
  EXPECT_EQ(s.at(x0 + 64, y0, 1), 0.0f);
  EXPECT_GT(s.at(x0 + 63, y0, 1), 0.0f);
  for (float v : s.pixels) total += v;
  EXPECT_NEAR(total / 3, 1.0, 1e-5) << "the streaks carry the hot texel's energy";
  EXPECT_EQ(s.at(x0, y0 + 1, 1), 0.0f) << "nothing off the streaks' line";
  // The weights of a pass are a^(4^n s), normalised.
  const auto w = streakWeights(0.9f, 1);
  const double sum = 1 + std::pow(0.9, 4) + std::pow(0.9, 8) + std::pow(0.9, 12);
  EXPECT_NEAR(w[2], std::pow(0.9, 8) / sum, 1e-6);
}

// The effects' own downsample (lensDownsample) at the scale 4 of a quarter-resolution image: each
// source texel lands on its two nearest destination texels per axis with the tent's weights,
// written out here from the tent itself (1 - |d| / 4 at the distance d of the texel's centre from
// the destination's, over 4 per axis), so that energy is kept and a texel moving by one pixel
// moves the image's centroid by exactly a quarter of a destination texel.
TEST(LensSource, AQuarterResolutionTentKeepsEnergyAndMovesWithTheTexel) {
  constexpr int kW = 64, kH = 48;
  double worst = 0, worstShift = 0;
  for (int sx = 20; sx < 28; ++sx) {
    Image hot = blackImage(kW, kH);
    setTexel(hot, sx, 21, glm::vec3(1.0f, 2.0f, 4.0f));
    const Image d = lensDownsample(hot, kW / 4, kH / 4);
    double sum = 0, cx = 0;
    for (int j = 0; j < d.height; ++j)
      for (int i = 0; i < d.width; ++i) {
        auto tent = [](double dist) { return std::max(0.0, 1.0 - std::abs(dist) / 4.0) / 4.0; };
        const double want = tent((sx + 0.5) - (4.0 * i + 2.0)) * tent((21 + 0.5) - (4.0 * j + 2.0));
        worst = std::max(worst, std::abs(d.at(i, j, 0) - want));
        sum += d.at(i, j, 0);
        cx += d.at(i, j, 0) * (i + 0.5);
      }
    EXPECT_NEAR(sum * 16, 1.0, 1e-5)
        << "texel at " << sx << ": energy (destination texels are 16 source texels)";
    // The centroid in destination texels is the texel's centre in source texels over 4.
    worstShift = std::max(worstShift, std::abs(cx / sum - (sx + 0.5) / 4.0));
  }
  EXPECT_LT(worst, 1e-6) << "the tent's weights (float rounding of 11/12 makes 1e-7)";
  EXPECT_LT(worstShift, 1e-5) << "the image glides with the texel";
  // The sources' sizes: a quarter and an eighth of the screen's at 720p.
  const Image bright = blackImage(1280, 720);
  EXPECT_EQ(streakSource(bright).width, 320);
  EXPECT_EQ(flareSource(bright).width, 160);
  EXPECT_EQ(flareSource(bright).height, 90);
}

TEST(LensFlare, AHotTexelsGhostsLandWhereFlareGhostPositionSays) {
  // Ghost i of a hot texel at p is at 1 - (p - 0.5 d i) / (1 - d i): one texel each, at the
  // texel the formula names (the source and the flare image the same size, 128 x 128).
  Image source(128, 128, 3);
  const glm::vec2 p((70 + 0.5f) / 128, (90 + 0.5f) / 128);
  for (int c = 0; c < 3; ++c) source.at(70, 90, c) = 1.0f;
  FlareParams f;
  f.ghosts = 3;
  f.haloWidth = 0;
  f.chromatic = 0;
  const Image flare = computeFlare(source, 128, 128, f, 1.0f);
  int checked = 0;
  for (int i = 0; i < f.ghosts; ++i) {
    const glm::vec2 q = flareGhostPosition(p, i, f.dispersal) * 128.0f;
    if (q.x < 0 || q.y < 0 || q.x > 128 || q.y > 128) continue;  // this one lands off the image
    ++checked;
    double best = 0;
    int bx = -1, by = -1;
    for (int y = 0; y < 128; ++y)
      for (int x = 0; x < 128; ++x) {
        const double d = std::hypot(x + 0.5 - q.x, y + 0.5 - q.y);
        if (d < 6 && flare.at(x, y, 1) > best) best = flare.at(x, y, 1), bx = x, by = y;
      }
    ASSERT_GT(best, 0) << "ghost " << i << " missing near (" << q.x << ", " << q.y << ")";
    EXPECT_LE(std::hypot(bx + 0.5 - q.x, by + 0.5 - q.y), 1.0) << "ghost " << i;
  }
  EXPECT_EQ(checked, 2);
}

}  // namespace
}  // namespace probe::display

#include "probe/display/depth_of_field.h"

namespace probe::display {
namespace {

TEST(DepthOfField, TheThinLensCircleOfConfusion) {
  // 45 degrees on a 24 mm high sensor: f = 12 / tan(22.5 degrees) = 28.97 mm.
  EXPECT_NEAR(focalLengthMm(45), 12 / std::tan(22.5 * std::numbers::pi / 180), 1e-4);
  DofParams p;
  p.fNumber = 2;
  const double f = focalLengthMm(45) / kDofUnitMm, aperture = f / 2, focus = 2.5;
  // c = A f |z - S| / (z (S - f)) on the sensor, in pixels of a 720-pixel-high image; signed.
  for (double z : {0.8, 1.5, 2.5, 4.0, 40.0}) {
    const double want =
        aperture * f * (z - focus) / (z * (focus - f)) / (kSensorHeightMm / kDofUnitMm) * 720;
    EXPECT_NEAR(circleOfConfusion(p, 2.5f, static_cast<float>(z), 45, 720), want,
                1e-4 * std::abs(want) + 1e-6)
        << "z " << z;
  }
  EXPECT_EQ(circleOfConfusion(p, 2.5f, 2.5f, 45, 720), 0.0f) << "the focus plane is sharp";
  EXPECT_LT(circleOfConfusion(p, 2.5f, 1.0f, 45, 720), 0.0f)
      << "nearer than the focus: the near field";
  const float atInfinity =
      circleOfConfusion(p, 2.5f, std::numeric_limits<float>::infinity(), 45, 720);
  EXPECT_NEAR(atInfinity, aperture * f / (focus - f) / (kSensorHeightMm / kDofUnitMm) * 720, 1e-3);
  EXPECT_GT(atInfinity, circleOfConfusion(p, 2.5f, 1000.0f, 45, 720))
      << "the limit is approached from below";
  // Twice the f-number, half the circle; off at 0; focus never nearer than 2 f.
  DofParams q = p;
  q.fNumber = 4;
  EXPECT_NEAR(circleOfConfusion(q, 2.5f, 40.0f, 45, 720),
              0.5 * circleOfConfusion(p, 2.5f, 40.0f, 45, 720), 1e-4);
  q.fNumber = 0;
  EXPECT_EQ(circleOfConfusion(q, 2.5f, 40.0f, 45, 720), 0.0f);
  EXPECT_EQ(focusDistance(DofParams{}, 3.0f, 45), 3.0f) << "0: the camera's distance to the object";
  // The depth buffer's value back to a distance: the near plane at 0, the far plane at 1 (less a
  // hair), the skybox at infinity; in between, a point projected by glm's perspective.
  EXPECT_NEAR(viewDistance(0.0f, 0.05f, 100.0f), 0.05, 1e-6);
  EXPECT_TRUE(std::isinf(viewDistance(1.0f, 0.05f, 100.0f)));
  for (float z : {0.3f, 2.0f, 17.0f}) {
    const float ndc =
        (100.05f / 99.95f) - 2 * 100 * 0.05f / (99.95f * z);  // glm::perspective's z / w
    EXPECT_NEAR(viewDistance(0.5f * ndc + 0.5f, 0.05f, 100.0f), z, 1e-3 * z) << z;
  }
  DofParams tooNear;
  tooNear.focus = 0.01f;
  EXPECT_NEAR(focusDistance(tooNear, 3.0f, 45), 2 * f, 1e-6);
}

}  // namespace
}  // namespace probe::display
