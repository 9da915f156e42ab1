// Cubemap: six square float faces in OpenGL / Vulkan / KTX order and orientation (see
// directions.h). The form every layout converts to for engines and the previewer.
#pragma once

#include <array>
#include <string_view>
#include <vector>

#include "probe/core/image.h"
#include "probe/layout/directions.h"

namespace probe {

enum class CubeFace { PosX = 0, NegX, PosY, NegY, PosZ, NegZ };

// "px", "nx", "py", "ny", "pz", "nz": the names a `faces` file pattern's {face} takes.
std::string_view cubeFaceName(CubeFace face);
constexpr std::array<CubeFace, 6> kCubeFaces = {CubeFace::PosX, CubeFace::NegX, CubeFace::PosY,
                                                CubeFace::NegY, CubeFace::PosZ, CubeFace::NegZ};

struct Cubemap {
  int size = 0;      // face edge in texels
  int channels = 0;  // per texel, the same for every face
  std::array<Image, 6> faces;

  Cubemap() = default;
  Cubemap(int size, int channels);  // zero-filled
  Image& face(CubeFace f) { return faces[static_cast<int>(f)]; }
  const Image& face(CubeFace f) const { return faces[static_cast<int>(f)]; }
};

// OpenGL's face selection and orientation: the direction through face texel position (s, t)
// (continuous, 0..1 across the face, t = 0 on the first row), and back.
Vec3 cubeDirection(CubeFace face, double s, double t);
void cubeFaceCoordinates(Vec3 direction, CubeFace& face, double& s, double& t);
// Solid angle (steradians) of texel (x, y) of a face of `size` texels: the same on every face;
// the sum over all six faces is 4 pi.
double cubeTexelSolidAngle(int size, int x, int y);

// Exact repacking between a Cubemap and the single-image cube layouts vcross, hcross and hstrip:
// texel copies with the face rotations those layouts use. (OpenEXR's cube has other texel
// positions; convert.h resamples it.) Cross cells outside the cross are 0 (alpha 0). The image's
// size must fit the layout (see LayoutGeometry::of).
Cubemap unpackCubeLayout(const Image& image, Layout layout);
Image packCubeLayout(const Cubemap& cube, Layout layout);

// Mip chain of a cube map: level 0 is `cube`, each next level half the size (rounded down, at
// least 1), filtered over solid angle from the level above (convertToCubemap, negative values
// kept). Count: floor(log2(size)) + 1.
std::vector<Cubemap> cubemapMipChain(const Cubemap& cube, int threads = 0);
// One step of that chain: the level below `above` (half its size, at least 1).
Cubemap cubemapNextMip(const Cubemap& above, int threads = 0);

}  // namespace probe
