// Band-by-band decoding helpers shared by the image readers (image_io.cpp, exr_input.cpp).
#pragma once

#include <algorithm>
#include <cstddef>
#include <vector>

namespace probe::detail {

// Rows per band: about 16 MB of decoded data, in whole multiples of `unit` rows (a tile's or an
// OpenEXR chunk's height), at most the image's height.
inline int bandRows(std::size_t rowBytes, int unit, int height) {
  const std::size_t target = std::size_t{16} << 20;
  const int rows = static_cast<int>(
      std::clamp<std::size_t>(target / std::max<std::size_t>(rowBytes, 1), 1, 1 << 20));
  return std::min(std::max(1, rows / unit) * unit, height);
}

// Band [y0, y1) of an image of `rowSamples` samples a row: `v` grown to hold rows up to y1 within
// capacity reserved once for the whole image (reserved pages cost no memory until written, so
// memory follows the decoded rows), and where row y0 goes. An Image's PixelBuffer grows
// uninitialised: the decoder writes every sample of the band.
template <typename T, typename A>
T* growBand(std::vector<T, A>& v, std::size_t rowSamples, long y0, long y1) {
  v.resize(rowSamples * static_cast<std::size_t>(y1));
  return v.data() + rowSamples * static_cast<std::size_t>(y0);
}

}  // namespace probe::detail
