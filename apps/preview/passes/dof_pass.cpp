#include "preview/passes/dof_pass.h"

#include <algorithm>
#include <limits>
#include <vector>

#include "probe/display/depth_of_field.h"

namespace probe::preview {

DofPass::DofPass()
    : prepare_(gl::makeProgram("fullscreen.vert", "dof_prepare.frag")),
      blur_(gl::makeProgram("fullscreen.vert", "dof_blur.frag")) {}

void DofPass::run(const Frame& f, const gl::RenderTarget& scene) {
  const RenderSettings& s = f.settings;
  const float focus = display::focusDistance(s.dof, s.camera.distance, s.camera.fovYDegrees);
  const float cocScale = display::circleOfConfusion(
      s.dof, focus, std::numeric_limits<float>::infinity(), s.camera.fovYDegrees, f.height);
  const int hw = (f.width + 1) / 2, hh = (f.height + 1) / 2;
  prepared_.ensure(hw, hh, GL_RGBA16F, false, GL_LINEAR);
  blurred_.ensure(hw, hh, GL_RGBA16F, false, GL_LINEAR);
  const float maxRadius = 0.5f * display::kDofMaxRadiusPixels;  // half-resolution pixels
  glBindFramebuffer(GL_FRAMEBUFFER, prepared_.framebuffer.get());
  glViewport(0, 0, hw, hh);
  gl::Draw(prepare_)
      .texture("scene", scene.color.get())
      .texture("depth", scene.depth.get())
      .set("nearPlane", s.camera.nearPlane)
      .set("farPlane", s.camera.farPlane)
      .set("focus", focus)
      .set("cocScale", cocScale)
      .set("maxRadius", maxRadius)
      .fullscreen(triangle_);
  glBindFramebuffer(GL_FRAMEBUFFER, blurred_.framebuffer.get());
  static const std::vector<glm::vec3> taps = display::dofTaps();
  gl::Draw(blur_)
      .texture("prepared", prepared_.color.get())
      .set("reach", std::min(maxRadius, display::kDofNearReachPixels))
      .set("maxRadius", maxRadius)
      .set("taps", taps.data(), static_cast<int>(taps.size()))
      .fullscreen(triangle_);
}

}  // namespace probe::preview
