// AVX2 + FMA path for the most common conversion: eight texels of a cube face (one tile row)
// from a lat-long with one bilinear tap each. Same arithmetic as LatLongSource::sample (the
// same atan2 polynomial, the same clamping), eight lanes at a time; a group that touches the
// rows past a pole returns false and is done by the scalar code. Chosen at run time when the CPU
// has AVX2 and FMA.
#pragma once

#if defined(__x86_64__)
#include <immintrin.h>

#include "samplers.h"

namespace probe::detail {

inline bool cpuHasAvx2Fma() {
  static const bool has = __builtin_cpu_supports("avx2") && __builtin_cpu_supports("fma");
  return has;
}

__attribute__((target("avx2,fma"))) inline __m256 atan2x8(__m256 y, __m256 x) {
  const __m256 sign = _mm256_set1_ps(-0.0f);
  const __m256 ax = _mm256_andnot_ps(sign, x), ay = _mm256_andnot_ps(sign, y);
  const __m256 mx = _mm256_max_ps(ax, ay), mn = _mm256_min_ps(ax, ay);
  const __m256 safe = _mm256_max_ps(mx, _mm256_set1_ps(1e-30f));
  const __m256 a = _mm256_div_ps(mn, safe);
  const __m256 s = _mm256_mul_ps(a, a);
  __m256 r = _mm256_set1_ps(-0.01172120f);
  r = _mm256_fmadd_ps(r, s, _mm256_set1_ps(0.05265332f));
  r = _mm256_fmadd_ps(r, s, _mm256_set1_ps(-0.11643287f));
  r = _mm256_fmadd_ps(r, s, _mm256_set1_ps(0.19354346f));
  r = _mm256_fmadd_ps(r, s, _mm256_set1_ps(-0.33262347f));
  r = _mm256_fmadd_ps(r, s, _mm256_set1_ps(0.99997726f));
  r = _mm256_mul_ps(r, a);
  r = _mm256_blendv_ps(r, _mm256_sub_ps(_mm256_set1_ps(0.5f * kPiF), r),
                       _mm256_cmp_ps(ay, ax, _CMP_GT_OQ));
  r = _mm256_blendv_ps(r, _mm256_sub_ps(_mm256_set1_ps(kPiF), r),
                       _mm256_cmp_ps(x, _mm256_setzero_ps(), _CMP_LT_OQ));
  return _mm256_or_ps(r, _mm256_and_ps(y, sign));  // copysign(r, y)
}

// Eight texels (x0 .. x0+7, row y) of a face target; `out` points at texel x0 (RGBA).
template <class Dst>
__attribute__((target("avx2,fma"))) bool latLongTap8(const LatLongSource& src, const Dst& dst,
                                                     const float* m, bool identity, int x0, int y,
                                                     float* out) {
  alignas(32) float dx[8], dy[8], dz[8];
  for (int i = 0; i < 8; ++i) {
    glm::vec3 d;
    dst.dir(x0 + i + 0.5f, y + 0.5f, d);
    dx[i] = d.x;
    dy[i] = d.y;
    dz[i] = d.z;
  }
  __m256 vx = _mm256_load_ps(dx), vy = _mm256_load_ps(dy), vz = _mm256_load_ps(dz);
  if (!identity) {
    const __m256 rx = _mm256_fmadd_ps(
        _mm256_set1_ps(m[0]), vx,
        _mm256_fmadd_ps(_mm256_set1_ps(m[1]), vy, _mm256_mul_ps(_mm256_set1_ps(m[2]), vz)));
    const __m256 ry = _mm256_fmadd_ps(
        _mm256_set1_ps(m[3]), vx,
        _mm256_fmadd_ps(_mm256_set1_ps(m[4]), vy, _mm256_mul_ps(_mm256_set1_ps(m[5]), vz)));
    const __m256 rz = _mm256_fmadd_ps(
        _mm256_set1_ps(m[6]), vx,
        _mm256_fmadd_ps(_mm256_set1_ps(m[7]), vy, _mm256_mul_ps(_mm256_set1_ps(m[8]), vz)));
    vx = rx;
    vy = ry;
    vz = rz;
  }
  const __m256 sign = _mm256_set1_ps(-0.0f);
  const __m256 lon = atan2x8(vx, _mm256_xor_ps(vz, sign));
  const __m256 rho = _mm256_sqrt_ps(_mm256_fmadd_ps(vx, vx, _mm256_mul_ps(vz, vz)));
  const __m256 lat = atan2x8(vy, rho);
  const __m256 w = _mm256_set1_ps(static_cast<float>(src.w)),
               h = _mm256_set1_ps(static_cast<float>(src.h));
  const __m256 half = _mm256_set1_ps(0.5f);
  __m256 X = _mm256_mul_ps(_mm256_fmadd_ps(lon, _mm256_set1_ps(0.5f / kPiF), half), w);
  __m256 Y = _mm256_mul_ps(_mm256_fnmadd_ps(lat, _mm256_set1_ps(1 / kPiF), half), h);
  X = _mm256_min_ps(_mm256_max_ps(X, _mm256_setzero_ps()), w);
  Y = _mm256_min_ps(_mm256_max_ps(Y, _mm256_setzero_ps()), h);
  const __m256 fx = _mm256_sub_ps(X, half), fy = _mm256_sub_ps(Y, half);
  const __m256 one = _mm256_set1_ps(1.0f);
  const __m256i ione = _mm256_set1_epi32(1);
  __m256i ix0 = _mm256_sub_epi32(_mm256_cvttps_epi32(_mm256_add_ps(fx, one)), ione);
  const __m256i iy0 = _mm256_sub_epi32(_mm256_cvttps_epi32(_mm256_add_ps(fy, one)), ione);
  const __m256 tx = _mm256_sub_ps(fx, _mm256_cvtepi32_ps(ix0));
  const __m256 ty = _mm256_sub_ps(fy, _mm256_cvtepi32_ps(iy0));
  const __m256i iy1 = _mm256_add_epi32(iy0, ione);
  // Past a pole: leave the group to the scalar code.
  const __m256i below = _mm256_cmpgt_epi32(_mm256_setzero_si256(), iy0);
  const __m256i above = _mm256_cmpgt_epi32(iy1, _mm256_set1_epi32(src.h - 1));
  if (!_mm256_testz_si256(_mm256_or_si256(below, above), _mm256_or_si256(below, above)))
    return false;
  const __m256i iw = _mm256_set1_epi32(src.w);
  __m256i ix1 = _mm256_add_epi32(ix0, ione);
  ix0 =
      _mm256_add_epi32(ix0, _mm256_and_si256(_mm256_cmpgt_epi32(_mm256_setzero_si256(), ix0), iw));
  ix1 = _mm256_sub_epi32(
      ix1, _mm256_and_si256(_mm256_cmpgt_epi32(ix1, _mm256_set1_epi32(src.w - 1)), iw));
  const __m256i ic = _mm256_set1_epi32(src.c);
  const __m256i row0 = _mm256_mullo_epi32(iy0, _mm256_mullo_epi32(iw, ic));
  const __m256i row1 = _mm256_add_epi32(row0, _mm256_mullo_epi32(iw, ic));
  const __m256i c0 = _mm256_mullo_epi32(ix0, ic), c1 = _mm256_mullo_epi32(ix1, ic);
  const __m256i i00 = _mm256_add_epi32(row0, c0), i10 = _mm256_add_epi32(row0, c1);
  const __m256i i01 = _mm256_add_epi32(row1, c0), i11 = _mm256_add_epi32(row1, c1);
  const __m256 w00 = _mm256_mul_ps(_mm256_sub_ps(one, tx), _mm256_sub_ps(one, ty));
  const __m256 w10 = _mm256_mul_ps(tx, _mm256_sub_ps(one, ty));
  const __m256 w01 = _mm256_mul_ps(_mm256_sub_ps(one, tx), ty);
  const __m256 w11 = _mm256_mul_ps(tx, ty);
  alignas(32) float channel[3][8];
  for (int k = 0; k < 3; ++k) {
    const float* base = src.p + k;
    __m256 v = _mm256_mul_ps(w00, _mm256_i32gather_ps(base, i00, 4));
    v = _mm256_fmadd_ps(w10, _mm256_i32gather_ps(base, i10, 4), v);
    v = _mm256_fmadd_ps(w01, _mm256_i32gather_ps(base, i01, 4), v);
    v = _mm256_fmadd_ps(w11, _mm256_i32gather_ps(base, i11, 4), v);
    _mm256_store_ps(channel[k], _mm256_min_ps(v, _mm256_set1_ps(kFloatMax)));  // as finiteMax
  }
  for (int i = 0; i < 8; ++i) {
    out[4 * i] = channel[0][i];
    out[4 * i + 1] = channel[1][i];
    out[4 * i + 2] = channel[2][i];
    out[4 * i + 3] = 1.0f;
  }
  return true;
}

}  // namespace probe::detail
#endif
