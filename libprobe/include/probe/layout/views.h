// Several photos of a mirror ball from different directions merged into one lat-long.
//
// One view of a ball hides what lies straight behind it, stretches the rim, and shows the
// photographer and camera in its centre; the remedy is two (or more) photos from directions
// about 90 degrees apart. Each view is unwrapped to a lat-long in the world frame (its yaw undone),
// and each direction is the weighted mean over the views, the weight of view v at a direction
// seen at angle phi from the view's forward direction (the ball's centre shows forward; the rim
// straight back) being
//   (cos^2(phi / 2))^sharpness  (cos(phi / 2): the ball's radial resolution there, relative to
//                    its centre; an orthographic ball is an equal-area map, so resolution is lost
//                    only along the radius. The power 8 makes each direction come from the view
//                    that samples it best, blended only where they sample it about as well: on
//                    views_bench, power 1 (an average) left the merge 0-39 % worse, 16 let the
//                    photographer's feathered edge through)
// times a ramp from 0 to 1 between maskDegrees and maskDegrees + featherDegrees of the angle to
// the photographer (the camera round the centre and the photographer's body and tripod below it,
// on the arc from the centre maskDownDegrees straight down, are left to the other views, the seam
// feathered: a cone round the centre alone left the simulated photographer's body, reaching 46
// degrees below the centre at 3 diameters, in the merge: on views_bench the photographers' texels
// were then 1.4-5x the error of merging views without photographers, and are now equal to it), and
// 0 beyond the ball's trusted ring (ConvertOptions::mirrorBallMaxAngleDegrees, and for a
// perspective ball its visible rim). Where every view is masked, the unmasked weights stand.
//
// Turn: view v's yaw in degrees about +Y in the sense of Rotation (a view made with
// `probe convert env.exr --rotate Y,0,0 --to mirrorball` has yaw Y), so merging views of one
// environment made that way gives it back unrotated. The yaws are refined from the images: in
// the lat-long a yaw is a shift of columns, and each view's shift against the first view is the
// one that best correlates their log luminance where both see the scene well (weights as above,
// times the solid angle), searched within searchDegrees of the given yaw (all the way round
// when no yaw is given), to a tenth of a column by a parabola through the best three. Then the
// whole turn of each view against the first, yaw, pitch and roll (a camera held higher, lower or
// tilted for one photo), is refined by a pattern search on the same correlation: steps of 2 to
// 1/4 degree at 256 columns, then 1/8 to 1/64 at 512 (views_bench: a view turned by pitch 4 and
// roll -3 is found within 0.05 degrees, and the merge's error falls 3-7x against the yaw alone
// on three of four probes).
#pragma once

#include <vector>

#include "probe/core/image.h"
#include "probe/layout/convert.h"

namespace probe {

struct BallViewOptions {
  double maskDegrees = 35;        // how far round the photographer each view leaves to the others
  double maskDownDegrees = 30;    // and round the arc this far below it: their body and tripod
  double featherDegrees = 10;     // the ramp's width after it
  double sharpness = 8;           // the resolution weight's power (see above)
  bool refineYaw = true;          // false: the yaws as given
  bool refineTilt = true;         // pitch and roll between the views refined from the images too
  double tiltSearchDegrees = 10;  // the most pitch or roll the refinement finds
  double searchDegrees = 15;      // how far from a given yaw the refinement looks
  ConvertOptions convert;         // how each view is unwrapped (its rotation is set per view)
};

struct BallViewReport {
  std::vector<double> yawDegrees;    // per view, as merged (the first view's as given)
  std::vector<double> pitchDegrees;  // per view, as merged (the first view's 0): its turn in the
  std::vector<double> rollDegrees;   // sense of `--rotate yaw,pitch,roll`
  std::vector<double> correlation;   // per view against the first (1 for it), at the turn found
  std::vector<double>
      weightShare;          // per view, its share of the merged image's weight (solid angle)
  double unmaskedOnly = 0;  // share of the sphere where every view was masked
  std::vector<ConvertReport> convert;  // per view
};

// The views (mirror-ball environments: Layout::MirrorBall, any camera model) merged into an RGBA
// lat-long of width x width / 2 (alpha 1). yawDegrees: one per view, or empty to estimate all
// (the first view then has yaw 0). Throws probe::Error for fewer than 2 views, a view that is not
// a mirror ball, a yaw count that does not match, or a width under 16. threads: 0 = one per
// hardware thread (probe/core/parallel.h); the result does not depend on it.
Image mergeBallViews(const std::vector<Environment>& views, const std::vector<double>& yawDegrees,
                     int width, const BallViewOptions& options = {},
                     BallViewReport* report = nullptr, int threads = 0);

}  // namespace probe
