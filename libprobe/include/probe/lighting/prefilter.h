// GGX (Trowbridge-Reitz) prefiltered specular cube maps for image-based lighting: the split-sum
// LD term of Karis 2013 with n = v = r.
//
// Level i of N holds, for perceptual roughness r_i = i / (N - 1) and alpha = r_i^2,
//   LD(R) = sum_l L(l) D(h) (n.l) w(l) / sum_l D(h) (n.l) w(l),   n = v = R, h = (R + l) / |R + l|,
// over the source's texels l with n.l > 0 (w: each texel's solid angle), D the GGX distribution
// alpha^2 / (pi ((n.h)^2 (alpha^2 - 1) + 1)^2). Level 0 (r = 0) is the source itself. Level i's
// faces are size >> i texels; the source's size must be a power of two.
//
// Method: the sums are over every source texel, but not texel by texel. The source is kept as a
// pyramid of texel groups (each level's texel the four of the level above), each group holding
// its solid angle, its radiance, the solid-angle and the luminance-weighted means of its
// directions and their spreads. For each output texel the pyramid is walked from its six top
// groups: a group wholly below R's horizon is skipped; a group is opened into its four while it
// is large against its distance from R or against the lobe (size > tolerance x max(2 sin(theta /
// 2), 1.29 alpha), 1.29 alpha being the angle where D falls to half), and while it straddles R's
// horizon holding more than 10x the sphere's mean luminance (a sun on the horizon, summed texel by
// texel as the brute force has it) and all it can add there (its luminance times D at its nearest
// point times its largest n.l) is over 1e-3 of what the texel has already summed from the groups
// above its horizon: a dim lamp on the horizon of a bright lobe is summed whole. An unopened group
// adds its radiance times the kernel at its luminance-weighted mean direction, corrected to second
// order by its spread (kernel + spread^2 x Laplacian / 4; across the horizon, where n.l is clipped,
// n.l is taken as normally spread about its mean and clipped). A group holding one bright texel (a
// sun) thus adds exactly what the texel adds, however far from R, so nothing bright in the kernel's
// long tail is lost and nothing is clamped; smooth groups add what their texels add to second
// order. Where the lobe is narrower than the source's texels the walk reaches single texels and the
// sum is the brute-force sum. The weights' sum is made the same way from the groups' solid angles
// and geometric means, so a uniform source stays exactly uniform. Every direction is a true 3-D
// direction, so there are no seams.
//
// The walk is shared: output texels go in tiles of 8 x 8 (fewer on smaller faces), and the
// pyramid is walked once per tile with every distance taken at the tile's nearest texel, so a
// group left whole is small enough for every texel of the tile. The groups wholly above every
// texel's horizon form one list, which each texel sums eight groups at a time with the kernel and
// its spread term in closed form (AVX2 where the processor has it); the groups straddling a
// texel's horizon that matter there (hot ones, and all of them for alpha >= 0.1, where the kernel
// at the horizon is over 4e-4 of its peak) are walked again texel by texel as above; the rest go
// in the list. Parallel over rows of tiles; the result does
// not depend on the thread count.
//
// Cost: about 1200 groups per texel at the finest filtered level (roughness 1/8), fewer with
// roughness (the report counts them); tests/unit/prefilter_test.cpp and prefilter_bench measure
// the error.
#pragma once

#include <array>
#include <vector>

#include "probe/layout/cubemap.h"

namespace probe {

struct PrefilterOptions {
  int levels = 0;          // 0: down to 1 x 1 (log2(size) + 1 levels)
  double tolerance = 0.4;  // a group is opened while its size is over this share of its distance
                           // (smaller: more exact and slower; prefilter_bench measures both)
};

struct PrefilterLevelReport {
  int size = 0;          // face edge
  double roughness = 0;  // perceptual (alpha = roughness^2)
  double milliseconds = 0;
  double groupsPerTexel = 0;  // pyramid groups visited per output texel
};

struct PrefilterReport {
  std::vector<PrefilterLevelReport> levels;
};

// The perceptual roughness of level i of n: i / (n - 1) (0 for a single level).
double prefilterRoughness(int level, int levels);

// The prefiltered chain, level 0 first (RGBA, alpha 1). Throws probe::Error for a face size that
// is not a power of two, under 3 channels, or more levels than the size allows.
// threads: probe/core/parallel.h; the result does not depend on it.
std::vector<Cubemap> prefilterGgx(const Cubemap& source, const PrefilterOptions& options = {},
                                  PrefilterReport* report = nullptr, int threads = 0);

// The brute-force LD at one direction (unit), every texel of `source` summed directly: the
// reference the tests and the benchmark compare with.
std::array<double, 3> prefilterReference(const Cubemap& source, double roughness,
                                         const Vec3& direction);

}  // namespace probe
