#include "preview/controls.h"

#define GLFW_INCLUDE_NONE  // key codes only; GL comes from epoxy
#include <GLFW/glfw3.h>

#include <algorithm>
#include <cmath>
#include <cstdio>

namespace probe::preview {

namespace {

constexpr float kExposureStep = 0.25f;  // stops (tev steps 0.5; a quarter is finer for probes)

float stepClamped(float v, float step, int direction, float lo, float hi) {
  return std::clamp(v + step * static_cast<float>(direction), lo, hi);
}

// An effect's intensity stepped by 1.25: from off, up to `start`; down past a tenth of it, off.
float stepIntensity(float v, int direction, float start) {
  if (direction > 0) return v <= 0 ? start : std::min(v * 1.25f, 10.0f);
  const float down = v / 1.25f;
  return down < 0.1f * start ? 0.0f : down;
}

// Multiplicative steps for quantities that span decades (bloom intensity, threshold).
float stepScaled(float v, float factor, int direction, float lo, float hi) {
  return std::clamp(direction > 0 ? v * factor : v / factor, lo, hi);
}

}  // namespace

Controls::Controls(int probeCount, int meshCount, RenderSettings initial, bool ocioAvailable)
    : initial_(initial), probeCount_(std::max(probeCount, 1)), meshCount_(std::max(meshCount, 1)) {
  state_.settings = initial;
  state_.ocioAvailable = ocioAvailable;
}

int Controls::addProbe() {
  state_.probeIndex = probeCount_++;
  return state_.probeIndex;
}

int Controls::addMesh() {
  state_.meshIndex = meshCount_++;
  return state_.meshIndex;
}

const std::vector<KeyBinding>& Controls::bindings() {
  static const std::vector<KeyBinding> list = {
      {"Left drag", "orbit the object"},
      {"Right drag / wheel", "zoom"},
      {"M", "next mesh"},
      {"C", "next cube map (the probes given or dropped)"},
      {"L",
       "histogram of the probe's log2 luminance (exposure's mid grey, clip and bloom threshold "
       "marked)"},
      {"W", "watch the probe's file: reload it when it changes (--watch)"},
      {"drop files",
       "a probe (image or KTX2) or a mesh file dropped on the window loads and shows"},
      {"H", "next material: reflect, refract, fresnel, dispersion, pbr, chrome-grey"},
      {"Space", "reset view and values"},
      {"E / Ctrl+E", "exposure +/- 0.25 stop"},
      {"X", "auto-exposure on/off (E is then compensation)"},
      {"O / Ctrl+O", "bloom intensity x/÷ 1.25 (K: bloom on/off)"},
      {"T / Ctrl+T", "bright-pass threshold x/÷ 1.25 (bloom, streaks and flare)"},
      {"U / Ctrl+U", "streak intensity x/÷ 1.25 (from off: 0.05; under 0.005: off)"},
      {"Y / Ctrl+Y", "streak directions +/- 1 (2 .. 16)"},
      {"N / Ctrl+N", "streak angle +/- 15 degrees"},
      {"V / Ctrl+V",
       "depth of field: open / close the aperture by a stop (f/2.8 from off; past f/64: off)"},
      {"Z / Ctrl+Z", "depth of field: focus distance x/÷ 1.1"},
      {"F / middle click", "depth of field: focus on what is under the cursor"},
      {"I / Ctrl+I", "lens flare intensity x/÷ 1.25 (from off: 0.05; under 0.005: off)"},
      {"8 / Ctrl+8", "lens flare ghosts +/- 1 (1 .. 8)"},
      {"9 / Ctrl+9", "lens flare halo radius +/- 0.05 of the height (0: none)"},
      {"R / Ctrl+R", "reflection factor +/- 0.05"},
      {"A / Ctrl+A", "eta +/- 0.01"},
      {"B, S, P / Ctrl+", "Fresnel bias, scale, power"},
      {"1, 2, 3 / Ctrl+", "material colour red, green, blue +/- 0.05"},
      {"5, 6, 7 / Ctrl+", "dispersion eta red, green, blue +/- 0.005"},
      {"G / Ctrl+G", "pbr roughness +/- 0.05"},
      {"J / Ctrl+J", "pbr metallic +/- 0.1"},
      {"D", "HDR / LDR split screen on/off"},
      {"Left / Right", "move the divider"},
      {"F2 .. F6", "tone map: seed, Reinhard, ACES, PBR Neutral, linear"},
      {"F8",
       "false colour: stops around mid grey, clipped magenta, black below the first 8-bit code"},
      {"F7", "OpenColorIO display/view (with --ocio-config)"},
      {"F1", "this help"},
      {"F10", "overlay on/off"},
      {"F12", "screenshot: PNG of the screen, EXR of the HDR buffer"},
      {"Esc / Q", "quit"},
  };
  return list;
}

bool Controls::pressKey(int key, int mods) {
  RenderSettings& s = state_.settings;
  display::MaterialParams& m = s.materialParams;
  const int dir = (mods & (GLFW_MOD_CONTROL | GLFW_MOD_SHIFT)) ? -1 : 1;
  switch (key) {
    case GLFW_KEY_M:
      state_.meshIndex = (state_.meshIndex + 1) % meshCount_;
      break;
    case GLFW_KEY_C:
      state_.probeIndex = (state_.probeIndex + 1) % probeCount_;
      break;
    case GLFW_KEY_H:
      s.material = static_cast<display::Material>((static_cast<int>(s.material) + 1) %
                                                  static_cast<int>(display::Material::Count));
      break;
    case GLFW_KEY_SPACE: {
      const bool ocio = s.useOcio;
      s = initial_;
      s.useOcio = ocio;
      break;
    }
    case GLFW_KEY_E:
      s.toneMapParams.exposureStops =
          stepClamped(s.toneMapParams.exposureStops, kExposureStep, dir, -20, 20);
      break;
    case GLFW_KEY_X:
      s.autoExposure = !s.autoExposure;
      break;
    case GLFW_KEY_O:
      s.bloomIntensity = stepScaled(std::max(s.bloomIntensity, 0.001f), 1.25f, dir, 0.001f, 1.0f);
      s.bloom = true;
      break;
    case GLFW_KEY_K:
      s.bloom = !s.bloom;
      break;
    case GLFW_KEY_T:
      s.bloomThreshold = stepScaled(std::max(s.bloomThreshold, 0.01f), 1.25f, dir, 0.01f, 1e4f);
      break;
    case GLFW_KEY_V:
      if (dir > 0)
        s.dof.fNumber = s.dof.fNumber <= 0 ? 2.8f : std::max(0.5f, s.dof.fNumber / std::sqrt(2.0f));
      else
        s.dof.fNumber = s.dof.fNumber <= 0 || s.dof.fNumber * std::sqrt(2.0f) > 64.5f
                            ? 0.0f
                            : s.dof.fNumber * std::sqrt(2.0f);
      break;
    case GLFW_KEY_Z: {
      const float from = s.dof.focus > 0 ? s.dof.focus : s.camera.distance;
      s.dof.focus = std::clamp(dir > 0 ? from * 1.1f : from / 1.1f, 0.1f, 1000.0f);
      break;
    }
    case GLFW_KEY_F:
      state_.focusRequested = true;
      break;
    case GLFW_KEY_U:
      s.streaks.intensity = stepIntensity(s.streaks.intensity, dir, 0.05f);
      break;
    case GLFW_KEY_Y:
      s.streaks.count = std::clamp(s.streaks.count + dir, 2, 16);
      break;
    case GLFW_KEY_N:
      s.streaks.angleDegrees =
          std::fmod(s.streaks.angleDegrees + 15.0f * static_cast<float>(dir) + 360.0f, 360.0f);
      break;
    case GLFW_KEY_I:
      s.flare.intensity = stepIntensity(s.flare.intensity, dir, 0.05f);
      break;
    case GLFW_KEY_8:
      s.flare.ghosts = std::clamp(s.flare.ghosts + dir, 1, 8);
      break;
    case GLFW_KEY_9:
      s.flare.haloWidth = stepClamped(s.flare.haloWidth, 0.05f, dir, 0, 1);
      break;
    case GLFW_KEY_R:
      m.reflectFactor = stepClamped(m.reflectFactor, 0.05f, dir, 0, 1);
      break;
    case GLFW_KEY_A:
      m.eta = stepClamped(m.eta, 0.01f, dir, 0.1f, 2.0f);
      break;
    case GLFW_KEY_B:
      m.fresnelBias = stepClamped(m.fresnelBias, 0.05f, dir, -1, 1);
      break;
    case GLFW_KEY_S:
      m.fresnelScale = stepClamped(m.fresnelScale, 0.1f, dir, 0, 10);
      break;
    case GLFW_KEY_P:
      m.fresnelPower = stepClamped(m.fresnelPower, 0.25f, dir, 0.25f, 10);
      break;
    case GLFW_KEY_1:
      m.color.r = stepClamped(m.color.r, 0.05f, dir, 0, 1);
      break;
    case GLFW_KEY_2:
      m.color.g = stepClamped(m.color.g, 0.05f, dir, 0, 1);
      break;
    case GLFW_KEY_3:
      m.color.b = stepClamped(m.color.b, 0.05f, dir, 0, 1);
      break;
    case GLFW_KEY_5:
      m.etaRgb.r = stepClamped(m.etaRgb.r, 0.005f, dir, 0.1f, 2.0f);
      break;
    case GLFW_KEY_6:
      m.etaRgb.g = stepClamped(m.etaRgb.g, 0.005f, dir, 0.1f, 2.0f);
      break;
    case GLFW_KEY_7:
      m.etaRgb.b = stepClamped(m.etaRgb.b, 0.005f, dir, 0.1f, 2.0f);
      break;
    case GLFW_KEY_G:
      m.roughness = stepClamped(m.roughness, 0.05f, dir, 0, 1);
      break;
    case GLFW_KEY_J:
      m.metallic = stepClamped(m.metallic, 0.1f, dir, 0, 1);
      break;
    case GLFW_KEY_D:
      s.split = !s.split;
      break;
    case GLFW_KEY_LEFT:
      s.splitPosition = stepClamped(s.splitPosition, 0.02f, -1, 0, 1);
      s.split = true;
      break;
    case GLFW_KEY_RIGHT:
      s.splitPosition = stepClamped(s.splitPosition, 0.02f, 1, 0, 1);
      s.split = true;
      break;
    case GLFW_KEY_F2:
      s.toneMap = display::ToneMap::Seed;
      s.useOcio = false;
      break;
    case GLFW_KEY_F3:
      s.toneMap = display::ToneMap::Reinhard;
      s.useOcio = false;
      break;
    case GLFW_KEY_F4:
      s.toneMap = display::ToneMap::Aces;
      s.useOcio = false;
      break;
    case GLFW_KEY_F5:
      s.toneMap = display::ToneMap::PbrNeutral;
      s.useOcio = false;
      break;
    case GLFW_KEY_F6:
      s.toneMap = display::ToneMap::Linear;
      s.useOcio = false;
      break;
    case GLFW_KEY_F8:
      s.toneMap = display::ToneMap::FalseColour;
      s.useOcio = false;
      break;
    case GLFW_KEY_F7:
      if (!state_.ocioAvailable) return false;
      s.useOcio = true;
      break;
    case GLFW_KEY_F1:
      state_.showHelp = !state_.showHelp;
      break;
    case GLFW_KEY_F10:
      state_.showOverlay = !state_.showOverlay;
      break;
    case GLFW_KEY_F12:
      state_.screenshotRequested = true;
      break;
    case GLFW_KEY_ESCAPE:
    case GLFW_KEY_Q:
      state_.quitRequested = true;
      break;
    case GLFW_KEY_W:
      state_.watch = !state_.watch;
      break;
    case GLFW_KEY_L:
      state_.showHistogram = !state_.showHistogram;
      break;
    default:
      return false;
  }
  return true;
}

void Controls::drag(int button, double dx, double dy) {
  OrbitCamera& c = state_.settings.camera;
  if (button == GLFW_MOUSE_BUTTON_LEFT) {
    c.yawDegrees = std::fmod(c.yawDegrees - static_cast<float>(dx) * 0.3f, 360.0f);
    c.pitchDegrees = std::clamp(c.pitchDegrees + static_cast<float>(dy) * 0.3f, -89.0f, 89.0f);
  } else if (button == GLFW_MOUSE_BUTTON_RIGHT) {
    c.distance = std::clamp(c.distance * std::exp(static_cast<float>(dy) * 0.005f), 1.2f, 50.0f);
  }
}

void Controls::scroll(double dy) {
  OrbitCamera& c = state_.settings.camera;
  c.distance = std::clamp(c.distance * std::exp(-static_cast<float>(dy) * 0.1f), 1.2f, 50.0f);
}

std::string describeStateJson(const ViewerState& st) {
  const RenderSettings& s = st.settings;
  const display::MaterialParams& m = s.materialParams;
  char buf[4096];
  std::snprintf(
      buf, sizeof buf,
      "{\"probe\": %d, \"mesh\": %d, \"material\": \"%s\", \"tonemap\": \"%s\", \"ocio\": %s, "
      "\"exposure\": %.6g, \"auto_exposure\": %s, \"bloom\": %s, \"bloom_intensity\": %.6g, "
      "\"threshold\": %.6g, \"streaks\": {\"intensity\": %.6g, \"count\": %d, \"angle\": %.6g}, "
      "\"flare\": {\"intensity\": %.6g, \"ghosts\": %d, \"halo\": %.6g}, "
      "\"dof\": {\"aperture\": %.6g, \"focus\": %.6g}, \"reflect\": %.6g, \"eta\": %.6g, "
      "\"eta_rgb\": [%.6g, %.6g, %.6g], "
      "\"fresnel\": [%.6g, %.6g, %.6g], \"color\": [%.6g, %.6g, %.6g], \"roughness\": %.6g, "
      "\"metallic\": %.6g, \"split\": %s, "
      "\"split_position\": %.6g, \"camera\": [%.6g, %.6g, %.6g], \"help\": %s, \"overlay\": %s, "
      "\"watch\": %s, \"reloads\": %d, \"histogram\": %s, \"cursor\": {\"valid\": %s, \"x\": %d, "
      "\"y\": %d, "
      "\"rgb\": [%.9g, %.9g, %.9g], \"luminance\": %.9g, \"direction\": [%.9g, %.9g, %.9g]}}",
      st.probeIndex, st.meshIndex, display::materialName(s.material).data(),
      display::toneMapName(s.toneMap).data(), s.useOcio ? "true" : "false",
      s.toneMapParams.exposureStops, s.autoExposure ? "true" : "false", s.bloom ? "true" : "false",
      s.bloomIntensity, s.bloomThreshold, s.streaks.intensity, s.streaks.count,
      s.streaks.angleDegrees, s.flare.intensity, s.flare.ghosts, s.flare.haloWidth, s.dof.fNumber,
      s.dof.focus, m.reflectFactor, m.eta, m.etaRgb.r, m.etaRgb.g, m.etaRgb.b, m.fresnelBias,
      m.fresnelScale, m.fresnelPower, m.color.r, m.color.g, m.color.b, m.roughness, m.metallic,
      s.split ? "true" : "false", s.splitPosition, s.camera.yawDegrees, s.camera.pitchDegrees,
      s.camera.distance, st.showHelp ? "true" : "false", st.showOverlay ? "true" : "false",
      st.watch ? "true" : "false", st.reloads, st.showHistogram ? "true" : "false",
      st.cursor.valid ? "true" : "false", st.cursor.x, st.cursor.y, st.cursor.rgb.r,
      st.cursor.rgb.g, st.cursor.rgb.b, st.cursor.luminance, st.cursor.direction.x,
      st.cursor.direction.y, st.cursor.direction.z);
  return buf;
}

}  // namespace probe::preview
