// The probe layouts probe knows, by name: what `probe info` detects and what the converters
// read and write.
#pragma once

#include <optional>
#include <string_view>
#include <vector>

namespace probe {

enum class Layout {
  LatLong,     // equirectangular, 2:1
  Angular,     // Debevec's angular map: disc centre looks forward, rim straight back
  MirrorBall,  // a photographed chrome ball, orthographic approximation
  VCross,      // 3 x 4 faces, the orientation of Debevec's gallery crosses
  HCross,      // 4 x 3 faces
  Cube,    // OpenEXR envmap=cube: six faces stacked vertically (1:6), as ImfEnvmap.h defines them
  HStrip,  // six faces side by side (6:1), OpenGL/KTX order and orientation (+X -X +Y -Y +Z -Z)
};

// "latlong", "angular", "mirrorball", "vcross", "hcross", "cube", "hstrip".
std::string_view layoutName(Layout layout);
std::optional<Layout> parseLayout(std::string_view name);
const std::vector<Layout>& allLayouts();

}  // namespace probe
