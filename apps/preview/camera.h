// The previewer's orbit camera: it circles the object at the origin, looking at it, with +Y up.
// At yaw 0 and pitch 0 it sits on +Z and looks towards -Z, the probe convention's forward
// (docs/layouts.md), so the default view shows the front of the probe behind the object.
// Shared by the renderer and by the CPU ray tracer the tests compare it with.
#pragma once

#include <glm/glm.hpp>

namespace probe::preview {

struct OrbitCamera {
  float yawDegrees = 0;    // about +Y; positive turns the camera towards +X
  float pitchDegrees = 0;  // positive looks down from above; kept within +-89
  float distance = 3;      // from the origin; the object fits the unit sphere
  float fovYDegrees = 45;  // vertical field of view
  float nearPlane = 0.05f;
  float farPlane = 100;

  glm::vec3 eye() const;
  glm::mat4 view() const;
  // The camera's right axis in world space (the view matrix's first row).
  glm::vec3 right() const;
  glm::mat4 projection(float aspect) const;
  // World-space direction (unit length) of the ray through continuous pixel position (px, py) of
  // a width x height image whose row 0 is the top; pixel centres are at +0.5.
  glm::vec3 rayDirection(float px, float py, int width, int height) const;
};

}  // namespace probe::preview
