// Aligning a hand-held bracket. Two stages:
//
// 1. Translation by median threshold bitmaps (Ward's MTB, cv::AlignMTB), `findShifts`. OpenCV's
//    default exclusion band (+-4 codes around the median) lets noise decide the bitmaps of dark,
//    flat frames (it shifts the darkest Memorial frames by about 62 px); here the band is derived
//    from each frame's own noise, and a pair whose bitmaps are one-sided (the median on the black
//    floor or on saturation) is searched in the window where both sides are represented, or else
//    by phase correlation of log-intensity gradients (cv::phaseCorrelate); a frame nothing
//    locates keeps its neighbour's shift and is reported as not measured.
//
// 2. Registration, `registerBracket`: per frame a plane transform to the reference (the middle
//    exposure), initialised with the MTB shift (found on the frames reduced to a quarter, or a
//    half where that leaves a short side under 128 px, and scaled back: ECC's coarsest level
//    refines it) and refined by ECC (Evangelidis and Psarakis, the
//    enhanced correlation coefficient) coarse-to-fine on a pyramid of gradient-magnitude images
//    of log intensity. The log makes an edge's gradient the same in every exposure (a code is
//    close to a power of the irradiance, and exposure only adds a constant to its log); ECC's
//    correlation coefficient is invariant to the remaining gain and offset. Neighbours in
//    exposure are registered to each other and the steps composed outwards from the reference,
//    as in findShifts: frames far apart in exposure share too little structure.
//    align.cpp runs the ECC iteration itself (the one cv::findTransformECC runs, for the three
//    models), in one pass over the pixels per iteration, with steps that reverse the one before
//    shortened (Gauss-Newton overshoots here). Each step is fitted on its own, from the MTB
//    shifts, the steps side by side on the call's threads; the chain then composes them.
//
//    The model is chosen by the data, per step, on held-out pixels: translation (2 parameters),
//    similarity (rotation, uniform scale and shift, 4) or homography (8). Every model is fitted on
//    one half of the frame's pixels (a checkerboard of 16-pixel blocks) and scored on the other
//    half by its residual 1 - rho (rho the correlation coefficient; the sum of squares of the
//    normalised difference is 2 (1 - rho)). Extra parameters that only fit noise or exposure
//    differences do not carry over to pixels they were not fitted on, so no count of
//    parameters needs guessing (an information criterion needs the number of independent
//    samples, which correlated residuals leave unknown: with pixels / 16 it took a false 0.3
//    degree roll on a small tripod frame, with pixels / 64 it kept translations and similarities
//    that left 0.5 px at the corners of shaken ones). A richer model is kept when both hold:
//      - its held-out residual is lower than the simpler one's, and
//      - it matters: it moves some point of the frame by more than kModelMatters (0.5 px) from
//        where the simpler model puts it. A pure shift's rich fit differs from the translation by
//        hundredths of a pixel, which the merge cannot see.
//
//    A frame that cannot be registered (ECC does not converge, its correlation stays below
//    kMinCorrelation, too little overlap with its neighbour, or an implausible transform: more
//    than 15 degrees of rotation, a scale off by more than 15 %) throws probe::Error naming the
//    file: a blurred merge is worse than none. A frame findShifts left unmeasured (too little
//    structure) keeps its neighbour's transform and is reported as not measured.
//
// `warpBracket` then resamples each frame onto the reference's pixel grid (bicubic on the code
// values, clamped to the code range) and sets each frame's coverage (Bracket::coverage) to where
// it has data, so the merge fills every pixel from the frames that cover it.
#pragma once

#include <array>
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "probe/assemble/bracket.h"

namespace probe {

struct Shift {
  int dx = 0;
  int dy = 0;
  bool measured = true;  // false: too little structure to align; left in place
};

struct AlignOptions {
  int maxBits = 6;  // pyramid levels: shifts up to 2^maxBits - 1 pixels
};

// Shifts of every image relative to the middle exposure (which gets 0, 0).
// threads: as everywhere (probe/core/parallel.h); the shifts do not depend on it.
std::vector<Shift> findShifts(const Bracket& bracket, const AlignOptions& options = {},
                              int threads = 0);
// Moves the images by the shifts (exposed borders are filled by clamping to the edge).
void applyShifts(Bracket& bracket, const std::vector<Shift>& shifts);

// A plane projective transform, row-major 3x3, on pixel coordinates (x right, y down, pixel
// centres at integers).
struct Homography {
  std::array<double, 9> m{1, 0, 0, 0, 1, 0, 0, 0, 1};
  static Homography translation(double dx, double dy) { return {{1, 0, dx, 0, 1, dy, 0, 0, 1}}; }
  std::array<double, 2> apply(double x, double y) const;
  Homography inverse() const;
  Homography operator*(const Homography& b) const;  // (a * b)(p) = a(b(p))
};

// RMS distance, in pixels, between where two transforms put a 17 x 17 grid of points spread over
// a width x height frame (its corners included): the registration error over the frame.
double transformDistanceRms(const Homography& a, const Homography& b, int width, int height);

// Rotation: a camera turned about its centre (yaw, pitch, roll), zoomed, with its focal length
// fitted too: the homography K' R K^-1 of a hand-held camera, with 5 parameters to the general
// homography's 8 (which it bends where the frame has nothing to fit, e.g. clipped corners).
enum class MotionModel { Translation, Similarity, Rotation, Homography };
const char* motionModelName(
    MotionModel model);  // "translation", "similarity", "rotation", "homography"

struct FrameRegistration {
  // Reference pixel -> this frame's pixel: the frame's pixel that shows what the reference shows
  // at a point (identity for the reference itself).
  Homography toFrame;
  MotionModel model = MotionModel::Translation;  // of the step from its neighbour
  bool measured = true;    // false: too little structure; its neighbour's transform is kept
  double correlation = 1;  // ECC correlation coefficient of the step, 1 for the reference
  // The motion that brings the frame onto the reference, summarised at the frame's centre: where
  // the centre goes (shift, px), the rotation (degrees; positive turns x towards y, clockwise on
  // screen as y points down) and scale of the transform's linear part there.
  double shiftX = 0, shiftY = 0, rotationDegrees = 0, scale = 1;
};

struct RegistrationOptions {
  AlignOptions shifts;  // the MTB initialiser's
  // The richest model tried (Translation forces a translation, e.g. to compare).
  MotionModel richestModel = MotionModel::Homography;
  double minCorrelation = 0.3;  // kMinCorrelation: below it, the frame is not registered
};

// Each frame's transform to the middle exposure; throws probe::Error naming a frame that cannot
// be registered.
std::vector<FrameRegistration> registerBracket(const Bracket& bracket,
                                               const RegistrationOptions& options = {},
                                               int threads = 0);

// Resamples every frame onto the reference's grid (bicubic on codes, clamped) and sets its
// coverage. Codes, not irradiance: registration and resampling come before the response is
// recovered (the response solve needs registered frames), so the irradiance is not yet known.
// Over the 4 x 4 footprint of the interpolation a smooth response is close to linear, so a
// blend of codes is close to the code of the blended irradiance except across strong edges
// (where the difference has not been measured). Clipped codes, whose irradiance is unknown
// either way, are kept out: a pixel whose footprint touches a code at the top of the range is
// set to the top code, so the merge treats it as clipped rather than trust a blend of a clipped
// and an unclipped code. Coverage: a pixel is covered where the whole interpolation footprint
// lies inside the frame (and inside its own coverage, if it had one).
void warpBracket(Bracket& bracket, const std::vector<FrameRegistration>& registration,
                 int threads = 0);

// The warp of one frame that warpBracket applies to each: resamples `image` onto an outWidth x
// outHeight grid through `toFrame` (output pixel -> the frame's pixel), bicubic on codes with the
// same clipping rule, and replaces `coverage` (empty: the frame covered everything) by the
// output's. Also the resampling of `probe assemble --ball` (ball_bracket.h), whose similarity per
// frame is a Homography.
void warpFrame(CodeImage& image, std::vector<std::uint8_t>& coverage, const Homography& toFrame,
               int outWidth, int outHeight);

struct PixelRect {
  int x = 0, y = 0, width = 0, height = 0;
};
// The largest axis-aligned rectangle that every frame covers; crops the images to it and clears
// the coverage (every pixel left is covered by every frame). Throws when no pixel is covered by
// all frames.
PixelRect cropToCommonCoverage(Bracket& bracket);

}  // namespace probe
