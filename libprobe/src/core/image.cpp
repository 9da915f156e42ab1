#include "probe/core/image.h"

#include <algorithm>
#include <cassert>

#include "bulk_memory.h"

namespace probe {

std::vector<std::string> defaultChannelNames(int channels) {
  switch (channels) {
    case 1:
      return {"Y"};
    case 2:
      return {"Y", "A"};
    case 3:
      return {"R", "G", "B"};
    case 4:
      return {"R", "G", "B", "A"};
    default:
      break;
  }
  std::vector<std::string> names = {"R", "G", "B", "A"};
  for (int c = 4; c < channels; ++c) names.push_back("C" + std::to_string(c));
  return names;
}

Image::Image(int w, int h, int c) : Image(uninitialised(w, h, c)) {
  std::fill(pixels.begin(), pixels.end(), 0.0f);
}

Image Image::uninitialised(int w, int h, int c) {
  assert(w >= 0 && h >= 0 && c >= 0);
  Image image;
  image.width = w;
  image.height = h;
  image.channels = c;
  image.channelNames = defaultChannelNames(c);
  detail::resizeBulk(image.pixels, static_cast<std::size_t>(w) * static_cast<std::size_t>(h) * c);
  return image;
}

CodeImage::CodeImage(int w, int h, int c, int bits)
    : width(w),
      height(h),
      channels(c),
      bitsPerSample(bits),
      codes(static_cast<std::size_t>(w) * static_cast<std::size_t>(h) * c, 0),
      channelNames(defaultChannelNames(c)) {
  assert(w >= 0 && h >= 0 && c >= 0);
  assert(bits == 8 || bits == 16);
}

}  // namespace probe
