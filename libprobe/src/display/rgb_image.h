// Helpers the display twins share (bloom.cpp, lens.cpp): 3-channel RGB images in GL texture
// space (display/bloom.h's conventions).
#pragma once

#include <glm/vec3.hpp>
#include <string>

#include "probe/core/error.h"
#include "probe/core/image.h"

namespace probe::display::internal {

// Throws "<what>: needs a non-empty RGB image, got W x H with C channels".
inline void requireRgb(const Image& image, const char* what) {
  if (image.channels < 3 || image.width < 1 || image.height < 1)
    throw Error(std::string(what) + ": needs a non-empty RGB image, got " +
                std::to_string(image.width) + "x" + std::to_string(image.height) + " with " +
                std::to_string(image.channels) + " channels");
}

inline void store(Image& image, int x, int y, glm::vec3 v) {
  float* p = image.pixel(x, y);
  p[0] = v.r;
  p[1] = v.g;
  p[2] = v.b;
}

}  // namespace probe::display::internal
