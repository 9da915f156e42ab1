// Deghosting: finding what moved between the exposures of a bracket, so that the merge shows a
// moving object once, sharp, as one reference exposure saw it, instead of two or three
// semi-transparent copies.
//
// Reference: the exposure with the most well-exposed pixels (exposures within 1 % of the best
// count tie, and the tie goes to the one nearest the middle of the bracket), or the caller's.
//
// Noise model, estimated from the bracket itself, per frame and code level: for each frame j,
// on the pixels well exposed (every channel) in both j and the reference, the reference's code
// predicts j's, z_j = g^-1(g(z_ref) - ln t_ref + ln t_j), through the recovered response and
// the exposure ratio; the residual (observed minus predicted) is binned by the predicted code
// (kNoiseBins bins per channel: by the observed one, a bright object moving into a dark
// background would fill bins no still pixel reaches) and each bin's s_j(z) is 1.4826 times the
// median |residual| (the MAD about zero: a normal's sigma). That spread holds both frames' noise in
// j's codes and the response's misfit between the two exposures, which grows with their distance in
// stops (Memorial's film frames 7 stops from the reference disagree by far more than their grain);
// adjacent pairs alone would see only the grain, and call the misfit motion. Robust statistics: the
// median ignores a few moving pixels, and where motion fills a bin (a dark person holds most of a
// bright scene's darkest codes) a second pass leaves out the first pass's motion (beyond 3
// sigma, opened, dilated). Bins with fewer than 50 residuals take the nearest filled bin's
// value; no s is below kNoiseFloor (quantisation). The residuals are taken on a sub-grid of at
// most about 65536 cells per frame (a median of that many is as good as one of all of them), and
// each bin's median from a histogram of |residual| at an eighth of a code.
//
// Detection: frame j disagrees with the reference at a pixel when, in any channel, its code is
// more than k s_j(z) from the code z the reference predicts (k = kMotionSigmas by default: see
// there). Near black (a channel in the bottom 5 % of the black..saturation range, hat weight 0.1
// or less) the reference carries almost no information: its noise is quantisation, the black
// level's clipping and JPEG's, not a normal's, and a disagreement there is not motion (a still
// night scene's unlit foreground was called moving in its three longest frames): the pixel
// takes the frames that measured it. Likewise a frame's own codes near black are no measure of
// motion. Clipping is handled as bounds: a prediction beyond saturation is met by a saturated
// code; a reference saturated in a channel says only "at least this bright", black "at most
// this dark", held to the frame's spread where the reference measures well
// (NoiseModel::boundSigma). Where the reference is clipped (saturated or black), each frame is also
// compared with the nearest exposure on the side that can measure the pixel (shorter for saturated,
// longer for black) that is well exposed there and agrees with the reference's bound: that
// exposure stands in for the reference there.
//
// Masks: the raw per-frame detection is opened (3x3: drops isolated noise pixels and one-pixel
// edges of a sub-pixel misregistration), closed (fills the objects), then dilated by r and
// blurred over r so that the closed mask stays at 255 and the mask falls to 0 over 2r pixels
// outside it (r grows with the image). The merge scales each frame's weight by 1 - mask / 255
// (Merger's `motion`); the reference's mask is 0, so a pixel is never left without a frame.
#pragma once

#include <cstdint>
#include <vector>

#include "probe/assemble/bracket.h"
#include "probe/assemble/response.h"

namespace probe {

// Noise bins per channel over the codes.
constexpr int kNoiseBins = 32;
// No code's noise is taken as less than this (quantisation's 0.29 plus the prediction's rounding).
constexpr double kNoiseFloor = 0.5;
// A disagreement of more than this many sigma is motion. For normal noise 3 sigma is exceeded by
// 0.27 % of the samples per channel, about 0.8 % of the pixels, each alone: the 3x3 opening
// removes them all (a 3x3 block of independent false alarms has odds of 1e-19), and simulated
// static brackets measure exactly 0 motion. 4 sigma missed a third of the clearly moving pixels
// of the frame two stops under the reference (its dark codes carry 10-15 levels of noise) and
// left 1.4-1.6x the static floor's error in the moving regions, 3 sigma 1.3-1.5x; Memorial
// (static, film) stays under 2 % of any frame's measurements at both. See docs/benchmarks.md.
constexpr double kMotionSigmas = 3.0;

struct NoiseModel {
  int reference = -1;  // the frame the residuals are measured against
  int binWidth = 8;    // codes per bin
  // [frame][channel][bin]: s in frame j's code levels (empty for the reference).
  std::vector<std::vector<std::vector<double>>> sigma;
  std::vector<std::vector<std::vector<std::uint64_t>>> samples;  // residuals measured there
  double at(int frame, int channel, double code) const;
  // For a bound (the reference clipped): the least spread measured within three bins of the
  // code's. The bound itself is exact, while the reference's codes next to it predict poorly
  // (the response's shoulder and toe spread one code over many of the frame's).
  double boundSigma(int frame, int channel, double code) const;
};

// The model above, against `reference` (an index into the bracket).
NoiseModel estimateNoise(const Bracket& bracket, const ResponseCurve& curve,
                         const SensorLevels& levels, int reference, int threads = 0);

// The reference exposure: most well-exposed pixels, ties to the middle one (see above).
int chooseReference(const Bracket& bracket, const SensorLevels& levels);

struct DeghostOptions {
  int reference = -1;  // index into the bracket; -1: chooseReference
  double k = kMotionSigmas;
};

struct DeghostResult {
  int reference = -1;
  NoiseModel noise;
  // Per frame, one byte per pixel: 255 where the frame saw something else than the reference
  // (the frame is left out of the merge there), 0 where it agrees, feathered in between; empty
  // for a frame with no motion (and the reference), which reads as all 0.
  std::vector<std::vector<std::uint8_t>> masks;
  // Per frame: the share of its measurements (well-exposed pixels) labelled motion (the
  // cleaned mask before feathering), i.e. what the merge leaves out of it.
  std::vector<double> motionFraction;
  // Pixels where the reference is clipped or black, some other frame measures the pixel, and
  // every frame that measures it disagrees with the reference: the merge keeps the reference's
  // bound there (the moving object is clipped in the reference and nothing else saw it).
  std::uint64_t noConsistentSource = 0;
};

// exposures: the frames' relative exposures in place of bracket.exposures (one per image:
// AssembleResult::exposures, refined from the images); empty: the bracket's.
// Throws probe::Error for a reference index outside the bracket, or a curve or exposures that do
// not match the bracket.
// threads: probe/core/parallel.h; the result does not depend on it.
DeghostResult detectMotion(const Bracket& bracket, const ResponseCurve& curve,
                           const SensorLevels& levels, const DeghostOptions& options = {},
                           const std::vector<double>& exposures = {}, int threads = 0);

}  // namespace probe
