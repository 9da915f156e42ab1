// Which probe layout an image most likely is, from its aspect ratio and its content.
//
// Aspect ratio narrows it down (2:1 lat-long, 3:4 vertical cross, 4:3 horizontal cross, 1:6 and
// 6:1 strips, 1:1 angular map or mirror ball); content confirms or refutes it: a cross's six
// empty cells are black, an angular map or cropped ball is a disc on black. Between an angular
// map and a mirror ball the content decides only when the evidence is strong; otherwise the
// guess says "ambiguous" and lists both rather than guessing. Also where a mirror ball lies in a
// photograph that is not cropped to it.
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

// A mirror ball's outline in a photograph: a ball filling a tight crop, cut by the frame's edge,
// small in a cluttered room, with a rim that is darker than the background on one side and
// lighter on the other, or that nearly vanishes where the scene behind the ball matches what
// lies beside it.
// - Seeds: OpenCV's Hough transform on log luminance (the radii in octaves, each with its own
//   best circles), the frame's inscribed circle and the circles touching three of its sides,
//   each with the radii its edges support, on a copy at most 640 pixels long.
// - The rim: along the circle's normals, every local maximum of the radial derivative of log
//   colour over the image's noise floor (three times its median gradient) whose gradient points
//   along the normal. A circle's support is the share of its visible normals with such an edge
//   within a pixel; its energy the normals' edge strengths over the floor (each at most 3),
//   averaged over the visible rim.
// - Each seed is scored there, the best are searched round exhaustively (every centre of a
//   shrinking grid, the radius its edges vote for) and refined by weighted least squares, on the
//   coarse copy and then on one at most 2048 pixels long (soft rims of large photos are clear
//   edges there), to a fraction of a pixel.
// - A circle convinces with support on half its visible rim, half the rim inside the frame. Of
//   the convincing circles one that lies wholly inside another may be a circle in the ball's
//   reflection (a lamp, the lens, a ring of the room) and drops out: the ball is outermost.
//   Circles that cross are rival readings of one rim (a larger circle through the background
//   meeting the ball's rim on one side): the one with the strongest rim wins.
struct BallFit {
  Circle circle;
  double support = 0;  // fraction of the visible rim with an edge on the circle
  double visible = 0;  // fraction of the rim inside the frame
  double rms = 0;      // RMS distance of the supporting edge points from the circle, pixels
  double energy = 0;   // the rim's mean edge strength over the noise floor (0 .. 3)
  int candidates = 0;  // circles refined at full detail
};
// What a bracket knows of a frame's ball from its other frames: its radius. Only a circle within
// `tolerance` (relative) of it is the ball, and it convinces at `minSupport` of its rim (instead
// of half); circles of that radius are searched round every candidate's centre.
struct BallRadiusPrior {
  double radius = 0;
  double tolerance = 0.01;
  double minSupport = 0.25;
};
// What the pixels hold: scene-linear values (a decoded probe) or display-encoded codes (a
// photograph's 8- or 16-bit values, roughly gamma 2.2), which sets where the log is floored.
enum class BallPixels { Linear, DisplayCodes };
// Throws probe::Error (naming `what`, ErrorTopic::MirrorBallCircle) when no circle is convincing;
// the message says how many circles were tried and the largest.
BallFit locateMirrorBall(const Image& image, const std::string& what,
                         const BallRadiusPrior* prior = nullptr,
                         BallPixels pixels = BallPixels::Linear);
Circle findMirrorBall(const Image& image, const std::string& what,
                      BallPixels pixels = BallPixels::Linear);

// "ball at 240.3, 160.1, radius 90.2 (edge support on 97 % of the visible rim, fit RMS 0.11 px)".
std::string describe(const BallFit& fit);

}  // namespace probe
