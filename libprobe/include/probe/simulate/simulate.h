// A bracket simulator: photographs an HDR image with a known camera, for tests, benchmarks and
// the demo. The camera: a response curve (a real one from the DoRF database, a gamma, or a
// saved probe curve), shot noise and read noise in the sensor's irradiance domain, clipping at
// full well, and quantisation to 8 or 16 bits. Deterministic for a given seed. With shake
// (simulate_shake.cpp), a hand-held camera: each frame is rendered from the scene radiance
// through its own camera pose, so registration can be checked against the true transforms.
#pragma once

#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

#include "probe/assemble/align.h"
#include "probe/assemble/bracket.h"
#include "probe/assemble/response.h"
#include "probe/core/image.h"
#include "probe/layout/directions.h"

namespace probe {

// Normalised irradiance (0..1, 1 = saturation) to normalised brightness (0..1), monotone.
struct CameraCurve {
  std::string name;
  std::vector<double> irradiance;     // increasing, from 0 to 1
  std::vector<double> brightness;     // non-decreasing, from 0 to 1
  double operator()(double x) const;  // brightness of irradiance x (clamped to 0..1)
  double inverse(double b) const;     // irradiance that gives brightness b
};

// The 201 curves of the Columbia DoRF database (dorf_irradiance.txt, dorf_brightness.txt in
// `folder`).
std::vector<CameraCurve> loadDorfCurves(const std::filesystem::path& folder);
CameraCurve gammaCurve(double gamma);
// A camera whose response is a saved curve's (its first channel).
CameraCurve cameraFromResponse(const ResponseCurve& response);

// A hand-held camera: per frame a rotation of the camera, drawn uniformly within the bounds from
// the seed. Yaw and pitch move the image (with the keystone perspective of a real rotation, which
// the field of view sets), roll rotates it, and a small step forward or back scales it. Every
// frame, the reference too, gets its own pose; the frames show the scene magnified about its
// centre just enough that every frame sees only the scene (no border to invent).
struct ShakeOptions {
  double maxShift = 0;        // of the image centre, as a fraction of the width (yaw, pitch)
  double maxRollDegrees = 0;  // rotation about the optical axis
  double maxScale = 0;        // relative change of scale (0.003: 0.3 %)
  double fovDegrees = 60;     // horizontal field of view of the lens
  bool active() const { return maxShift > 0 || maxRollDegrees > 0 || maxScale > 0; }
};

struct SimulateOptions {
  std::vector<double> stops = {-2, 0, 2};  // exposure of each image, in stops
  double noise = 1.0;  // in code levels: read noise and, at full scale, shot noise of this size
  int bits = 8;
  std::uint32_t seed = 1;
  double baseSeconds = 1.0 / 100;  // exposure time at stop 0
  // Irradiance at stop 0 of the image's median luminance (0 picks 0.18, mid grey).
  double medianIrradiance = 0.18;
  // Nominal times off the true ones, as real shutters are: each frame's listed time is its true
  // time times (1 + u), u uniform in [-timeError, timeError] (0: exact times).
  double timeError = 0;
  ShakeOptions shake;  // none by default: a tripod
};

struct SimulatedBracket {
  Bracket bracket;                    // images and exposure times (seconds)
  double scale = 0;                   // irradiance at stop 0 = scale * radiance
  std::vector<double> trueExposures;  // the times the frames were taken with (bracket.exposures
                                      // holds the listed ones, off by timeError)
  // With motion (simulateMotionBracket): the frame whose scene is the truth, the scene each
  // frame was photographed from, and per frame 1 where its scene differs from the reference's
  // by more than 2 % in some channel (the reference's own mask is all 0). Empty without motion.
  int reference = -1;
  std::vector<Image> scenes;
  std::vector<std::vector<std::uint8_t>> motion;
  // Per image, the true transform from the reference's pixels (the middle exposure, as
  // registerBracket takes it) to the image's: identity without shake.
  std::vector<Homography> truth;
};

// The frames on `threads` threads (probe/core/parallel.h); the result does not depend on it.
SimulatedBracket simulateBracket(const Image& radiance, const CameraCurve& camera,
                                 const SimulateOptions& options, int threads = 0);

// Things that move while the bracket is shot (simulate_motion.cpp). Sizes are relative to the
// frame; each object crosses the frame horizontally (wrapping around: lat-long images do),
// moving more than its own width between frames, so that its copies do not overlap.
struct MotionOptions {
  int people = 2;  // a third of the frame's height tall, an eighth of that wide, head and body
  int cars = 1;    // a quarter of the frame's width, an eighth of its height, darker windows
  int leaves = 0;  // patches (1/12 of the height across) whose cells flicker by ~30 % per frame
  // Objects are lit like the scene: radiance = albedo (0.08 .. 0.7, tinted) x 2 x the scene's
  // median luminance, times this (above 1: a glint, bright enough to clip).
  double brightness = 1.0;
  int reference = -1;  // the frame whose scene is the truth; -1: the middle one
  // Every frame photographed from the reference frame's scene, with the same noise as the
  // moving bracket: the same bracket without motion (the static floor of an error).
  bool frozen = false;
};

// The scene (`radiance`, the background) with objects that move between frames; deterministic
// for options.seed. The exposure scale is the background's (as simulateBracket's).
SimulatedBracket simulateMotionBracket(const Image& radiance, const CameraCurve& camera,
                                       const SimulateOptions& options, const MotionOptions& motion);

// A chrome ball photographed in an HDR environment (simulate_ball.cpp), for finding the ball and
// unwrapping it against ground truth. A pinhole camera looks along +Z at a mirror sphere on its
// optical axis, `distance` ball diameters away; image x runs along world +X and image y along -Y,
// as the mirrorball layout has it, so the ball's centre shows forward (-Z) and its rim straight
// back. Each camera ray that hits the sphere is reflected about the normal at the hit point and
// sees the environment (lat-long, world directions) in the reflected direction, times the ball's
// reflectance; a ray that misses sees the background. The photographer and the camera are dark
// spheres round the camera, which the ball reflects. Off-centre balls, crops and per-frame
// jitter move the frame's window over the image plane (as a shift lens or a crop of a larger
// sensor does), so the ball's outline stays the exact circle where its tangent cone meets the
// image plane: centre at the axis's pixel, radius f / sqrt(L^2 - 1) for L the distance in ball
// radii. Every pixel is the mean of supersample^2 rays, so the rim is antialiased.
struct ChromeBallOptions {
  int width = 900, height = 600;      // the photo before the crop, pixels
  double distance = 5;                // camera to ball centre, in ball diameters (> 0.5)
  double focalPixels = 1500;          // focal length in pixels (focal mm / sensor width mm x width)
  double centerX = -1, centerY = -1;  // the ball's centre in the photo (pixels); -1: the middle
  double reflectance = 0.6;           // polished steel
  const Image* background = nullptr;  // lat-long seen past the ball; null: the environment itself
  int clutter = 0;                    // random rectangles, discs and bars over the background
  // Speckle over the background (a granite floor, foliage): its radiance times exp(texture n),
  // n a standard normal drawn per pixel of the photo (fixed: the room does not move with the
  // ball's jitter). 0: none; 0.3 is a speckled stone.
  double texture = 0;
  bool photographer = true;  // dark photographer and camera reflected in the ball's centre
  // A round lamp in the environment (angular radius in degrees, 0: none) in world direction
  // lampDirection, lampRadiance times the environment's median luminance: a bright circular
  // reflection inside the ball.
  double lampDegrees = 0;
  Vec3 lampDirection{0.25, 0.3, -1};
  double lampRadiance = 500;
  double jitter = 0;  // per frame, the ball moves up to this many pixels along each axis
  int cropX = 0, cropY = 0, cropWidth = 0, cropHeight = 0;  // a window of the photo; 0 x 0: none
  // simulateChromeBall: each frame then cropped round its ball by hand, with a margin of 0 to
  // handCrop pixels on each side drawn per frame from the seed, so the frames differ in size (as
  // crops made one by one do; `probe assemble --ball` takes them). 0: none.
  int handCrop = 0;
  int supersample = 4;  // rays per pixel along each axis
};

struct ChromeBallBracket {
  SimulatedBracket simulated;
  std::vector<Circle> circles;  // per frame, the ball's true outline in its pixels
};

// One frame's radiance (the environment's units) and its true circle, the ball's centre moved by
// (shiftX, shiftY) pixels from options' position before the crop. threads (here and below): 0 =
// one per hardware thread (probe/core/parallel.h); the result does not depend on it.
struct ChromeBallFrame {
  Image radiance;
  Circle circle;
};
ChromeBallFrame renderChromeBall(const Image& environment, const ChromeBallOptions& ball,
                                 double shiftX = 0, double shiftY = 0, int threads = 0);

// A bracket of the ball through the camera model of simulateBracket (exposures, noise, bits,
// seed from `options`; its shake is not used): each frame's jitter is drawn from the seed.
ChromeBallBracket simulateChromeBall(const Image& environment, const CameraCurve& camera,
                                     const SimulateOptions& options, const ChromeBallOptions& ball,
                                     int threads = 0);

// Writes the true circles as `ball.txt` in `folder`: a comment, then per image `file cx cy r`
// (continuous pixel coordinates: pixel (x, y) covers [x, x+1) x [y, y+1)).
void writeBallTruth(const std::filesystem::path& folder, const ChromeBallBracket& simulated);

// The true response of a simulated camera as a ResponseCurve: ln of the irradiance that each
// code's centre corresponds to, per channel (same curve in each), in units of `scale`.
ResponseCurve trueResponse(const CameraCurve& camera, int bits, int channels);

// Writes images (PNG for 8 bit, TIFF for 16 bit) named 0.png, 1.png, ... and exposures.txt.
void writeBracket(const std::filesystem::path& folder, const Bracket& bracket);
// Writes the true transforms as `shake.txt` in `folder`: a comment naming the reference, then per
// image `file h00 h01 h02 h10 h11 h12 h20 h21 h22` (reference pixel -> the image's pixel).
void writeShakeTruth(const std::filesystem::path& folder, const SimulatedBracket& simulated);

}  // namespace probe
