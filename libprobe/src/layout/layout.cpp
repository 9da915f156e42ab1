#include "probe/layout/layout.h"

#include <array>
#include <utility>

namespace probe {
namespace {
constexpr std::array<std::pair<Layout, std::string_view>, 7> kNames = {{
    {Layout::LatLong, "latlong"},
    {Layout::Angular, "angular"},
    {Layout::MirrorBall, "mirrorball"},
    {Layout::VCross, "vcross"},
    {Layout::HCross, "hcross"},
    {Layout::Cube, "cube"},
    {Layout::HStrip, "hstrip"},
}};
}  // namespace

std::string_view layoutName(Layout layout) {
  for (const auto& [l, name] : kNames)
    if (l == layout) return name;
  return "unknown";
}

std::optional<Layout> parseLayout(std::string_view name) {
  for (const auto& [l, n] : kNames)
    if (n == name) return l;
  return std::nullopt;
}

const std::vector<Layout>& allLayouts() {
  static const std::vector<Layout> kAll = [] {
    std::vector<Layout> all;
    for (const auto& entry : kNames) all.push_back(entry.first);
    return all;
  }();
  return kAll;
}

}  // namespace probe
