// Streaks and lens flare: the CPU twins of the previewer's GPU passes (shaders/lib/lens.glsl,
// lens_down.frag, streak.frag, flare.frag). Both read bloom's bright pass (display/bloom.h: the
// same threshold) at reduced size (streakSource, flareSource), and the composite adds intensity
// x their image, magnified bilinearly, to the scene.
//
// Streaks: Kawase's streak filter ("Frame Buffer Postprocessing Effects in DOUBLE-S.T.E.A.L
// (Wreckless)", GDC 2003; "Practical Implementation of High Dynamic Range Rendering", GDC 2004).
// Per direction, kStreakPasses passes of kStreakTaps taps; pass n takes taps s = 0..3 at
// s x 4^n texels back along the direction, weighted a^(4^n s) and normalised. The passes
// compose to one kernel a^t / sum over t = 0..63 texels of the source level (every t is one
// base-4 number), so a hot texel grows a streak 64 texels of that level long (256 screen pixels
// at quarter resolution), falling by 1/e every 1 / ln(1/a) texels. The image is the mean of the
// directions: its energy is the bright pass's, and the composite adds intensity x that.
//
// Lens flare: John Chapman's pseudo lens flare ("Pseudo Lens Flare", 2013). At each texel,
// mirrored through the screen centre (t = 1 - uv), ghosts i = 0..N-1 sample the source at
// t + (0.5 - t) x dispersal x i, weighted by (1 - |0.5 - offset| / |0.5|)^2 (fading towards the
// rim; Chapman's 10th power left a sun 0.4 of the screen off centre throwing ghosts 10^-4 of its
// light, invisible); a halo samples it at t + halo width along the direction to the centre (a
// ring round the centre, circular on screen), weighted by the same falloff to the 5th power. Red
// and blue are read a little apart along that direction (the chromatic offset). A hot texel at p
// thus shows ghost i where t + (0.5 - t) d i = p: at uv = 1 - (p - 0.5 d i) / (1 - d i).
//
// Images are 3-channel RGB float in GL texture space (display/bloom.h's conventions: texel (i, j)
// covers [i, i+1) x [j, j+1), row j is image row j, GL_LINEAR + GL_CLAMP_TO_EDGE).
#pragma once

#include <array>
#include <glm/vec2.hpp>
#include <vector>

#include "probe/core/image.h"

namespace probe::display {

struct StreakParams {
  float intensity = 0;        // the fraction of the bright pass's energy added (0: off)
  int count = 4;              // directions, evenly spread (2 .. 16)
  float angleDegrees = 45;    // the first direction, counter-clockwise from screen right
  float attenuation = 0.95f;  // a, per texel of the source level
};

struct FlareParams {
  float intensity = 0;      // scale of the ghosts and halo added (0: off)
  int ghosts = 4;           // 1 .. 8
  float haloWidth = 0.45f;  // the halo's radius, as a fraction of the screen height (0: no halo)
  float dispersal = 0.37f;  // spacing of the ghosts along the line through the centre
  float chromatic = 1.5f;   // red and blue read this many source texels apart from green
};

constexpr float kGhostFalloffPower = 2.0f;  // shaders/lib/lens.glsl has the same numbers
constexpr float kHaloFalloffPower = 5.0f;
constexpr int kStreakPasses = 3;
constexpr int kStreakTaps = 4;
constexpr int kStreakLength = 64;  // kStreakTaps^kStreakPasses texels of the source level

// The size each effect reads the bright pass at, as an index into bloomLevelSizes: a quarter of
// the screen's for streaks (sharp), an eighth for the flare (its ghosts soft, as a real lens's
// are); larger when the chain is shorter.
int streakSourceLevel(int levelCount);
int flareSourceLevel(int levelCount);

// The effects read bloom's bright pass (the same threshold) through images of their own, not
// bloom's chain: its half-resolution first level is most of the chain's cost, which streaks or a
// flare alone would pay otherwise (render_bench: 6.5 of 8.5 ms at 720p).
//
// lensDownsample: a separable tent as wide as two destination texels, by 4 x 4 bilinear taps;
// per axis at +-0.9167 s/4 source texels (weight 6/16) and +-2.75 s/4 (2/16), s the scale (source
// over destination size). At s = 4 this is the tent exactly, texel weights 1 3 5 7 7 5 3 1 / 32:
// each bright texel is shared linearly between its two nearest destination texels per axis, so
// the energy is kept and a sun moving by a pixel moves its image a quarter texel, not by jumps.
Image lensDownsample(const Image& bright, int dstWidth, int dstHeight);
// The streaks' source: lensDownsample of the full-resolution bright pass to streakSourceLevel's
// size. The flare's: that, downsampled by bloom's 13-tap filter to flareSourceLevel's size.
Image streakSource(const Image& bright);
Image flareSource(const Image& bright);

// Direction k of `count` (unit, in texel space, x right and y up as GL's texture space).
glm::vec2 streakDirection(const StreakParams& p, int k);
// Pass `pass`'s tap weights a^(4^pass s), s = 0..3, normalised to sum 1.
std::array<float, kStreakTaps> streakWeights(float attenuation, int pass);
// One pass: taps s = 0..3 at s x 4^pass texels back along `direction`, weights streakWeights.
Image streakPass(const Image& source, glm::vec2 direction, int pass, float attenuation);
// The mean over the directions of the composed passes: the image the composite scales by the
// intensity and magnifies to the screen.
Image computeStreaks(const Image& source, const StreakParams& p);
// The composed kernel's weight at t texels along a direction (a^t / sum of a^0..a^63; 0 past 63).
double streakKernel(float attenuation, int t);

// The flare image at `width` x `height` (its target's size) from the source level.
Image computeFlare(const Image& source, int width, int height, const FlareParams& p, float aspect);
// Where ghost i of a hot texel at normalised position p lands (normalised texture coordinates).
glm::vec2 flareGhostPosition(glm::vec2 p, int i, float dispersal);

// The composite's last step: `effect` magnified bilinearly to width x height, times `weight`.
Image magnify(const Image& effect, int width, int height, float weight);

}  // namespace probe::display
