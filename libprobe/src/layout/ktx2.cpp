#include "probe/layout/ktx2.h"

#include <Imath/half.h>

#include <algorithm>
#include <array>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <limits>
#include <system_error>

#include "../core/halves.h"
#include "probe/core/atomic_file.h"
#include "probe/core/error.h"

namespace probe {
namespace fs = std::filesystem;
namespace {

constexpr std::array<std::uint8_t, 12> kKtx2Identifier = {0xAB, 0x4B, 0x54, 0x58, 0x20, 0x32,
                                                          0x30, 0xBB, 0x0D, 0x0A, 0x1A, 0x0A};
constexpr std::uint32_t kVkR16G16B16A16Sfloat = 97;
constexpr std::uint32_t kVkR32G32B32A32Sfloat = 109;
constexpr std::uint32_t kVkR16G16Sfloat = 83;
constexpr std::uint32_t kVkR32G32Sfloat = 103;
constexpr float kHalfMax = 65504.0f;

void put32(std::vector<std::uint8_t>& b, std::uint32_t v) {
  for (int i = 0; i < 4; ++i) b.push_back(static_cast<std::uint8_t>(v >> (8 * i)));
}
void put64(std::vector<std::uint8_t>& b, std::uint64_t v) {
  for (int i = 0; i < 8; ++i) b.push_back(static_cast<std::uint8_t>(v >> (8 * i)));
}
void set64(std::vector<std::uint8_t>& b, std::size_t at, std::uint64_t v) {
  for (int i = 0; i < 8; ++i) b[at + i] = static_cast<std::uint8_t>(v >> (8 * i));
}
std::uint32_t get32(const std::uint8_t* p) {
  return p[0] | (p[1] << 8) | (p[2] << 16) | (static_cast<std::uint32_t>(p[3]) << 24);
}
std::uint64_t get64(const std::uint8_t* p) {
  return get32(p) | (static_cast<std::uint64_t>(get32(p + 4)) << 32);
}

// The basic data format descriptor of a 4-channel (RGBA) or 2-channel (RG) float format (the
// Khronos Data Format Specification's block for VK_FORMAT_R16G16B16A16_SFLOAT /
// R32G32B32A32_SFLOAT / R16G16_SFLOAT / R32G32_SFLOAT).
std::vector<std::uint8_t> dataFormatDescriptor(int bytesPerChannel, int channels = 4) {
  std::vector<std::uint8_t> d;
  const std::uint32_t blockSize = 24 + 16 * static_cast<std::uint32_t>(channels);
  put32(d, 4 + blockSize);           // dfdTotalSize
  put32(d, 0);                       // vendorId 0 (Khronos), descriptorType 0 (basic)
  put32(d, 2u | (blockSize << 16));  // versionNumber 2, descriptorBlockSize
  put32(d, 1u | (1u << 8) |
               (1u << 16));  // colorModel RGBSDA, primaries BT709, transfer linear, flags 0
  put32(d, 0);               // texelBlockDimension 1x1x1x1 (stored minus one)
  put32(d, static_cast<std::uint32_t>(channels * bytesPerChannel));  // bytesPlane0
  put32(d, 0);                                                       // bytesPlane4..7
  const std::array<std::uint32_t, 4> channelIds = {0, 1, 2, 15};     // R, G, B, A
  for (int s = 0; s < channels; ++s) {
    const std::uint32_t bits = 8u * bytesPerChannel;
    const std::uint32_t qualifiers = 0x80u | 0x40u;  // FLOAT | SIGNED
    put32(d, (s * bits) | ((bits - 1) << 16) | ((channelIds[s] | qualifiers) << 24));
    put32(d, 0);            // samplePosition 0,0,0,0
    put32(d, 0xBF800000u);  // sampleLower: -1.0f
    put32(d, 0x3F800000u);  // sampleUpper: 1.0f
  }
  return d;
}

void keyValue(std::vector<std::uint8_t>& b, const std::string& key, const std::string& value) {
  const std::uint32_t length = static_cast<std::uint32_t>(key.size() + 1 + value.size() + 1);
  put32(b, length);
  b.insert(b.end(), key.begin(), key.end());
  b.push_back(0);
  b.insert(b.end(), value.begin(), value.end());
  b.push_back(0);
  while (b.size() % 4) b.push_back(0);
}

// The key/value data: KTXorientation "rd", KTXwriter "probe" and the caller's pairs, sorted
// byte-wise by key as the specification requires; reserved, empty or repeated keys refused.
std::vector<std::uint8_t> keyValueData(
    const fs::path& path, const std::vector<std::pair<std::string, std::string>>& extra) {
  std::vector<std::pair<std::string, std::string>> pairs = {{"KTXorientation", "rd"},
                                                            {"KTXwriter", "probe"}};
  for (const auto& kv : extra) {
    if (kv.first.empty() || kv.first == "KTXorientation" || kv.first == "KTXwriter" ||
        kv.first.find('\0') != std::string::npos || kv.second.find('\0') != std::string::npos)
      throw Error(path, "KTX2 key '" + kv.first + "' cannot be written");
    pairs.push_back(kv);
  }
  std::sort(pairs.begin(), pairs.end());
  for (std::size_t i = 1; i < pairs.size(); ++i)
    if (pairs[i].first == pairs[i - 1].first)
      throw Error(path, "KTX2 key '" + pairs[i].first + "' given twice");
  std::vector<std::uint8_t> kvd;
  for (const auto& [key, value] : pairs) keyValue(kvd, key, value);
  return kvd;
}

// The 80-byte header, up to the level index: the data format descriptor and the key/value data
// are to follow that index (`levels` entries of 24 bytes) in this order, no supercompression.
std::vector<std::uint8_t> ktx2Head(std::uint32_t format, int typeSize, int width, int height,
                                   int faces, int levels, const std::vector<std::uint8_t>& dfd,
                                   const std::vector<std::uint8_t>& kvd) {
  std::vector<std::uint8_t> head(kKtx2Identifier.begin(), kKtx2Identifier.end());
  put32(head, format);
  put32(head, static_cast<std::uint32_t>(typeSize));
  put32(head, static_cast<std::uint32_t>(width));
  put32(head, static_cast<std::uint32_t>(height));
  put32(head, 0);  // pixelDepth
  put32(head, 0);  // layerCount
  put32(head, static_cast<std::uint32_t>(faces));
  put32(head, static_cast<std::uint32_t>(levels));
  put32(head, 0);  // supercompressionScheme
  const std::size_t dfdOffset = 80 + 24u * static_cast<std::size_t>(levels),
                    kvdOffset = dfdOffset + dfd.size();
  put32(head, static_cast<std::uint32_t>(dfdOffset));
  put32(head, static_cast<std::uint32_t>(dfd.size()));
  put32(head, static_cast<std::uint32_t>(kvdOffset));
  put32(head, static_cast<std::uint32_t>(kvd.size()));
  put64(head, 0);  // sgdByteOffset
  put64(head, 0);  // sgdByteLength
  return head;
}

// File samples (little-endian halves, or floats) into floats.
void decodeSamples(const std::vector<std::uint8_t>& raw, std::size_t channelBytes,
                   PixelBuffer& out) {
  if (channelBytes == 4) {
    std::memcpy(out.data(), raw.data(), raw.size());
    return;
  }
  for (std::size_t i = 0; i < out.size(); ++i) {
    half v;
    v.setBits(static_cast<std::uint16_t>(raw[2 * i] | (raw[2 * i + 1] << 8)));
    out[i] = v;
  }
}

// RGBA samples of one face, rows [y0, y1), as file samples: finite, within half's range when
// writing halves (counted when changed), alpha taken from the face or 1.
std::uint64_t rgbaChunk(const Image& face, std::size_t first, std::size_t count, float* out,
                        bool toHalfRange) {
  std::uint64_t clamped = 0;
  const int c = face.channels;
  const float limit = toHalfRange ? kHalfMax : std::numeric_limits<float>::max();
  for (std::size_t i = 0; i < count; ++i) {
    const float* p = face.pixels.data() + (first + i) * c;
    float* o = out + i * 4;
    for (int k = 0; k < 4; ++k) {
      float v = k < 3 ? p[c >= 3 ? k : 0] : (c == 4 || c == 2 ? p[c - 1] : 1.0f);
      if (!(v >= -limit && v <= limit)) {
        v = std::isnan(v) ? 0.0f : std::copysign(limit, v);
        ++clamped;
      }
      o[k] = v;
    }
  }
  return clamped;
}

void writeAll(const fs::path& path, std::FILE* f, const void* data, std::size_t bytes) {
  if (bytes && std::fwrite(data, 1, bytes, f) != bytes) {
    const int err = errno;
    std::fclose(f);
    throw Error(path, std::string("write failed: ") + std::strerror(err));
  }
}

}  // namespace

struct Ktx2Writer::State {
  fs::path path;
  std::unique_ptr<AtomicFile> out;
  std::FILE* file = nullptr;
  bool float32 = false;
  std::vector<int> sizes;  // per level, level 0 first
  std::vector<std::size_t> levelOffsets;
  std::size_t alignment = 8;
  std::size_t written = 0;
  int nextLevel = 0;  // file order: smallest level first
  int nextFace = 0;
  std::vector<float> chunk;
  std::vector<std::uint16_t> halves;
  WriteReport report;

  ~State() {
    if (file) std::fclose(file);
  }
};

namespace {

void openKtx2(Ktx2Writer::State& st, const fs::path& path, int size, bool float32, int levels,
              const std::vector<std::pair<std::string, std::string>>& extra = {}) {
  if (size <= 0) throw Error(path, "cannot write an empty cube map");
  st.path = path;
  st.float32 = float32;
  for (int l = 0; l < levels; ++l) st.sizes.push_back(std::max(1, size >> l));
  const int bytesPerChannel = float32 ? 4 : 2;
  const std::size_t texelBytes = 4u * bytesPerChannel;
  st.alignment = float32 ? 16 : 8;  // lcm(texel block size, 4)

  const std::vector<std::uint8_t> dfd = dataFormatDescriptor(bytesPerChannel);
  const std::vector<std::uint8_t> kvd = keyValueData(path, extra);
  std::vector<std::uint8_t> head = ktx2Head(float32 ? kVkR32G32B32A32Sfloat : kVkR16G16B16A16Sfloat,
                                            bytesPerChannel, size, size, 6, levels, dfd, kvd);
  const std::size_t levelIndexAt = head.size();
  for (int l = 0; l < levels; ++l) {
    put64(head, 0);
    put64(head, 0);
    put64(head, 0);
  }
  head.insert(head.end(), dfd.begin(), dfd.end());
  head.insert(head.end(), kvd.begin(), kvd.end());
  // Level data, smallest level first, each level aligned.
  std::size_t offset = head.size();
  st.levelOffsets.assign(levels, 0);
  for (int l = levels - 1; l >= 0; --l) {
    offset = (offset + st.alignment - 1) / st.alignment * st.alignment;
    st.levelOffsets[l] = offset;
    const std::size_t n = static_cast<std::size_t>(st.sizes[l]);
    const std::size_t bytes = 6 * texelBytes * n * n;
    set64(head, levelIndexAt + 24u * l, offset);
    set64(head, levelIndexAt + 24u * l + 8, bytes);
    set64(head, levelIndexAt + 24u * l + 16, bytes);
    offset += bytes;
  }
  st.out = std::make_unique<AtomicFile>(path);
  st.file = std::fopen(st.out->tempPath().c_str(), "wb");
  if (!st.file) throw Error(path, std::string("cannot write: ") + std::strerror(errno));
  writeAll(path, st.file, head.data(), head.size());
  st.written = head.size();
  st.nextLevel = levels - 1;
  // Faces go out in chunks through small buffers that stay in cache: no face-sized scratch.
  constexpr std::size_t kChunk = 16384;  // texels
  st.chunk.resize(kChunk * 4);
  st.halves.resize(kChunk * 4);
}

void writeKtx2Face(Ktx2Writer::State& st, const Image& face) {
  if (!st.file || st.nextLevel < 0) throw Error(st.path, "all faces are already written");
  const int n = st.sizes[st.nextLevel];
  if (face.width != n || face.height != n || face.channels < 1 || face.channels > 4)
    throw Error(st.path, "face is " + std::to_string(face.width) + " x " +
                             std::to_string(face.height) + ", expected " + std::to_string(n) +
                             " x " + std::to_string(n));
  if (st.nextFace == 0) {
    static const std::array<std::uint8_t, 16> zeros{};
    writeAll(st.path, st.file, zeros.data(), st.levelOffsets[st.nextLevel] - st.written);
    st.written = st.levelOffsets[st.nextLevel];
  }
  const std::size_t texels = face.pixelCount(), kChunk = st.chunk.size() / 4;
  for (std::size_t first = 0; first < texels; first += kChunk) {
    const std::size_t count = std::min(kChunk, texels - first);
    st.report.clampedSamples += rgbaChunk(face, first, count, st.chunk.data(), !st.float32);
    if (st.float32) {
      writeAll(st.path, st.file, st.chunk.data(), count * 4 * sizeof(float));
      st.written += count * 4 * sizeof(float);
    } else {
      detail::toHalves(st.chunk.data(), st.halves.data(), count * 4);
      writeAll(st.path, st.file, st.halves.data(), count * 4 * 2);
      st.written += count * 4 * 2;
    }
  }
  if (++st.nextFace == 6) {
    st.nextFace = 0;
    --st.nextLevel;
  }
}

WriteReport commitKtx2(Ktx2Writer::State& st) {
  if (st.nextLevel >= 0) throw Error(st.path, "cube map incomplete: not every face was written");
  std::FILE* f = st.file;
  st.file = nullptr;
  if (std::fclose(f) != 0)
    throw Error(st.path, std::string("write failed: ") + std::strerror(errno));
  st.out->commit();
  return st.report;
}

}  // namespace

Ktx2Writer::Ktx2Writer(const fs::path& path, int faceSize, bool float32)
    : state_(std::make_unique<State>()) {
  openKtx2(*state_, path, faceSize, float32, 1);
}
Ktx2Writer::~Ktx2Writer() = default;
void Ktx2Writer::writeFace(const Image& face) { writeKtx2Face(*state_, face); }
WriteReport Ktx2Writer::commit() { return commitKtx2(*state_); }

WriteReport writeKtx2Levels(const fs::path& path, const std::vector<Cubemap>& levels,
                            const Ktx2Options& options) {
  if (levels.empty() || levels[0].size <= 0) throw Error(path, "cannot write an empty cube map");
  for (std::size_t l = 0; l < levels.size(); ++l) {
    const int want = std::max(1, levels[0].size >> l);
    if (levels[l].size != want)
      throw Error(path,
                  "mip level " + std::to_string(l) + " is not " + std::to_string(want) + " texels");
    for (const Image& face : levels[l].faces)
      if (face.width != want || face.height != want)
        throw Error(path, "cube map faces do not match their level's size");
  }
  Ktx2Writer::State st;
  openKtx2(st, path, levels[0].size, options.float32, static_cast<int>(levels.size()),
           options.keyValues);
  for (int l = static_cast<int>(levels.size()) - 1; l >= 0; --l)
    for (const Image& face : levels[l].faces) writeKtx2Face(st, face);
  return commitKtx2(st);
}

WriteReport writeKtx2(const fs::path& path, const Cubemap& cube, const Ktx2Options& options,
                      int threads) {
  if (cube.size <= 0) throw Error(path, "cannot write an empty cube map");
  for (const Image& face : cube.faces)
    if (face.width != cube.size || face.height != cube.size)
      throw Error(path, "cube map faces do not match its size");
  // Level 0 is the caller's cube (not copied); the smaller levels are made here.
  std::vector<Cubemap> mips;
  if (options.mipmaps) {
    mips = cubemapMipChain(cube, threads);
    mips.erase(mips.begin());
  }
  std::vector<const Cubemap*> chain{&cube};
  for (const Cubemap& m : mips) chain.push_back(&m);
  Ktx2Writer::State st;
  openKtx2(st, path, cube.size, options.float32, static_cast<int>(chain.size()), options.keyValues);
  for (int l = static_cast<int>(chain.size()) - 1; l >= 0; --l)
    for (const Image& face : chain[l]->faces) writeKtx2Face(st, face);
  return commitKtx2(st);
}

WriteReport writeKtx2Table(const fs::path& path, const Image& table, const Ktx2Options& options) {
  if (table.width <= 0 || table.height <= 0 || table.channels < 2)
    throw Error(path, "cannot write an empty or one-channel table");
  const int bytesPerChannel = options.float32 ? 4 : 2;
  const std::vector<std::uint8_t> dfd = dataFormatDescriptor(bytesPerChannel, 2);
  const std::vector<std::uint8_t> kvd = keyValueData(path, options.keyValues);
  std::vector<std::uint8_t> head =
      ktx2Head(options.float32 ? kVkR32G32Sfloat : kVkR16G16Sfloat, bytesPerChannel, table.width,
               table.height, 1, 1, dfd, kvd);
  const std::size_t kvdOffset = 80 + 24 + dfd.size();
  const std::size_t alignment = options.float32 ? 8 : 4;  // lcm(texel block size, 4)
  const std::size_t dataOffset = (kvdOffset + kvd.size() + alignment - 1) / alignment * alignment;
  const std::size_t texels = table.pixelCount(), bytes = texels * 2 * bytesPerChannel;
  put64(head, dataOffset);
  put64(head, bytes);
  put64(head, bytes);
  head.insert(head.end(), dfd.begin(), dfd.end());
  head.insert(head.end(), kvd.begin(), kvd.end());
  head.resize(dataOffset, 0);
  WriteReport report;
  std::vector<float> rg(texels * 2);
  const float limit = options.float32 ? std::numeric_limits<float>::max() : kHalfMax;
  for (std::size_t i = 0; i < texels; ++i)
    for (int k = 0; k < 2; ++k) {
      float v = table.pixels[i * table.channels + k];
      if (!(v >= -limit && v <= limit)) {
        v = std::isnan(v) ? 0.0f : std::copysign(limit, v);
        ++report.clampedSamples;
      }
      rg[i * 2 + k] = v;
    }
  if (options.float32) {
    const auto* p = reinterpret_cast<const std::uint8_t*>(rg.data());
    head.insert(head.end(), p, p + bytes);
  } else {
    std::vector<std::uint16_t> halves(rg.size());
    detail::toHalves(rg.data(), halves.data(), rg.size());
    const auto* p = reinterpret_cast<const std::uint8_t*>(halves.data());
    head.insert(head.end(), p, p + bytes);
  }
  AtomicFile out(path);
  std::FILE* f = std::fopen(out.tempPath().c_str(), "wb");
  if (!f) throw Error(path, std::string("cannot write: ") + std::strerror(errno));
  writeAll(path, f, head.data(), head.size());
  if (std::fclose(f) != 0) throw Error(path, std::string("write failed: ") + std::strerror(errno));
  out.commit();
  return report;
}

bool isKtx2File(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  std::array<char, 12> id{};
  if (!in.read(id.data(), id.size())) return false;
  return std::memcmp(id.data(), kKtx2Identifier.data(), id.size()) == 0;
}

namespace {

struct Ktx2Layout {
  Ktx2Header header;
  std::uint64_t offset = 0;
};

Ktx2Layout checkKtx2(const fs::path& path, std::ifstream& in, const ReadLimits& limits) {
  std::error_code ec;
  if (!fs::exists(path, ec)) throw Error(path, "no such file");
  if (fs::is_directory(path, ec)) throw Error(path, "is a directory, not a KTX2 file");
  const std::uintmax_t fileSize = fs::file_size(path, ec);
  if (ec) throw Error(path, ec.message());
  in.open(path, std::ios::binary);
  if (!in) throw Error(path, "cannot open");
  std::array<std::uint8_t, 80> h{};
  if (fileSize < h.size() || !in.read(reinterpret_cast<char*>(h.data()), h.size()))
    throw Error(path, "truncated KTX2 header");
  if (std::memcmp(h.data(), kKtx2Identifier.data(), 12) != 0) throw Error(path, "not a KTX2 file");
  const std::uint32_t format = get32(&h[12]), width = get32(&h[20]), height = get32(&h[24]);
  const std::uint32_t depth = get32(&h[28]), layers = get32(&h[32]), faces = get32(&h[36]);
  const std::uint32_t levels = std::max<std::uint32_t>(1, get32(&h[40])), scheme = get32(&h[44]);
  const bool table = format == kVkR16G16Sfloat || format == kVkR32G32Sfloat;
  if (format != kVkR16G16B16A16Sfloat && format != kVkR32G32B32A32Sfloat && !table)
    throw Error(
        path,
        "KTX2 format " + std::to_string(format) +
            " is not supported (RGBA16F = 97 or RGBA32F = 109 cube maps, RG16F = 83 or RG32F = "
            "103 tables only)");
  if (scheme != 0) throw Error(path, "supercompressed KTX2 is not supported");
  if (table) {
    if (faces != 1 || depth != 0 || layers > 1 || levels != 1)
      throw Error(path, "an RG KTX2 must be one 2-D table (one face, one layer, one level)");
    if (width == 0 || height == 0) throw Error(path, "KTX2 table of no texels");
    if (static_cast<std::uint64_t>(width) * height > limits.maxPixels)
      throw Error(path, "KTX2 table of " + std::to_string(width) + " x " + std::to_string(height) +
                            " exceeds the pixel limit");
  } else {
    if (faces != 6 || depth != 0 || layers > 1)
      throw Error(path, "not a KTX2 cube map (one layer of six faces)");
    if (width == 0 || width != height) throw Error(path, "KTX2 cube faces must be square");
    if (static_cast<std::uint64_t>(width) * width * 6 > limits.maxPixels)
      throw Error(path, "KTX2 faces of " + std::to_string(width) + " x " + std::to_string(width) +
                            " exceed the pixel limit");
  }
  if (levels > 32) throw Error(path, "KTX2 claims " + std::to_string(levels) + " levels");
  std::array<std::uint8_t, 24> level0{};
  if (!in.read(reinterpret_cast<char*>(level0.data()), level0.size()))
    throw Error(path, "truncated KTX2 level index");
  const std::uint64_t offset = get64(&level0[0]), length = get64(&level0[8]);
  const std::size_t channelBytes =
      (format == kVkR16G16B16A16Sfloat || format == kVkR16G16Sfloat) ? 2 : 4;
  const std::uint64_t expected =
      table ? 1ull * width * height * 2 * channelBytes : 6ull * width * width * 4 * channelBytes;
  if (length != expected)
    throw Error(path, "KTX2 level 0 holds " + std::to_string(length) + " bytes, expected " +
                          std::to_string(expected));
  if (offset > fileSize || fileSize - offset < length)
    throw Error(path, "truncated KTX2 file (level 0 is cut off)");
  Ktx2Layout layout;
  // Key/value data: within the file and a megabyte, each entry inside it, keys NUL-terminated.
  const std::uint32_t kvdOffset = get32(&h[56]), kvdLength = get32(&h[60]);
  if (kvdLength > 0) {
    if (kvdLength > (1u << 20))
      throw Error(path, "KTX2 key/value data of " + std::to_string(kvdLength) + " bytes");
    if (kvdOffset > fileSize || fileSize - kvdOffset < kvdLength)
      throw Error(path, "truncated KTX2 key/value data");
    std::vector<char> kvd(kvdLength);
    const auto back = in.tellg();
    in.seekg(kvdOffset);
    if (!in.read(kvd.data(), kvdLength)) throw Error(path, "truncated KTX2 key/value data");
    in.seekg(back);
    std::size_t at = 0;
    while (at + 4 <= kvd.size()) {
      const std::uint32_t entryLength =
          get32(reinterpret_cast<const std::uint8_t*>(kvd.data() + at));
      at += 4;
      if (entryLength > kvd.size() - at)
        throw Error(path, "KTX2 key/value entry runs past its data");
      const std::string entry(kvd.data() + at, entryLength);
      const std::size_t nul = entry.find('\0');
      if (nul == std::string::npos || nul == 0)
        throw Error(path, "KTX2 key/value entry without a key");
      std::string value = entry.substr(nul + 1);
      if (!value.empty() && value.back() == '\0') value.pop_back();
      layout.header.keyValues.emplace_back(entry.substr(0, nul), value);
      at += std::min<std::size_t>(kvd.size() - at,
                                  (static_cast<std::size_t>(entryLength) + 3) / 4 * 4);
    }
  }
  layout.header.faceSize = static_cast<int>(width);
  layout.header.height = static_cast<int>(height);
  layout.header.levels = static_cast<int>(levels);
  layout.header.float32 = format == kVkR32G32B32A32Sfloat || format == kVkR32G32Sfloat;
  layout.header.table = table;
  layout.offset = offset;
  return layout;
}

}  // namespace

Ktx2Header readKtx2Header(const fs::path& path, const ReadLimits& limits) {
  std::ifstream in;
  return checkKtx2(path, in, limits).header;
}

Cubemap readKtx2(const fs::path& path, const ReadLimits& limits, Ktx2Header* header) {
  std::ifstream in;
  const Ktx2Layout layout = checkKtx2(path, in, limits);
  if (header) *header = layout.header;
  if (layout.header.table)
    throw Error(path, "is a KTX2 2-D table (an RG table such as probe dfg's), not a cube map");
  const std::uint64_t offset = layout.offset;
  const int width = layout.header.faceSize;
  const std::size_t channelBytes = layout.header.float32 ? 4 : 2;
  in.seekg(static_cast<std::streamoff>(offset));
  const int n = static_cast<int>(width);
  Cubemap cube(n, 4);
  std::vector<std::uint8_t> raw(static_cast<std::size_t>(n) * n * 4 * channelBytes);
  for (Image& face : cube.faces) {
    if (!in.read(reinterpret_cast<char*>(raw.data()), static_cast<std::streamsize>(raw.size())))
      throw Error(path, "truncated KTX2 face data");
    decodeSamples(raw, channelBytes, face.pixels);
  }
  return cube;
}

Image readKtx2Table(const fs::path& path, const ReadLimits& limits, Ktx2Header* header) {
  std::ifstream in;
  const Ktx2Layout layout = checkKtx2(path, in, limits);
  if (header) *header = layout.header;
  if (!layout.header.table) throw Error(path, "is a KTX2 cube map, not a 2-D table");
  const int w = layout.header.faceSize, h = layout.header.height;
  const std::size_t channelBytes = layout.header.float32 ? 4 : 2;
  in.seekg(static_cast<std::streamoff>(layout.offset));
  Image image(w, h, 2);
  image.channelNames = {"R", "G"};
  std::vector<std::uint8_t> raw(image.pixels.size() * channelBytes);
  if (!in.read(reinterpret_cast<char*>(raw.data()), static_cast<std::streamsize>(raw.size())))
    throw Error(path, "truncated KTX2 table data");
  decodeSamples(raw, channelBytes, image.pixels);
  return image;
}

}  // namespace probe
