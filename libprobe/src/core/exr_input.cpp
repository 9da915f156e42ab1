#include "exr_input.h"

#include <ImfChannelList.h>
#include <ImfDoubleAttribute.h>
#include <ImfFloatAttribute.h>
#include <ImfFrameBuffer.h>
#include <ImfHeader.h>
#include <ImfIntAttribute.h>
#include <ImfStandardAttributes.h>
#include <ImfStringAttribute.h>
#include <ImfTileDescription.h>

#include <algorithm>
#include <array>
#include <cstdint>
#include <fstream>
#include <string_view>

#include "bands.h"
#include "probe/core/error.h"
#include "probe/core/parallel.h"

namespace probe::detail {
namespace fs = std::filesystem;
namespace {

constexpr std::uint32_t kMagic = 20000630;      // 0x762f3101, little-endian in the file
constexpr std::uint32_t kNonImageFlag = 0x800;  // deep data
constexpr std::uint32_t kMultiPartFlag = 0x1000;

// The magic number and the version field's flags, when the file starts with them.
std::optional<std::uint32_t> exrVersion(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  unsigned char b[8] = {};
  if (!in.read(reinterpret_cast<char*>(b), sizeof b)) return std::nullopt;
  auto word = [&](int i) {
    return static_cast<std::uint32_t>(b[i]) | static_cast<std::uint32_t>(b[i + 1]) << 8 |
           static_cast<std::uint32_t>(b[i + 2]) << 16 | static_cast<std::uint32_t>(b[i + 3]) << 24;
  };
  if (word(0) != kMagic) return std::nullopt;
  return word(4);
}

// A channel as OpenImageIO 2.4 sorts them (exrinput.cpp, ChanNameHolder): by layer (the name up
// to its last '.'), then within a layer the reserved names first in a fixed order, then the rest
// by name.
struct Channel {
  std::string full, layer, suffix;
  Imf::PixelType type;
  int xSampling, ySampling;
  int special = 10000;
};

void setSpecial(Channel& c, bool xyzLayer) {
  static constexpr std::array<std::string_view, 20> kUsual = {
      "R",     "Red", "G",  "Green", "B",  "Blue", "Y",  "real", "imag",  "A",
      "Alpha", "AR",  "RA", "AG",    "GA", "AB",   "BA", "Z",    "Depth", "Zback"};
  // Layers that hold a position or normal (X with Y or Z).
  static constexpr std::array<std::string_view, 21> kXyz = {
      "R", "Red",   "G",  "Green", "B",  "Blue", "X",  "Y",  "Z",     "real", "imag",
      "A", "Alpha", "AR", "RA",    "AG", "GA",   "AB", "BA", "Depth", "Zback"};
  auto find = [&](const auto& list) {
    for (std::size_t i = 0; i < list.size(); ++i)
      if (equalsIgnoreCase(c.suffix, list[i])) return static_cast<int>(i);
    return 10000;
  };
  c.special = xyzLayer ? find(kXyz) : find(kUsual);
}

std::vector<Channel> sortedChannels(const Imf::ChannelList& list) {
  std::vector<Channel> channels;
  for (auto it = list.begin(); it != list.end(); ++it) {
    Channel c{it.name(),
              "",
              it.name(),
              it.channel().type,
              it.channel().xSampling,
              it.channel().ySampling};
    if (const auto dot = c.full.rfind('.'); dot != std::string::npos) {
      c.layer = c.full.substr(0, dot);
      c.suffix = c.full.substr(dot + 1);
    }
    channels.push_back(std::move(c));
  }
  std::sort(channels.begin(), channels.end(),
            [](const Channel& a, const Channel& b) { return a.layer < b.layer; });
  for (auto begin = channels.begin(); begin != channels.end();) {
    auto end = std::find_if(begin, channels.end(),
                            [&](const Channel& c) { return c.layer != begin->layer; });
    auto has = [&](std::string_view s) {
      return std::any_of(begin, end,
                         [&](const Channel& c) { return equalsIgnoreCase(c.suffix, s); });
    };
    const bool xyz = has("X") && (has("Y") || has("Z"));
    for (auto c = begin; c != end; ++c) setSpecial(*c, xyz);
    std::sort(begin, end, [](const Channel& a, const Channel& b) {
      if (a.special != b.special) return a.special < b.special;
      return a.suffix < b.suffix;
    });
    begin = end;
  }
  return channels;
}

bool isLuminanceChroma(const std::vector<Channel>& channels) {
  if (channels.size() < 3 || channels.size() > 4) return false;
  auto has = [&](std::string_view s) {
    return std::any_of(channels.begin(), channels.end(),
                       [&](const Channel& c) { return equalsIgnoreCase(c.suffix, s); });
  };
  if (!has("Y") || !has("BY") || !has("RY")) return false;
  return channels.size() == 3 || has("A") || has("Alpha");
}

PixelType pixelTypeOf(Imf::PixelType type) {
  switch (type) {
    case Imf::UINT:
      return PixelType::UInt32;
    case Imf::HALF:
      return PixelType::Half;
    case Imf::FLOAT:
      return PixelType::Float;
    default:
      return PixelType::Other;
  }
}

int sizeOf(PixelType type) { return type == PixelType::Half ? 2 : 4; }

std::optional<std::string_view> compressionName(Imf::Compression c) {
  for (const ExrCompression& e : kExrCompressions)
    if (e.value == c) return e.name;
  return std::nullopt;
}

// OpenImageIO's names for OpenEXR's standard attributes ("" = not passed on as an attribute).
std::string_view oiioName(std::string_view exr) {
  static constexpr std::array<std::pair<std::string_view, std::string_view>, 20> kNames = {{
      {"cameraTransform", "worldtocamera"},
      {"capDate", "DateTime"},
      {"comments", "ImageDescription"},
      {"owner", "Copyright"},
      {"pixelAspectRatio", "PixelAspectRatio"},
      {"xDensity", "XResolution"},
      {"expTime", "ExposureTime"},
      {"aperture", "FNumber"},
      {"chunkCount", "openexr:chunkCount"},
      {"maxSamplesPerPixel", "openexr:maxSamplesPerPixel"},
      {"dwaCompressionLevel", "openexr:dwaCompressionLevel"},
      {"channels", ""},
      {"compression", ""},
      {"dataWindow", ""},
      {"displayWindow", ""},
      {"envmap", ""},
      {"tiledesc", ""},
      {"tiles", ""},
      {"type", ""},
      {"lineOrder", ""},  // OpenImageIO 2.4.7 does not pass it on either
  }};
  for (const auto& [from, to] : kNames)
    if (exr == from) return to;
  return exr;
}

Attributes headerAttributes(const Imf::Header& header, bool tiled, bool mipmapped,
                            int roundingMode) {
  Attributes a;
  a.set("oiio:ColorSpace", std::string("Linear"));  // OpenImageIO 2.4 says so of every EXR
  if (mipmapped) a.set("openexr:roundingmode", roundingMode);
  if (Imf::hasEnvmap(header)) {
    const bool cube = Imf::envmap(header) == Imf::ENVMAP_CUBE;
    a.set("textureformat", std::string(cube ? "CubeFace Environment" : "LatLong Environment"));
    if (!cube) a.set("oiio:updirection", std::string("y"));
    a.set("oiio:sampleborder", 1);
  } else if (tiled && header.tileDescription().mode == Imf::MIPMAP_LEVELS) {
    a.set("textureformat", std::string("Plain Texture"));
  }
  if (const auto c = compressionName(header.compression())) a.set("compression", std::string(*c));
  for (auto it = header.begin(); it != header.end(); ++it) {
    const std::string_view name = oiioName(it.name());
    if (name.empty()) continue;
    const Imf::Attribute& attribute = it.attribute();
    if (const auto* s = dynamic_cast<const Imf::StringAttribute*>(&attribute)) {
      if (!s->value().empty()) a.set(name, s->value());
    } else if (const auto* i = dynamic_cast<const Imf::IntAttribute*>(&attribute)) {
      a.set(name, i->value());
    } else if (const auto* f = dynamic_cast<const Imf::FloatAttribute*>(&attribute)) {
      a.set(name, f->value());
    } else if (const auto* d = dynamic_cast<const Imf::DoubleAttribute*>(&attribute)) {
      a.set(name, static_cast<float>(d->value()));
    }
    // Vectors, matrices, boxes, chromaticities, rationals, time and key codes are not scalars:
    // probe does not carry them (nor from OpenImageIO's spec).
  }
  if (const auto x = a.number("XResolution"); x && *x != 0.0) {
    const double aspect = a.number("PixelAspectRatio").value_or(0.0);
    a.set("YResolution", static_cast<float>(*x * (aspect != 0.0 ? aspect : 1.0)));
    a.set("ResolutionUnit", std::string("in"));
  }
  if (header.hasName()) a.set("oiio:subimagename", header.name());
  a.set("oiio:subimages", 1);
  return a;
}

}  // namespace

bool hasExrSignature(const fs::path& path) { return exrVersion(path).has_value(); }

ExrInput::ExrInput(ExrInput&&) noexcept = default;
ExrInput& ExrInput::operator=(ExrInput&&) noexcept = default;
ExrInput::~ExrInput() = default;

std::optional<ExrInput> ExrInput::open(const fs::path& path) {
  const std::optional<std::uint32_t> version = exrVersion(path);
  if (!version || (*version & kMultiPartFlag)) return std::nullopt;
  ExrInput input;
  input.path_ = path;
  input.spec_.format = "openexr";
  if (*version & kNonImageFlag) {  // deep: refused by the caller, as OpenImageIO's would be
    input.spec_.deep = true;
    input.spec_.width = input.spec_.height = input.spec_.channels = 1;
    return input;
  }
  useOpenExrThreads();
  try {
    input.file_ = std::make_unique<Imf::InputFile>(path.c_str());
    const Imf::Header& header = input.file_->header();
    const std::vector<Channel> channels = sortedChannels(header.channels());
    if (channels.empty()) throw Error(path, "cannot read image: no channels found");
    if (isLuminanceChroma(channels)) return std::nullopt;
    for (const Channel& c : channels)
      if (c.xSampling != 1 || c.ySampling != 1) return std::nullopt;

    oiio::Spec& spec = input.spec_;
    const Imath::Box2i window = header.dataWindow();
    spec.x = window.min.x;
    spec.y = window.min.y;
    const long width = static_cast<long>(window.max.x) - window.min.x + 1;
    const long height = static_cast<long>(window.max.y) - window.min.y + 1;
    if (width <= 0 || height <= 0 || width > INT32_MAX || height > INT32_MAX)
      throw Error(path, "cannot read image: the data window is empty or too large");
    spec.width = static_cast<int>(width);
    spec.height = static_cast<int>(height);
    spec.channels = static_cast<int>(channels.size());
    bool oneType = true;
    for (const Channel& c : channels) {
      spec.channelNames.push_back(c.full);
      oneType &= c.type == channels.front().type;
      if (spec.alphaChannel < 0 &&
          (equalsIgnoreCase(c.suffix, "A") || equalsIgnoreCase(c.suffix, "Alpha")))
        spec.alphaChannel = static_cast<int>(&c - channels.data());
    }
    // One type throughout: that type; mixed: float (OpenImageIO's basetype_merge).
    spec.pixelType = oneType ? pixelTypeOf(channels.front().type) : PixelType::Float;
    spec.bitsPerSample = 8 * sizeOf(spec.pixelType);
    const bool tiled = header.hasTileDescription();
    if (tiled) {
      spec.tileWidth = static_cast<int>(header.tileDescription().xSize);
      spec.tileHeight = static_cast<int>(header.tileDescription().ySize);
    }
    const bool mipmapped = tiled && header.tileDescription().mode != Imf::ONE_LEVEL;
    spec.attributes =
        headerAttributes(header, tiled, mipmapped,
                         tiled ? static_cast<int>(header.tileDescription().roundingMode) : 0)
            .items();
    return input;
  } catch (const Error&) {
    throw;
  } catch (const std::exception& e) {
    throw Error(path, "cannot read image: " + withoutPath(singleLine(e.what()), path));
  }
}

void ExrInput::readPixels(PixelBuffer& pixels) {
  try {
    const Imath::Box2i window = file_->header().dataWindow();
    const long width = spec_.width, height = spec_.height;
    const int channels = spec_.channels;
    const std::size_t xStride = sizeof(float) * static_cast<std::size_t>(channels);
    const std::size_t yStride = xStride * static_cast<std::size_t>(width);
    const std::size_t rowSamples = static_cast<std::size_t>(width) * channels;
    // Bands of whole chunks (OpenEXR decodes a band's chunks in parallel).
    const int chunkRows = file_->header().compression() == Imf::NO_COMPRESSION ? 1 : 32;
    const int rows = bandRows(yStride, chunkRows, static_cast<int>(height));
    for (long y0 = 0; y0 < height; y0 += rows) {
      const long y1 = std::min<long>(height, y0 + rows);
      float* band = growBand(pixels, rowSamples, y0, y1);
      // Slice::Make takes the band's first pixel and its position in the data window, and forms
      // OpenEXR's base address itself (in integers: no out-of-range pointer arithmetic here,
      // whatever the window's origin).
      const Imath::V2i origin(window.min.x, static_cast<int>(window.min.y + y0));
      Imf::FrameBuffer frame;
      for (int c = 0; c < channels; ++c)
        frame.insert(spec_.channelNames[c], Imf::Slice::Make(Imf::FLOAT, band + c, origin, width,
                                                             y1 - y0, xStride, yStride));
      file_->setFrameBuffer(frame);
      file_->readPixels(origin.y, static_cast<int>(window.min.y + y1 - 1));
    }
  } catch (const std::exception& e) {
    throw Error(path_, "cannot decode pixels (truncated or corrupt file?): " +
                           withoutPath(singleLine(e.what()), path_));
  }
}

}  // namespace probe::detail
