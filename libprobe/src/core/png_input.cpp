#include "png_input.h"

#include <png.h>

#include <cmath>
#include <csetjmp>
#include <cstdio>
#include <cstring>
#include <string>
#include <string_view>
#include <vector>

namespace probe::detail {
namespace fs = std::filesystem;
namespace {

// libpng reports errors by longjmp. Every call into it that can fail is made from a function
// below that sets the jump buffer and holds nothing with a destructor, so that a jump skips no
// C++ clean-up; the message is kept in a fixed buffer.
struct Decoder {
  std::FILE* file = nullptr;
  png_structp png = nullptr;
  png_infop info = nullptr;
  char message[256] = "";

  ~Decoder() {
    if (png) png_destroy_read_struct(&png, info ? &info : nullptr, nullptr);
    if (file) std::fclose(file);
  }
};

extern "C" void keepError(png_structp png, png_const_charp text) {
  auto* decoder = static_cast<Decoder*>(png_get_error_ptr(png));
  std::snprintf(decoder->message, sizeof decoder->message, "%s", text ? text : "libpng error");
  png_longjmp(png, 1);
}

// Warnings (a bad CRC in an ancillary chunk, an unknown sRGB intent, ...) are dropped, as
// OpenImageIO drops them.
extern "C" void ignoreWarning(png_structp, png_const_charp) {}

bool readInfo(Decoder& d) {
  if (setjmp(png_jmpbuf(d.png))) return false;
  png_init_io(d.png, d.file);
  png_read_info(d.png, d.info);
  if (png_get_bit_depth(d.png, d.info) == 16) png_set_swap(d.png);  // PNG is big-endian
  png_read_update_info(d.png, d.info);
  return true;
}

bool readRow(Decoder& d, png_bytep row) {
  if (setjmp(png_jmpbuf(d.png))) return false;
  png_read_row(d.png, row, nullptr);
  return true;
}

// What makes a file OpenImageIO's to read: anything it turns into something this reader does
// not make (expanded palettes and bit depths, alpha from tRNS, interlaced passes) and the
// metadata it decodes with code of its own (ICC profiles, Exif in eXIf or in ImageMagick's text
// chunk, XMP), and the rarer chunks libpng reads that this reader has not been checked against.
bool needsOpenImageIO(const Decoder& d) {
  const int depth = png_get_bit_depth(d.png, d.info);
  const int colour = png_get_color_type(d.png, d.info);
  if (depth != 8 && depth != 16) return true;
  if (colour != PNG_COLOR_TYPE_GRAY && colour != PNG_COLOR_TYPE_GRAY_ALPHA &&
      colour != PNG_COLOR_TYPE_RGB && colour != PNG_COLOR_TYPE_RGB_ALPHA)
    return true;
  if (png_get_interlace_type(d.png, d.info) != PNG_INTERLACE_NONE) return true;
  constexpr png_uint_32 kOthers = PNG_INFO_PLTE | PNG_INFO_tRNS | PNG_INFO_iCCP | PNG_INFO_eXIf |
                                  PNG_INFO_sPLT | PNG_INFO_hIST | PNG_INFO_sCAL | PNG_INFO_pCAL;
  if (png_get_valid(d.png, d.info, kOthers)) return true;
  png_textp text = nullptr;
  const int texts = png_get_text(d.png, d.info, &text, nullptr);
  for (int i = 0; i < texts; ++i) {
    const std::string_view key = text[i].key ? text[i].key : "";
    if (equalsIgnoreCase(key, "XML:com.adobe.xmp") ||
        equalsIgnoreCase(key, "Raw profile type exif"))
      return true;
  }
  return false;
}

// Sets like OpenImageIO's ImageSpec::attribute: an attribute of the same name (in any case) is
// replaced where it stands, under the new spelling.
void setAttribute(std::vector<Attribute>& attributes, const std::string& name,
                  AttributeValue value) {
  for (Attribute& a : attributes)
    if (equalsIgnoreCase(a.name, name)) {
      a.name = name;
      a.value = std::move(value);
      return;
    }
  attributes.push_back({name, std::move(value)});
}

// The description OpenImageIO 2.4.7's PNG reader gives (png_pvt.h, read_info), opened with
// "oiio:UnassociatedAlpha" as the module opens every file.
oiio::Spec describe(const Decoder& d) {
  oiio::Spec spec;
  spec.format = "png";
  spec.width = static_cast<int>(png_get_image_width(d.png, d.info));
  spec.height = static_cast<int>(png_get_image_height(d.png, d.info));
  spec.channels = png_get_channels(d.png, d.info);
  const bool sixteen = png_get_bit_depth(d.png, d.info) == 16;
  spec.pixelType = sixteen ? PixelType::UInt16 : PixelType::UInt8;
  spec.bitsPerSample = sixteen ? 16 : 8;
  switch (spec.channels) {
    case 1:
      spec.channelNames = {"Y"};
      break;
    case 2:
      spec.channelNames = {"Y", "A"}, spec.alphaChannel = 1;
      break;
    case 3:
      spec.channelNames = {"R", "G", "B"};
      break;
    default:
      spec.channelNames = {"R", "G", "B", "A"}, spec.alphaChannel = 3;
      break;
  }
  std::vector<Attribute>& attributes = spec.attributes;
  int intent = 0;
  double gamma = 0.0;
  if (png_get_sRGB(d.png, d.info, &intent)) {
    setAttribute(attributes, "oiio:ColorSpace", std::string("sRGB"));
  } else if (png_get_gAMA(d.png, d.info, &gamma) && gamma > 0.0) {
    // OpenImageIO rounds the exponent to hundredths (2.2, not 2.19998).
    float g = static_cast<float>(1.0 / gamma);
    g = std::round(static_cast<float>(100.0 * g)) / 100.0f;
    setAttribute(attributes, "oiio:Gamma", g);
    char name[32];
    std::snprintf(name, sizeof name, "Gamma%.2g", static_cast<double>(g));
    setAttribute(attributes, "oiio:ColorSpace",
                 g == 1.0f ? std::string("linear") : std::string(name));
  } else {
    setAttribute(attributes, "oiio:ColorSpace", std::string("sRGB"));
  }
  png_timep time = nullptr;
  if (png_get_tIME(d.png, d.info, &time) && time) {
    char date[64];
    std::snprintf(date, sizeof date, "%4d:%02d:%02d %02d:%02d:%02d", time->year, time->month,
                  time->day, time->hour, time->minute, time->second);
    setAttribute(attributes, "DateTime", std::string(date));
  }
  png_textp text = nullptr;
  const int texts = png_get_text(d.png, d.info, &text, nullptr);
  for (int i = 0; i < texts; ++i) {
    const std::string key = text[i].key ? text[i].key : "";
    std::string value = text[i].text ? text[i].text : "";
    if (key.empty()) continue;  // ImageSpec::attribute ignores an empty name
    if (equalsIgnoreCase(key, "Description"))
      setAttribute(attributes, "ImageDescription", std::move(value));
    else if (equalsIgnoreCase(key, "Author"))
      setAttribute(attributes, "Artist", std::move(value));
    else if (equalsIgnoreCase(key, "Title"))
      setAttribute(attributes, "DocumentName", std::move(value));
    else
      setAttribute(attributes, key, std::move(value));
  }
  spec.x = static_cast<int>(png_get_x_offset_pixels(d.png, d.info));
  spec.y = static_cast<int>(png_get_y_offset_pixels(d.png, d.info));
  png_uint_32 resX = 0, resY = 0;
  int unit = 0;
  if (png_get_pHYs(d.png, d.info, &resX, &resY, &unit)) {
    float scale = 1;
    if (unit == PNG_RESOLUTION_METER) {
      scale = static_cast<float>(2.54 / 100.0);  // to inches, as other formats give it
      setAttribute(attributes, "ResolutionUnit", std::string("inch"));
    } else {
      setAttribute(attributes, "ResolutionUnit", std::string("none"));
    }
    setAttribute(attributes, "XResolution", static_cast<float>(resX) * scale);
    setAttribute(attributes, "YResolution", static_cast<float>(resY) * scale);
  }
  const float aspect = png_get_pixel_aspect_ratio(d.png, d.info);
  if (aspect != 0 && aspect != 1) setAttribute(attributes, "PixelAspectRatio", aspect);
  setAttribute(attributes, "oiio:UnassociatedAlpha", 1);
  return spec;
}

class PngInput final : public oiio::Input {
 public:
  PngInput(std::unique_ptr<Decoder> decoder, oiio::Spec spec)
      : decoder_(std::move(decoder)), spec_(std::move(spec)) {
    rowBytes_ = png_get_rowbytes(decoder_->png, decoder_->info);
  }

  const oiio::Spec& spec() const override { return spec_; }

  bool readRows(int y0, int y1, PixelType type, void* out) override {
    if (y0 != next_ || y1 < y0 || y1 > spec_.height) {
      error_ = "rows " + std::to_string(y0) + " to " + std::to_string(y1) +
               " asked for out of order (the next is " + std::to_string(next_) + ")";
      return false;
    }
    const bool sixteen = spec_.pixelType == PixelType::UInt16;
    const bool native = type == spec_.pixelType;
    if (!native && type != PixelType::Float) {
      error_ = "cannot convert " + std::string(pixelTypeName(spec_.pixelType)) + " rows to " +
               std::string(pixelTypeName(type));
      return false;
    }
    if (!native) row_.resize(rowBytes_);
    const std::size_t samples = static_cast<std::size_t>(spec_.width) * spec_.channels;
    auto* bytes = static_cast<unsigned char*>(out);
    for (int y = y0; y < y1; ++y) {
      unsigned char* target =
          native ? bytes + rowBytes_ * static_cast<std::size_t>(y - y0) : row_.data();
      if (!readRow(*decoder_, target)) {
        error_ = decoder_->message;
        next_ = -1;  // libpng's state after an error is not to be read on
        return false;
      }
      ++next_;
      if (native) continue;
      // As OpenImageIO converts (fmath.h, convert_type): code times 1 / (2^bits - 1).
      float* row = static_cast<float*>(out) + samples * static_cast<std::size_t>(y - y0);
      if (sixteen) {
        constexpr float kScale = 1.0f / 65535.0f;
        const unsigned char* p = row_.data();
        for (std::size_t i = 0; i < samples; ++i) {
          std::uint16_t v;
          std::memcpy(&v, p + 2 * i, 2);
          row[i] = static_cast<float>(v) * kScale;
        }
      } else {
        constexpr float kScale = 1.0f / 255.0f;
        for (std::size_t i = 0; i < samples; ++i) row[i] = static_cast<float>(row_[i]) * kScale;
      }
    }
    return true;
  }

  std::string error() override {
    return error_.empty() ? std::string("unknown libpng error") : error_;
  }

 private:
  std::unique_ptr<Decoder> decoder_;
  oiio::Spec spec_;
  std::size_t rowBytes_ = 0;
  std::vector<unsigned char> row_;
  int next_ = 0;
  std::string error_;
};

}  // namespace

std::unique_ptr<oiio::Input> openPng(const fs::path& path) {
  auto decoder = std::make_unique<Decoder>();
  decoder->file = std::fopen(path.c_str(), "rb");
  if (!decoder->file) return nullptr;
  unsigned char signature[8];
  if (std::fread(signature, 1, sizeof signature, decoder->file) != sizeof signature ||
      png_sig_cmp(signature, 0, sizeof signature) != 0)
    return nullptr;
  decoder->png =
      png_create_read_struct(PNG_LIBPNG_VER_STRING, decoder.get(), keepError, ignoreWarning);
  if (!decoder->png) return nullptr;
  decoder->info = png_create_info_struct(decoder->png);
  if (!decoder->info) return nullptr;
  png_set_sig_bytes(decoder->png, sizeof signature);
  if (!readInfo(*decoder) || needsOpenImageIO(*decoder)) return nullptr;
  oiio::Spec spec = describe(*decoder);
  const std::size_t bytes = spec.pixelType == PixelType::UInt16 ? 2 : 1;
  if (png_get_rowbytes(decoder->png, decoder->info) !=
      static_cast<std::size_t>(spec.width) * spec.channels * bytes)
    return nullptr;
  return std::make_unique<PngInput>(std::move(decoder), std::move(spec));
}

}  // namespace probe::detail
