// The one direction convention, and each layout's map between pixels and directions.
//
// Convention (docs/layouts.md has the pictures):
//   - Right-handed, +Y up. "Forward" is -Z (where an OpenGL camera looks by default), +X is to its
//     right, +Z straight back.
//   - latlong: pixel (x, y) of a W x H image has its centre at u = (x + 0.5) / W,
//     v = (y + 0.5) / H. Longitude phi = 2 pi (u - 0.5), latitude theta = pi (0.5 - v);
//     direction = (sin phi cos theta, sin theta, -cos phi cos theta). The image's centre looks
//     forward (-Z), its right quarter at +X, its left and right edges straight back, its top row
//     at the zenith.
//   - angular (Debevec): in the disc, with (a, b) the position from the centre in radii (a to the
//     right, b up), r = |(a, b)|, the angle from forward is pi r; rim = straight back.
//   - mirrorball: a chrome ball seen orthographically from the front; r = sin(angle / 2). The
//     centre shows forward-looking directions as the angular map does; the rim is straight back.
//     With LayoutGeometry::ballDistance set, the ball is seen by a pinhole camera that far away
//     on its axis instead (the exact reflection, layout_maps.h perspectiveBallAngles): the same
//     centre and orientation, the rim at pi - asin(1 / L) from forward for L the distance in
//     ball radii (what lies closer to straight back is hidden behind the ball).
//   - vcross / hcross: the middle row looks at -X, -Z (forward, the centre cell), +X (, +Z for
//     hcross), upright; +Y above the forward cell, -Y below it; vcross puts +Z below -Y, rotated
//     180 degrees (Debevec's gallery crosses).
//   - hstrip, faces, KTX2 and the in-memory Cubemap: OpenGL / Vulkan cube faces (+X -X +Y -Y +Z
//     -Z), each oriented as glTexImage2D(GL_TEXTURE_CUBE_MAP_POSITIVE_X + i) expects with the
//     first row at t = 0, so texture(cube, d) in a shader returns the environment in world
//     direction d.
//   - cube (OpenEXR envmap=cube): ImfEnvmap.h's faces, orientation and texel positions, through
//     OpenEXR's own helpers, as exrenvmap reads and writes it (the faces stacked +X -X +Y -Y +Z
//     -Z, each the view from the centre: a texel sits at CubeMap::pixelPosition of its face's
//     positionInFace, so +X has columns -z to +z, -X +z to -z, +Z +x to -x, -Z -x to +x, all four
//     with rows +y to -y; +Y columns -x to +x, rows +z to -z; -Y columns -x to +x, rows -z to +z).
//     Its first and last texel centres lie on the face edges (each edge is stored twice), so it
//     is never an exact copy of the other cube layouts.
//   - A latlong read from an OpenEXR file whose envmap attribute says latlong follows ImfEnvmap's
//     LatLongMap instead (first pixel centre on the pole, centre looking at +Z), through its
//     helpers.
//
// Continuous pixel coordinates are used throughout: pixel (x, y) covers [x, x+1) x [y, y+1).
#pragma once

#include <array>
#include <glm/vec3.hpp>
#include <optional>

#include "probe/core/circle.h"
#include "probe/layout/layout.h"

namespace probe {

// A direction or position in world space. GLM's, as the display code and the shaders' CPU twins
// use (in float there); `Vec3 v;` is uninitialised, `Vec3 v{}` zero.
using Vec3 = glm::dvec3;

// Where the environment lies in an image of a given layout.
struct LayoutGeometry {
  Layout layout = Layout::LatLong;
  int width = 0;
  int height = 0;
  Circle disc;                  // angular / mirrorball: the disc (default: inscribed in the image)
  bool openexrLatLong = false;  // latlong only: ImfEnvmap's LatLongMap convention
  // mirrorball only: the camera's distance from the ball's centre in ball diameters (more than
  // 0.5); 0: orthographic (infinitely far, the classic unwrap).
  double ballDistance = 0;
  // mirrorball source only: the ball's reflectance at normal incidence (0 < R <= 1), divided out
  // of what is read with Schlick's rise to 1 at grazing incidence; 1: read as an ideal mirror.
  // Not applied when a mirror ball is written (the output is an ideal mirror).
  double ballReflectance = 1;

  // The inscribed disc for disc layouts; checks the aspect ratio of face layouts.
  static LayoutGeometry of(Layout layout, int width, int height);
  int faceSize() const;  // cube-type layouts: the face edge in pixels
};

// True for the layouts made of six square faces (vcross, hcross, cube, hstrip).
bool isCubeLayout(Layout layout);

// The direction (unit) seen through continuous pixel position (x, y), or nothing where the
// image holds no environment (outside a disc, the empty cells of a cross).
std::optional<Vec3> pixelToDirection(const LayoutGeometry& geometry, double x, double y);

// The continuous pixel position where a direction is stored. Every direction has one (for
// vcross/hcross/hstrip the position within the face that holds it).
std::array<double, 2> directionToPixel(const LayoutGeometry& geometry, Vec3 direction);

// Solid angle per unit pixel area at continuous pixel position (x, y) (steradians per pixel),
// 0 outside the environment. Integrating it over an image gives 4 pi. For OpenEXR's cube (and
// envmap lat-long), whose edge texels lie on shared edges, it is the texel's quadrature weight
// (halved on a shared edge), so the sum over texels is 4 pi.
double solidAnglePerPixel(const LayoutGeometry& geometry, double x, double y);

// A rotation of the environment: content seen in direction d is seen in direction R d after it.
// Yaw turns about +Y (positive: forward content moves towards -X, counter-clockwise from
// above), then pitch about +X (positive: forward content moves up), then roll about the
// forward axis (positive: clockwise as seen looking forward). R = Ry(yaw) Rx(pitch) Rz(-roll).
struct Rotation {
  std::array<double, 9> m{1, 0, 0, 0, 1, 0, 0, 0, 1};  // row-major

  static Rotation fromYawPitchRoll(double yawDegrees, double pitchDegrees, double rollDegrees);
  Vec3 apply(Vec3 v) const;
  Rotation transposed() const;
  bool isIdentity() const;
};

}  // namespace probe
