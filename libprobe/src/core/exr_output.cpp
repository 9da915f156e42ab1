#include "exr_output.h"

#include <ImfChannelList.h>
#include <ImfDoubleAttribute.h>
#include <ImfFloatAttribute.h>
#include <ImfFrameBuffer.h>
#include <ImfHeader.h>
#include <ImfIntAttribute.h>
#include <ImfOutputFile.h>
#include <ImfStandardAttributes.h>
#include <ImfStringAttribute.h>

#include <algorithm>
#include <array>
#include <cstdio>
#include <ctime>
#include <optional>
#include <stdexcept>
#include <string_view>

#include "exr_input.h"
#include "probe/core/parallel.h"

namespace probe::detail {
namespace {

bool istartsWith(std::string_view s, std::string_view prefix) {
  return s.size() >= prefix.size() && equalsIgnoreCase(s.substr(0, prefix.size()), prefix);
}

enum class Expect { Any, Float, String };

// OpenImageIO 2.4's translation of its names to OpenEXR's (exroutput.cpp, exr_meta_translation),
// matched case-insensitively on either name; "" drops the attribute.
struct Translation {
  std::string_view oiio, exr;
  Expect type;
};
constexpr std::array<Translation, 20> kTranslations = {{
    {"worldtocamera", "worldToCamera", Expect::Any},
    {"worldtoNDC", "worldToNDC", Expect::Any},
    {"worldtoscreen", "worldToScreen", Expect::Any},
    {"DateTime", "capDate", Expect::String},
    {"ImageDescription", "comments", Expect::String},
    {"description", "comments", Expect::String},
    {"Copyright", "owner", Expect::String},
    {"PixelAspectRatio", "pixelAspectRatio", Expect::Float},
    {"XResolution", "xDensity", Expect::Float},
    {"ExposureTime", "expTime", Expect::Float},
    {"FNumber", "aperture", Expect::Float},
    {"oiio:subimagename", "name", Expect::String},
    {"openexr:dwaCompressionLevel", "dwaCompressionLevel", Expect::Float},
    {"YResolution", "", Expect::Any},
    {"planarconfig", "", Expect::Any},
    {"type", "", Expect::Any},
    {"tiles", "", Expect::Any},
    {"chunkCount", "", Expect::Any},
    {"maxSamplesPerPixel", "", Expect::Any},
    {"openexr:roundingmode", "", Expect::Any},
}};

// Format names OpenImageIO knows: their "format:" attributes are not written into an EXR.
bool isOtherFormatPrefix(std::string_view name) {
  static constexpr std::array<std::string_view, 14> kFormats = {
      "png",  "jpeg", "tiff",     "hdr", "pnm",   "bmp", "gif",
      "webp", "heif", "jpeg2000", "dpx", "targa", "raw", "psd"};
  const auto colon = name.find(':');
  if (colon == std::string_view::npos) return false;
  const std::string_view prefix = name.substr(0, colon);
  return std::any_of(kFormats.begin(), kFormats.end(),
                     [&](std::string_view f) { return equalsIgnoreCase(prefix, f); });
}

// OpenImageIO's rule: "deflate" is zip, and so is a name it does not know.
Imf::Compression compressionOf(std::string_view name) {
  for (const ExrCompression& e : kExrCompressions)
    if (equalsIgnoreCase(name, e.name)) return e.value;
  return Imf::ZIP_COMPRESSION;
}

// One attribute into the header as OpenImageIO's put_parameter does; false when it is dropped.
bool put(Imf::Header& header, const Attribute& a) {
  std::string name = a.name;
  Expect expect = Expect::Any;
  for (const Translation& t : kTranslations)
    if (equalsIgnoreCase(name, t.oiio) || (!t.exr.empty() && equalsIgnoreCase(name, t.exr))) {
      name = std::string(t.exr);
      expect = t.type;
      break;
    }
  if (istartsWith(name, "oiio:") && !equalsIgnoreCase(name, "oiio:ConstantColor") &&
      !equalsIgnoreCase(name, "oiio:AverageColor") && !equalsIgnoreCase(name, "oiio:SHA-1"))
    return false;
  if (isOtherFormatPrefix(name) || istartsWith(name, "ICCProfile:") || name.empty()) return false;
  try {
    if (const int* i = std::get_if<int>(&a.value)) {
      if (expect == Expect::Float)
        header.insert(name, Imf::FloatAttribute(static_cast<float>(*i)));
      else if (expect == Expect::Any)
        header.insert(name, Imf::IntAttribute(*i));
      else
        return false;
    } else if (const float* f = std::get_if<float>(&a.value)) {
      if (expect == Expect::String) return false;
      header.insert(name, Imf::FloatAttribute(*f));
    } else if (const std::string* s = std::get_if<std::string>(&a.value)) {
      if (expect == Expect::Float) return false;
      header.insert(name, Imf::StringAttribute(*s));
    }
  } catch (const std::exception&) {
    return false;  // a name OpenEXR keeps for another type (OpenImageIO skips those too)
  }
  return true;
}

Imf::Header headerFor(const oiio::Spec& spec) {
  Imf::Header header(spec.width, spec.height);
  const Imf::PixelType type = spec.pixelType == PixelType::Half ? Imf::HALF : Imf::FLOAT;
  for (const std::string& name : spec.channelNames)
    header.channels().insert(name, Imf::Channel(type));

  Attributes attributes;
  for (const Attribute& a : spec.attributes) attributes.set(a.name, a.value);

  // Compression, with a level after a colon ("dwaa:45"; zip's level is OpenImageIO's 4).
  const std::string text = attributes.string("compression").value_or("zip");
  const std::string method = text.substr(0, text.find(':'));
  int quality = -1;
  if (const auto colon = text.find(':'); colon != std::string::npos) {
    try {
      quality = std::stoi(text.substr(colon + 1));
    } catch (const std::exception&) {
      quality = -1;
    }
  }
  header.compression() = compressionOf(method);
  if (istartsWith(method, "zip"))
    header.zipCompressionLevel() = quality >= 1 && quality <= 9 ? quality : 4;
  // DWA's level (45, OpenEXR's default, when none is given) is also kept as an attribute, so
  // that a reader knows it; any other compression keeps what the attributes say.
  if (istartsWith(method, "dwa")) {
    const float level = quality > 0 ? static_cast<float>(quality) : 45.0f;
    header.dwaCompressionLevel() = level;
    attributes.set("openexr:dwaCompressionLevel", level);
  }
  attributes.erase("compression");

  // A capture date when none is given (OpenImageIO's writer adds the time of writing).
  if (!attributes.find("DateTime")) {
    const std::time_t now = std::time(nullptr);
    std::tm local{};
    localtime_r(&now, &local);
    char date[96];  // room for any int the fields could hold
    std::snprintf(date, sizeof date, "%04d:%02d:%02d %02d:%02d:%02d", local.tm_year + 1900,
                  local.tm_mon + 1, local.tm_mday, local.tm_hour, local.tm_min, local.tm_sec);
    attributes.set("DateTime", std::string(date));
  }

  if (const std::optional<std::string> format = attributes.string("textureformat")) {
    if (equalsIgnoreCase(*format, "CubeFace Environment"))
      header.insert("envmap", Imf::EnvmapAttribute(Imf::ENVMAP_CUBE));
    else if (equalsIgnoreCase(*format, "LatLong Environment"))
      header.insert("envmap", Imf::EnvmapAttribute(Imf::ENVMAP_LATLONG));
  }

  // Density and aspect made consistent (OpenEXR keeps pixels per inch).
  const auto number = [&](std::string_view name) {
    return static_cast<float>(attributes.number(name).value_or(0.0));
  };
  const float aspect = number("PixelAspectRatio"), xDensity = number("XResolution"),
              yDensity = number("YResolution");
  if (aspect == 0.0f && xDensity != 0.0f && yDensity != 0.0f)
    attributes.set("PixelAspectRatio", xDensity / yDensity);
  if (xDensity != 0.0f && yDensity != 0.0f && attributes.string("ResolutionUnit") == "cm") {
    attributes.set("XResolution", xDensity / 2.54f);
    attributes.set("YResolution", yDensity / 2.54f);
  }

  for (const Attribute& a : attributes.items()) {
    // Rows are written top to bottom: always increasing Y. (OpenImageIO's writer honours a
    // "decreasingY" request and then leaves rows out of the file written top to bottom.)
    if (equalsIgnoreCase(a.name, "openexr:lineOrder")) continue;
    put(header, a);
  }
  return header;
}

}  // namespace

void writeExr(const std::filesystem::path& file, const oiio::Spec& spec,
              const std::function<const void*(int y0, int y1)>& rows, int threads) {
  if (spec.pixelType != PixelType::Half && spec.pixelType != PixelType::Float)
    throw std::invalid_argument("OpenEXR output is half or float");
  useOpenExrThreads();
  const Imf::Header header = headerFor(spec);
  // OpenEXR's count is of line buffers compressed at once on its pool; 0 compresses on the
  // caller.
  const int n = resolveThreads(threads);
  Imf::OutputFile out(file.c_str(), header, n == 1 ? 0 : n);
  const Imf::PixelType type = spec.pixelType == PixelType::Half ? Imf::HALF : Imf::FLOAT;
  const std::size_t sample = spec.pixelType == PixelType::Half ? 2 : 4;
  const std::size_t xStride = sample * static_cast<std::size_t>(spec.channels);
  const std::size_t yStride = xStride * static_cast<std::size_t>(spec.width);
  // Bands of 64 rows: whole chunks of every compression (1, 16 or 32 rows).
  for (int y0 = 0; y0 < spec.height; y0 += 64) {
    const int y1 = std::min(spec.height, y0 + 64);
    const char* band = static_cast<const char*>(rows(y0, y1));
    Imf::FrameBuffer frame;
    for (int c = 0; c < spec.channels; ++c)
      frame.insert(spec.channelNames[c],
                   Imf::Slice::Make(type, band + c * sample, Imath::V2i(0, y0), spec.width, y1 - y0,
                                    xStride, yStride));
    out.setFrameBuffer(frame);
    out.writePixels(y1 - y0);
  }
}

}  // namespace probe::detail
