// The whole assembly of a bracket into a radiance map, as `probe assemble` runs it:
// levels -> (alignment) -> response (recovered, linear or loaded) -> (deghosting) -> merge.
#pragma once

#include <filesystem>
#include <functional>
#include <string>
#include <vector>

#include "probe/assemble/align.h"
#include "probe/assemble/bracket.h"
#include "probe/assemble/deghost.h"
#include "probe/assemble/exposure_check.h"
#include "probe/assemble/merge.h"
#include "probe/assemble/response.h"

namespace probe {

enum class ResponseMethod { Debevec, Robertson, Linear, File };

struct AssembleOptions {
  ResponseMethod method = ResponseMethod::Debevec;
  std::filesystem::path responseFile;  // for ResponseMethod::File
  DebevecOptions debevec;
  RobertsonOptions robertson;
  bool align = false;  // register (align.h's registerBracket) and resample the frames first
  RegistrationOptions alignment;
  bool alignCrop = false;  // then crop to the area every frame covers
  // Find what moved between the frames and merge it as the reference frame saw it (deghost.h).
  // Off here, so that a caller asks for it; `probe assemble` turns it on (--no-deghost).
  bool deghost = false;
  DeghostOptions deghosting;
  // With deghosting and a response recovered from the images (Debevec, Robertson): when some
  // frame has more than kResolveMotionShare of its measurements moving, solve the response
  // again without them (each frame's moving pixels, mask at least half, left out of the
  // sampling as if not covered: recoverResponseDebevec's `excluded`) and look for motion again
  // through the new curve. Moving pixels are outliers of the solve: on simulated motion brackets
  // they cost the still regions 1.5x their error (docs/benchmarks.md, deghost_bench).
  bool resolveWithoutMotion = true;
  // Refuse times that contradict the images (checkExposureOrder) before the response solve.
  bool checkTimes = true;
  // Refine the exposure ratios from the images (after the check): jointly with the Debevec
  // solve, or through the linear or loaded curve (refineExposuresWithCurve). The merge uses the
  // refined times. Not with Robertson (its iteration assumes the times).
  bool refineTimes = false;
  int threads = 0;
};

// A frame's share of moving measurements above which the response is solved again without
// them. Below a few percent the solve's flattest-patch samples hardly reach the moving pixels
// (their edges are rough), and a second solve only moves the gauge: Memorial, static film whose
// worst frame's misfit reads as 1.7 % motion, came out 0.6 % different (median) and no closer
// to its authors' radiance map (0.0482 against 0.0483) when it was solved again. Simulated
// people and cars move 3-11 % of a frame, sculpture_garden's walkers 9-13 %.
constexpr double kResolveMotionShare = 0.02;

struct AssembleResult {
  Image radiance;
  ResponseCurve curve;
  SensorLevels levels;
  ResponseReport response;
  MergeReport merge;
  std::vector<FrameRegistration> registration;  // per image, when aligned
  PixelRect crop;                      // the area kept by alignCrop (the whole frame otherwise)
  ExposureCheck timeCheck;             // when checked
  DeghostResult deghost;               // when deghosted (reference -1 otherwise)
  bool resolvedWithoutMotion = false;  // the response was solved again without the moving pixels
  // The exposures the deghosting and the merge took, one per image: refined from the images when
  // refineTimes (the bracket's exposures are the nominal ones), the bracket's otherwise.
  std::vector<double> exposures;
  // When refined: the common power of the nominal ln ratios that the joint solve took from them
  // (1 when a known curve fixed the ratios).
  double refinePower = 1;
};

// Runs every step on the bracket, which it leaves as it is: aligned, the steps read a resampled
// copy of the frames (held for the call, the bracket's size once more), and the result's
// radiance, masks and crop are on the reference frame's grid. Throws probe::Error when no
// pixel is well exposed anywhere, the exposure times contradict the images (unless
// checkTimes is off), or a loaded curve does not fit the images.
AssembleResult assemble(const Bracket& bracket, const AssembleOptions& options);

// The same with the merge handed to `merge`: every step before it runs, then merge(result, merger)
// is called with the result so far (radiance empty) and a Merger over the bracket, which it
// drives band by band (`probe assemble` writes each band as it is merged, never holding the
// float image). result.merge then counts the rows it merged; result.radiance stays empty.
using MergeSink = std::function<void(const AssembleResult& result, Merger& merger)>;
AssembleResult assemble(const Bracket& bracket, const AssembleOptions& options,
                        const MergeSink& merge);

}  // namespace probe
