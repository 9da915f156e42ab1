// Depth of field: the thin-lens circle of confusion, the CPU twin of shaders/lib/dof.glsl.
//
// The previewer's camera is a thin lens of focal length f in front of a full-frame sensor
// (kSensorHeightMm high): f = (sensor height / 2) / tan(vertical field of view / 2), so the
// field of view fixes it (45 degrees: 29 mm). One scene unit is kDofUnitMm (10 cm: the object
// fits a ball 20 cm across, the size of the reference balls shot beside a probe, seen from 30 cm
// at the default distance of 3). With the aperture A = f / N (N the f-number) and the focus
// distance S, a point at distance z along the view axis images as a disc of diameter
//     c = A f |z - S| / (z (S - f))          on the sensor,
// c / sensor height x image height pixels, signed: negative in front of the focus plane (the
// near field), positive behind it (the far field). The skybox is at infinity: c = A f / (S - f).
//
// The blur (renderer, shaders/dof_*.frag): a half-resolution copy of the scene with each texel's
// signed radius, then a gather of kDofTaps taps on a disc (Vogel's golden-angle spiral) of the
// largest radius the frame can hold: a tap adds to a texel when its own disc covers it (scatter as
// gather), each weighted by 1 / its disc's area, into a far field (taps behind the texel, or
// in focus there) and a near field (taps in front of the focus plane), the near one with its
// coverage as alpha, as in Jimenez, "Next Generation Post Processing in Call of Duty: Advanced
// Warfare" (SIGGRAPH 2014). The composite blends the sharp scene to the far field by the texel's
// own radius (fully blurred from 1.5 pixels of radius on, carried in the far field's alpha) and
// the near field over it.
#pragma once

#include <glm/vec3.hpp>
#include <vector>

namespace probe::display {

constexpr float kSensorHeightMm = 24;  // full frame
constexpr float kDofUnitMm = 100;      // one scene unit
constexpr int kDofTaps = 16;
constexpr float kDofMaxRadiusPixels = 24;  // the gather's largest radius, full-resolution pixels
constexpr float kDofNearReachPixels =
    4;  // how far a near field spreads over texels in focus (half resolution)

struct DofParams {
  float focus =
      0;  // scene units along the view axis; 0: the orbit camera's distance to the object's centre
  float fNumber = 0;  // 0: off (everything sharp)
};

float focalLengthMm(float fovYDegrees);
// The gather's kDofTaps offsets on the unit disc (x, y) and their radius (z): Vogel's spiral, tap
// i at radius sqrt((i + 0.5) / kDofTaps) and angle i x the golden angle (evenly spread).
std::vector<glm::vec3> dofTaps();
// The distance along the view axis of a depth-buffer value `depth` (GL's default depth range)
// under a perspective projection with these planes; infinity for the skybox (depth 1).
float viewDistance(float depth, float nearPlane, float farPlane);
// The focus distance the renderer uses: `p.focus`, or `cameraDistance` when that is 0; never
// closer than twice the focal length (a thin lens cannot focus nearer than f).
float focusDistance(const DofParams& p, float cameraDistance, float fovYDegrees);
// The signed circle of confusion's diameter in pixels of an image `imageHeight` tall, for a point
// `distance` scene units along the view axis (infinity: the limit). 0 when depth of field is off.
float circleOfConfusion(const DofParams& p, float focus, float distance, float fovYDegrees,
                        int imageHeight);

}  // namespace probe::display
