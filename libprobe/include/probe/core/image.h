// The two pixel containers everything else passes around.
//
//   Image      scene-linear float pixels, as read from HDR files or produced by a merge.
//   CodeImage  integer code values exactly as an LDR file stores them (8 or 16 bit): no colour
//              conversion, no premultiplication, no rescaling. Response recovery needs them
//              untouched.
//
// Both are interleaved, row-major, top row first, with `channels` samples per pixel.
#pragma once

#include <cassert>
#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

#include "probe/core/attributes.h"

namespace probe {

struct Image {
  int width = 0;
  int height = 0;
  int channels = 0;
  std::vector<float> pixels;
  std::vector<std::string> channelNames;  // "R", "G", "B", "A", ... (defaults from the count)
  Attributes attributes;                  // metadata to carry into written files

  Image() = default;
  // Zero-filled image; channel names default to R,G,B,A / Y / Y,A.
  Image(int width, int height, int channels);

  std::size_t pixelCount() const noexcept {
    return static_cast<std::size_t>(width) * static_cast<std::size_t>(height);
  }
  bool empty() const noexcept { return pixels.empty(); }

  float* pixel(int x, int y) noexcept {
    assert(x >= 0 && x < width && y >= 0 && y < height);
    return pixels.data() + (static_cast<std::size_t>(y) * width + x) * channels;
  }
  const float* pixel(int x, int y) const noexcept {
    assert(x >= 0 && x < width && y >= 0 && y < height);
    return pixels.data() + (static_cast<std::size_t>(y) * width + x) * channels;
  }
  float& at(int x, int y, int c) noexcept { return pixel(x, y)[c]; }
  float at(int x, int y, int c) const noexcept { return pixel(x, y)[c]; }
};

struct CodeImage {
  int width = 0;
  int height = 0;
  int channels = 0;
  int bitsPerSample = 8;        // 8 or 16
  std::vector<uint16_t> codes;  // 0 .. maxCode()
  std::vector<std::string> channelNames;
  Attributes attributes;
  int alphaChannel = -1;  // the channel that holds alpha (coverage), -1 for none

  CodeImage() = default;
  CodeImage(int width, int height, int channels, int bitsPerSample);

  uint16_t maxCode() const noexcept { return static_cast<uint16_t>((1u << bitsPerSample) - 1u); }
  std::size_t pixelCount() const noexcept {
    return static_cast<std::size_t>(width) * static_cast<std::size_t>(height);
  }
  bool empty() const noexcept { return codes.empty(); }

  uint16_t* pixel(int x, int y) noexcept {
    assert(x >= 0 && x < width && y >= 0 && y < height);
    return codes.data() + (static_cast<std::size_t>(y) * width + x) * channels;
  }
  const uint16_t* pixel(int x, int y) const noexcept {
    assert(x >= 0 && x < width && y >= 0 && y < height);
    return codes.data() + (static_cast<std::size_t>(y) * width + x) * channels;
  }
  uint16_t at(int x, int y, int c) const noexcept { return pixel(x, y)[c]; }
};

// Default channel names for a channel count: Y; Y,A; R,G,B; R,G,B,A; then C4, C5, ...
std::vector<std::string> defaultChannelNames(int channels);

}  // namespace probe
