// Floats to IEEE half bits, for the writers of half files (OpenEXR, KTX2): F16C where the CPU
// has it (8 at a time, round to nearest even), Imath's conversion otherwise; both give the
// same bits.
#pragma once

#include <cstddef>
#include <cstdint>

namespace probe::detail {

// n floats, already finite and within half's range (+-65504), to half bits.
void toHalves(const float* in, std::uint16_t* out, std::size_t n);

}  // namespace probe::detail
