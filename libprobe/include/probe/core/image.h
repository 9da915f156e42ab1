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
#include <memory>
#include <new>
#include <string>
#include <type_traits>
#include <utility>
#include <vector>

#include "probe/core/attributes.h"

namespace probe {

// std::allocator, except that a vector's resize() leaves new elements default-initialised (for
// float: not written), so a buffer that a decoder, a resampler or a copy is about to fill is not
// first cleared: clearing 100 MB of a 4096 x 2048 RGB float image was 10 % of a conversion. A
// vector of it is filled only where asked (resize(n, value), assign). Image's own constructor
// still zero-fills.
template <class T>
struct DefaultInitAllocator : std::allocator<T> {
  template <class U>
  struct rebind {
    using other = DefaultInitAllocator<U>;
  };
  DefaultInitAllocator() = default;
  template <class U>
  DefaultInitAllocator(const DefaultInitAllocator<U>&) noexcept {}
  template <class U>
  void construct(U* p) noexcept(std::is_nothrow_default_constructible_v<U>) {
    ::new (static_cast<void*>(p)) U;
  }
  template <class U, class... Args>
  void construct(U* p, Args&&... args) {
    ::new (static_cast<void*>(p)) U(std::forward<Args>(args)...);
  }
};
// An image's samples: a std::vector<float> whose resize() does not clear.
using PixelBuffer = std::vector<float, DefaultInitAllocator<float>>;

struct Image {
  int width = 0;
  int height = 0;
  int channels = 0;
  PixelBuffer pixels;
  std::vector<std::string> channelNames;  // "R", "G", "B", "A", ... (defaults from the count)
  Attributes attributes;                  // metadata to carry into written files

  Image() = default;
  // Zero-filled image; channel names default to R,G,B,A / Y / Y,A.
  Image(int width, int height, int channels);
  // The same, its samples not written: for a caller that writes every one of them.
  static Image uninitialised(int width, int height, int channels);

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
  std::vector<uint16_t> codes;  // 0 .. maxCode(); empty when packed
  // An 8-bit image may hold its codes one byte per sample instead (`codes` empty): half the
  // memory, which on a bracket of nine 12 MP JPEGs is 324 MB (readCodeImage with
  // CodeStorage::Compact; loadBracket reads so). Read them through visitCodes.
  std::vector<uint8_t> bytes;
  std::vector<std::string> channelNames;
  Attributes attributes;
  int alphaChannel = -1;  // the channel that holds alpha (coverage), -1 for none
  // Decoded from a lossy format (JPEG): round a clipped area its codes ring a few levels under the
  // clip (a clipped lamp reads 248..255, not 255), so they are not measurements there.
  bool lossy = false;

  CodeImage() = default;
  CodeImage(int width, int height, int channels, int bitsPerSample);

  uint16_t maxCode() const noexcept { return static_cast<uint16_t>((1u << bitsPerSample) - 1u); }
  std::size_t pixelCount() const noexcept {
    return static_cast<std::size_t>(width) * static_cast<std::size_t>(height);
  }
  bool empty() const noexcept { return codes.empty() && bytes.empty(); }
  bool packed() const noexcept { return codes.empty() && !bytes.empty(); }
  std::size_t sampleCount() const noexcept { return packed() ? bytes.size() : codes.size(); }
  // The code of sample i (pixel i / channels, channel i % channels), in either storage.
  uint16_t code(std::size_t i) const noexcept { return packed() ? bytes[i] : codes[i]; }

  // Wide storage only (assert): tests and the simulator build images this way.
  uint16_t* pixel(int x, int y) noexcept {
    assert(!packed());
    assert(x >= 0 && x < width && y >= 0 && y < height);
    return codes.data() + (static_cast<std::size_t>(y) * width + x) * channels;
  }
  const uint16_t* pixel(int x, int y) const noexcept {
    assert(!packed());
    assert(x >= 0 && x < width && y >= 0 && y < height);
    return codes.data() + (static_cast<std::size_t>(y) * width + x) * channels;
  }
  uint16_t at(int x, int y, int c) const noexcept {
    return code((static_cast<std::size_t>(y) * width + x) * channels + c);
  }
};

// Calls f with a pointer to the image's codes as stored: const uint8_t* when packed, else const
// uint16_t*; hot loops are written once as a generic lambda and compiled for both.
template <typename F>
decltype(auto) visitCodes(const CodeImage& image, F&& f) {
  if (image.packed()) return f(static_cast<const uint8_t*>(image.bytes.data()));
  return f(static_cast<const uint16_t*>(image.codes.data()));
}
template <typename F>
decltype(auto) visitCodes(CodeImage& image, F&& f) {
  if (image.packed()) return f(image.bytes.data());
  return f(image.codes.data());
}

// Default channel names for a channel count: Y; Y,A; R,G,B; R,G,B,A; then C4, C5, ...
std::vector<std::string> defaultChannelNames(int channels);

}  // namespace probe
