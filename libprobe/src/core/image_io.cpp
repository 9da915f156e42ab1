#include "probe/core/image_io.h"

#include <unistd.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <limits>
#include <memory>
#include <mutex>
#include <system_error>
#include <type_traits>
#include <vector>

#include "bands.h"
#include "bulk_memory.h"
#include "exr_input.h"
#include "exr_output.h"
#include "file_prechecks.h"
#include "halves.h"
#include "oiio_module.h"
#include "parallel.h"
#include "png_input.h"
#include "probe/core/atomic_file.h"
#include "probe/core/error.h"
#include "probe/core/parallel.h"

namespace probe {
namespace fs = std::filesystem;
namespace {

constexpr float kHalfMax = 65504.0f;

std::string lowerExtension(const fs::path& path) {
  std::string ext = path.extension().string();
  std::transform(ext.begin(), ext.end(), ext.begin(),
                 [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  return ext;
}

// The problems a file can have before any decoder sees it, each with its own plain message.
void checkReadable(const fs::path& path) {
  std::error_code ec;
  const fs::file_status status = fs::status(path, ec);
  if (ec || !fs::exists(status)) {
    if (ec && ec != std::errc::no_such_file_or_directory) throw Error(path, ec.message());
    throw Error(path, "no such file");
  }
  if (fs::is_directory(status)) throw Error(path, "is a directory, not an image file");
  if (!fs::is_regular_file(status)) throw Error(path, "is not a regular file");
  const auto size = fs::file_size(path, ec);
  if (ec) throw Error(path, ec.message());
  if (size == 0) throw Error(path, "empty file (0 bytes)");
}

// A library's message as one line, "unknown error" when it gave none.
std::string oneLine(const std::string& message) {
  return message.empty() ? std::string("unknown error") : singleLine(message);
}

// An open image file, header checked against the limits: single-part OpenEXR through OpenEXR,
// the usual PNGs through libpng (png_input.h), everything else through the OpenImageIO module.
struct OpenedInput {
  std::optional<detail::ExrInput> exr;
  std::unique_ptr<detail::oiio::Input> input;
  ImageHeader header;
};

// OpenImageIO's own header limits (checked inside its readers, before their allocations), kept
// at this read's limits. They are process-wide: set only when they change.
void setLibraryLimits(const detail::oiio::Module& module, const ReadLimits& limits) {
  static std::mutex mutex;
  static std::uint64_t lastBytes = 0;
  static int lastChannels = 0;
  const std::lock_guard<std::mutex> lock(mutex);
  if (limits.maxBytes == lastBytes && limits.maxChannels == lastChannels) return;
  const std::uint64_t mb =
      std::clamp<std::uint64_t>((limits.maxBytes + (1u << 20) - 1) >> 20, 1, 1u << 30);
  module.setLimits(static_cast<int>(mb), std::max(1, limits.maxChannels));
  lastBytes = limits.maxBytes;
  lastChannels = limits.maxChannels;
}

OpenedInput openChecked(const fs::path& path, const ReadLimits& limits) {
  checkReadable(path);
  detail::precheckImageFile(path, limits);  // claims the libraries would allocate or read unchecked
  OpenedInput opened;
  opened.exr = detail::ExrInput::open(path);
  if (!opened.exr) opened.input = detail::openPng(path);
  if (!opened.exr && !opened.input) {
    const detail::oiio::Module& module = detail::oiio::module();
    setLibraryLimits(module, limits);
    std::string error;
    opened.input = module.open(path.string(), error);
    if (!opened.input) throw Error(path, "cannot read image: " + withoutPath(oneLine(error), path));
  }
  const detail::oiio::Spec& spec = opened.exr ? opened.exr->spec() : opened.input->spec();
  if (spec.width <= 0 || spec.height <= 0 || spec.channels <= 0) {
    throw Error(path, "header gives an empty image (" + std::to_string(spec.width) + " x " +
                          std::to_string(spec.height) + ", " + std::to_string(spec.channels) +
                          " channels)");
  }
  const std::uint64_t pixels = static_cast<std::uint64_t>(spec.width) *
                               static_cast<std::uint64_t>(spec.height) *
                               static_cast<std::uint64_t>(std::max(spec.depth, 1));
  if (pixels > limits.maxPixels) {
    throw Error(path, "header claims " + std::to_string(spec.width) + " x " +
                          std::to_string(spec.height) +
                          (spec.depth > 1 ? " x " + std::to_string(spec.depth) : "") +
                          " pixels, more than the limit of " + std::to_string(limits.maxPixels) +
                          " (corrupt or hostile file?)");
  }
  if (spec.channels > limits.maxChannels) {
    throw Error(path, "header claims " + std::to_string(spec.channels) +
                          " channels, more than the limit of " +
                          std::to_string(limits.maxChannels));
  }
  if (spec.depth > 1) throw Error(path, "volume images are not supported");
  if (spec.deep) throw Error(path, "deep images are not supported");

  ImageHeader& header = opened.header;
  header.format = spec.format;
  header.width = spec.width;
  header.height = spec.height;
  header.channels = spec.channels;
  header.channelNames = spec.channelNames;
  if (static_cast<int>(header.channelNames.size()) != spec.channels)
    header.channelNames = defaultChannelNames(spec.channels);
  header.alphaChannel =
      spec.alphaChannel >= 0 && spec.alphaChannel < spec.channels ? spec.alphaChannel : -1;
  for (int c = 0; c < spec.channels && header.alphaChannel < 0 && spec.channels > 1; ++c) {
    std::string name = header.channelNames[c];
    for (char& ch : name) ch = static_cast<char>(std::tolower(static_cast<unsigned char>(ch)));
    if (name == "a" || name == "alpha") header.alphaChannel = c;
  }
  header.pixelType = spec.pixelType;
  header.bitsPerSample = spec.bitsPerSample;
  header.subimages = std::max(1, spec.subimages);
  for (const Attribute& a : spec.attributes) header.attributes.set(a.name, a.value);
  header.exposure = exposureFromAttributes(header.attributes);
  return opened;
}

// Refuses a read whose decoded buffer would pass the memory budget, before any allocation.
void checkBudget(const fs::path& path, const ImageHeader& header, std::size_t bytesPerSample,
                 const ReadLimits& limits) {
  const std::uint64_t bytes = static_cast<std::uint64_t>(header.width) *
                              static_cast<std::uint64_t>(header.height) *
                              static_cast<std::uint64_t>(header.channels) * bytesPerSample;
  if (bytes > limits.maxBytes) {
    char text[160];
    std::snprintf(
        text, sizeof text, "decoding needs %.2f GiB, more than the memory budget of %.2f GiB",
        static_cast<double>(bytes) / (1u << 30), static_cast<double>(limits.maxBytes) / (1u << 30));
    throw Error(path, text);
  }
}

std::size_t bytesOf(PixelType type) {
  return type == PixelType::UInt8                               ? 1
         : type == PixelType::UInt16 || type == PixelType::Half ? 2
                                                                : 4;
}

// Decodes the image band by band through the OpenImageIO module. For each band of rows [y0, y1),
// `grow(y0, y1)` makes room for the rows decoded so far and returns where row y0 goes: the
// buffer grows only as data decodes, so a file whose header claims far more than it holds fails
// at its first missing band.
template <typename Grow>
void readPixels(const fs::path& path, detail::oiio::Input& input, PixelType type, Grow&& grow) {
  const detail::oiio::Spec& spec = input.spec();
  const std::size_t line = static_cast<std::size_t>(spec.width) * spec.channels * bytesOf(type);
  const int rows = detail::bandRows(line, std::max(1, spec.tileHeight), spec.height);
  for (int y0 = 0; y0 < spec.height; y0 += rows) {
    const int y1 = std::min(spec.height, y0 + rows);
    if (!input.readRows(y0, y1, type, grow(y0, y1)))
      throw Error(path, "cannot decode pixels (truncated or corrupt file?): " +
                            withoutPath(oneLine(input.error()), path));
  }
}

// Attributes that describe a file's encoding, not its content: never copied into another file.
bool isEncodingAttribute(const std::string& name, const std::string& targetFormat) {
  static const std::array<const char*, 5> kEncoding = {"compression", "planarconfig",
                                                       "oiio:bitspersample", "oiio:subimages",
                                                       "oiio:unassociatedalpha"};
  std::string lower = name;
  std::transform(lower.begin(), lower.end(), lower.begin(),
                 [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  for (const char* e : kEncoding)
    if (lower == e) return true;
  // Format-specific namespaces ("png:", "jpeg:", "openexr:", ...) belong to their own format.
  static const std::array<const char*, 7> kFormats = {"png",     "jpeg", "tiff", "hdr",
                                                      "openexr", "exr",  "pnm"};
  const auto colon = lower.find(':');
  if (colon == std::string::npos) return false;
  const std::string prefix = lower.substr(0, colon);
  for (const char* f : kFormats)
    if (prefix == f)
      return prefix != targetFormat && !(prefix == "exr" && targetFormat == "openexr");
  return false;
}

void addAttributes(Attributes& to, const Attributes& attributes, const std::string& targetFormat) {
  for (const Attribute& a : attributes.items())
    if (!isEncodingAttribute(a.name, targetFormat)) to.set(a.name, a.value);
}

enum class OutputKind { Exr, Hdr, Png, Jpeg, Tiff };

OutputKind outputKind(const fs::path& path) {
  const std::string ext = lowerExtension(path);
  if (ext == ".exr") return OutputKind::Exr;
  if (ext == ".hdr") return OutputKind::Hdr;
  if (ext == ".png") return OutputKind::Png;
  if (ext == ".jpg" || ext == ".jpeg") return OutputKind::Jpeg;
  if (ext == ".tif" || ext == ".tiff") return OutputKind::Tiff;
  std::string valid;
  for (const auto& e : imageOutputExtensions()) valid += (valid.empty() ? "" : ", ") + e;
  throw Error(path, "unsupported output format '" + ext + "' (valid: " + valid + ")");
}

const char* formatName(OutputKind kind) {
  switch (kind) {
    case OutputKind::Exr:
      return "openexr";
    case OutputKind::Hdr:
      return "hdr";
    case OutputKind::Png:
      return "png";
    case OutputKind::Jpeg:
      return "jpeg";
    case OutputKind::Tiff:
      return "tiff";
  }
  return "";
}

void checkCompression(const fs::path& path, const std::string& compression) {
  const std::string base = compression.substr(0, compression.find(':'));
  std::string valid;
  for (const detail::ExrCompression& e : detail::kExrCompressions) {
    if (base == e.name) return;
    valid += (valid.empty() ? "" : ", ") + std::string(e.name);
  }
  throw Error(path, "unknown OpenEXR compression '" + compression + "' (valid: " + valid + ")");
}

// Opens `path` for `spec` under a temporary name through the OpenImageIO module, writes rows in
// bands of at most 64 (fill(y0, y1) returns rows [y0, y1) as samples of `type`, contiguous),
// closes and renames into place: one error line naming the file on any failure, no partial
// output.
template <typename Fill>
void writeThroughOiio(const fs::path& path, const detail::oiio::Spec& spec, PixelType type,
                      Fill&& fill) {
  std::string error;
  auto output = detail::oiio::module().create(path.string(), error);
  if (!output) throw Error(path, "cannot write: " + withoutPath(oneLine(error), path));
  AtomicFile file(path);
  auto fail = [&] {
    throw Error(path, "cannot write: " + withoutPath(oneLine(output->error()), path));
  };
  if (!output->open(file.tempPath().string(), spec)) fail();
  bool wrote = true;
  for (int y0 = 0; y0 < spec.height && wrote; y0 += 64) {
    const int y1 = std::min(spec.height, y0 + 64);
    wrote = output->writeRows(y0, y1, type, fill(y0, y1));
  }
  const bool closed = output->close();
  if (!wrote || !closed) fail();
  file.commit();
}

}  // namespace

std::uint64_t defaultMemoryBudget() {
  static const std::uint64_t budget = [] {
    const long pages = ::sysconf(_SC_PHYS_PAGES), pageSize = ::sysconf(_SC_PAGESIZE);
    const std::uint64_t physical =
        pages > 0 && pageSize > 0
            ? static_cast<std::uint64_t>(pages) * static_cast<std::uint64_t>(pageSize)
            : 0;
    return std::max(physical / 2, std::uint64_t{1} << 30);
  }();
  return budget;
}

std::string_view pixelTypeName(PixelType type) {
  switch (type) {
    case PixelType::UInt8:
      return "uint8";
    case PixelType::UInt16:
      return "uint16";
    case PixelType::UInt32:
      return "uint32";
    case PixelType::Half:
      return "half";
    case PixelType::Float:
      return "float";
    case PixelType::Double:
      return "double";
    case PixelType::Other:
      return "other";
  }
  return "other";
}

const std::vector<std::string>& imageOutputExtensions() {
  static const std::vector<std::string> kExtensions = {".exr",  ".hdr", ".png", ".jpg",
                                                       ".jpeg", ".tif", ".tiff"};
  return kExtensions;
}

ImageHeader readImageHeader(const fs::path& path, const ReadLimits& limits) {
  return openChecked(path, limits).header;
}

namespace {

// The file into `image`, its buffer reused when large enough.
void readImageInto(const fs::path& path, Image& image, ImageHeader& header,
                   const ReadLimits& limits) {
  OpenedInput opened = openChecked(path, limits);
  checkBudget(path, opened.header, sizeof(float), limits);
  header = opened.header;
  image.width = header.width;
  image.height = header.height;
  image.channels = header.channels;
  image.channelNames = header.channelNames;
  image.attributes = header.attributes;
  const std::size_t rowSamples =
      static_cast<std::size_t>(image.width) * static_cast<std::size_t>(image.channels);
  image.pixels.clear();
  detail::reserveBulk(image.pixels, rowSamples * static_cast<std::size_t>(image.height));
  // Single-part OpenEXR straight through OpenEXR into float slices: three times faster than
  // OpenImageIO's conversion (docs/benchmarks.md), same values.
  if (opened.exr) {
    opened.exr->readPixels(image.pixels);
  } else {
    readPixels(path, *opened.input, PixelType::Float,
               [&](int y0, int y1) { return detail::growBand(image.pixels, rowSamples, y0, y1); });
  }
}

}  // namespace

Image readImage(const fs::path& path, ImageHeader& header, const ReadLimits& limits) {
  Image image;
  readImageInto(path, image, header, limits);
  return image;
}

Image readImage(const fs::path& path, const ReadLimits& limits) {
  ImageHeader header;
  return readImage(path, header, limits);
}

CodeImage readCodeImage(const fs::path& path, const ReadLimits& limits, CodeStorage storage) {
  OpenedInput opened = openChecked(path, limits);
  const ImageHeader& header = opened.header;
  if (header.pixelType != PixelType::UInt8 && header.pixelType != PixelType::UInt16) {
    throw Error(path, "holds " + std::string(pixelTypeName(header.pixelType)) +
                          " pixels; code values need an 8- or 16-bit integer file");
  }
  const int bits = header.pixelType == PixelType::UInt8 ? 8 : 16;
  CodeImage image;
  image.width = header.width;
  image.height = header.height;
  image.channels = header.channels;
  image.bitsPerSample = bits;
  image.channelNames = header.channelNames;
  image.attributes = header.attributes;
  image.alphaChannel = header.alphaChannel;
  image.lossy = header.format == "jpeg";
  const bool compact = bits == 8 && storage == CodeStorage::Compact;
  checkBudget(path, header, compact ? 1 : sizeof(std::uint16_t), limits);
  const std::size_t rowSamples =
      static_cast<std::size_t>(image.width) * static_cast<std::size_t>(image.channels);
  if (compact) {
    detail::reserveBulk(image.bytes, rowSamples * static_cast<std::size_t>(image.height));
    readPixels(path, *opened.input, PixelType::UInt8,
               [&](int y0, int y1) { return detail::growBand(image.bytes, rowSamples, y0, y1); });
    return image;
  }
  detail::reserveBulk(image.codes, rowSamples * static_cast<std::size_t>(image.height));
  if (bits == 8) {
    // Each band decoded as bytes into one reused buffer, then widened into place.
    // (A band is widened when the next one starts, the last after the loop.)
    std::vector<std::uint8_t> bytes;
    auto widen = [&] { image.codes.insert(image.codes.end(), bytes.begin(), bytes.end()); };
    readPixels(path, *opened.input, PixelType::UInt8, [&](int y0, int y1) {
      widen();
      bytes.resize(rowSamples * static_cast<std::size_t>(y1 - y0));
      return bytes.data();
    });
    widen();
  } else {
    readPixels(path, *opened.input, PixelType::UInt16,
               [&](int y0, int y1) { return detail::growBand(image.codes, rowSamples, y0, y1); });
  }
  return image;
}

namespace {

// What an output file holds: its channels, its sample type and the range it can store.
struct OutputSamples {
  int channels = 0;
  PixelType type = PixelType::Float;
  float lowest = -std::numeric_limits<float>::max();
  float highest = std::numeric_limits<float>::max();
};

OutputSamples outputSamples(const fs::path& path, OutputKind kind, int imageChannels,
                            const WriteOptions& options) {
  OutputSamples out;
  out.channels = imageChannels;
  switch (kind) {
    case OutputKind::Exr:
      checkCompression(path, options.exrCompression);
      if (options.exrPixelType == PixelType::Half) {
        out.type = PixelType::Half;
        out.lowest = -kHalfMax;
        out.highest = kHalfMax;
      } else if (options.exrPixelType != PixelType::Float) {
        throw Error(path, "OpenEXR output is half or float");
      }
      break;
    case OutputKind::Hdr:
      out.channels = 3;  // RGBE holds RGB only
      out.lowest = 0.0f;
      break;
    case OutputKind::Png:
    case OutputKind::Jpeg:
      out.type = PixelType::UInt8;
      out.lowest = 0.0f;
      out.highest = 1.0f;
      if (kind == OutputKind::Jpeg && out.channels > 3) out.channels = 3;
      break;
    case OutputKind::Tiff:
      break;
  }
  return out;
}

// One pass that fixes what the file type cannot hold, a row at a time: non-finite samples to 0,
// the rest clamped to the file's range, channels mapped to the output's, and 8-bit outputs
// through a transfer (each colour sample to its code, as code / 255, which OpenImageIO's
// conversion to 8 bits gives back exactly; alpha as it is).
class RowFixer {
 public:
  RowFixer(int width, int inChannels, const OutputSamples& out, OutputKind kind,
           const WriteOptions& options)
      : width_(width), in_(inChannels), out_(out) {
    const int alpha = out.channels == 4 || out.channels == 2 ? out.channels - 1 : -1;
    if (options.ldrTransfer && (kind == OutputKind::Png || kind == OutputKind::Jpeg)) {
      encode_ = std::make_unique<const TransferCurve>(
          *options.ldrTransfer, 255, std::max(1, alpha >= 0 ? alpha : out.channels));
      encodeAlpha_ = alpha;
    }
  }
  bool encodes() const { return encode_ != nullptr; }
  // One row of samples fixed for the file, into dst (the output's channels per pixel); returns
  // how many were clamped.
  std::uint64_t operator()(const float* src, float* dst) const {
    std::uint64_t clamped = 0;
    const int outChannels = out_.channels;
    for (int x = 0; x < width_; ++x, src += in_, dst += outChannels) {
      for (int c = 0; c < outChannels; ++c) {
        // Same layout: channel for channel. Fewer output channels: RGB from RGB(A), grey to RGB.
        const int from = (outChannels == in_ || in_ >= 3) ? c : 0;
        float v = src[from];
        if (!std::isfinite(v)) {
          v = 0.0f;
          ++clamped;
        } else if (v < out_.lowest || v > out_.highest) {
          v = std::clamp(v, out_.lowest, out_.highest);
          ++clamped;
        }
        if (encode_ && c != encodeAlpha_) v = static_cast<float>(encode_->encode(c, v)) / 255.0f;
        dst[c] = v;
      }
    }
    return clamped;
  }

 private:
  int width_, in_;
  OutputSamples out_;
  // Held by pointer: GCC 12 at -O1 warns that an optional's vectors "may be used uninitialized".
  std::unique_ptr<const TransferCurve> encode_;
  int encodeAlpha_ = -1;
};

// A band's rows (y1 - y0 rows of inRow samples from `rows`) fixed in parallel (nearly all of the
// writer's own work, beside the codec's), into the codec's buffer of outRow samples a row:
// floats, or half EXR's halves (converted here, F16C where the CPU has it, rather than one more
// serial pass in OpenImageIO). Returns the samples clamped.
template <typename Sample>
std::uint64_t fillBand(const RowSource& rows, const RowFixer& fix, int y0, int y1,
                       std::size_t inRow, std::size_t outRow, Sample* buffer, int threads) {
  const float* band = rows(y0, y1);
  std::vector<std::uint64_t> clampedRows(static_cast<std::size_t>(y1 - y0), 0);
  detail::parallelFor(y1 - y0, threads, [&](int i) {
    const float* src = band + static_cast<std::size_t>(i) * inRow;
    if constexpr (std::is_same_v<Sample, float>) {
      clampedRows[i] = fix(src, buffer + static_cast<std::size_t>(i) * outRow);
    } else {
      thread_local std::vector<float> fixed;
      fixed.resize(outRow);
      clampedRows[i] = fix(src, fixed.data());
      detail::toHalves(fixed.data(), buffer + static_cast<std::size_t>(i) * outRow, outRow);
    }
  });
  std::uint64_t clamped = 0;
  for (std::uint64_t n : clampedRows) clamped += n;
  return clamped;
}

// The file's description: size, channels and their names, and the attributes to write (the
// image's when kept, the codec's settings, and for an encoded 8-bit file the curve its codes
// went through).
detail::oiio::Spec outputSpec(const Image& image, OutputKind kind, const OutputSamples& out,
                              const WriteOptions& options, bool encoded) {
  detail::oiio::Spec spec;
  spec.width = image.width;
  spec.height = image.height;
  spec.channels = out.channels;
  spec.pixelType = out.type;
  if (out.channels == image.channels && static_cast<int>(image.channelNames.size()) == out.channels)
    spec.channelNames = image.channelNames;
  else
    spec.channelNames = defaultChannelNames(out.channels);
  if (spec.channelNames.size() == 4 || spec.channelNames.size() == 2)
    spec.alphaChannel = static_cast<int>(spec.channelNames.size()) - 1;
  Attributes attributes;
  if (options.keepAttributes) addAttributes(attributes, image.attributes, formatName(kind));
  if (kind == OutputKind::Exr) attributes.set("compression", options.exrCompression);
  if (kind == OutputKind::Jpeg)
    attributes.set("compression",
                   "jpeg:" + std::to_string(std::clamp(options.jpegQuality, 1, 100)));
  if (kind == OutputKind::Png || kind == OutputKind::Tiff)
    attributes.set("oiio:UnassociatedAlpha", 1);
  if (encoded) {
    // Say what the codes hold (PNG: an sRGB or gAMA chunk), so that reading the file back
    // decodes it through the same curve.
    const TransferSpec& t = *options.ldrTransfer;
    attributes.erase("oiio:ColorSpace");
    if (t.kind == TransferSpec::Kind::Srgb) attributes.set("oiio:ColorSpace", std::string("sRGB"));
    if (t.kind == TransferSpec::Kind::Linear)
      attributes.set("oiio:ColorSpace", std::string("Linear"));
    if (t.kind == TransferSpec::Kind::Gamma) {
      char name[32];
      std::snprintf(name, sizeof name, "Gamma%g", t.gamma);
      attributes.set("oiio:ColorSpace", std::string(name));
    }
  }
  spec.attributes = attributes.items();
  return spec;
}

}  // namespace

WriteReport writeImage(const fs::path& path, const Image& image, const WriteOptions& options,
                       int threads) {
  if (image.empty() || image.width <= 0 || image.height <= 0 || image.channels <= 0)
    throw Error(path, "cannot write an empty image");
  if (image.pixels.size() != image.pixelCount() * static_cast<std::size_t>(image.channels))
    throw Error(path, "image buffer does not match its size");
  const std::size_t row = static_cast<std::size_t>(image.width) * image.channels;
  return writeImageRows(
      path, image,
      [&](int y0, int) { return image.pixels.data() + static_cast<std::size_t>(y0) * row; },
      options, threads);
}

WriteReport writeImageRows(const fs::path& path, const Image& image, const RowSource& rows,
                           const WriteOptions& options, int threads) {
  const OutputKind kind = outputKind(path);
  if (image.width <= 0 || image.height <= 0 || image.channels <= 0)
    throw Error(path, "cannot write an empty image");
  const OutputSamples out = outputSamples(path, kind, image.channels, options);
  // The fix runs band by band as the rows are written (a whole-image copy would be one more
  // image of fresh memory, the slowest part of writing a phone-sized radiance map here).
  const RowFixer fix(image.width, image.channels, out, kind, options);
  const detail::oiio::Spec spec = outputSpec(image, kind, out, options, fix.encodes());
  const std::size_t inRow = static_cast<std::size_t>(image.width) * image.channels;
  const std::size_t outRow = static_cast<std::size_t>(image.width) * out.channels;
  WriteReport report;
  // Each band fixed for the file into one reused buffer: half bits for a half EXR, floats
  // otherwise (OpenImageIO converts those to the file's type).
  std::vector<std::uint16_t> halves;
  std::vector<float> floats;
  auto band = [&](int y0, int y1) -> const void* {
    const std::size_t n = outRow * static_cast<std::size_t>(y1 - y0);
    if (out.type == PixelType::Half) {
      halves.resize(n);
      report.clampedSamples += fillBand(rows, fix, y0, y1, inRow, outRow, halves.data(), threads);
      return halves.data();
    }
    floats.resize(n);
    report.clampedSamples += fillBand(rows, fix, y0, y1, inRow, outRow, floats.data(), threads);
    return floats.data();
  };
  if (kind != OutputKind::Exr) {
    writeThroughOiio(path, spec, PixelType::Float, band);
    return report;
  }
  // Straight through OpenEXR (exr_output.h): an EXR job never opens the OpenImageIO module.
  AtomicFile file(path);
  try {
    detail::writeExr(file.tempPath(), spec, band, threads);
  } catch (const Error&) {
    throw;
  } catch (const std::exception& e) {
    throw Error(path, "cannot write: " + withoutPath(oneLine(e.what()), file.tempPath()));
  }
  file.commit();
  return report;
}

void writeCodeImage(const fs::path& path, const CodeImage& image, const WriteOptions& options) {
  const OutputKind kind = outputKind(path);
  if (kind != OutputKind::Png && kind != OutputKind::Tiff && kind != OutputKind::Jpeg)
    throw Error(path, "code values are written as .png, .tif or .jpg");
  if (image.bitsPerSample != 8 && image.bitsPerSample != 16)
    throw Error(path, "code images are 8 or 16 bit, not " + std::to_string(image.bitsPerSample));
  if (kind == OutputKind::Jpeg && image.bitsPerSample != 8)
    throw Error(path, "JPEG holds 8-bit codes only; write 16-bit codes as .png or .tif");
  if (image.empty() ||
      image.sampleCount() != image.pixelCount() * static_cast<std::size_t>(image.channels))
    throw Error(path, "cannot write an empty or inconsistent code image");

  detail::oiio::Spec spec;
  spec.width = image.width;
  spec.height = image.height;
  spec.channels = image.channels;
  spec.pixelType = image.bitsPerSample == 8 ? PixelType::UInt8 : PixelType::UInt16;
  spec.channelNames = static_cast<int>(image.channelNames.size()) == image.channels
                          ? image.channelNames
                          : defaultChannelNames(image.channels);
  if (image.channels == 4 || image.channels == 2) spec.alphaChannel = image.channels - 1;
  Attributes attributes;
  if (options.keepAttributes) addAttributes(attributes, image.attributes, formatName(kind));
  attributes.set("oiio:UnassociatedAlpha", 1);
  if (kind == OutputKind::Jpeg)
    attributes.set("compression",
                   "jpeg:" + std::to_string(std::clamp(options.jpegQuality, 1, 100)));
  spec.attributes = attributes.items();

  const std::size_t row = static_cast<std::size_t>(image.width) * image.channels;
  if (image.packed()) {
    writeThroughOiio(path, spec, spec.pixelType,
                     [&](int y0, int) { return image.bytes.data() + y0 * row; });
  } else if (image.bitsPerSample == 8) {
    std::vector<std::uint8_t> bytes;
    writeThroughOiio(path, spec, spec.pixelType, [&](int y0, int y1) {
      bytes.resize(row * static_cast<std::size_t>(y1 - y0));
      const std::uint16_t* codes = image.codes.data() + y0 * row;
      for (std::size_t i = 0; i < bytes.size(); ++i)
        bytes[i] = static_cast<std::uint8_t>(std::min<std::uint16_t>(codes[i], 255));
      return bytes.data();
    });
  } else {
    writeThroughOiio(path, spec, spec.pixelType,
                     [&](int y0, int) { return image.codes.data() + y0 * row; });
  }
}

}  // namespace probe
