#include "file_prechecks.h"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <string>
#include <utility>
#include <vector>

#include "probe/core/error.h"

namespace probe::detail {
namespace fs = std::filesystem;
namespace {

// Small reads anywhere in a file through one window (16 KB by default): a walk over headers
// reads only the bytes around them.
class FileWindow {
 public:
  explicit FileWindow(const fs::path& path) : fd_(::open(path.c_str(), O_RDONLY | O_CLOEXEC)) {
    if (fd_ < 0) throw Error(path, std::string("cannot open: ") + std::strerror(errno));
    struct stat st {};
    if (::fstat(fd_, &st) == 0 && st.st_size > 0) size_ = static_cast<std::uint64_t>(st.st_size);
  }
  ~FileWindow() { ::close(fd_); }
  FileWindow(const FileWindow&) = delete;
  FileWindow& operator=(const FileWindow&) = delete;

  std::uint64_t size() const { return size_; }
  // How much a read outside the window loads: small for walks that jump far between reads.
  void setWindow(std::size_t bytes) { window_ = std::max<std::size_t>(bytes, 1); }
  // Bytes from `at` to the end of the file.
  std::uint64_t left(std::uint64_t at) const { return at < size_ ? size_ - at : 0; }

  // Copies n bytes at `at` into out; false when the file ends first.
  bool read(std::uint64_t at, void* out, std::size_t n) {
    if (n > left(at)) return false;
    auto* dst = static_cast<unsigned char*>(out);
    while (n > 0) {
      if (at < start_ || at >= start_ + length_) {
        buffer_.resize(window_);
        ssize_t got;
        do {
          got = ::pread(fd_, buffer_.data(), window_, static_cast<off_t>(at));
        } while (got < 0 && errno == EINTR);
        if (got <= 0) return false;
        start_ = at;
        length_ = static_cast<std::size_t>(got);
      }
      const std::size_t k =
          static_cast<std::size_t>(std::min<std::uint64_t>(n, start_ + length_ - at));
      std::memcpy(dst, buffer_.data() + (at - start_), k);
      dst += k;
      at += k;
      n -= k;
    }
    return true;
  }

 private:
  int fd_;
  std::size_t window_ = 16 << 10;
  std::uint64_t size_ = 0;
  std::vector<unsigned char> buffer_;
  std::uint64_t start_ = 0;
  std::size_t length_ = 0;
};

std::uint32_t le32(const unsigned char* b) {
  return b[0] | b[1] << 8 | b[2] << 16 | static_cast<std::uint32_t>(b[3]) << 24;
}
std::uint32_t be32(const unsigned char* b) {
  return static_cast<std::uint32_t>(b[0]) << 24 | b[1] << 16 | b[2] << 8 | b[3];
}
unsigned be16(const unsigned char* b) { return static_cast<unsigned>(b[0] << 8 | b[1]); }

std::string printable(const std::string& text) {
  std::string out;
  for (const unsigned char c : text) {
    if (c >= 0x20 && c < 0x7f) {
      out += static_cast<char>(c);
    } else {
      char hex[8];
      std::snprintf(hex, sizeof hex, "\\x%02x", c);
      out += hex;
    }
  }
  return out;
}

[[noreturn]] void hostile(const fs::path& path, const std::string& problem) {
  throw Error(path, problem + " (corrupt or hostile file?)");
}

// --- OpenEXR: magic, version, then headers of attributes (name\0 type\0 int32 size, value),
// each header ended by an empty name; a multi-part file's list of headers by an empty header.

struct ExrPart {
  bool tiled = false, deep = false;
  bool hasWindow = false, hasTiles = false;
  std::int64_t width = 0, height = 0;
  int compression = -1;
  std::uint64_t bytesPerPixel = 0;  // every channel as if unsampled: an upper bound
  std::uint64_t tileX = 0, tileY = 0;
  std::int64_t chunkCount = -1;
};

// Scan lines per chunk by OpenEXR compression code (ImfCompression.h): none, rle, zips, zip,
// piz, pxr24, b44, b44a, dwaa, dwab.
int exrLinesPerChunk(int compression) {
  static const int kLines[] = {1, 1, 1, 16, 32, 16, 32, 32, 32, 256};
  return compression >= 0 && compression < 10 ? kLines[compression] : 0;
}

// A NUL-terminated name of at most `maxLength` characters at `at`.
std::string exrName(const fs::path& path, FileWindow& file, std::uint64_t& at,
                    std::size_t maxLength) {
  std::string name;
  for (;;) {
    unsigned char c;
    if (!file.read(at, &c, 1))
      hostile(path, "OpenEXR header is cut short at byte " + std::to_string(at));
    ++at;
    if (c == 0) return name;
    if (name.size() == maxLength)
      hostile(path, "OpenEXR header name '" + printable(name) + "...' runs past " +
                        std::to_string(maxLength) + " characters");
    name += static_cast<char>(c);
  }
}

// OpenEXR reads some attribute types by their own layout, not by the size the header declares: a
// channel list up to its empty name, a preview as width x height x 4 bytes after its size, the
// fixed-size types as their size. Where the declared size differs, OpenEXR's reading and this
// walk would part ways (a chlist declared one byte short hid the rest of a header from the walk,
// and OpenEXR then allocated a 2 GB line buffer from it): such a header is refused.
void checkExrExtent(const fs::path& path, FileWindow& file, std::uint64_t at,
                    const std::string& name, const std::string& type, std::uint32_t size) {
  static const std::pair<const char*, std::uint32_t> kFixed[] = {
      {"box2i", 16},      {"box2f", 16},    {"v2i", 8},      {"v2f", 8},
      {"v2d", 16},        {"v3i", 12},      {"v3f", 12},     {"v3d", 24},
      {"m33f", 36},       {"m33d", 72},     {"m44f", 64},    {"m44d", 128},
      {"int", 4},         {"float", 4},     {"double", 8},   {"rational", 8},
      {"compression", 1}, {"lineOrder", 1}, {"envmap", 1},   {"deepImageState", 1},
      {"tiledesc", 9},    {"keycode", 28},  {"timecode", 8}, {"chromaticities", 32}};
  std::uint64_t extent = size;
  if (type == "chlist") {
    // Entries of name\0 and 16 bytes, then an empty name.
    extent = 0;
    for (;;) {
      unsigned char c;
      std::uint64_t nameLength = 0;
      do {
        if (!file.read(at + extent + nameLength, &c, 1))
          hostile(path, "OpenEXR channel list runs past the end of the file");
        ++nameLength;
      } while (c != 0 && nameLength <= 256);
      if (c != 0) hostile(path, "OpenEXR channel list has a name longer than 255 characters");
      extent += nameLength;
      if (nameLength == 1) break;  // the empty name ends the list
      extent += 16;
      if (extent > size) break;  // already past its declared size: refused below
    }
  } else if (type == "preview") {
    unsigned char b[8];
    if (size < 8 || !file.read(at, b, 8))
      hostile(path, "OpenEXR preview attribute '" + printable(name) + "' of " +
                        std::to_string(size) + " bytes is shorter than its 8-byte size");
    extent = 8 + 4 * static_cast<std::uint64_t>(le32(b)) * le32(b + 4);
  } else {
    for (const auto& [fixedType, bytes] : kFixed)
      if (type == fixedType) extent = bytes;
  }
  if (extent != size)
    hostile(path, "OpenEXR header attribute '" + printable(name) + "' (" + printable(type) +
                      ") declares " + std::to_string(size) + " bytes, but its value takes " +
                      std::to_string(extent));
}

// The value of an attribute probe needs for its estimates, read when its type and size are as
// OpenEXR writes them (anything else is left to OpenEXR to refuse).
void readExrValue(FileWindow& file, std::uint64_t at, const std::string& name,
                  const std::string& type, std::uint32_t size, ExrPart& part) {
  unsigned char b[16];
  if (name == "dataWindow" && type == "box2i" && size == 16 && file.read(at, b, 16)) {
    const auto v = [&](int i) {
      return static_cast<std::int64_t>(static_cast<std::int32_t>(le32(b + 4 * i)));
    };
    part.width = v(2) - v(0) + 1;
    part.height = v(3) - v(1) + 1;
    part.hasWindow = true;
  } else if (name == "compression" && type == "compression" && size == 1 && file.read(at, b, 1)) {
    part.compression = b[0];
  } else if (name == "tiles" && type == "tiledesc" && size == 9 && file.read(at, b, 9)) {
    part.tileX = le32(b);
    part.tileY = le32(b + 4);
    part.hasTiles = true;
  } else if (name == "chunkCount" && type == "int" && size == 4 && file.read(at, b, 4)) {
    part.chunkCount = static_cast<std::int32_t>(le32(b));
  } else if (name == "type" && type == "string" && size < 16) {
    char text[16] = {};
    if (!file.read(at, text, size)) return;
    const std::string value(text, size);
    part.tiled = value == "tiledimage" || value == "deeptile";
    part.deep = value == "deepscanline" || value == "deeptile";
  } else if (name == "channels" && type == "chlist" && size <= (1u << 20)) {
    // Entries: name\0, int32 pixel type, uint8 pLinear, 3 reserved, int32 x and y sampling.
    std::vector<unsigned char> list(size);
    if (!file.read(at, list.data(), size)) return;
    std::size_t i = 0;
    while (i < list.size() && list[i] != 0) {
      while (i < list.size() && list[i] != 0) ++i;
      if (list.size() - i < 17) return;
      const std::uint32_t pixelType = le32(list.data() + i + 1);
      part.bytesPerPixel += pixelType == 1 ? 2 : 4;  // HALF, else UINT or FLOAT
      i += 17;
    }
  }
}

void precheckExr(const fs::path& path, FileWindow& file, const ReadLimits& limits) {
  unsigned char head[8];
  if (!file.read(0, head, 8)) return;
  const std::uint32_t version = le32(head + 4);
  const bool multipart = (version & 0x1000) != 0;
  const std::size_t maxName = (version & 0x400) ? 255 : 31;
  std::uint64_t at = 8;
  std::vector<ExrPart> parts;
  for (;;) {
    if (multipart) {
      unsigned char c;
      if (file.read(at, &c, 1) && c == 0) {
        ++at;  // the empty header that ends the list
        break;
      }
    }
    ExrPart part;
    part.tiled = !multipart && (version & 0x200) != 0;
    part.deep = !multipart && (version & 0x800) != 0;
    for (;;) {
      const std::string name = exrName(path, file, at, maxName);
      if (name.empty()) break;
      const std::string type = exrName(path, file, at, maxName);
      unsigned char b[4];
      if (!file.read(at, b, 4))
        hostile(path, "OpenEXR header is cut short at byte " + std::to_string(at));
      at += 4;
      const std::uint32_t size = le32(b);
      if (size > 0x7fffffffu || size > file.left(at)) {
        hostile(path, "OpenEXR header attribute '" + printable(name) + "' (" + printable(type) +
                          ") claims " + std::to_string(static_cast<std::int32_t>(size)) +
                          " bytes, but only " + std::to_string(file.left(at)) +
                          " remain in the file");
      }
      checkExrExtent(path, file, at, name, type, size);
      readExrValue(file, at, name, type, size, part);
      at += size;
    }
    parts.push_back(part);
    if (!multipart) break;
  }

  // What OpenEXR sets up per part from these headers before reading a pixel: a chunk offset
  // table (8 bytes a chunk, stored in the file right after the headers; zero-filled in memory),
  // and line or tile buffers of (scan lines per chunk or a tile's size) x the window's width.
  // (In double: a hostile header's products pass 2^64.)
  double tableBytes = 0;
  const double left = static_cast<double>(file.left(at));
  for (const ExrPart& part : parts) {
    if (!part.hasWindow || part.width <= 0 || part.height <= 0) continue;  // OpenEXR refuses these
    const double w = static_cast<double>(part.width), h = static_cast<double>(part.height);
    const double pixelBytes = static_cast<double>(part.bytesPerPixel);
    double chunks = 0, buffer = 0;
    if (part.tiled) {
      if (!part.hasTiles || part.tileX == 0 || part.tileY == 0) continue;
      const double tx = static_cast<double>(part.tileX), ty = static_cast<double>(part.tileY);
      chunks = std::ceil(w / tx) * std::ceil(h / ty);  // level 0 only: a lower bound on all levels
      buffer = tx * ty * pixelBytes;
    } else {
      const int lines = exrLinesPerChunk(part.compression);
      if (lines == 0) continue;
      chunks = std::ceil(h / lines);
      buffer = w * pixelBytes * lines;
    }
    if (part.chunkCount >= 0) chunks = std::max(chunks, static_cast<double>(part.chunkCount));
    tableBytes += 8 * chunks;
    char text[240];
    if (tableBytes > left) {
      std::snprintf(
          text, sizeof text,
          "OpenEXR header's data window (%lld x %lld) needs a table of %.0f chunk offsets "
          "(8 bytes each), but only %.0f bytes remain in the file",
          static_cast<long long>(part.width), static_cast<long long>(part.height), chunks, left);
      hostile(path, text);
    }
    if (!part.deep && buffer > static_cast<double>(limits.maxBytes)) {
      const std::string what =
          part.tiled ? std::to_string(part.tileX) + " x " + std::to_string(part.tileY) + " tile"
                     : std::to_string(part.width) + "-pixel-wide band of scan lines";
      std::snprintf(text, sizeof text,
                    "OpenEXR's decoding buffer for a %s would take %.2f GiB, more than the memory "
                    "budget of %.2f GiB",
                    what.c_str(), buffer / (1u << 30),
                    static_cast<double>(limits.maxBytes) / (1u << 30));
      hostile(path, text);
    }
  }
}

// --- PNG: signature, then chunks of length (4, big-endian), type (4), data, CRC (4).
void precheckPng(const fs::path& path, FileWindow& file) {
  file.setWindow(64);  // one chunk header a read: pixel data is skipped, never read
  std::uint64_t at = 8;
  unsigned char b[8];
  while (file.read(at, b, 8)) {
    const std::uint32_t length = be32(b);
    const std::string type(reinterpret_cast<const char*>(b + 4), 4);
    at += 8;
    if (length > 0x7fffffffu) {
      hostile(path, "PNG chunk '" + printable(type) + "' claims " + std::to_string(length) +
                        " bytes, more than PNG's limit of 2^31 - 1");
    }
    if (length > file.left(at)) {
      // Cut-short pixel data is streamed, never allocated whole: the decoder reports it.
      if (type == "IDAT") return;
      hostile(path, "PNG chunk '" + printable(type) + "' claims " + std::to_string(length) +
                        " bytes, but only " + std::to_string(file.left(at)) +
                        " remain in the file");
    }
    if (type == "IEND") return;
    at += std::uint64_t{length} + 4;
  }
}

// --- JPEG: markers up to the first scan. OpenImageIO 2.4.7 decodes an APP13 segment that
// starts "Photoshop 3.0\0" as: "8BIM", a 16-bit resource type (1028: IPTC), 4 bytes it skips, a
// 16-bit size, then that many bytes of IPTC records (0x1C, 2 or 1, tag, 16-bit size, data),
// none checked against the segment; and an APP1 "Exif\0\0" segment as Exif at its length - 6.
// It tells the segments apart with strcmp on their data (see below).
void precheckJpegSegment(const fs::path& path, FileWindow& file, unsigned marker, std::uint64_t at,
                         std::size_t length) {
  static const char kPhotoshop[] = "Photoshop 3.0";  // with its NUL: 14 bytes
  if (marker == 0xE1 || marker == 0xE2 || marker == 0xED) {
    // OpenImageIO 2.4.7 compares the start of every APP1, APP2 and APP13 segment with "Exif",
    // the XMP namespace, "ICC_PROFILE" and "Photoshop 3.0" through strcmp: a segment with no NUL
    // in it (every real identifier ends with one) is read as a C string past its end.
    bool terminated = false;
    unsigned char chunk[4096];
    for (std::size_t done = 0; done < length && !terminated;) {
      const std::size_t k = std::min(length - done, sizeof chunk);
      if (!file.read(at + done, chunk, k)) return;
      terminated = std::memchr(chunk, 0, k) != nullptr;
      done += k;
    }
    if (!terminated)
      hostile(path, "JPEG APP" + std::to_string(marker - 0xE0) + " segment of " +
                        std::to_string(length) + " bytes has no NUL-terminated identifier");
  }
  unsigned char b[26];
  const std::size_t n = std::min(length, sizeof b);
  if (!file.read(at, b, n)) return;
  if (marker == 0xE1 && n >= 5 && std::memcmp(b, "Exif", 5) == 0 && length < 6) {
    hostile(path, "JPEG APP1 Exif segment of " + std::to_string(length) +
                      " bytes is shorter than its 6-byte header");
  }
  // An ICC profile chunk: "ICC_PROFILE\0", its sequence number and count, then the data at
  // length - 14, which OpenImageIO takes unsigned.
  if (marker == 0xE2 && n >= 12 && std::memcmp(b, "ICC_PROFILE", 12) == 0 && length < 14) {
    hostile(path, "JPEG APP2 ICC profile segment of " + std::to_string(length) +
                      " bytes is shorter than its 14-byte header");
  }
  if (marker != 0xED || n < sizeof kPhotoshop || std::memcmp(b, kPhotoshop, sizeof kPhotoshop) != 0)
    return;
  if (length < sizeof b) {
    hostile(path, "JPEG APP13 Photoshop segment of " + std::to_string(length) +
                      " bytes is shorter than the 26-byte IPTC header OpenImageIO reads");
  }
  if (std::memcmp(b + 14, "8BIM", 4) != 0 || be16(b + 18) != 1028) return;
  const std::size_t iptc = be16(b + 24);
  if (iptc > length - sizeof b) {
    hostile(path, "JPEG APP13 IPTC block claims " + std::to_string(iptc) +
                      " bytes, but its segment holds only " + std::to_string(length - sizeof b));
  }
  // The records, as OpenImageIO walks them: each must end within the block.
  std::uint64_t record = at + sizeof b;
  std::size_t left = iptc;
  unsigned char r[5];
  while (left >= 5 && file.read(record, r, 5) && r[0] == 0x1c && (r[1] == 0x02 || r[1] == 0x01)) {
    const std::size_t size = be16(r + 3);
    if (size > left - 5) {
      hostile(path, "JPEG APP13 IPTC record " + std::to_string(r[2]) + " claims " +
                        std::to_string(size) + " bytes, but its block holds only " +
                        std::to_string(left - 5));
    }
    record += 5 + size;
    left -= 5 + size;
  }
}

void precheckJpeg(const fs::path& path, FileWindow& file) {
  std::uint64_t at = 2;
  unsigned char c;
  for (;;) {
    // As libjpeg finds the next marker: bytes up to 0xFF are skipped, then fill bytes 0xFF;
    // 0xFF 0x00 is not a marker.
    do {
      if (!file.read(at++, &c, 1)) return;
    } while (c != 0xFF);
    do {
      if (!file.read(at++, &c, 1)) return;
    } while (c == 0xFF);
    if (c == 0x00) continue;
    if (c == 0xDA || c == 0xD9) return;  // start of scan, end of image: the metadata is behind
    if (c == 0x01 || c == 0xD8 || (c >= 0xD0 && c <= 0xD7)) continue;  // markers without length
    unsigned char b[2];
    if (!file.read(at, b, 2)) return;
    const std::size_t length = be16(b);
    // A length under 2 is a bogus length word: libjpeg reads no data for it and looks for the
    // next marker right after it, so the walk goes on there (a fuzzed file hid an APP13 segment
    // without a NUL behind an APP0 of length 0). A segment longer than the file is cut short by
    // libjpeg's end-of-file marker: nothing behind it is read.
    if (length < 2) {
      at += 2;
      continue;
    }
    if (length - 2 > file.left(at + 2)) return;
    precheckJpegSegment(path, file, c, at + 2, length - 2);
    at += length;
  }
}

}  // namespace

void precheckImageFile(const fs::path& path, const ReadLimits& limits) {
  FileWindow file(path);
  unsigned char magic[8];
  if (!file.read(0, magic, sizeof magic)) return;
  if (le32(magic) == 20000630) {
    precheckExr(path, file, limits);
  } else if (std::memcmp(magic, "\x89PNG\r\n\x1a\n", 8) == 0) {
    precheckPng(path, file);
  } else if (magic[0] == 0xFF && magic[1] == 0xD8) {
    precheckJpeg(path, file);
  }
}

}  // namespace probe::detail
