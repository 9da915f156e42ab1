// A mirror ball's circle carried in the image file itself: the `probe:ball` attribute, "cx,cy,r" in
// continuous pixel coordinates (pixel (x, y) covers [x, x+1) x [y, y+1)), as `probe assemble
// --ball` writes it. `probe convert` reads the circle from it instead of searching for the ball.
#pragma once

#include <optional>
#include <string>
#include <string_view>

#include "probe/core/circle.h"

namespace probe {

inline constexpr const char* kBallAttribute = "probe:ball";

// "240.5,240.5,240.5": enough digits that parsing gives back the same doubles.
std::string formatBallAttribute(const Circle& circle);

// Three finite numbers separated by commas (spaces round them allowed), a positive radius; nullopt
// for anything else.
std::optional<Circle> parseBallAttribute(std::string_view text);

}  // namespace probe
