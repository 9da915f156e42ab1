// Shared by the libFuzzer targets in this folder: the library's promises as checks, and a
// private scratch folder for the readers that take file names.
//
// Promises checked on every input:
//  - every exception the library throws is probe::Error (anything else aborts: libFuzzer
//    reports it as a crash with the stack of the abort);
//  - resampled output holds no NaN, Inf or negative sample (InvalidPixels::Clamp, the default);
//  - memory stays bounded: left to libFuzzer's -rss_limit_mb / -malloc_limit_mb (scripts/fuzz.sh).
#pragma once
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <exception>
#include <filesystem>
#include <fstream>
#include <string>
#include <string_view>
#include <typeinfo>
#include <vector>

#include "probe/core/error.h"
#include "probe/core/image.h"
#include "probe/core/image_io.h"

namespace probe::fuzz {

// Runs `body`; probe::Error is an accepted outcome, any other exception a broken promise.
template <class F>
void expectOnlyProbeErrors(const char* what, F&& body) {
  try {
    body();
  } catch (const probe::Error&) {
    // the documented failure
  } catch (const std::exception& e) {
    std::fprintf(stderr, "%s threw %s, not probe::Error: %s\n", what, typeid(e).name(), e.what());
    std::abort();
  } catch (...) {
    std::fprintf(stderr, "%s threw a non-std exception\n", what);
    std::abort();
  }
}

// A folder of this process's own, removed at exit. /dev/shm when there is one (no disk I/O).
inline const std::filesystem::path& scratchDir() {
  static const std::filesystem::path dir = [] {
    std::error_code ec;
    std::filesystem::path base = std::filesystem::is_directory("/dev/shm", ec)
                                     ? std::filesystem::path("/dev/shm")
                                     : std::filesystem::temp_directory_path();
    std::string templ = (base / "probe-fuzz-XXXXXX").string();
    if (!mkdtemp(templ.data())) {
      std::perror("mkdtemp");
      std::abort();
    }
    static std::filesystem::path made = templ;
    std::atexit([] {
      std::error_code e;
      std::filesystem::remove_all(made, e);
    });
    return made;
  }();
  return dir;
}

inline std::filesystem::path writeScratch(const std::string& name, const std::uint8_t* data,
                                          std::size_t size) {
  std::filesystem::path p = scratchDir() / name;
  std::ofstream out(p, std::ios::binary | std::ios::trunc);
  out.write(reinterpret_cast<const char*>(data), static_cast<std::streamsize>(size));
  out.close();
  if (!out) {
    std::fprintf(stderr, "cannot write %s\n", p.c_str());
    std::abort();
  }
  return p;
}

// The read limits the readers run under: the library's defaults, with the decoded-pixel budget
// (ReadLimits::maxBytes) at 1 GiB so that a file claiming more is refused rather than reserved:
// libFuzzer's -malloc_limit_mb=2048 counts reserved bytes too.
inline probe::ReadLimits readLimits() {
  probe::ReadLimits limits;
  limits.maxBytes = std::uint64_t{1} << 30;
  return limits;
}

inline void checkImageShape(const char* what, const Image& image) {
  if (image.width < 0 || image.height < 0 || image.channels < 0 ||
      image.pixels.size() != image.pixelCount() * static_cast<std::size_t>(image.channels)) {
    std::fprintf(stderr, "%s: %d x %d x %d image holds %zu samples\n", what, image.width,
                 image.height, image.channels, image.pixels.size());
    std::abort();
  }
}

// Converted output: finite and non-negative everywhere (the Clamp policy's promise).
inline void checkValidPixels(const char* what, const Image& image) {
  checkImageShape(what, image);
  for (std::size_t i = 0; i < image.pixels.size(); ++i) {
    const float v = image.pixels[i];
    if (!std::isfinite(v) || v < 0) {
      const std::size_t px = i / static_cast<std::size_t>(image.channels);
      std::fprintf(stderr, "%s: sample %g at (%zu, %zu) channel %zu of a %d x %d image\n", what,
                   static_cast<double>(v), px % static_cast<std::size_t>(image.width),
                   px / static_cast<std::size_t>(image.width),
                   i % static_cast<std::size_t>(image.channels), image.width, image.height);
      std::abort();
    }
  }
}

// Reads fixed-size fields off the front of the input; zeros once it runs out.
class ByteReader {
 public:
  ByteReader(const std::uint8_t* data, std::size_t size) : data_(data), size_(size) {}
  std::uint8_t u8() { return pos_ < size_ ? data_[pos_++] : 0; }
  std::uint16_t u16() {
    const std::uint16_t lo = u8();
    return static_cast<std::uint16_t>(lo | (u8() << 8));
  }
  float f32() { return fromBits<float, std::uint32_t>(); }
  double f64() { return fromBits<double, std::uint64_t>(); }
  // `n` bytes (fewer at the end).
  std::string_view bytes(std::size_t n) {
    n = std::min(n, size_ - pos_);
    std::string_view s(reinterpret_cast<const char*>(data_ + pos_), n);
    pos_ += n;
    return s;
  }
  std::string_view rest() { return bytes(size_ - pos_); }
  std::size_t remaining() const { return size_ - pos_; }

 private:
  // sizeof(T) little-endian bytes taken as T's bit pattern.
  template <typename T, typename Bits>
  T fromBits() {
    static_assert(sizeof(T) == sizeof(Bits));
    Bits bits = 0;
    for (std::size_t i = 0; i < sizeof(Bits); ++i) bits |= static_cast<Bits>(u8()) << (8 * i);
    T v;
    std::memcpy(&v, &bits, sizeof v);
    return v;
  }

  const std::uint8_t* data_;
  std::size_t size_;
  std::size_t pos_ = 0;
};

}  // namespace probe::fuzz
