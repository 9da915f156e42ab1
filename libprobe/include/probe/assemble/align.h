// Aligning a hand-held bracket by translation, with OpenCV's median threshold bitmaps (Ward's
// MTB, cv::AlignMTB). OpenCV's default exclusion band (+-4 codes around the median) lets noise
// decide the bitmaps of dark, flat frames (it shifts the darkest Memorial frames by about 62 px);
// here the band is derived from each frame's own noise, and a pair whose bitmaps are one-sided
// (the median on the black floor or on saturation) is searched in the window where both sides
// are represented, or else by phase correlation of log-intensity gradients (cv::phaseCorrelate);
// a frame nothing locates keeps its neighbour's shift and is reported as not measured.
#pragma once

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
std::vector<Shift> findShifts(const Bracket& bracket, const AlignOptions& options = {});
// Moves the images by the shifts (exposed borders are filled by clamping to the edge).
void applyShifts(Bracket& bracket, const std::vector<Shift>& shifts);

}  // namespace probe
