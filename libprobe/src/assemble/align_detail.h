// What the alignment's files share (align_shifts.cpp, align.cpp, warp.cpp; align.h is the
// public side): each frame's analysis, computed once for both stages, the chain of steps, the
// shifts that start the registration, and the distance between two transforms.
#pragma once

#include <cstddef>
#include <opencv2/core.hpp>
#include <utility>
#include <vector>

#include "probe/assemble/align.h"

namespace probe::detail {

// What both stages read of a frame, computed once: its 8-bit grey image (Rec. 601 weights on
// codes, as cv::cvtColor) and its noise in codes (the median absolute deviation from its 3 x 3
// median, as a Gaussian sigma).
struct FrameAnalysis {
  cv::Mat grey;
  double sigma = 0;
};
// Every frame's, on `threads` threads.
std::vector<FrameAnalysis> analyseFrames(const Bracket& bracket, int threads);

// The steps of a chain outwards from the middle exposure (neighbours in exposure share most
// structure): pairs (from, to) of positions in exposure order, the first step of each side from
// the middle, each later one from the frame the step before reached.
std::vector<std::pair<std::size_t, std::size_t>> chainSteps(std::size_t count);

// The shifts that start the registration: findShifts' on reduced frames (align_shifts.cpp says
// how), scaled back.
std::vector<Shift> coarseShifts(const Bracket& bracket, const std::vector<FrameAnalysis>& frames,
                                const AlignOptions& options, int threads);

// Whether a frame has structure of its own: its whole-frame bitmaps balanced, with its band.
bool hasStructure(const FrameAnalysis& frame, const AlignOptions& options);

// The largest distance over a 17 x 17 grid of the frame between where two transforms put a point.
double transformDistanceMax(const Homography& a, const Homography& b, int width, int height);

}  // namespace probe::detail
