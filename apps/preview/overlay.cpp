#include "preview/overlay.h"

#include <imgui.h>

#include <algorithm>
#include <cmath>
#include <filesystem>

namespace probe::preview {

namespace {

// The probe's log2 luminance over the sphere (L), with three marks: the scene luminance this
// exposure shows as mid grey (green), the one it clips at (red, exposed value 1), and the bloom
// threshold (yellow; the bright pass compares scene values with it).
void drawHistogram(const display::LuminanceHistogram& h, float exposureStops,
                   float bloomThreshold) {
  if (h.fraction.empty()) return;
  const float peak = *std::max_element(h.fraction.begin(), h.fraction.end());
  ImGui::PlotHistogram("##luminance", h.fraction.data(), static_cast<int>(h.fraction.size()), 0,
                       nullptr, 0.0f, peak > 0 ? peak : 1.0f, ImVec2(360, 70));
  const ImVec2 a = ImGui::GetItemRectMin(), b = ImGui::GetItemRectMax();
  ImDrawList* draw = ImGui::GetWindowDrawList();
  auto mark = [&](float stops, ImU32 colour) {
    const float t = h.position(stops) / static_cast<float>(h.fraction.size());
    if (t < 0 || t > 1) return;
    const float x = a.x + t * (b.x - a.x);
    draw->AddLine(ImVec2(x, a.y), ImVec2(x, b.y), colour, 2.0f);
  };
  mark(std::log2(0.18f) - exposureStops, IM_COL32(60, 220, 60, 255));
  mark(-exposureStops, IM_COL32(240, 60, 60, 255));
  if (bloomThreshold > 0) mark(std::log2(bloomThreshold), IM_COL32(240, 220, 40, 255));
  ImGui::Text(
      "log2 luminance (L) %.0f .. %.0f stops; unlit %.1f %%; marks: mid grey, clip, bloom "
      "threshold",
      h.loStops, h.hiStops, 100.0 * h.unlit);
}

}  // namespace

void drawOverlay(const ViewerState& st, const Assets& assets, const Renderer& renderer,
                 double frameMs, const std::string& glName) {
  const RenderSettings& s = st.settings;
  const display::MaterialParams& m = s.materialParams;
  if (st.showOverlay) {
    ImGui::SetNextWindowPos(ImVec2(10, 10), ImGuiCond_FirstUseEver);
    ImGui::SetNextWindowBgAlpha(0.6f);
    ImGui::Begin("probe preview", nullptr,
                 ImGuiWindowFlags_AlwaysAutoResize | ImGuiWindowFlags_NoFocusOnAppearing);
    const auto& probe = assets.probe(st.probeIndex);
    ImGui::Text("probe %d/%zu: %s", st.probeIndex + 1, assets.probeCount(),
                std::filesystem::path(assets.probeName(st.probeIndex)).filename().c_str());
    if (probe.value) {
      ImGui::Text("  %s, cube faces %d", probe.value->description.c_str(),
                  probe.value->cube().size);
      if (probe.value->transfer.decoded)
        ImGui::Text("  input: %s", probe.value->transfer.describe().c_str());
      if (!probe.value->ballModel.empty())
        ImGui::TextWrapped("  mirror ball: %s", probe.value->ballModel.c_str());
    } else if (probe.failed)
      ImGui::TextColored(ImVec4(1, 0.4f, 0.3f, 1), "  failed: %s (still showing the last probe)",
                         probe.error.c_str());
    else
      ImGui::TextColored(ImVec4(1, 0.8f, 0.3f, 1), "  loading...");
    if (st.watch)
      ImGui::Text("  watching its file (W): %d reload%s", st.reloads, st.reloads == 1 ? "" : "s");
    if (!assets.reloadError().empty())
      ImGui::TextColored(ImVec4(1, 0.4f, 0.3f, 1),
                         "  reload failed: %s (still showing the last good one)",
                         assets.reloadError().c_str());
    const auto& mesh = assets.mesh(st.meshIndex);
    if (mesh.value)
      ImGui::Text("mesh: %s (%zu triangles)", mesh.value->name.c_str(),
                  mesh.value->triangleCount());
    else if (mesh.failed)
      ImGui::TextColored(ImVec4(1, 0.4f, 0.3f, 1), "mesh failed: %s", mesh.error.c_str());
    else
      ImGui::TextColored(ImVec4(1, 0.8f, 0.3f, 1), "mesh: %s loading...",
                         assets.meshName(st.meshIndex).c_str());
    ImGui::Separator();
    ImGui::Text("material (H): %s", display::materialName(s.material).data());
    ImGui::Text("colour (1 2 3): %.2f %.2f %.2f   reflect (R): %.2f", m.color.r, m.color.g,
                m.color.b, m.reflectFactor);
    ImGui::Text("eta (A): %.3f   eta rgb (5 6 7): %.3f %.3f %.3f", m.eta, m.etaRgb.r, m.etaRgb.g,
                m.etaRgb.b);
    ImGui::Text("fresnel bias/scale/power (B S P): %.2f %.2f %.2f", m.fresnelBias, m.fresnelScale,
                m.fresnelPower);
    ImGui::Text("pbr: roughness (G) %.2f   metallic (J) %.2f", m.roughness, m.metallic);
    if (display::usesImageBasedLighting(s.material)) {
      const auto& l = assets.lighting(st.probeIndex);
      if (l.value)
        ImGui::Text("  lit by a %zu-level GGX chain (%d px), SH irradiance, DFG; made in %.0f ms",
                    l.value->hdr.specular.size(), l.value->hdr.specular.front().size,
                    l.value->hdr.milliseconds);
      else if (l.failed)
        ImGui::TextColored(ImVec4(1, 0.4f, 0.3f, 1), "  lighting failed: %s", l.error.c_str());
      else
        ImGui::TextColored(ImVec4(1, 0.8f, 0.3f, 1),
                           "  lighting: prefiltering... (shown as reflect)");
    }
    ImGui::Separator();
    if (s.useOcio)
      ImGui::Text("display (F7): OCIO %s", renderer.ocioDescription().c_str());
    else
      ImGui::Text("tone map (F2-F6): %s", display::toneMapName(s.toneMap).data());
    ImGui::Text("exposure (E): %+.2f stops%s", s.toneMapParams.exposureStops,
                s.autoExposure ? " + auto (X)" : "");
    if (!s.autoExposure)
      ImGui::Text("  over the probe's metered %+.2f stops (auto-exposure: X)", s.baseExposureStops);
    ImGui::Text("bloom (K O T): %s, intensity %.3f, threshold %.3g, %d levels",
                s.bloom ? "on" : "off", s.bloomIntensity, s.bloomThreshold, renderer.bloomLevels());
    if (s.streaks.intensity > 0)
      ImGui::Text("streaks (U Y N): intensity %.3f, %d directions from %.0f degrees",
                  s.streaks.intensity, s.streaks.count, s.streaks.angleDegrees);
    else
      ImGui::Text("streaks (U Y N): off");
    if (s.flare.intensity > 0)
      ImGui::Text("lens flare (I 8 9): intensity %.3f, %d ghosts, halo %.2f", s.flare.intensity,
                  s.flare.ghosts, s.flare.haloWidth);
    else
      ImGui::Text("lens flare (I 8 9): off");
    if (s.dof.fNumber > 0)
      ImGui::Text(
          "depth of field (V Z F, middle click): f/%.2g, focus %.2f (x 10 cm), %.0f mm lens",
          s.dof.fNumber, display::focusDistance(s.dof, s.camera.distance, s.camera.fovYDegrees),
          display::focalLengthMm(s.camera.fovYDegrees));
    else
      ImGui::Text("depth of field (V Z F, middle click): off");
    if (st.showHistogram && probe.value)
      drawHistogram(probe.value->histogram, renderer.lastExposureStops(), s.bloomThreshold);
    ImGui::Text("split (D, Left/Right): %s at %.2f (HDR left, LDR right)", s.split ? "on" : "off",
                s.splitPosition);
    ImGui::Text("camera: yaw %.1f pitch %.1f distance %.2f", s.camera.yawDegrees,
                s.camera.pitchDegrees, s.camera.distance);
    if (st.cursor.valid) {
      const glm::vec3 d = st.cursor.direction;
      const double azimuth = std::atan2(d.x, -d.z) * 180 / 3.14159265358979,
                   elevation = std::asin(std::clamp(d.y, -1.0f, 1.0f)) * 180 / 3.14159265358979;
      ImGui::Text("cursor (%d, %d): radiance %.4g %.4g %.4g, luminance %.4g (%+.2f stops)",
                  st.cursor.x, st.cursor.y, st.cursor.rgb.r, st.cursor.rgb.g, st.cursor.rgb.b,
                  st.cursor.luminance,
                  st.cursor.luminance > 0 ? std::log2(st.cursor.luminance) : -99.0);
      ImGui::Text(
          "  view ray (%.3f, %.3f, %.3f): azimuth %.1f, elevation %.1f degrees (the sky's "
          "direction there)",
          d.x, d.y, d.z, azimuth, elevation);
    }
    ImGui::Separator();
    ImGui::Text("frame %.2f ms (%.0f fps)", frameMs, frameMs > 0 ? 1000.0 / frameMs : 0.0);
    ImGui::TextDisabled("%s", glName.c_str());
    ImGui::TextDisabled("F1 help, F12 screenshot");
    ImGui::End();
  }
  if (st.showHelp) {
    ImGui::SetNextWindowPos(ImVec2(420, 10), ImGuiCond_FirstUseEver);
    ImGui::Begin("keys (F1)", nullptr, ImGuiWindowFlags_AlwaysAutoResize);
    for (const KeyBinding& b : Controls::bindings())
      ImGui::Text("%-20s %s", b.keys.c_str(), b.what.c_str());
    ImGui::End();
  }
}

}  // namespace probe::preview
