// The split-sum DFG table (Karis 2013; the form Filament's cmgen writes): how much of the
// specular reflectance a GGX microfacet surface returns, as a scale A and a bias B of its F0, so
// that the split sum is prefiltered LD x (F0 A + B).
//
// For n.v = c and perceptual roughness r (alpha = r^2), single scattering, over the hemisphere of
// l (h the half vector):
//   A = integral of D V (1 - Fc) (n.l) dl,   B = integral of D V Fc (n.l) dl,
// V Smith's height-correlated GGX visibility 0.5 / (n.l sqrt(c^2 (1 - a2) + a2) + c sqrt((n.l)^2
// (1 - a2) + a2)), a2 = alpha^2, Fc = (1 - v.h)^5 (Schlick). Integrated over h as Karis and
// Filament sample it (h from D(h) (n.h), the term V 4 (n.l) (v.h) / (n.h)), but by a product
// midpoint rule rather than random or Hammersley points: in the sampling variable u (through
// u = 1 - (1 - w)^2, which takes out the 1 / (n.h) growth near the horizon) and in phi over exactly
// the arc where l lies above the horizon. At 1024 points per texel it is within 0.31 % of a direct
// 600 x 1200 quadrature over l at roughness 0.3 to 1 (prefilter_bench), where 1024 Hammersley
// points are 2.4 % off at grazing n.v. Single scattering: energy lost to multiple bounces at high
// roughness is not added back (multiply by 1 + F0 (1 / (A + B) - 1) for that, as Filament does).
//
// Table layout: column i holds n.v = (i + 0.5) / size, row j (the first row at the top) perceptual
// roughness (j + 0.5) / size; channel R is A, G is B (B channel 0).
#pragma once

#include <array>

#include "probe/core/image.h"

namespace probe {

// A and B at one point, by about `samples` points of the rule above (deterministic).
std::array<double, 2> dfgAt(double nDotV, double roughness, int samples = 1024);

// The whole table (3 channels: A, B, 0), parallel over rows. Throws probe::Error for a size
// outside 2..4096 or samples under 16.
Image dfgTable(int size = 128, int samples = 1024, int threads = 0);

}  // namespace probe
