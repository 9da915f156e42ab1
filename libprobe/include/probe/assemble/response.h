// Camera response curves (probe/core/response_curve.h) recovered from a bracket (Debevec-Malik
// on Ceres, or Robertson), or linear for raw data; the sensor levels found in the data. Every
// curve probe returns is finite at every code and strictly increasing over the codes between
// the black and saturation levels.
#pragma once

#include <filesystem>
#include <string>
#include <vector>

#include "probe/assemble/bracket.h"
#include "probe/core/response_curve.h"

namespace probe {

// Black and saturation levels per channel, found in the data: codes at or below `black` or at
// or above `saturation` carry no measurement. In a bracket of lossy frames (JPEG) the saturation
// of a channel that clips is `ringing` codes under its clip level (the pile at the top of its
// histogram, `clip`): the codes round a clipped area ring that far under it.
struct SensorLevels {
  std::vector<int> black;
  std::vector<int> saturation;
  std::vector<int> clip;  // per channel: the clip level found (saturation + ringing where it rings)
  int ringing = 0;        // codes of JPEG ringing taken off the clip levels (0: lossless frames)
  // The pixels inside clipped areas that showed it (under kMinRingingSamples: the default taken).
  int ringingSamples = 0;
};
// JPEG ringing when fewer than kMinRingingSamples pixels inside clipped areas show it (a bracket
// whose clipped areas are a few specks): 5 codes, as the shared data's phone and camera JPEGs ring
// (the 99th percentile of the codes inside clipped areas lies 2 to 5 under the clip, a lamp reads
// 248..255).
constexpr int kDefaultJpegRinging = 5;
constexpr int kMinRingingSamples = 100;
SensorLevels estimateLevels(const Bracket& bracket, int threads = 0);

// For linear (raw) data: g(z) = ln((z - black) / (saturation - black)), continued below black.
ResponseCurve linearResponse(const SensorLevels& levels, int bits);

struct DebevecOptions {
  // Smoothness weight, scale-free: the smoothness terms are weighted by (data residuals / knots)
  // so that lambda means the same whatever the sample, exposure and knot counts. The default was
  // chosen on simulated brackets (tests/bench/assemble_bench): radiance error is flat from 300
  // to 1000 and grows below 100.
  double lambda = 300.0;
  // Most knots (degrees of freedom) per channel; fewer when the data holds fewer codes.
  int maxKnots = 256;
  // Estimate the exposure ratios with the response (ResponseReport::refinedExposures): one
  // log-exposure offset per frame, the middle one the reference. The data fix the ratios up to
  // one common power (the exponential ambiguity); the nominal list sets that power.
  bool refineExposures = false;
};

// The residual over noise above which a fit is implausible (ResponseReport::implausibleFit).
// The noise is that of a patch mean, and a smooth curve through real data leaves model error
// on top: consistent simulated brackets measure 1.4-3x, real tripod brackets 9x (sculpture
// garden, people walking) and 21x (Memorial, film scans); frames of one brightness given
// doubling times 92x, an inverted list 350x. 40 sits between, twice Memorial's.
constexpr double kImplausibleResidual = 40.0;

struct ResponseReport {
  int samples = 0;                  // pixels used
  int knots = 0;                    // degrees of freedom per channel
  int codesPerKnot = 1;             // the widest knot spacing, in codes
  std::vector<double> finalCost;    // per channel (Ceres)
  std::vector<int> iterations;      // per channel, summed over monotonicity passes
  std::vector<int> monotonePasses;  // per channel: solves until monotone
  // Per channel (Debevec): the fit's residual per sample in code levels (hat-weighted RMS of
  // observed minus predicted patch-mean codes), and the noise of a patch mean estimated from
  // the samples' own patches.
  std::vector<double> residualCodes;
  std::vector<double> noiseCodes;
  std::vector<double> refinedExposures;  // per image, when refined (the reference unchanged)
  double refinePower = 1;  // the common power the nominal list set (see refineExposures)
  // How many times the noise the worst channel's residual is (0 when not measured).
  double residualOverNoise() const;
  // A residual no camera could produce: more than kImplausibleResidual times the noise.
  bool implausibleFit() const;
  double lambda = 0;
  double seconds = 0;  // wall time of the solve
};

// threads (here and below): probe/core/parallel.h; the result does not depend on it.
// excluded (here and below): per frame, empty or one byte per pixel, nonzero where the frame's
// pixel is left out of the solve as if the frame did not cover it (Bracket::coverage): `assemble`
// leaves the moving pixels out so (AssembleOptions::resolveWithoutMotion). Empty: none.
ResponseCurve recoverResponseDebevec(const Bracket& bracket, const SensorLevels& levels,
                                     const DebevecOptions& options = {},
                                     ResponseReport* report = nullptr, int threads = 0,
                                     const FrameMasks& excluded = {});

struct RobertsonOptions {
  int maxIterations = 30;
  double tolerance = 1e-4;
};
ResponseCurve recoverResponseRobertson(const Bracket& bracket, const SensorLevels& levels,
                                       const RobertsonOptions& options = {},
                                       ResponseReport* report = nullptr, int threads = 0,
                                       const FrameMasks& excluded = {});

// Pixel samples for response recovery (indices into width*height), chosen deliberately:
// flat regions first (smallest local range over the patch in every exposure), stratified so that
// every code the bracket contains between the levels is covered by `perCode` samples where the data
// allows, and at least enough that N (P - 1) comfortably exceeds the unknowns. Samples are the
// centres of flat (2 kSampleRadius + 1)^2 patches; solvers may average over them.
constexpr int kSampleRadius = 2;
std::vector<std::size_t> selectSamples(const Bracket& bracket, const SensorLevels& levels,
                                       int knots, int perCode = 6, int threads = 0,
                                       const FrameMasks& excluded = {});
// The same selection kept apart per channel: the samples that fill channel c's cells (plus
// the top-up), for solvers that treat channels separately.
std::vector<std::vector<std::size_t>> selectSamplesPerChannel(const Bracket& bracket,
                                                              const SensorLevels& levels, int knots,
                                                              int perCode = 6, int threads = 0,
                                                              const FrameMasks& excluded = {});

}  // namespace probe
