// Do the exposure times agree with the images? A longer exposure never gives lower codes: for
// each pair of frames adjacent in time, the share of pixels whose codes rise with exposure
// tells a consistent pair (~1), equal exposures (~0.5) and an inverted pair (~0) apart, whatever
// the response (only its monotonicity is assumed).
#pragma once

#include <cstddef>
#include <vector>

#include "probe/assemble/bracket.h"
#include "probe/assemble/response.h"

namespace probe {

struct ExposurePair {
  std::size_t shorter = 0, longer = 0;  // image indices, by nominal exposure
  // Of the channel samples well exposed in both frames whose codes differ, the fraction that is
  // higher in the longer exposure.
  double risingFraction = 0;
  std::size_t samples = 0;  // channel samples whose codes differ (the fraction's support)
  bool judged = false;      // enough samples to decide
};

struct ExposureCheck {
  std::vector<ExposurePair> pairs;  // adjacent in nominal exposure, shortest first
  // The smallest rising fraction among the judged pairs (1 when none was judged).
  double minRisingFraction() const;
};

// Measures every adjacent pair (pixels sampled evenly, at most about 2^20 per pair), the pairs
// on `threads` threads (probe/core/parallel.h).
ExposureCheck measureExposureOrder(const Bracket& bracket, const SensorLevels& levels,
                                   int threads = 0);

// Throws probe::Error (ErrorTopic::ExposureOrder) naming the first pair whose times contradict
// the images: "exposure times contradict the images: A (1/1024 s) is brighter than B (1 s)"
// (or "is as bright as" for frames of one brightness given different times).
ExposureCheck checkExposureOrder(const Bracket& bracket, const SensorLevels& levels,
                                 int threads = 0);

// Exposure ratios refined from the images through a known response (a linear camera, a saved
// curve): with g fixed, ln t_j follows from the frames' agreement, ln E_i + ln t_j = g(z_ij) on
// the well-exposed samples (a two-way weighted least squares, solved by alternating means; the
// reference frame, the middle exposure, keeps its time). A known curve also fixes the common
// power that a joint solve leaves to the nominal list (DebevecOptions::refineExposures), so
// here the ratios are determined by the data alone. Returns the refined exposures, one per image.
std::vector<double> refineExposuresWithCurve(const Bracket& bracket, const ResponseCurve& curve,
                                             const SensorLevels& levels);

}  // namespace probe
