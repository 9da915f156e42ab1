// The probe layouts probe knows, by name: what `probe info` detects and, later, what the
// converters read and write.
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
  VStrip,      // six faces stacked vertically (1:6); OpenEXR's own cube map layout
  HStrip,      // six faces side by side (6:1)
};

// "latlong", "angular", "mirrorball", "vcross", "hcross", "vstrip", "hstrip".
std::string_view layoutName(Layout layout);
std::optional<Layout> parseLayout(std::string_view name);
const std::vector<Layout>& allLayouts();

}  // namespace probe
