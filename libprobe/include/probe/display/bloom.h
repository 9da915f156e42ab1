// Bloom: the CPU twin of the previewer's GPU bloom (shaders/lib/bloom.glsl). The filter is
// Jimenez's, "Next Generation Post Processing in Call of Duty: Advanced Warfare" (SIGGRAPH 2014):
// a 13-tap downsample chain and a 3x3 tent upsample chain, without the Karis average so that
// energy is conserved and a bright-pass image's energy comes out unchanged.
//
// Images are 3-channel RGB float; coordinates are GL texture space in texels: texel (i, j) covers
// [i, i+1) x [j, j+1), row j is image row j (no flip), and sampling is GL_LINEAR with
// GL_CLAMP_TO_EDGE.
#pragma once

#include <array>
#include <glm/vec3.hpp>
#include <vector>

#include "probe/core/image.h"

namespace probe::display {

// clamp(floor(log2(min(w, h))) - 3, 1, 8): the smallest level is about 8..16 texels.
int bloomLevelCount(int width, int height);
// Sizes of levels 1..N; each halves the previous one (integer division, at least 1).
std::vector<std::array<int, 2>> bloomLevelSizes(int width, int height);

// Hard luminance threshold, hue preserved: c * (L - threshold) / L above the threshold, 0 at or
// below it and for non-finite colour. Meant for threshold >= 0.
glm::vec3 brightPass(glm::vec3 c, float threshold);
Image brightPassImage(const Image& scene, float threshold);

// GL_LINEAR + GL_CLAMP_TO_EDGE at continuous texel position (x, y).
glm::vec3 sampleBilinear(const Image& image, float x, float y);

// Both compute the destination's first `columns` columns (all when negative) and leave the
// rest 0.
Image bloomDownsample(const Image& src, int dstWidth, int dstHeight, int columns = -1);
Image bloomUpsampleTent(const Image& coarse, int dstWidth, int dstHeight, int columns = -1);
// The split screen blooms its HDR side only, the first hdrWidth of width columns: the bright
// pass is 0 right of them, and the LDR side reads no bloom. The chain then computes only the
// first bloomSplitColumns(width, hdrWidth, levelWidth) columns of each level, the divider's
// place on the level, c = hdrWidth * levelWidth / width, rounded up, plus kBloomSplitMargin:
//  - the 13-tap chain carries light at most 2.5 texels of a level past c (each step reaches
//    (e + 3.5) / s - 0.5 from its source's last lit texel e, s >= 2 the scale), so every texel
//    left out is 0 exactly;
//  - the tent reads the coarser level at most 3 texels past its c, and the composite's bilinear
//    tap level 1 at most 1 past its c, so what they read is computed.
// All columns (levelWidth) when hdrWidth >= width or is negative.
constexpr int kBloomSplitMargin = 4;
int bloomSplitColumns(int width, int hdrWidth, int levelWidth);

// Levels 1..N of the downsample chain from a full-resolution bright-pass image; hdrWidth: the
// split screen's columns (bloomSplitColumns), -1 for all.
std::vector<Image> bloomPyramid(const Image& level0, int hdrWidth = -1);

// The bloom image at the scene's size; the renderer composites scene + intensity * bloom.
// hdrWidth < scene.width: the split screen's bloom (see bloomSplitColumns), 0 from column
// hdrWidth on, computed over the columns the renderer computes.
Image computeBloom(const Image& scene, float threshold, int hdrWidth = -1);

// Sum of one channel's values times the texel area, the area of a texel of a
// fullWidth x fullHeight image being 1: equal for every level of an energy-conserving chain.
double imageEnergy(const Image& image, int channel, int fullWidth, int fullHeight);

}  // namespace probe::display
