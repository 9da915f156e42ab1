// The options `probe render` and `probe preview` share: what is seen and how it is shown. They
// fill a preview::RenderSettings; bad values throw probe::Error listing the valid ones.
#pragma once

#include <CLI/CLI.hpp>
#include <array>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <string>

#include "number_list.h"
#include "preview/environment.h"
#include "preview/renderer.h"
#include "probe/core/error.h"
#include "probe/layout/probe_file.h"
#include "probe_input_option.h"

namespace probe::cli {

// "WIDTHxHEIGHT" for --size, each 1 to 16384: two decimal integers and nothing else (no sign,
// no spaces, no overflow wrapping round to a small number).
inline std::array<int, 2> parseSize(const std::string& text) {
  auto fail = [&]() -> std::array<int, 2> {
    throw Error("--size " + text + ": WIDTHxHEIGHT, each 1 to 16384 (e.g. 1280x720)");
  };
  const std::size_t x = text.find('x');
  if (x == std::string::npos) return fail();
  auto number = [&](const char* begin, const char* end, int& value) {
    if (begin == end || *begin < '0' || *begin > '9') return false;
    const auto [ptr, ec] = std::from_chars(begin, end, value);
    return ec == std::errc() && ptr == end && value >= 1 && value <= 16384;
  };
  int w = 0, h = 0;
  const char* s = text.data();
  if (!number(s, s + x, w) || !number(s + x + 1, s + text.size(), h)) return fail();
  return {w, h};
}

struct ViewOptions {
  std::string mesh = "sphere";
  std::string material = "fresnel";
  std::string toneMap = "aces";
  double exposure = 0;
  double maxBrightness = display::ToneMapParams{}.maxBrightness;
  double whitePoint = display::ToneMapParams{}.whitePoint;
  double bloom = preview::RenderSettings{}.bloomIntensity;
  double threshold = preview::RenderSettings{}.bloomThreshold;
  double streaks = display::StreakParams{}.intensity;
  int streakCount = display::StreakParams{}.count;
  double streakAngle = display::StreakParams{}.angleDegrees;
  double flare = display::FlareParams{}.intensity;
  int flareGhosts = display::FlareParams{}.ghosts;
  double flareHalo = display::FlareParams{}.haloWidth;
  double focus = display::DofParams{}.focus;
  double aperture = display::DofParams{}.fNumber;
  std::string split;   // empty: no split; otherwise the divider's position 0..1
  std::string camera;  // yaw,pitch,distance
  bool autoExposure = false;
  bool rawExposure = false;
  double reflect = display::MaterialParams{}.reflectFactor;
  double eta = display::MaterialParams{}.eta;
  std::string etaRgb;
  std::string fresnel;  // bias,scale,power
  std::string color;    // r,g,b
  double roughness = display::MaterialParams{}.roughness;
  double metallic = display::MaterialParams{}.metallic;
  double reflectance = display::MaterialParams{}.reflectance;
  std::string ocioConfig;
  std::string ocioDisplay;
  std::string ocioView;
  ProbeInputOption input;  // --from, the read limits, --input-transfer, the ball's options
  int faceSize = 0;

  void add(CLI::App& cmd) {
    cmd.add_option("--mesh", mesh, "sphere, torus, or a mesh file (OBJ, glTF/GLB, ... via Assimp)")
        ->capture_default_str();
    cmd.add_option(
           "--material", material,
           "reflect, refract, fresnel, dispersion; pbr (GGX image-based lighting: --roughness, "
           "--metallic, --color), or chrome-grey (a chrome and an 18 % grey ball side by side)")
        ->capture_default_str();
    cmd.add_option(
           "--tonemap", toneMap,
           "seed, reinhard, aces, neutral, linear, false-colour, or ocio (with --ocio-config)")
        ->capture_default_str();
    cmd.add_option("--exposure", exposure, "exposure in stops (with --auto-exposure: compensation)")
        ->capture_default_str();
    cmd.add_option("--max-brightness", maxBrightness, "the seed operator's maximum brightness")
        ->capture_default_str();
    cmd.add_option("--white-point", whitePoint,
                   "Reinhard's white point (exposed luminance that maps to 1)")
        ->capture_default_str();
    cmd.add_option("--bloom", bloom,
                   "bloom intensity: the fraction of the bright-pass energy added (0: off)")
        ->capture_default_str();
    cmd.add_option("--threshold", threshold, "bloom's bright-pass threshold (scene luminance)")
        ->capture_default_str();
    cmd.add_option("--streaks", streaks,
                   "Kawase streaks from the bright pass (--threshold): the fraction of its energy "
                   "added (0: off)")
        ->capture_default_str();
    cmd.add_option("--streak-count", streakCount, "streak directions, evenly spread (2 to 16)")
        ->capture_default_str();
    cmd.add_option("--streak-angle", streakAngle,
                   "the first streak's direction, degrees counter-clockwise from right")
        ->capture_default_str();
    cmd.add_option("--flare", flare,
                   "pseudo lens flare (ghosts mirrored through the centre, a halo) from the bright "
                   "pass: intensity (0: off)")
        ->capture_default_str();
    cmd.add_option("--flare-ghosts", flareGhosts, "lens flare: ghosts (1 to 8)")
        ->capture_default_str();
    cmd.add_option(
           "--flare-halo", flareHalo,
           "lens flare: the halo's radius, as a fraction of the height (0: none; at most 1)")
        ->capture_default_str();
    cmd.add_option("--aperture", aperture,
                   "depth of field: the lens's f-number (a thin lens on a full-frame sensor, its "
                   "focal length from "
                   "the field of view; 0: off, everything sharp)")
        ->capture_default_str();
    cmd.add_option("--focus", focus,
                   "depth of field: the focus distance in scene units (the object's radius is 1, "
                   "the lens takes a unit "
                   "as 10 cm; 0: the object's centre)")
        ->capture_default_str();
    splitOption =
        cmd.add_option("--split", split,
                       "HDR/LDR split screen with the divider at this fraction of the width")
            ->expected(0, 1)
            ->default_str("0.5");
    cmd.add_option("--camera", camera,
                   "yaw,pitch,distance of the orbit camera (degrees, degrees, units)");
    cmd.add_flag("--auto-exposure", autoExposure,
                 "eye adaptation from the scene's log-average luminance");
    cmd.add_flag("--raw-exposure", rawExposure,
                 "--exposure is relative to the file's values (default: to the probe's metered "
                 "exposure, which maps its log-average luminance to middle grey)");
    cmd.add_option("--reflect", reflect,
                   "reflection factor: mix of material colour (0) and environment (1)")
        ->capture_default_str();
    cmd.add_option("--eta", eta, "ratio of refraction indices (outside / inside)")
        ->capture_default_str();
    cmd.add_option("--eta-rgb", etaRgb,
                   "per-channel eta for dispersion: r,g,b (default 0.67,0.66,0.65)");
    cmd.add_option("--fresnel", fresnel, "Fresnel bias,scale,power (default 0.1,1,2)");
    cmd.add_option("--color", color, "material colour r,g,b (default 1,1,1; pbr: the base colour)");
    cmd.add_option("--roughness", roughness, "pbr: perceptual roughness 0..1 (alpha = roughness^2)")
        ->capture_default_str();
    cmd.add_option("--metallic", metallic, "pbr: metalness 0..1")->capture_default_str();
    cmd.add_option("--reflectance", reflectance,
                   "pbr: a dielectric's reflectance 0..1, F0 = 0.16 reflectance^2")
        ->capture_default_str();
    cmd.add_option("--ocio-config", ocioConfig,
                   "OpenColorIO config for --tonemap ocio (default: $OCIO)");
    cmd.add_option("--display", ocioDisplay, "OCIO display (default: the config's)");
    cmd.add_option("--view", ocioView, "OCIO view (default: the display's)");
    input.add(cmd);
    cmd.add_option("--face-size", faceSize,
                   "cube map face size (default: what the probe can fill, at most 2048)");
  }

  // Splitting the option text is done here so that both commands word errors the same way.
  preview::RenderSettings settings(bool& wantsOcio, preview::OcioView& ocio) const {
    preview::RenderSettings s;
    auto m = display::parseMaterial(material);
    if (!m) throw Error("--material " + material + ": use " + display::materialChoices());
    s.material = *m;
    // An OCIO view is set up for --tonemap ocio, and whenever --ocio-config is given (the preview's
    // F7 switches to it); only --tonemap ocio starts with it.
    const bool startWithOcio = toneMap == "ocio";
    wantsOcio = startWithOcio || !ocioConfig.empty();
    if (!startWithOcio) {
      auto t = display::parseToneMap(toneMap);
      if (!t)
        throw Error("--tonemap " + toneMap + ": use " + display::toneMapChoices() + " or ocio");
      s.toneMap = *t;
    }
    if (wantsOcio) {
      ocio.config = ocioConfig;
      if (ocio.config.empty()) {
        const char* env = std::getenv("OCIO");
        if (env == nullptr || *env == '\0')
          throw Error("--tonemap ocio needs --ocio-config FILE or the OCIO environment variable");
        ocio.config = env;
      }
      ocio.display = ocioDisplay;
      ocio.view = ocioView;
      s.useOcio = startWithOcio;
    }
    auto finite = [](const char* name, double v) {
      if (!std::isfinite(v)) throw Error(std::string(name) + ": not a finite number");
      return static_cast<float>(v);
    };
    s.toneMapParams.exposureStops = finite("--exposure", exposure);
    s.toneMapParams.maxBrightness = finite("--max-brightness", maxBrightness);
    if (s.toneMapParams.maxBrightness <= 0) throw Error("--max-brightness must be above 0");
    s.toneMapParams.whitePoint = finite("--white-point", whitePoint);
    if (s.toneMapParams.whitePoint <= 0) throw Error("--white-point must be above 0");
    s.bloomIntensity = finite("--bloom", bloom);
    if (s.bloomIntensity < 0) throw Error("--bloom must be 0 (off) or more");
    s.bloom = s.bloomIntensity > 0;
    s.bloomThreshold = finite("--threshold", threshold);
    if (s.bloomThreshold < 0) throw Error("--threshold must be 0 or more");
    s.streaks.intensity = finite("--streaks", streaks);
    if (s.streaks.intensity < 0) throw Error("--streaks must be 0 (off) or more");
    if (streakCount < 2 || streakCount > 16)
      throw Error("--streak-count " + std::to_string(streakCount) + ": from 2 to 16");
    s.streaks.count = streakCount;
    s.streaks.angleDegrees = finite("--streak-angle", streakAngle);
    s.flare.intensity = finite("--flare", flare);
    if (s.flare.intensity < 0) throw Error("--flare must be 0 (off) or more");
    if (flareGhosts < 1 || flareGhosts > 8)
      throw Error("--flare-ghosts " + std::to_string(flareGhosts) + ": from 1 to 8");
    s.flare.ghosts = flareGhosts;
    s.flare.haloWidth = finite("--flare-halo", flareHalo);
    if (s.flare.haloWidth < 0 || s.flare.haloWidth > 1) throw Error("--flare-halo: from 0 to 1");
    s.dof.fNumber = finite("--aperture", aperture);
    if (s.dof.fNumber != 0 && !(s.dof.fNumber >= 0.5f && s.dof.fNumber <= 128))
      throw Error("--aperture: an f-number from 0.5 to 128 (0: off)");
    s.dof.focus = finite("--focus", focus);
    if (s.dof.focus < 0)
      throw Error("--focus: a distance in scene units, or 0 for the object's centre");
    if (splitOption != nullptr && splitOption->count() > 0) {
      s.split = true;
      s.splitPosition =
          split.empty() ? 0.5f : static_cast<float>(parseNumberList("--split", split, "0.5", 1)[0]);
      if (s.splitPosition < 0 || s.splitPosition > 1)
        throw Error("--split: a fraction from 0 to 1");
    }
    if (!camera.empty()) {
      const auto c = parseNumberList("--camera", camera, "30,10,3", 3);
      s.camera.yawDegrees = static_cast<float>(c[0]);
      s.camera.pitchDegrees = static_cast<float>(c[1]);
      s.camera.distance = static_cast<float>(c[2]);
      if (c[1] < -89 || c[1] > 89) throw Error("--camera: pitch must be within -89..89 degrees");
      if (c[2] <= 1.0)
        throw Error("--camera: distance must be above 1 (the object fits the unit sphere)");
    }
    s.autoExposure = autoExposure;
    display::MaterialParams& p = s.materialParams;
    p.reflectFactor = finite("--reflect", reflect);
    p.eta = finite("--eta", eta);
    if (p.eta <= 0) throw Error("--eta must be above 0");
    if (!etaRgb.empty()) {
      const auto e = parseNumberList("--eta-rgb", etaRgb, "0.67,0.66,0.65", 3);
      p.etaRgb = {static_cast<float>(e[0]), static_cast<float>(e[1]), static_cast<float>(e[2])};
    }
    if (!fresnel.empty()) {
      const auto f = parseNumberList("--fresnel", fresnel, "0.1,1,2", 3);
      p.fresnelBias = static_cast<float>(f[0]);
      p.fresnelScale = static_cast<float>(f[1]);
      p.fresnelPower = static_cast<float>(f[2]);
    }
    if (!color.empty()) {
      const auto c = parseNumberList("--color", color, "1,0.8,0.6", 3);
      p.color = {static_cast<float>(c[0]), static_cast<float>(c[1]), static_cast<float>(c[2])};
    }
    auto unit = [&](const char* name, double v) {
      const float f = finite(name, v);
      if (f < 0 || f > 1) throw Error(std::string(name) + " must be within 0..1");
      return f;
    };
    p.roughness = unit("--roughness", roughness);
    p.metallic = unit("--metallic", metallic);
    p.reflectance = unit("--reflectance", reflectance);
    return s;
  }

  preview::EnvironmentOptions environment() const {
    preview::EnvironmentOptions e;
    e.load = input.options();
    if (faceSize < 0) throw Error("--face-size must be above 0");
    e.faceSize = faceSize;
    return e;
  }

  CLI::Option* splitOption = nullptr;  // --split may come without a value
};

}  // namespace probe::cli
