// KTX2 files read back with a parser written here from the KTX 2.0 specification (not the
// library's reader): header, index, data format descriptor, key/value data, level layout, face
// order and the half-float texels themselves.
#include "probe/layout/ktx2.h"

#include <Imath/half.h>
#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>
#include <cstring>
#include <fstream>
#include <map>
#include <string>
#include <vector>

#include "probe/core/error.h"
#include "probe/layout/convert.h"
#include "support/temp_dir.h"

namespace probe {
namespace {

std::vector<std::uint8_t> slurp(const std::filesystem::path& path) {
  std::ifstream in(path, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

struct Reader {
  const std::vector<std::uint8_t>& b;
  std::uint32_t u32(std::size_t at) const {
    std::uint32_t v;
    std::memcpy(&v, b.data() + at, 4);  // the file is little-endian, as is this machine
    return v;
  }
  std::uint64_t u64(std::size_t at) const {
    std::uint64_t v;
    std::memcpy(&v, b.data() + at, 8);
    return v;
  }
  float half16(std::size_t at) const {
    half h;
    h.setBits(static_cast<std::uint16_t>(b[at] | (b[at + 1] << 8)));
    return h;
  }
};

struct Ktx2File {
  std::uint32_t vkFormat, typeSize, width, height, depth, layers, faces, levels, scheme;
  std::uint32_t dfdOffset, dfdLength, kvdOffset, kvdLength;
  std::vector<std::array<std::uint64_t, 3>> levelIndex;
  std::map<std::string, std::string> keyValues;
};

Ktx2File parse(const std::vector<std::uint8_t>& bytes) {
  const std::uint8_t id[12] = {0xAB, 'K', 'T', 'X', ' ', '2', '0', 0xBB, '\r', '\n', 0x1A, '\n'};
  EXPECT_GE(bytes.size(), 80u);
  EXPECT_EQ(std::memcmp(bytes.data(), id, 12), 0) << "file identifier";
  Reader r{bytes};
  Ktx2File f{};
  f.vkFormat = r.u32(12);
  f.typeSize = r.u32(16);
  f.width = r.u32(20);
  f.height = r.u32(24);
  f.depth = r.u32(28);
  f.layers = r.u32(32);
  f.faces = r.u32(36);
  f.levels = r.u32(40);
  f.scheme = r.u32(44);
  f.dfdOffset = r.u32(48);
  f.dfdLength = r.u32(52);
  f.kvdOffset = r.u32(56);
  f.kvdLength = r.u32(60);
  EXPECT_EQ(r.u64(64), 0u);  // no supercompression global data
  EXPECT_EQ(r.u64(72), 0u);
  for (std::uint32_t l = 0; l < std::max(1u, f.levels); ++l)
    f.levelIndex.push_back({r.u64(80 + 24 * l), r.u64(88 + 24 * l), r.u64(96 + 24 * l)});
  for (std::size_t at = f.kvdOffset; at < f.kvdOffset + f.kvdLength;) {
    const std::uint32_t length = r.u32(at);
    const char* kv = reinterpret_cast<const char*>(bytes.data() + at + 4);
    const std::string key(kv);
    const std::string value(kv + key.size() + 1, kv + length);
    f.keyValues[key] = value.substr(0, value.find('\0'));
    at += 4 + (length + 3) / 4 * 4;
  }
  return f;
}

Cubemap numberedCube(int n) {
  Cubemap cube(n, 4);
  for (int f = 0; f < 6; ++f)
    for (int y = 0; y < n; ++y)
      for (int x = 0; x < n; ++x) {
        float* p = cube.faces[f].pixel(x, y);
        p[0] = static_cast<float>(f + 1);
        p[1] = static_cast<float>(x) / n;
        p[2] = static_cast<float>(y) / n * 100;
        p[3] = 1;
      }
  return cube;
}

TEST(Ktx2, FileFollowsTheSpecification) {
  test::TempDir dir;
  const auto path = dir.path() / "cube.ktx2";
  const Cubemap cube = numberedCube(16);
  writeKtx2(path, cube);
  const auto bytes = slurp(path);
  const Ktx2File f = parse(bytes);
  EXPECT_EQ(f.vkFormat, 97u);  // VK_FORMAT_R16G16B16A16_SFLOAT
  EXPECT_EQ(f.typeSize, 2u);
  EXPECT_EQ(f.width, 16u);
  EXPECT_EQ(f.height, 16u);
  EXPECT_EQ(f.depth, 0u);
  EXPECT_EQ(f.layers, 0u);
  EXPECT_EQ(f.faces, 6u);
  EXPECT_EQ(f.levels, 1u);
  EXPECT_EQ(f.scheme, 0u);
  EXPECT_EQ(f.keyValues.at("KTXorientation"), "rd");
  EXPECT_EQ(f.keyValues.count("KTXwriter"), 1u);

  // Data format descriptor: one basic block, RGBSDA / BT.709 / linear, four 16-bit float samples.
  Reader r{bytes};
  const std::size_t d = f.dfdOffset;
  EXPECT_EQ(r.u32(d), f.dfdLength);
  EXPECT_EQ(r.u32(d + 4), 0u);                  // vendor 0, type 0
  EXPECT_EQ(r.u32(d + 8) & 0xFFFF, 2u);         // version 2
  EXPECT_EQ(r.u32(d + 8) >> 16, 24u + 16 * 4);  // block size
  EXPECT_EQ(r.u32(d + 12) & 0xFF, 1u);          // KHR_DF_MODEL_RGBSDA
  EXPECT_EQ((r.u32(d + 12) >> 8) & 0xFF, 1u);   // BT709
  EXPECT_EQ((r.u32(d + 12) >> 16) & 0xFF, 1u);  // linear
  EXPECT_EQ(r.u32(d + 20) & 0xFF, 8u);          // bytesPlane0
  const std::uint32_t channels[4] = {0, 1, 2, 15};
  for (int s = 0; s < 4; ++s) {
    const std::uint32_t w = r.u32(d + 28 + 16 * s);
    EXPECT_EQ(w & 0xFFFF, 16u * s) << "bit offset";
    EXPECT_EQ((w >> 16) & 0xFF, 15u) << "bit length - 1";
    EXPECT_EQ((w >> 24) & 0x0F, channels[s]) << "channel id";
    EXPECT_EQ((w >> 24) & 0xC0, 0xC0u) << "float | signed";
  }

  // Level 0: six faces in order, rows top first, aligned to 8 bytes.
  const auto [offset, length, uncompressed] = f.levelIndex[0];
  EXPECT_EQ(offset % 8, 0u);
  EXPECT_EQ(length, 6u * 16 * 16 * 8);
  EXPECT_EQ(uncompressed, length);
  ASSERT_LE(offset + length, bytes.size());
  for (int face = 0; face < 6; ++face)
    for (int y = 0; y < 16; ++y)
      for (int x = 0; x < 16; ++x) {
        const std::size_t at = offset + ((static_cast<std::size_t>(face) * 16 + y) * 16 + x) * 8;
        const float* p = cube.faces[face].pixel(x, y);
        for (int k = 0; k < 4; ++k)
          ASSERT_EQ(r.half16(at + 2 * k), static_cast<float>(half(p[k])))
              << "face " << face << " texel " << x << "," << y << " channel " << k;
      }
  const Cubemap back = readKtx2(path);
  for (int face = 0; face < 6; ++face)
    for (std::size_t i = 0; i < back.faces[face].pixels.size(); ++i)
      ASSERT_EQ(back.faces[face].pixels[i], static_cast<float>(half(cube.faces[face].pixels[i])));
}

TEST(Ktx2, MipChainIsStoredSmallestFirstAndKeepsTheMean) {
  test::TempDir dir;
  const auto path = dir.path() / "mips.ktx2";
  const Cubemap cube = numberedCube(32);
  Ktx2Options options;
  options.mipmaps = true;
  options.float32 = true;
  writeKtx2(path, cube, options);
  const auto bytes = slurp(path);
  const Ktx2File f = parse(bytes);
  EXPECT_EQ(f.vkFormat, 109u);  // VK_FORMAT_R32G32B32A32_SFLOAT
  ASSERT_EQ(f.levels, 6u);      // 32, 16, 8, 4, 2, 1
  for (std::uint32_t l = 0; l < f.levels; ++l) {
    const std::uint64_t n = 32u >> l;
    EXPECT_EQ(f.levelIndex[l][1], 6 * n * n * 16) << "level " << l;
    EXPECT_EQ(f.levelIndex[l][0] % 16, 0u) << "level " << l;
    if (l > 0) {
      EXPECT_LT(f.levelIndex[l][0], f.levelIndex[l - 1][0]) << "smaller levels come first";
    }
  }
  // Face 2's red channel is 3 everywhere; its mean is kept at every level.
  Reader r{bytes};
  for (std::uint32_t l = 0; l < f.levels; ++l) {
    const std::uint64_t n = 32u >> l;
    const std::size_t at = f.levelIndex[l][0] + 2 * n * n * 16;
    float red;
    std::memcpy(&red, bytes.data() + at, 4);
    EXPECT_NEAR(red, 3.0f, 1e-5) << "level " << l;
  }
  (void)r;
}

TEST(Ktx2, AGivenChainAndItsKeyValuesAreStoredAndReadBack) {
  test::TempDir dir;
  std::vector<Cubemap> levels;
  for (int size : {4, 2, 1}) {
    Cubemap c(size, 4);
    for (Image& face : c.faces)
      std::fill(face.pixels.begin(), face.pixels.end(), static_cast<float>(size));
    levels.push_back(std::move(c));
  }
  Ktx2Options o;
  o.keyValues = {{"probe.roughness", "0,0.5,1"}, {"probe.a", "first"}};
  writeKtx2Levels(dir / "chain.ktx2", levels, o);
  const Ktx2Header h = readKtx2Header(dir / "chain.ktx2");
  EXPECT_EQ(h.levels, 3);
  // Sorted by key, byte-wise, as the specification requires: KTX... before probe....
  const std::vector<std::pair<std::string, std::string>> want = {{"KTXorientation", "rd"},
                                                                 {"KTXwriter", "probe"},
                                                                 {"probe.a", "first"},
                                                                 {"probe.roughness", "0,0.5,1"}};
  EXPECT_EQ(h.keyValues, want);
  const Cubemap first = readKtx2(dir / "chain.ktx2");
  EXPECT_EQ(first.size, 4);
  EXPECT_EQ(first.faces[3].pixels[0], 4.0f);
  std::vector<Cubemap> wrong = {Cubemap(4, 4), Cubemap(1, 4)};
  EXPECT_THROW(writeKtx2Levels(dir / "wrong.ktx2", wrong), Error);
  EXPECT_FALSE(std::filesystem::exists(dir / "wrong.ktx2"));
  o.keyValues = {{"KTXwriter", "someone"}};
  EXPECT_THROW(writeKtx2Levels(dir / "dup.ktx2", levels, o), Error);
}

TEST(Ktx2, AnRgTableIsStoredAsOneFaceOfTwoChannelsAndReadBack) {
  test::TempDir dir;
  Image t(5, 3, 3);
  for (std::size_t i = 0; i < t.pixels.size(); ++i) t.pixels[i] = 0.01f * static_cast<float>(i);
  for (bool float32 : {false, true}) {
    Ktx2Options o;
    o.float32 = float32;
    o.keyValues = {{"probe.dfg", "R = A, G = B"}};
    const auto path = dir / (float32 ? "t32.ktx2" : "t16.ktx2");
    writeKtx2Table(path, t, o);
    // The raw header, as the specification lays it out.
    std::ifstream in(path, std::ios::binary);
    std::vector<unsigned char> b((std::istreambuf_iterator<char>(in)),
                                 std::istreambuf_iterator<char>());
    auto u32 = [&](std::size_t at) {
      return b[at] | (b[at + 1] << 8) | (b[at + 2] << 16) | (std::uint32_t(b[at + 3]) << 24);
    };
    EXPECT_EQ(u32(12), float32 ? 103u : 83u);  // VK_FORMAT_R32G32_SFLOAT / R16G16_SFLOAT
    EXPECT_EQ(u32(20), 5u);
    EXPECT_EQ(u32(24), 3u);
    EXPECT_EQ(u32(36), 1u);  // faceCount
    EXPECT_EQ(u32(40), 1u);  // levelCount
    const std::uint32_t dfdOffset = u32(48);
    EXPECT_EQ(u32(dfdOffset), 4u + 24u + 2u * 16u);  // two samples: R and G
    Ktx2Header h;
    const Image back = readKtx2Table(path, {}, &h);
    EXPECT_TRUE(h.table);
    EXPECT_EQ(h.faceSize, 5);
    EXPECT_EQ(h.height, 3);
    ASSERT_EQ(back.channels, 2);
    for (int y = 0; y < 3; ++y)
      for (int x = 0; x < 5; ++x)
        for (int c = 0; c < 2; ++c)
          EXPECT_NEAR(back.at(x, y, c), t.at(x, y, c),
                      float32 ? 0.0f : 1e-3f * t.at(x, y, c) + 1e-6f)
              << x << "," << y;
    EXPECT_EQ(h.keyValues.back(),
              (std::pair<std::string, std::string>{"probe.dfg", "R = A, G = B"}));
    // A table is not a cube map, and a cube map not a table: each refused with one line.
    try {
      readKtx2(path);
      ADD_FAILURE() << "a table read as a cube map";
    } catch (const Error& e) {
      EXPECT_NE(std::string(e.what()).find("2-D table"), std::string::npos) << e.what();
    }
  }
  writeKtx2(dir / "cube.ktx2", Cubemap(2, 4));
  EXPECT_THROW(readKtx2Table(dir / "cube.ktx2"), Error);
}

TEST(Ktx2, BadFilesAreRefusedWithOneLine) {
  test::TempDir dir;
  const auto good = dir.path() / "good.ktx2";
  writeKtx2(good, numberedCube(8));
  const auto bytes = slurp(good);
  auto writeBytes = [&](const std::string& name, const std::vector<std::uint8_t>& b) {
    const auto p = dir.path() / name;
    std::ofstream(p, std::ios::binary)
        .write(reinterpret_cast<const char*>(b.data()), static_cast<std::streamsize>(b.size()));
    return p;
  };
  std::vector<std::pair<std::filesystem::path, std::string>> cases;
  cases.push_back(
      {writeBytes("short.ktx2", {bytes.begin(), bytes.begin() + 40}), "truncated KTX2 header"});
  cases.push_back({writeBytes("cut.ktx2", {bytes.begin(), bytes.end() - 100}), "truncated"});
  auto wrongFormat = bytes;
  wrongFormat[12] = 37;  // R8G8B8A8_UNORM
  cases.push_back({writeBytes("format.ktx2", wrongFormat), "not supported"});
  auto huge = bytes;
  huge[20] = huge[24] = 0xFF;
  huge[21] = huge[25] = 0xFF;  // 65535 x 65535 faces
  cases.push_back({writeBytes("huge.ktx2", huge), "exceed the pixel limit"});
  for (const auto& [path, expected] : cases) {
    try {
      readKtx2(path);
      ADD_FAILURE() << path << " was accepted";
    } catch (const Error& e) {
      const std::string what = e.what();
      EXPECT_NE(what.find(path.filename().string()), std::string::npos) << what;
      EXPECT_NE(what.find(expected), std::string::npos) << what;
      EXPECT_EQ(what.find('\n'), std::string::npos) << what;
    }
  }
}

}  // namespace
}  // namespace probe
