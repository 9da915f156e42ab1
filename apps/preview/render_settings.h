// What one frame of the previewer's renderer draws (RenderSettings), what it writes (OutputKind),
// and what it cost (PassTimes): the inputs every pass of apps/preview/passes/ reads.
#pragma once

#include <string>

#include "preview/camera.h"
#include "probe/display/depth_of_field.h"
#include "probe/display/eye_adaptation.h"
#include "probe/display/lens.h"
#include "probe/display/materials.h"
#include "probe/display/tonemap.h"

namespace probe::preview {

// OpenColorIO's display/view transform in place of the built-in tone maps.
struct OcioView {
  std::string config;   // path of a config.ocio
  std::string display;  // empty: the config's default display
  std::string view;     // empty: the display's default view
};

struct RenderSettings {
  OrbitCamera camera;
  bool showMesh = true;
  display::Material material = display::Material::Fresnel;
  display::MaterialParams materialParams;

  display::ToneMap toneMap = display::ToneMap::Aces;
  display::ToneMapParams toneMapParams;  // exposureStops: manual exposure (compensation when auto)
  // The probe's metered exposure (PreparedEnvironment::meteredStops: its solid-angle log-average
  // luminance to middle grey), added to the manual exposure; ignored when auto-exposure is on.
  // 0 shows the file's values as they are.
  float baseExposureStops = 0;
  bool useOcio = false;  // use the OCIO view set with Renderer::setOcioView

  bool bloom = true;
  float bloomIntensity = 0.04f;  // fraction of the bright-pass energy added back
  float bloomThreshold = 2.0f;   // scene luminance (before exposure) where blooming starts

  // Streaks and lens flare from bloom's bright pass (same threshold), off at intensity 0
  // (probe/display/lens.h).
  display::StreakParams streaks;
  display::FlareParams flare;
  // Depth of field (probe/display/depth_of_field.h): off while fNumber is 0.
  display::DofParams dof;

  bool autoExposure = false;
  display::EyeAdaptationParams adaptation;

  bool split = false;  // HDR on the left of the divider, LDR (8-bit probe, 8-bit buffer) right
  float splitPosition = 0.5f;  // the divider, as a fraction of the width
};

enum class OutputKind {
  Display,  // tone-mapped and display-encoded, 8 bits per channel
  Linear,   // scene-linear: exposure x (scene + bloom), RGBA16F, no curve (the HDR buffer)
};

// Milliseconds per pass of the last frame, measured with glFinish() between passes when
// profiling is on (see Renderer::setProfiling); zeros otherwise.
struct PassTimes {
  // bloom: the bright pass, the downsample chain and the upsample; streaks and flare: their own
  // passes on that chain.
  double skybox = 0, mesh = 0, bloom = 0, streaks = 0, flare = 0, dof = 0, exposure = 0,
         toneMap = 0;
  double total() const {
    return skybox + mesh + bloom + streaks + flare + dof + exposure + toneMap;
  }
};

}  // namespace probe::preview
