// Which probe layout an image most likely is, from its aspect ratio and its content.
//
// Aspect ratio narrows it down (2:1 lat-long, 3:4 vertical cross, 4:3 horizontal cross, 1:6 and
// 6:1 strips, 1:1 angular map or mirror ball); content confirms or refutes it: a cross's six
// empty cells are black, an angular map or cropped ball is a disc on black. Between an angular
// map and a mirror ball the content decides only when the evidence is strong; otherwise the
// guess says "ambiguous" and lists both rather than guessing. Where a mirror ball lies in a
// photograph that is not cropped to it is ball/find_ball.h.
#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "probe/core/image.h"
#include "probe/layout/directions.h"
#include "probe/layout/layout.h"

namespace probe {

struct LayoutGuess {
  std::optional<Layout> layout;    // set when the evidence points to one layout
  std::vector<Layout> candidates;  // one when decided, several when ambiguous, none when unknown
  std::string reason;              // the evidence, in one line

  bool ambiguous() const noexcept { return !layout && candidates.size() > 1; }
  bool unknown() const noexcept { return !layout && candidates.empty(); }
};

// From the aspect ratio alone (a square gives the ambiguous angular/mirrorball pair).
LayoutGuess guessLayoutFromShape(int width, int height);

// Aspect ratio, an OpenEXR "envmap" attribute if present, and content.
LayoutGuess detectLayout(const Image& image);

// "vcross", "ambiguous (angular or mirrorball)", "unknown".
std::string describe(const LayoutGuess& guess);

// One byte per pixel, 1 where the layout holds environment data (inside a cross's faces,
// inside an angular map's or ball's disc), 0 elsewhere.
std::vector<std::uint8_t> coverageMask(Layout layout, int width, int height);

// The content measures that separate angular maps from mirror balls. Both layouts put "straight
// back" on the disc's rim, but an angular map's ring at radius rho sees a cone of half-angle
// pi (1 - rho) round it, a mirror ball's a far wider one, 2 acos(rho). So near the rim an
// angular map varies little around each ring (low rimRatio: rim-ring variation of log luminance
// over that of rings at half radius) and that variation shrinks linearly towards the rim
// (rimSlope, the log-log slope of ring variation against 1 - rho, near 1); a mirror ball's
// rings vary more and the variation barely shrinks (slope near 0.5 or below). Neither is proof:
// a disc in one layout is a valid, distorted environment in the other, so detection only claims
// a layout when both measures agree strongly. NaN when the disc holds too little detail.
struct DiscEvidence {
  double rimRatio = 0;
  double rimSlope = 0;
};
DiscEvidence discEvidence(const Image& image);

}  // namespace probe
