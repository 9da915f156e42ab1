#include "probe/core/image_io.h"

#include <ImfChannelList.h>
#include <ImfFrameBuffer.h>
#include <ImfHeader.h>
#include <ImfInputFile.h>
#include <ImfThreading.h>
#include <OpenImageIO/imageio.h>
#include <unistd.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <limits>
#include <mutex>
#include <system_error>
#include <type_traits>
#include <vector>

#include "bulk_memory.h"
#include "file_prechecks.h"
#include "halves.h"
#include "parallel.h"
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

// The error of an ImageInput/ImageOutput, else OpenImageIO's global one, as one line. Both are
// always fetched so that OpenImageIO does not print unretrieved errors at exit.
template <typename IO>
std::string oiioError(const IO* io) {
  std::string message = io ? io->geterror() : std::string();
  const std::string global = OIIO::geterror();
  if (message.empty()) message = global;
  if (message.empty()) message = "unknown error";
  return singleLine(message);
}
std::string oiioGlobalError() { return oiioError<OIIO::ImageInput>(nullptr); }

// OpenImageIO's messages often repeat the full path, which our Error already puts first:
// shorten it to the file name.
std::string withoutPath(std::string message, const fs::path& path) {
  const std::string full = path.string(), name = path.filename().string();
  if (full == name) return message;
  for (auto at = message.find(full); at != std::string::npos; at = message.find(full, at)) {
    message.replace(at, full.size(), name);
    at += name.size();
  }
  return message;
}

PixelType fromTypeDesc(OIIO::TypeDesc type) {
  switch (type.basetype) {
    case OIIO::TypeDesc::UINT8: return PixelType::UInt8;
    case OIIO::TypeDesc::UINT16: return PixelType::UInt16;
    case OIIO::TypeDesc::UINT32: return PixelType::UInt32;
    case OIIO::TypeDesc::HALF: return PixelType::Half;
    case OIIO::TypeDesc::FLOAT: return PixelType::Float;
    case OIIO::TypeDesc::DOUBLE: return PixelType::Double;
    default: return PixelType::Other;
  }
}

Attributes attributesFromSpec(const OIIO::ImageSpec& spec) {
  Attributes attributes;
  for (const OIIO::ParamValue& p : spec.extra_attribs) {
    const OIIO::TypeDesc t = p.type();
    if (p.nvalues() != 1 || t.aggregate != OIIO::TypeDesc::SCALAR || t.arraylen != 0) continue;
    switch (t.basetype) {
      case OIIO::TypeDesc::INT8:
      case OIIO::TypeDesc::UINT8:
      case OIIO::TypeDesc::INT16:
      case OIIO::TypeDesc::UINT16:
      case OIIO::TypeDesc::INT32:
        attributes.set(p.name().string(), p.get_int());
        break;
      case OIIO::TypeDesc::UINT32: {
        const unsigned v = p.get<unsigned>();
        if (v <= static_cast<unsigned>(std::numeric_limits<int>::max()))
          attributes.set(p.name().string(), static_cast<int>(v));
        break;
      }
      case OIIO::TypeDesc::HALF:
      case OIIO::TypeDesc::FLOAT:
      case OIIO::TypeDesc::DOUBLE:
        attributes.set(p.name().string(), p.get_float());
        break;
      case OIIO::TypeDesc::STRING:
        attributes.set(p.name().string(), p.get_string());
        break;
      default:
        break;  // arrays, matrices, timecodes: not carried
    }
  }
  return attributes;
}

// An open image file, header checked against the limits.
struct OpenedInput {
  std::unique_ptr<OIIO::ImageInput> input;
  ImageHeader header;
};

// OpenImageIO's own header limits (checked inside its readers, before their allocations), kept
// at this read's limits. They are process-wide: set only when they change.
void setLibraryLimits(const ReadLimits& limits) {
  static std::mutex mutex;
  static std::uint64_t lastBytes = 0;
  static int lastChannels = 0;
  const std::lock_guard<std::mutex> lock(mutex);
  if (limits.maxBytes == lastBytes && limits.maxChannels == lastChannels) return;
  const std::uint64_t mb = std::clamp<std::uint64_t>((limits.maxBytes + (1u << 20) - 1) >> 20, 1, 1u << 30);
  OIIO::attribute("limits:imagesize_MB", static_cast<int>(mb));
  OIIO::attribute("limits:channels", std::max(1, limits.maxChannels));
  lastBytes = limits.maxBytes;
  lastChannels = limits.maxChannels;
}

OpenedInput openChecked(const fs::path& path, const ReadLimits& limits) {
  checkReadable(path);
  detail::precheckImageFile(path, limits);  // claims the libraries would allocate or read unchecked
  setLibraryLimits(limits);
  OIIO::ImageSpec config;
  config.attribute("oiio:UnassociatedAlpha", 1);  // keep stored values: no premultiplication
  auto input = OIIO::ImageInput::open(path.string(), &config);
  if (!input) throw Error(path, "cannot read image: " + withoutPath(oiioGlobalError(), path));

  const OIIO::ImageSpec& spec = input->spec();
  if (spec.width <= 0 || spec.height <= 0 || spec.nchannels <= 0) {
    throw Error(path, "header gives an empty image (" + std::to_string(spec.width) + " x " +
                          std::to_string(spec.height) + ", " + std::to_string(spec.nchannels) +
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
  if (spec.nchannels > limits.maxChannels) {
    throw Error(path, "header claims " + std::to_string(spec.nchannels) +
                          " channels, more than the limit of " +
                          std::to_string(limits.maxChannels));
  }
  if (spec.depth > 1) throw Error(path, "volume images are not supported");
  if (spec.deep) throw Error(path, "deep images are not supported");

  OpenedInput opened;
  opened.header.format = input->format_name();
  opened.header.width = spec.width;
  opened.header.height = spec.height;
  opened.header.channels = spec.nchannels;
  opened.header.channelNames = spec.channelnames;
  if (static_cast<int>(opened.header.channelNames.size()) != spec.nchannels)
    opened.header.channelNames = defaultChannelNames(spec.nchannels);
  opened.header.alphaChannel =
      spec.alpha_channel >= 0 && spec.alpha_channel < spec.nchannels ? spec.alpha_channel : -1;
  for (int c = 0; c < spec.nchannels && opened.header.alphaChannel < 0 && spec.nchannels > 1; ++c) {
    std::string name = opened.header.channelNames[c];
    for (char& ch : name) ch = static_cast<char>(std::tolower(static_cast<unsigned char>(ch)));
    if (name == "a" || name == "alpha") opened.header.alphaChannel = c;
  }
  // Per-channel formats differ only in exotic EXRs; the widest decides what we report.
  OIIO::TypeDesc type = spec.format;
  for (const auto& f : spec.channelformats)
    if (f.size() > type.size()) type = f;
  opened.header.pixelType = fromTypeDesc(type);
  opened.header.bitsPerSample = spec.get_int_attribute("oiio:BitsPerSample",
                                                       static_cast<int>(type.size() * 8));
  opened.header.subimages = std::max(1, spec.get_int_attribute("oiio:subimages", 1));
  opened.header.attributes = attributesFromSpec(spec);
  opened.header.exposure = exposureFromAttributes(opened.header.attributes);
  opened.input = std::move(input);
  return opened;
}

// Refuses a read whose decoded buffer would pass the memory budget, before any allocation.
void checkBudget(const fs::path& path, const ImageHeader& header, std::size_t bytesPerSample,
                 const ReadLimits& limits) {
  const std::uint64_t bytes = static_cast<std::uint64_t>(header.width) * static_cast<std::uint64_t>(header.height) *
                              static_cast<std::uint64_t>(header.channels) * bytesPerSample;
  if (bytes > limits.maxBytes) {
    char text[160];
    std::snprintf(text, sizeof text, "decoding needs %.2f GiB, more than the memory budget of %.2f GiB",
                  static_cast<double>(bytes) / (1u << 30), static_cast<double>(limits.maxBytes) / (1u << 30));
    throw Error(path, text);
  }
}

// Rows per band: about 16 MB of decoded data, in whole multiples of `unit` rows (a tile's or an
// OpenEXR chunk's height), at most the image's height.
int bandRows(std::size_t rowBytes, int unit, int height) {
  const std::size_t target = std::size_t{16} << 20;
  const int rows = static_cast<int>(std::clamp<std::size_t>(target / std::max<std::size_t>(rowBytes, 1), 1, 1 << 20));
  return std::min(std::max(1, rows / unit) * unit, height);
}

// Band [y0, y1) of an image of `rowSamples` samples a row: `v` grown to hold rows up to y1 within
// capacity reserved once for the whole image (reserved pages cost no memory until written, so
// memory follows the decoded rows), and where row y0 goes.
template <typename T>
T* growBand(std::vector<T>& v, std::size_t rowSamples, long y0, long y1) {
  v.resize(rowSamples * static_cast<std::size_t>(y1));
  return v.data() + rowSamples * static_cast<std::size_t>(y0);
}

// Decodes the image band by band. For each band of rows [y0, y1), `grow(y0, y1)` makes room for
// the rows decoded so far and returns where row y0 goes: the buffer grows only as data decodes, so
// a file whose header claims far more than it holds fails at its first missing band.
template <typename Grow>
void readPixels(const fs::path& path, OIIO::ImageInput& input, OIIO::TypeDesc type, Grow&& grow) {
  const OIIO::ImageSpec& spec = input.spec();
  const int channels = spec.nchannels;
  auto fail = [&] {
    throw Error(path, "cannot decode pixels (truncated or corrupt file?): " +
                          withoutPath(oiioError(&input), path));
  };
  const std::size_t line = static_cast<std::size_t>(spec.width) * channels * type.size();
  const int rows = bandRows(line, std::max(1, spec.tile_height), spec.height);
  for (int y0 = 0; y0 < spec.height; y0 += rows) {
    const int y1 = std::min(spec.height, y0 + rows);
    auto* out = reinterpret_cast<char*>(grow(y0, y1));
    if (spec.tile_width == 0) {
      // Scanline files line by line, straight into place: for PNG this is 1.4x faster than
      // read_image, which decodes into a buffer of its own first (docs/benchmarks.md).
      for (int y = y0; y < y1; ++y)
        if (!input.read_scanline(spec.y + y, spec.z, type, out + static_cast<std::size_t>(y - y0) * line)) fail();
    } else if (!input.read_tiles(0, 0, spec.x, spec.x + spec.width, spec.y + y0, spec.y + y1, spec.z,
                                 spec.z + std::max(1, spec.depth), 0, channels, type, out)) {
      fail();
    }
    // Some decoders report a short read as an error while still returning true.
    if (input.has_error()) fail();
  }
}

// OpenEXR pixels straight through OpenEXR's own reader into float slices: three times faster
// than going through OpenImageIO's conversion here (docs/benchmarks.md), same values. The
// header (and so the channel order and names) still comes from OpenImageIO.
// Returns false, having read nothing, for files that need OpenImageIO's general path
// (subsampled luminance/chroma channels).
bool readExrPixels(const fs::path& path, const ImageHeader& header, std::vector<float>& pixels) {
  static std::once_flag threads;
  std::call_once(threads, [] {
    Imf::setGlobalThreadCount(hardwareThreads());  // OpenEXR's own pool (probe/core/parallel.h)
  });
  try {
    Imf::InputFile file(path.string().c_str());
    const Imath::Box2i window = file.header().dataWindow();
    const long width = static_cast<long>(window.max.x) - window.min.x + 1;
    const long height = static_cast<long>(window.max.y) - window.min.y + 1;
    if (width != header.width || height != header.height)
      throw Error(path, "OpenEXR data window does not match the header");
    for (int c = 0; c < header.channels; ++c) {
      const Imf::Channel* channel = file.header().channels().findChannel(header.channelNames[c]);
      if (!channel || channel->xSampling != 1 || channel->ySampling != 1) return false;
    }
    const std::size_t xStride = sizeof(float) * static_cast<std::size_t>(header.channels);
    const std::size_t yStride = xStride * static_cast<std::size_t>(width);
    const std::size_t rowSamples = static_cast<std::size_t>(width) * header.channels;
    // Bands of whole chunks (OpenEXR decodes a band's chunks in parallel).
    const int chunkRows = file.header().compression() == Imf::NO_COMPRESSION ? 1 : 32;
    const int rows = bandRows(yStride, chunkRows, static_cast<int>(height));
    for (long y0 = 0; y0 < height; y0 += rows) {
      const long y1 = std::min<long>(height, y0 + rows);
      float* band = growBand(pixels, rowSamples, y0, y1);
      // Slice::Make takes the band's first pixel and its position in the data window, and forms
      // OpenEXR's base address itself (in integers: no out-of-range pointer arithmetic here,
      // whatever the window's origin).
      const Imath::V2i origin(window.min.x, static_cast<int>(window.min.y + y0));
      Imf::FrameBuffer frame;
      for (int c = 0; c < header.channels; ++c)
        frame.insert(header.channelNames[c],
                     Imf::Slice::Make(Imf::FLOAT, band + c, origin, width, y1 - y0, xStride, yStride));
      file.setFrameBuffer(frame);
      file.readPixels(origin.y, static_cast<int>(window.min.y + y1 - 1));
    }
    return true;
  } catch (const Error&) {
    throw;
  } catch (const std::exception& e) {
    throw Error(path, "cannot decode pixels (truncated or corrupt file?): " +
                          withoutPath(singleLine(e.what()), path));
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
  static const std::array<const char*, 7> kFormats = {"png", "jpeg", "tiff", "hdr",
                                                      "openexr", "exr", "pnm"};
  const auto colon = lower.find(':');
  if (colon == std::string::npos) return false;
  const std::string prefix = lower.substr(0, colon);
  for (const char* f : kFormats)
    if (prefix == f) return prefix != targetFormat && !(prefix == "exr" && targetFormat == "openexr");
  return false;
}

void addAttributes(OIIO::ImageSpec& spec, const Attributes& attributes,
                   const std::string& targetFormat) {
  for (const Attribute& a : attributes.items()) {
    if (isEncodingAttribute(a.name, targetFormat)) continue;
    std::visit([&](const auto& v) { spec.attribute(a.name, v); }, a.value);
  }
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
    case OutputKind::Exr: return "openexr";
    case OutputKind::Hdr: return "hdr";
    case OutputKind::Png: return "png";
    case OutputKind::Jpeg: return "jpeg";
    case OutputKind::Tiff: return "tiff";
  }
  return "";
}

void checkCompression(const fs::path& path, const std::string& compression) {
  static const std::array<const char*, 10> kValid = {"none", "rle",  "zips", "zip",  "piz",
                                                     "pxr24", "b44", "b44a", "dwaa", "dwab"};
  const std::string base = compression.substr(0, compression.find(':'));
  for (const char* v : kValid)
    if (base == v) return;
  throw Error(path, "unknown OpenEXR compression '" + compression +
                        "' (valid: none, rle, zips, zip, piz, pxr24, b44, b44a, dwaa, dwab)");
}

// Opens the temporary, writes the pixels, closes, renames. One place for every format.
// Opens `path` for `spec` under a temporary name, runs write(output) (false: failed), closes and
// renames into place: one error line naming the file on any failure, no partial output.
template <typename Write>
void writeAtomicallyThroughOiio(const fs::path& path, const OIIO::ImageSpec& spec, Write&& write) {
  auto output = OIIO::ImageOutput::create(path.string());
  if (!output) throw Error(path, "cannot write: " + oiioGlobalError());
  AtomicFile file(path);
  if (!output->open(file.tempPath().string(), spec)) {
    throw Error(path, "cannot write: " + oiioError(output.get()));
  }
  const bool wrote = write(*output);
  const bool closed = output->close();
  if (!wrote || !closed) throw Error(path, "cannot write: " + oiioError(output.get()));
  file.commit();
}

void writeThroughOiio(const fs::path& path, const OIIO::ImageSpec& spec,
                      OIIO::TypeDesc dataType, const void* data) {
  writeAtomicallyThroughOiio(path, spec, [&](OIIO::ImageOutput& output) { return output.write_image(dataType, data); });
}

// The same for rows made band by band: fill(y0, y1, buffer) writes rows [y0, y1) of the
// output's layout into buffer, as samples of `type` (FLOAT or HALF, Sample); bands of OpenEXR's
// chunk height (32 rows for PIZ) multiples.
template <typename Sample, typename Fill>
void writeBandsThroughOiio(const fs::path& path, const OIIO::ImageSpec& spec, OIIO::TypeDesc type, Fill&& fill) {
  writeAtomicallyThroughOiio(path, spec, [&](OIIO::ImageOutput& output) {
    const std::size_t row = static_cast<std::size_t>(spec.width) * spec.nchannels;
    const int rows = std::min(spec.height, 64);
    std::vector<Sample> buffer(row * static_cast<std::size_t>(rows));
    for (int y0 = 0; y0 < spec.height; y0 += rows) {
      const int y1 = std::min(spec.height, y0 + rows);
      fill(y0, y1, buffer.data());
      if (!output.write_scanlines(spec.y + y0, spec.y + y1, 0, type, buffer.data())) return false;
    }
    return true;
  });
}

}  // namespace

std::uint64_t defaultMemoryBudget() {
  static const std::uint64_t budget = [] {
    const long pages = ::sysconf(_SC_PHYS_PAGES), pageSize = ::sysconf(_SC_PAGESIZE);
    const std::uint64_t physical =
        pages > 0 && pageSize > 0 ? static_cast<std::uint64_t>(pages) * static_cast<std::uint64_t>(pageSize) : 0;
    return std::max(physical / 2, std::uint64_t{1} << 30);
  }();
  return budget;
}

std::string_view pixelTypeName(PixelType type) {
  switch (type) {
    case PixelType::UInt8: return "uint8";
    case PixelType::UInt16: return "uint16";
    case PixelType::UInt32: return "uint32";
    case PixelType::Half: return "half";
    case PixelType::Float: return "float";
    case PixelType::Double: return "double";
    case PixelType::Other: return "other";
  }
  return "other";
}

bool isFloatingPoint(PixelType type) {
  return type == PixelType::Half || type == PixelType::Float || type == PixelType::Double;
}

const std::vector<std::string>& imageOutputExtensions() {
  static const std::vector<std::string> kExtensions = {".exr", ".hdr", ".png", ".jpg",
                                                       ".jpeg", ".tif", ".tiff"};
  return kExtensions;
}

ImageHeader readImageHeader(const fs::path& path, const ReadLimits& limits) {
  return openChecked(path, limits).header;
}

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
  const std::size_t rowSamples = static_cast<std::size_t>(image.width) * static_cast<std::size_t>(image.channels);
  image.pixels.clear();
  detail::reserveBulk(image.pixels, rowSamples * static_cast<std::size_t>(image.height));
  // Multi-part and subsampled OpenEXR files take OpenImageIO's general path.
  const bool exr = header.format == "openexr" && header.subimages == 1;
  if (!exr || !readExrPixels(path, header, image.pixels)) {
    readPixels(path, *opened.input, OIIO::TypeDesc::FLOAT,
               [&](int y0, int y1) { return growBand(image.pixels, rowSamples, y0, y1); });
  }
}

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
  const bool compact = bits == 8 && storage == CodeStorage::Compact;
  checkBudget(path, header, compact ? 1 : sizeof(std::uint16_t), limits);
  const std::size_t rowSamples = static_cast<std::size_t>(image.width) * static_cast<std::size_t>(image.channels);
  if (compact) {
    detail::reserveBulk(image.bytes, rowSamples * static_cast<std::size_t>(image.height));
    readPixels(path, *opened.input, OIIO::TypeDesc::UINT8,
               [&](int y0, int y1) { return growBand(image.bytes, rowSamples, y0, y1); });
    return image;
  }
  detail::reserveBulk(image.codes, rowSamples * static_cast<std::size_t>(image.height));
  if (bits == 8) {
    // Each band decoded as bytes into one reused buffer, then widened into place.
    // (A band is widened when the next one starts, the last after the loop.)
    std::vector<std::uint8_t> bytes;
    auto widen = [&] { image.codes.insert(image.codes.end(), bytes.begin(), bytes.end()); };
    readPixels(path, *opened.input, OIIO::TypeDesc::UINT8, [&](int y0, int y1) {
      widen();
      bytes.resize(rowSamples * static_cast<std::size_t>(y1 - y0));
      return bytes.data();
    });
    widen();
  } else {
    readPixels(path, *opened.input, OIIO::TypeDesc::UINT16,
               [&](int y0, int y1) { return growBand(image.codes, rowSamples, y0, y1); });
  }
  return image;
}

WriteReport writeImage(const fs::path& path, const Image& image, const WriteOptions& options) {
  if (image.empty() || image.width <= 0 || image.height <= 0 || image.channels <= 0)
    throw Error(path, "cannot write an empty image");
  if (image.pixels.size() != image.pixelCount() * static_cast<std::size_t>(image.channels))
    throw Error(path, "image buffer does not match its size");
  const std::size_t row = static_cast<std::size_t>(image.width) * image.channels;
  return writeImageRows(
      path, image, [&](int y0, int) { return image.pixels.data() + static_cast<std::size_t>(y0) * row; },
      options);
}

WriteReport writeImageRows(const fs::path& path, const Image& image, const RowSource& rows,
                           const WriteOptions& options) {
  const OutputKind kind = outputKind(path);
  if (image.width <= 0 || image.height <= 0 || image.channels <= 0)
    throw Error(path, "cannot write an empty image");

  int outChannels = image.channels;
  OIIO::TypeDesc fileType = OIIO::TypeDesc::FLOAT;
  float lowest = -std::numeric_limits<float>::max();
  float highest = std::numeric_limits<float>::max();
  switch (kind) {
    case OutputKind::Exr:
      checkCompression(path, options.exrCompression);
      if (options.exrPixelType == PixelType::Half) {
        fileType = OIIO::TypeDesc::HALF;
        lowest = -kHalfMax;
        highest = kHalfMax;
      } else if (options.exrPixelType != PixelType::Float) {
        throw Error(path, "OpenEXR output is half or float");
      }
      break;
    case OutputKind::Hdr:
      outChannels = 3;  // RGBE holds RGB only
      lowest = 0.0f;
      break;
    case OutputKind::Png:
    case OutputKind::Jpeg:
      fileType = OIIO::TypeDesc::UINT8;
      lowest = 0.0f;
      highest = 1.0f;
      if (kind == OutputKind::Jpeg && outChannels > 3) outChannels = 3;
      break;
    case OutputKind::Tiff:
      break;
  }

  // One pass that fixes what the file type cannot hold, into a buffer of the output's layout,
  // band by band as the rows are written (a whole-image copy would be one more image of fresh
  // memory, the slowest part of writing a phone-sized radiance map here).
  WriteReport report;
  // 8-bit outputs through a transfer: each colour sample to its code (as code / 255, which
  // OpenImageIO's conversion to 8 bits gives back exactly); alpha as it is.
  std::optional<TransferCurve> encode;
  if (options.ldrTransfer && (kind == OutputKind::Png || kind == OutputKind::Jpeg))
    encode.emplace(*options.ldrTransfer, 255, std::max(1, outChannels == 4 || outChannels == 2 ? outChannels - 1 : outChannels));
  const int encodeAlpha = outChannels == 4 || outChannels == 2 ? outChannels - 1 : -1;
  // One row of samples fixed for the file, into dst (outChannels per pixel); returns how many
  // were clamped.
  auto fixRow = [&](const float* src, float* dst) {
    std::uint64_t clamped = 0;
    for (int x = 0; x < image.width; ++x, src += image.channels, dst += outChannels) {
      for (int c = 0; c < outChannels; ++c) {
        // Same layout: channel for channel. Fewer output channels: RGB from RGB(A), grey to RGB.
        const int from = (outChannels == image.channels || image.channels >= 3) ? c : 0;
        float v = src[from];
        if (!std::isfinite(v)) {
          v = 0.0f;
          ++clamped;
        } else if (v < lowest || v > highest) {
          v = std::clamp(v, lowest, highest);
          ++clamped;
        }
        if (encode && c != encodeAlpha) v = static_cast<float>(encode->encode(c, v)) / 255.0f;
        dst[c] = v;
      }
    }
    return clamped;
  };
  // A band's rows in parallel (nearly all of the writer's own work, beside the codec's), into
  // the codec's buffer: floats, or half EXR's halves (converted here, F16C where the CPU has it,
  // rather than one more serial pass in OpenImageIO).
  const std::size_t inRow = static_cast<std::size_t>(image.width) * image.channels;
  const std::size_t outRow = static_cast<std::size_t>(image.width) * outChannels;
  std::vector<std::uint64_t> clampedRows;
  auto fillBand = [&](int y0, int y1, auto* buffer) {
    const float* band = rows(y0, y1);
    clampedRows.assign(static_cast<std::size_t>(y1 - y0), 0);
    detail::parallelFor(y1 - y0, 0, [&](int i) {
      const float* src = band + static_cast<std::size_t>(i) * inRow;
      if constexpr (std::is_same_v<std::remove_pointer_t<decltype(buffer)>, float>) {
        clampedRows[i] = fixRow(src, buffer + static_cast<std::size_t>(i) * outRow);
      } else {
        thread_local std::vector<float> fixed;
        fixed.resize(outRow);
        clampedRows[i] = fixRow(src, fixed.data());
        detail::toHalves(fixed.data(), buffer + static_cast<std::size_t>(i) * outRow, outRow);
      }
    });
    for (std::uint64_t n : clampedRows) report.clampedSamples += n;
  };

  OIIO::ImageSpec spec(image.width, image.height, outChannels, fileType);
  if (outChannels == image.channels && static_cast<int>(image.channelNames.size()) == outChannels)
    spec.channelnames = image.channelNames;
  else
    spec.channelnames = defaultChannelNames(outChannels);
  if (spec.channelnames.size() == 4 || spec.channelnames.size() == 2)
    spec.alpha_channel = static_cast<int>(spec.channelnames.size()) - 1;
  if (options.keepAttributes) addAttributes(spec, image.attributes, formatName(kind));
  if (kind == OutputKind::Exr) spec.attribute("compression", options.exrCompression);
  if (kind == OutputKind::Jpeg)
    spec.attribute("compression", "jpeg:" + std::to_string(std::clamp(options.jpegQuality, 1, 100)));
  if (kind == OutputKind::Png || kind == OutputKind::Tiff)
    spec.attribute("oiio:UnassociatedAlpha", 1);
  if (encode) {
    // Say what the codes hold (PNG: an sRGB or gAMA chunk), so that reading the file back
    // decodes it through the same curve.
    const TransferSpec& t = *options.ldrTransfer;
    spec.erase_attribute("oiio:ColorSpace");
    if (t.kind == TransferSpec::Kind::Srgb) spec.attribute("oiio:ColorSpace", "sRGB");
    if (t.kind == TransferSpec::Kind::Linear) spec.attribute("oiio:ColorSpace", "Linear");
    if (t.kind == TransferSpec::Kind::Gamma) {
      char name[32];
      std::snprintf(name, sizeof name, "Gamma%g", t.gamma);
      spec.attribute("oiio:ColorSpace", name);
    }
  }
  if (fileType == OIIO::TypeDesc::HALF)
    writeBandsThroughOiio<std::uint16_t>(path, spec, OIIO::TypeDesc::HALF,
                                         [&](int y0, int y1, std::uint16_t* b) { fillBand(y0, y1, b); });
  else
    writeBandsThroughOiio<float>(path, spec, OIIO::TypeDesc::FLOAT,
                                 [&](int y0, int y1, float* b) { fillBand(y0, y1, b); });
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
  if (image.empty() || image.sampleCount() != image.pixelCount() * static_cast<std::size_t>(image.channels))
    throw Error(path, "cannot write an empty or inconsistent code image");

  const OIIO::TypeDesc type =
      image.bitsPerSample == 8 ? OIIO::TypeDesc::UINT8 : OIIO::TypeDesc::UINT16;
  OIIO::ImageSpec spec(image.width, image.height, image.channels, type);
  if (static_cast<int>(image.channelNames.size()) == image.channels)
    spec.channelnames = image.channelNames;
  if (image.channels == 4 || image.channels == 2) spec.alpha_channel = image.channels - 1;
  if (options.keepAttributes) addAttributes(spec, image.attributes, formatName(kind));
  spec.attribute("oiio:UnassociatedAlpha", 1);
  if (kind == OutputKind::Jpeg)
    spec.attribute("compression", "jpeg:" + std::to_string(std::clamp(options.jpegQuality, 1, 100)));

  if (image.packed()) {
    writeThroughOiio(path, spec, type, image.bytes.data());
  } else if (image.bitsPerSample == 8) {
    std::vector<std::uint8_t> bytes(image.codes.size());
    for (std::size_t i = 0; i < bytes.size(); ++i)
      bytes[i] = static_cast<std::uint8_t>(std::min<uint16_t>(image.codes[i], 255));
    writeThroughOiio(path, spec, type, bytes.data());
  } else {
    writeThroughOiio(path, spec, type, image.codes.data());
  }
}

}  // namespace probe
