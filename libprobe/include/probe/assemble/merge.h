// Merging a bracket into one scene-linear radiance map through a response curve.
//
// Per pixel, an exposure counts only when every channel is strictly between the black and
// saturation levels (so a pixel clipped in one channel never turns magenta). The merge is a
// weighted mean of ln E = g(z) - ln t over the counting exposures, with Debevec's hat weight
// between the levels found in the data (zero at both). A pixel no exposure measures takes the
// shortest exposure's value when it is saturated there (a lower bound), else the longest one's. A
// pixel clipped in every exposure whose channels are all clipped or measured only in the top band
// (the top 5 % of the levels' range, hat weight <= 0.1) is a neutral lower bound: each channel the
// largest of the bounds; one with other channels measured under the top band keeps those, and its
// bounding channels share one bound, the largest of the bounds and the measured values (never under
// a measured channel). Frames with coverage masks (Bracket::coverage) count only where they cover
// the pixel, and motion masks (Merger's `motion`) scale a frame's weight down to leaving it out;
// a pixel that no frame covers is 0 in every channel (the output has no alpha) and counted.
// Elsewhere output is finite and positive, in units of the curve's gauge divided by the exposures'
// units (seconds unless EXIF gave more).
#pragma once

#include <cstdint>
#include <memory>
#include <vector>

#include "probe/assemble/bracket.h"
#include "probe/assemble/response.h"
#include "probe/core/image.h"

namespace probe {

struct MergeReport {
  std::uint64_t saturatedEverywhere = 0;  // pixels given the shortest exposure's lower bound
  std::uint64_t darkEverywhere = 0;       // pixels given the longest exposure's value
  // Pixels clipped in every exposure whose every channel is clipped or measured only in the top
  // band (a lamp's core): given a neutral lower bound, the largest channel's, in each channel.
  std::uint64_t neutralLowerBounds = 0;
  // Pixels clipped in every exposure in some channels and measured in others: the clipped
  // channels given one lower bound, their largest or the largest measured channel's if that is
  // above it.
  std::uint64_t sharedLowerBounds = 0;
  std::uint64_t uncovered = 0;  // pixels no frame covers (alpha masks): written as 0
};

// The merge a band of rows at a time, for a writer that streams the result: `probe assemble`
// merges each band of the output as it writes it, so the float image (144 MB for 12 MP) is never
// held. mergeExposures is this over every row. Keeps references to its arguments, which must
// outlive it.
class Merger {
 public:
  // motion: motion masks (deghost.h: detectMotion), none (empty) or one per image, each empty or
  // one byte per pixel: the image's merge weight is scaled by 1 - mask / 255, and at 255 the image
  // counts as not covering the pixel (Bracket::coverage), for the fallbacks too.
  // exposures: the images' relative exposures to merge with in place of bracket.exposures (one per
  // image: AssembleResult::exposures, refined from the images); empty: the bracket's.
  // threads: merge()'s, over the rows (probe/core/parallel.h); the result does not depend on it.
  // Throws probe::Error as mergeExposures does (curve, masks or exposures that do not match the
  // bracket).
  Merger(const Bracket& bracket, const ResponseCurve& curve, const SensorLevels& levels,
         const FrameMasks& motion = {}, const std::vector<double>& exposures = {}, int threads = 0);
  ~Merger();
  Merger(const Merger&) = delete;
  Merger& operator=(const Merger&) = delete;

  int width() const noexcept;
  int height() const noexcept;
  int channels() const noexcept;
  // Rows [y0, y1) into out, (y1 - y0) rows of width * channels floats, in parallel over the rows
  // (on the constructor's threads). Rows may come in any order; merge each once for report() to
  // count it once.
  void merge(int y0, int y1, float* out);
  // The counts over the rows merged so far.
  MergeReport report() const;

 private:
  struct State;
  std::unique_ptr<State> state_;
};

// A Merger over every row, at the bracket's exposures.
Image mergeExposures(const Bracket& bracket, const ResponseCurve& curve, const SensorLevels& levels,
                     const FrameMasks& motion = {}, MergeReport* report = nullptr, int threads = 0);

}  // namespace probe
