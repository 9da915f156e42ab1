// Finding a mirror ball in a photograph: its circle, how well its rim supports it, and the
// method.
#pragma once

#include <string>

#include "probe/core/circle.h"
#include "probe/core/image.h"

namespace probe {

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
