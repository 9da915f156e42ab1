// Spherical harmonics of a probe's radiance, and of the irradiance it casts (Ramamoorthi &
// Hanrahan 2001), with the basis written down.
//
// Basis: real spherical harmonics of the unit direction (x, y, z) in the toolkit's convention
// (+Y up, forward -Z), in the order (l, m) = (0,0), (1,-1), (1,0), (1,1), (2,-2), (2,-1), (2,0),
// (2,1), (2,2):
//   0.282095; 0.488603 y; 0.488603 z; 0.488603 x; 1.092548 xy; 1.092548 yz;
//   0.315392 (3 z^2 - 1); 1.092548 xz; 0.546274 (x^2 - y^2)
// (orthonormal over the sphere: the integral of Y_i Y_j is 1 for i = j, else 0). `bands` is l + 1
// for the highest l: 1 (1 coefficient), 2 (4) or 3 (9).
//
// Radiance coefficients L_lm = integral of L(d) Y_lm(d) over the sphere, summed over the cube
// map's texels with their solid angles, so that L(d) ~ sum L_lm Y_lm(d).
// Irradiance coefficients E_lm = A_l L_lm, A_0 = pi, A_1 = 2 pi / 3, A_2 = pi / 4: the irradiance
// on a surface of normal n, E(n) = integral of L(l) max(n.l, 0) dl ~ sum E_lm Y_lm(n). A white
// Lambertian surface then reflects E(n) / pi.
#pragma once

#include <array>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "probe/layout/cubemap.h"

namespace probe {

struct SphericalHarmonics {
  int bands = 3;
  std::vector<std::array<double, 3>> coefficients;  // RGB per basis function, in the order above
};

// The basis functions at unit direction d (bands^2 values). Throws probe::Error for bands
// outside 1..3.
std::vector<double> shBasis(int bands, const Vec3& d);

// The radiance's coefficients from a cube map (its first three channels), or from a lat-long's
// own pixels (each pixel its direction and solid angle, directions.h; what `probe sh` does for a
// lat-long, so no resampling comes between the file and its coefficients).
SphericalHarmonics projectSh(const Cubemap& cube, int bands = 3, int threads = 0);
SphericalHarmonics projectShLatLong(const Image& latlong, int bands = 3, int threads = 0);

// Irradiance coefficients from radiance coefficients (E_lm = A_l L_lm).
SphericalHarmonics irradianceSh(const SphericalHarmonics& radiance);

// The function the coefficients stand for, at unit direction d.
std::array<double, 3> evaluateSh(const SphericalHarmonics& sh, const Vec3& d);

// Irradiance over normal n summed directly over every texel of `cube`: E(n) = sum L(l) max(n.l, 0)
// w(l). The reference the SH irradiance is measured against, and what `probe prefilter
// --irradiance` writes (divided by pi).
std::array<double, 3> directIrradiance(const Cubemap& cube, const Vec3& n);

// The diffuse cube map: each texel E(n) / pi from directIrradiance over `source` (RGBA, alpha 1).
Cubemap irradianceCube(const Cubemap& source, int size, int threads = 0);

// Windowing against ringing (Sloan, "Stupid Spherical Harmonics Tricks", 2008): each band l of n
// scaled by a factor that falls to the cut-off, so a function made of a few bright lights rings
// less (no or smaller negative lobes) at the price of blurring it. Hann: (1 + cos(pi l / n)) / 2;
// Lanczos: sinc(l / n) = sin(pi l / n) / (pi l / n); None: 1. prefilter_bench measures each on the
// irradiance against the direct sum.
enum class ShWindow { None, Hann, Lanczos };
std::string_view shWindowName(ShWindow w);  // "none", "hann", "lanczos"
std::optional<ShWindow> parseShWindow(std::string_view name);
double shWindowFactor(ShWindow w, int l, int bands);
SphericalHarmonics windowSh(const SphericalHarmonics& sh, ShWindow w);

// {"bands": 3, "radiance": [[r,g,b], ...], "irradiance": [[r,g,b], ...]}, numbers to 7
// significant digits.
std::string shJson(const SphericalHarmonics& radiance, const SphericalHarmonics& irradiance);

}  // namespace probe
