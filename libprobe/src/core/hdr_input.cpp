#include "hdr_input.h"

#include <stb_image.h>

#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <string>
#include <vector>

namespace probe::detail {
namespace fs = std::filesystem;
namespace {

// The header's text is at most this long in any file this reader takes (OpenImageIO's reader
// reads lines of up to 128 bytes; comments make real headers a few hundred bytes).
constexpr std::size_t kMaxHeader = 64 * 1024;

struct Header {
  int width = 0, height = 0;
  bool hasExposure = false;
  float exposure = 1;
};

// Reads and checks the header; false for anything this reader leaves to OpenImageIO.
bool readHeader(std::FILE* file, Header& h) {
  char line[1024];
  std::size_t total = 0;
  bool format = false;  // OpenImageIO refuses a file without its FORMAT line
  auto next = [&]() -> bool {
    if (!std::fgets(line, sizeof line, file)) return false;
    const std::size_t n = std::strlen(line);
    total += n;
    if (n == 0 || line[n - 1] != '\n' || total > kMaxHeader) return false;
    line[n - 1] = '\0';
    return true;
  };
  if (!next() || (std::strcmp(line, "#?RADIANCE") != 0 && std::strcmp(line, "#?RGBE") != 0))
    return false;
  for (;;) {
    if (!next()) return false;
    if (line[0] == '\0') break;  // the blank line that ends the variables
    if (line[0] == '#') continue;
    if (std::strcmp(line, "FORMAT=32-bit_rle_rgbe") == 0) {
      format = true;
      continue;
    }
    if (std::strncmp(line, "EXPOSURE=", 9) == 0 && !h.hasExposure) {
      char* end = nullptr;
      h.exposure = std::strtof(line + 9, &end);
      while (*end == ' ' || *end == '\t') ++end;
      if (end == line + 9 || *end != '\0') return false;
      h.hasExposure = true;
      continue;
    }
    return false;
  }
  if (!format || !next()) return false;
  char tail = 0;
  if (std::sscanf(line, "-Y %d +X %d%c", &h.height, &h.width, &tail) != 2) return false;
  return h.width > 0 && h.height > 0;
}

// Walks the pixel data as stb_image 2.27 will (stbi__hdr_load), without decoding it, and says
// what is wrong with it, if anything: data that ends early (past the end stb_image reads zeros:
// a flat file would decode black, a run-length one loop for ever on counts of 0) and a run-length
// count of 0 inside the data (stb_image skips it; OpenImageIO refuses the file, as it refuses a
// cut one). Empty when stb_image will decode every pixel from real data.
std::string checkPixelData(const unsigned char* p, std::size_t size, int width, int height) {
  const std::size_t w = static_cast<std::size_t>(width);
  std::size_t at = 0;
  auto flat = [&](std::size_t pixels) {
    return size - at >= pixels * 4 ? std::string() : std::string("the pixel data ends early");
  };
  if (width < 8 || width >= 32768) return flat(w * static_cast<std::size_t>(height));
  for (int y = 0; y < height; ++y) {
    if (size - at < 4) return "the pixel data ends early";
    if (p[at] != 2 || p[at + 1] != 2 || (p[at + 2] & 0x80) != 0)
      // Not run-length encoded: stb_image reads this and every later pixel flat.
      return flat((static_cast<std::size_t>(height) - static_cast<std::size_t>(y)) * w);
    if ((static_cast<std::size_t>(p[at + 2]) << 8 | p[at + 3]) != w)
      return "a scanline's length does not match the width";
    at += 4;
    for (int channel = 0; channel < 4; ++channel)
      for (std::size_t x = 0; x < w;) {
        if (at >= size) return "the pixel data ends early";
        std::size_t count = p[at++];
        const bool run = count > 128;
        if (run) count -= 128;
        if (count == 0 || count > w - x) return "bad run-length data";
        const std::size_t bytes = run ? 1 : count;
        if (size - at < bytes) return "the pixel data ends early";
        at += bytes;
        x += count;
      }
  }
  return {};
}

class HdrInput final : public oiio::Input {
 public:
  HdrInput(fs::path path, oiio::Spec spec) : path_(std::move(path)), spec_(std::move(spec)) {}
  ~HdrInput() override {
    if (pixels_) stbi_image_free(pixels_);
  }

  const oiio::Spec& spec() const override { return spec_; }

  bool readRows(int y0, int y1, PixelType type, void* out) override {
    if (y0 != next_ || y1 < y0 || y1 > spec_.height) {
      error_ = "rows " + std::to_string(y0) + " to " + std::to_string(y1) +
               " asked for out of order (the next is " + std::to_string(next_) + ")";
      return false;
    }
    if (type != PixelType::Float) {
      error_ = "Radiance pixels are read as float only";
      return false;
    }
    if (!pixels_ && !decode()) return false;
    const std::size_t row = static_cast<std::size_t>(spec_.width) * 3;
    std::memcpy(out, pixels_ + row * static_cast<std::size_t>(y0),
                row * static_cast<std::size_t>(y1 - y0) * sizeof(float));
    next_ = y1;
    return true;
  }

  std::string error() override { return error_.empty() ? std::string("unknown error") : error_; }

 private:
  bool decode() {
    std::vector<unsigned char> bytes;
    std::size_t dataStart = 0;
    if (!readFile(bytes, dataStart)) return fail("cannot read the file again to decode it");
    const std::string wrong = checkPixelData(bytes.data() + dataStart, bytes.size() - dataStart,
                                             spec_.width, spec_.height);
    if (!wrong.empty()) return fail(wrong + " (corrupt or truncated file?)");
    int w = 0, h = 0, channels = 0;
    pixels_ =
        stbi_loadf_from_memory(bytes.data(), static_cast<int>(bytes.size()), &w, &h, &channels, 3);
    if (!pixels_ || w != spec_.width || h != spec_.height) {
      const char* why = stbi_failure_reason();
      return fail(pixels_ ? std::string("the pixel data does not match the header")
                          : std::string("cannot decode the pixels: ") + (why ? why : ""));
    }
    return true;
  }

  // The whole file, and where its pixel data starts (after the resolution line).
  bool readFile(std::vector<unsigned char>& bytes, std::size_t& dataStart) const {
    std::FILE* file = std::fopen(path_.c_str(), "rb");
    if (!file) return false;
    bool ok = std::fseek(file, 0, SEEK_END) == 0;
    const long size = ok ? std::ftell(file) : -1;
    ok = ok && size > 0 && std::fseek(file, 0, SEEK_SET) == 0;
    if (ok) {
      bytes.resize(static_cast<std::size_t>(size));
      ok = std::fread(bytes.data(), 1, bytes.size(), file) == bytes.size();
    }
    std::fclose(file);
    if (!ok || bytes.size() > 0x7fffffffu) return false;
    // The variables end at the blank line; the resolution line follows it.
    const unsigned char* begin = bytes.data();
    const unsigned char* end = begin + bytes.size();
    const unsigned char twoNewlines[2] = {'\n', '\n'};
    const unsigned char* blank = std::search(begin, end, twoNewlines, twoNewlines + 2);
    if (blank == end) return false;
    const unsigned char* resolutionEnd = std::find(blank + 2, end, '\n');
    if (resolutionEnd == end) return false;
    dataStart = static_cast<std::size_t>(resolutionEnd + 1 - begin);
    return true;
  }

  bool fail(const std::string& message) {
    if (pixels_) stbi_image_free(pixels_);
    pixels_ = nullptr;
    error_ = message;
    next_ = -1;
    return false;
  }

  fs::path path_;
  oiio::Spec spec_;
  float* pixels_ = nullptr;  // stb_image's, RGB float, row 0 at the top
  int next_ = 0;
  std::string error_;
};

}  // namespace

std::unique_ptr<oiio::Input> openHdr(const fs::path& path) {
  std::FILE* file = std::fopen(path.c_str(), "rb");
  if (!file) return nullptr;
  Header h;
  const bool plain = readHeader(file, h);
  std::fclose(file);
  // What stb_image refuses to allocate (over 2^31 bytes) is left to OpenImageIO's checks.
  if (!plain ||
      static_cast<std::uint64_t>(h.width) * static_cast<std::uint64_t>(h.height) * 12 > 0x7fffffffu)
    return nullptr;
  oiio::Spec spec;
  spec.format = "hdr";
  spec.width = h.width;
  spec.height = h.height;
  spec.channels = 3;
  spec.channelNames = {"R", "G", "B"};
  spec.pixelType = PixelType::Float;
  spec.bitsPerSample = 32;
  // In OpenImageIO's order.
  spec.attributes.push_back({"oiio:ColorSpace", AttributeValue(std::string("linear"))});
  if (h.hasExposure) spec.attributes.push_back({"hdr:exposure", AttributeValue(h.exposure)});
  spec.attributes.push_back({"Orientation", AttributeValue(1)});
  return std::make_unique<HdrInput>(path, std::move(spec));
}

}  // namespace probe::detail
