// ECC registration of one pair of frames (align.cpp's stage 2, align.h): each frame's pyramid of
// exposure-invariant gradient images, and the fit of one motion model between two of them, coarse
// to fine, by the enhanced correlation coefficient (Evangelidis and Psarakis).
#pragma once

#include <opencv2/core.hpp>
#include <vector>

#include "probe/assemble/align.h"
#include "probe/core/image.h"

namespace probe::detail {

// Pyramid level l's pixel coordinates (each level halves, cv::pyrDown) and full resolution's.
Homography levelToFull(int level);
Homography atLevel(const Homography& full, int level);
Homography atFull(const Homography& h, int level);

// The frame's exposure-invariant image: the gradient magnitude of the log of its luminance (on
// the 0..255 scale), per pyramid level. The log is offset by three noise sigmas so that the
// grain of a dark frame, which the log would otherwise magnify without bound, stays small.
// With it, per level, the mask of pixels away from clipping (any channel at the top code, grown
// by the reach of the Sobel kernel and a margin): the edge of a clipped area is where the code
// stopped, not an edge of the scene, and it lies elsewhere in the next exposure. ECC leaves the
// masked pixels of the frame it warps out of the correlation (zeroing them instead makes edges
// of its own, which pulled fits by pixels).
struct GradientPyramid {
  std::vector<cv::Mat> magnitude;
  std::vector<cv::Mat> unclipped;     // 255 where usable
  std::vector<cv::Mat> gradX, gradY;  // of the magnitude (central differences), for ECC
};
GradientPyramid gradientPyramid(const CodeImage& image, double sigma, int levels);

// Frame b at one level, packed for the sampling: value, the gradient (central differences, as
// ECC's own) and 1 where ECC may use it (the gradient is zeroed outside, as ECC pre-masks it).
struct EccSample {
  float value, gx, gy, usable;
};
struct EccBuffers {
  std::vector<EccSample> image;  // reused from fit to fit: fresh pages are slow to touch here
  int threads = 0;               // the fits' thread count (probe/core/parallel.h), the call's
};

// One ECC fit of `model`, from `h` (full-resolution coordinates), coarse to fine over levels
// top .. bottom; returns false when ECC does not converge. rho: the last level's correlation.
// `refining`: h is already this model's fit at the level above (else a simpler model's, or the
// MTB shift). train: the half of b's pixels to fit on (all when null).
bool fitEcc(const GradientPyramid& a, const GradientPyramid& b, MotionModel model, int top,
            int bottom, Homography& h, double& rho, EccBuffers& buffers, bool refining = false,
            const std::vector<cv::Mat>* train = nullptr);

}  // namespace probe::detail
