#include "preview/passes/composite_pass.h"

#include <cmath>
#include <vector>

namespace probe::preview {

CompositePass::CompositePass() {
  program({RenderSettings{}.toneMap, true, false, false, false, false, false});
}

const gl::Program& CompositePass::program(Variant v) {
  if (v.ldrSide) v.bloom = v.lens = v.dof = false;  // the LDR side takes none of the effects
  const std::string key = std::to_string(static_cast<int>(v.toneMap)) + (v.bloom ? "b" : "-") +
                          (v.lens ? "s" : "-") + (v.dof ? "f" : "-") + (v.ldrSide ? "L" : "-") +
                          (v.linear ? "l" : "d") + (v.ocio ? "o" : "-");
  auto it = variants_.find(key);
  if (it == variants_.end()) {
    std::vector<std::string> defines = {
        "PROBE_BLOOM " + std::string(v.bloom ? "1" : "0"),
        "PROBE_LENS " + std::string(v.lens ? "1" : "0"),
        "PROBE_DOF " + std::string(v.dof ? "1" : "0"),
        "PROBE_SIDE " + std::string(v.ldrSide ? "1" : "0"),
        "PROBE_LINEAR_OUTPUT " + std::string(v.linear ? "true" : "false")};
    if (v.ocio)
      defines.push_back("PROBE_OCIO");
    else
      defines.push_back("PROBE_TONEMAP " + std::to_string(static_cast<int>(v.toneMap)));
    const std::string ocioFile = v.ocio ? ocioShader_ : "// no OpenColorIO view\n";
    it = variants_
             .emplace(key, gl::makeProgram("fullscreen.vert", "composite.frag", defines,
                                           {{"ocio.glsl", ocioFile}}))
             .first;
  }
  return it->second;
}

void CompositePass::setOcioView(const OcioView& view) {
  OcioDisplay ocio(view);
  // Drop the variants of an earlier view, then compile this one now so that errors show here.
  for (auto it = variants_.begin(); it != variants_.end();)
    it = it->first.back() == 'o' ? variants_.erase(it) : std::next(it);
  ocioShader_ = ocio.shaderText();
  ocio_ = std::move(ocio);
  program({display::ToneMap::Aces, true, false, true, false, false, false});
}

std::string CompositePass::ocioDescription() const {
  return ocio_ ? ocio_->description() : std::string();
}

float CompositePass::run(const Frame& f, const Inputs& in, GLuint framebuffer, OutputKind output) {
  const RenderSettings& s = f.settings;
  const bool ocio = s.useOcio && ocio_ && output == OutputKind::Display;
  const bool linear = output == OutputKind::Linear;
  const float manual =
      s.toneMapParams.exposureStops + (s.autoExposure ? 0.0f : s.baseExposureStops);
  glBindFramebuffer(GL_FRAMEBUFFER, framebuffer);
  glViewport(0, 0, f.width, f.height);
  auto side = [&](bool ldrSide, int x0, int x1) {
    if (x1 <= x0) return;
    gl::Draw d(program({s.toneMap, f.bloom, linear, ocio, f.lens(), f.dof, ldrSide}));
    d.texture("sceneHdr", in.sceneHdr)
        .texture("sceneLdr", s.split ? in.sceneLdr : in.sceneHdr)
        .texture("bloomLevel1", in.bloom)
        .texture("adaptedExposure", in.adaptedExposure)
        .texture("lensImage", in.lensImage)
        .texture("dofBlurred", f.dof ? in.dofBlurred : 0)
        .set("bloomWeight", f.bloom ? s.bloomIntensity / static_cast<float>(in.bloomLevels) : 0.0f)
        .set("autoExposure", s.autoExposure ? 1 : 0)
        .set("exposureStops", manual)
        .set("ldrScale", std::exp2(-in.ldrExposureStops))
        .set("toneMap", static_cast<int>(s.toneMap))
        .set("maxBrightness", s.toneMapParams.maxBrightness)
        .set("whitePoint", s.toneMapParams.whitePoint)
        .set("splitX", s.split ? static_cast<float>(f.splitX) : -1.0f)
        .set("linearOutput", linear ? 1 : 0);
    if (ocio) ocio_->bind(d.program(), d.nextUnit());
    const bool part = x0 > 0 || x1 < f.width;
    if (part) {
      glEnable(GL_SCISSOR_TEST);
      glScissor(x0, 0, x1 - x0, f.height);
    }
    d.fullscreen(triangle_);
    if (part) glDisable(GL_SCISSOR_TEST);
  };
  side(false, 0, s.split ? f.splitX : f.width);
  if (s.split) side(true, f.splitX, f.width);
  return manual;
}

}  // namespace probe::preview
