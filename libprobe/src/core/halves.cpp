#include "halves.h"

#include <Imath/half.h>

#if defined(__x86_64__) || defined(__i386__)
#include <cpuid.h>
#include <immintrin.h>
#endif

namespace probe::detail {
namespace {

#if defined(__x86_64__) || defined(__i386__)
__attribute__((target("f16c,avx"))) void halvesF16c(const float* in, std::uint16_t* out,
                                                    std::size_t n) {
  std::size_t i = 0;
  for (; i + 8 <= n; i += 8)
    _mm_storeu_si128(reinterpret_cast<__m128i*>(out + i),
                     _mm256_cvtps_ph(_mm256_loadu_ps(in + i), _MM_FROUND_TO_NEAREST_INT));
  for (; i < n; ++i) out[i] = half(in[i]).bits();
}
// F16C is CPUID leaf 1, ECX bit 29 (<cpuid.h>: bit_F16C); AVX through the compiler's own check,
// which also asks whether the OS saves the YMM registers. Clang 14's __builtin_cpu_supports
// does not know "f16c", so the bit is read directly.
bool hasF16c() {
  unsigned eax = 0, ebx = 0, ecx = 0, edx = 0;
  if (!__get_cpuid(1, &eax, &ebx, &ecx, &edx)) return false;
  return (ecx & bit_F16C) != 0 && __builtin_cpu_supports("avx");
}
#endif

}  // namespace

void toHalves(const float* in, std::uint16_t* out, std::size_t n) {
#if defined(__x86_64__) || defined(__i386__)
  static const bool f16c = hasF16c();
  if (f16c) {
    halvesF16c(in, out, n);
    return;
  }
#endif
  for (std::size_t i = 0; i < n; ++i) out[i] = half(in[i]).bits();
}

}  // namespace probe::detail
